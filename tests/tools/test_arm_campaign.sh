#!/usr/bin/env bash
# arm_campaign end to end on a small campaign: the result files are the same
# bytes under mpirun -np 1 and -np 3 and without a launcher; the counts agree
# with the per-scene records; the report is written; a rank that dies leaves
# a checkpoint naming the rank and the scene, and --resume finishes only the
# missing scenes, giving the same bytes; a scene whose planner is bypassed by
# a bad plan is counted as a collision and the exit code says so.
set -uo pipefail
B=${ARMSIL_BUILD:-build}
C=$B/bin/arm_campaign
d=$(mktemp -d /tmp/armsil_campaign_XXXXXX); trap 'rm -rf "$d"' EXIT
echo "1..9"
fail() { echo "not ok - $*"; tail -20 "$d/log" 2>/dev/null; exit 1; }
MPI=(mpirun --allow-run-as-root --oversubscribe)
A=(--scenes 20 --seed 7 --timeout 15 --spacing 5 --progress none)

"${MPI[@]}" -np 1 "$C" "${A[@]}" --out "$d/np1" >>"$d/log" 2>&1 || fail "campaign under mpirun -np 1"
"${MPI[@]}" -np 3 "$C" "${A[@]}" --out "$d/np3" >>"$d/log" 2>&1 || fail "campaign under mpirun -np 3"
cmp -s "$d/np1/campaign.json" "$d/np3/campaign.json" && cmp -s "$d/np1/results.jsonl" "$d/np3/results.jsonl" ||
  fail "campaign.json or results.jsonl differ between 1 and 3 ranks"
echo "ok 1 - 20 scenes on 1 and 3 ranks: identical campaign.json and results.jsonl"

python3 - "$d/np1" <<'PY' >>"$d/log" 2>&1 || fail "counts do not match the records"
import json, sys
d = sys.argv[1]
v = json.load(open(d + "/campaign.json"))
recs = [json.loads(l) for l in open(d + "/results.jsonl")]
k = v["counts"]
assert [r["index"] for r in recs] == list(range(20)), "one record per scene, sorted"
assert k["scenes"] == 20
assert k["solved"] == sum(r.get("plan_status") == "solved" for r in recs)
assert k["reached_goal"] == sum(bool(r.get("reached_goal")) for r in recs)
assert k["collisions"] == sum(bool(r.get("collision")) for r in recs) == 0, "planned runs must not collide"
assert k["timeouts"] == sum(r["status"] == "timeout" for r in recs)
# The independent tube check of every run: counted (runs with a breach), and
# a planned run never leaves its certified tube.
assert k["tube_breaches"] is not None, "tube breaches recorded as null"
assert k["tube_breaches"] == sum(r.get("tube_breaches", 0) > 0 for r in recs) == 0, k["tube_breaches"]
assert k["reached_goal"] <= k["solved"]
assert k["solved"] > 0 and k["reached_goal"] > 0, "a campaign that solves nothing tests nothing"
assert k["solved"] + k["no_path"] + sum(n for r, n in k["refused"].items() if r.startswith("planner")) \
    + k["errors"] == 20
assert v["quantiles"]["min_clearance_m"]["min"] > 0
assert v["verdict"] == "no_collision"
assert len(v["failing_runs"]) == sum(not r.get("reached_goal") for r in recs)
print("counts", k)
PY
echo "ok 2 - counts agree with the per-scene records, no collision, no tube breach, verdict no_collision"

[[ -s "$d/np1/report.html" ]] && grep -q "data:image/png;base64" "$d/np1/report.html" &&
  grep -q "Quantiles" "$d/np1/report.html" || fail "report.html missing or without histograms"
[[ -s "$d/np1/timings.json" ]] || fail "timings.json missing"
if grep -q "wall\|plan_time_ms\|real_time_factor" "$d/np1/campaign.json" "$d/np1/results.jsonl"; then
  fail "wall-clock figures in the compared files"
fi
echo "ok 3 - report.html with histograms; wall-clock figures only in timings.json"

"$C" "${A[@]}" --scenes 6 --out "$d/single" >>"$d/log" 2>&1 || fail "campaign without a launcher"
head -6 "$d/np1/results.jsonl" | cmp -s - "$d/single/results.jsonl" || fail "no-launcher records differ"
echo "ok 4 - without mpirun it runs as one rank, the same records"

"${MPI[@]}" -np 3 "$C" "${A[@]}" --out "$d/res" --die-at 7 >"$d/die.out" 2>"$d/die.err"; rc=$?
cat "$d/die.err" >>"$d/log"
[[ $rc -ne 0 ]] || fail "a dying rank must fail the campaign"
grep -q "rank 1 died (signal 6) while running scene 7" "$d/die.err" || fail "the error does not name rank 1 and scene 7"
[[ ! -e "$d/res/campaign.json" && -n "$(cat "$d/res"/checkpoint/*.records.jsonl 2>/dev/null)" ]] ||
  fail "the dead campaign must leave a checkpoint and no verdict"
done_before=$(cat "$d/res"/checkpoint/*.records.jsonl | wc -l)
echo "ok 5 - a dying rank names itself and its scene and leaves a checkpoint ($done_before scenes)"

if "$C" "${A[@]}" --out "$d/res" >"$d/log2" 2>&1; then fail "a second run over a checkpoint without --resume"; fi
grep -q "pass --resume" "$d/log2" || fail "refusal does not say --resume"
"${MPI[@]}" -np 2 "$C" "${A[@]}" --out "$d/res" --resume >>"$d/log" 2>&1 || fail "resume"
cmp -s "$d/np1/campaign.json" "$d/res/campaign.json" && cmp -s "$d/np1/results.jsonl" "$d/res/results.jsonl" ||
  fail "resumed campaign differs from the uninterrupted one"
ran=$(cat "$d/res"/checkpoint/a1-*.records.jsonl | wc -l)
[[ $((ran + done_before)) -eq 20 ]] || fail "resume ran $ran scenes, $done_before were done already"
echo "ok 6 - --resume on 2 ranks ran only the $ran missing scenes: identical bytes"

"$C" "${A[@]}" --scenes 3 --inject-bad-plan 1 --out "$d/bad" >"$d/bad.out" 2>"$d/bad.err"; rc=$?
cat "$d/bad.err" >>"$d/log"
[[ $rc -eq 1 ]] || fail "a colliding run must exit 1, got $rc"
grep -q "collided.*random_7_1" "$d/bad.err" || fail "the collision message does not name random_7_1"
python3 -c '
import json, sys
v = json.load(open(sys.argv[1] + "/campaign.json"))
r = [json.loads(l) for l in open(sys.argv[1] + "/results.jsonl")]
assert v["counts"]["collisions"] == 1 and v["verdict"] == "collision", v["counts"]
assert r[1]["collision"] and r[1]["injected_bad_plan"] and not r[0]["collision"] and not r[2]["collision"]
' "$d/bad" || fail "the injected bad plan is not counted as the one collision"
echo "ok 7 - a bad plan injected into scene 1 is counted as a collision, exit 1"

"$B/bin/arm_campaign_report" "$d/bad" --baseline "$d/single" >"$d/cmp.out" 2>>"$d/log" || fail "--baseline report"
grep -q "collisions *0 *1" "$d/cmp.out" && grep -q "Before / after" "$d/bad/report.html" ||
  fail "before/after table missing: $(cat "$d/cmp.out")"
echo "ok 8 - --baseline: before/after table (collisions 0 -> 1)"

"$C" "${A[@]}" --out "$d/int" >>"$d/log" 2>&1 & pid=$!
sleep 4; kill -INT $pid; wait $pid; rc=$?
if [[ $rc -eq 130 ]]; then
  [[ ! -e "$d/int/campaign.json" && -f "$d/int/checkpoint/settings.json" ]] || fail "SIGINT must leave the checkpoint only"
  what="SIGINT stopped it (exit 130)"
elif [[ $rc -eq 0 ]]; then what="the run finished before the SIGINT arrived"
else fail "interrupted campaign exited $rc"; fi
if [[ $rc -eq 130 ]]; then
  "$C" "${A[@]}" --out "$d/int" --resume >>"$d/log" 2>&1 || fail "resume after SIGINT"
fi
cmp -s "$d/np1/campaign.json" "$d/int/campaign.json" || fail "interrupted + resumed campaign differs"
echo "ok 9 - Ctrl-C: $what; resumed: identical campaign.json"
