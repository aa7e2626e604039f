#!/usr/bin/env bash
# arm_tune end to end on a tiny budget: the outputs are byte-identical
# whether the run is whole, stopped after 5 cells and resumed on another
# thread count, or interrupted with SIGINT (exit 130, checkpoint kept) and
# resumed; a changed setting is refused on resume, naming the field.  The
# build's generator (arm_gain_table) rebuilds the C table from the JSON alone,
# byte for byte, and refuses a schedule that lacks its provenance.
set -uo pipefail
B=${ARMSIL_BUILD:-build}
T=$B/bin/arm_tune
d=$(mktemp -d /tmp/armsil_tune_XXXXXX); trap 'rm -rf "$d"' EXIT
fail() { echo "FAIL: $*"; cat "$d/log" 2>/dev/null; exit 1; }
A=(--horizon 0.3 --population 10 --first-restarts 1 --first-generations 2 --generations 1 --progress none)

"$T" "${A[@]}" --out "$d/x.c" 2>>"$d/log" || fail "whole run"
cp "$d/x.c" "$d/whole.c"; cp "$d/x.json" "$d/whole.json"; rm -f "$d/x.c" "$d/x.json" "$d/x.ckpt.json"
# The reproducing command names the normal build's program whatever the
# build directory (the table's bytes do not depend on it).
grep -q "Command: build/bin/arm_tune --horizon 0.3" "$d/whole.c" || fail "header does not record the command"
grep -q "Seed: 1" "$d/whole.c" || fail "header does not record the seed"
echo "ok: whole run wrote the table and its header"
G=$B/bin/arm_gain_table
"$G" "$d/whole.json" "$d/regen.c" 2>>"$d/log" || fail "arm_gain_table on the run's JSON"
cmp -s "$d/regen.c" "$d/whole.c" || fail "the table generated from the JSON differs from arm_tune's"
echo "ok: arm_gain_table rebuilds arm_tune's C table from its JSON byte for byte"
python3 -c 'import json,sys; j=json.load(open(sys.argv[1])); del j["meta"]["first_cell"]; json.dump(j,open(sys.argv[2],"w"))' \
  "$d/whole.json" "$d/nofirst.json"
if "$G" "$d/nofirst.json" "$d/bad.c" 2>"$d/err"; then fail "schedule without meta.first_cell accepted"; fi
grep -q "nofirst.json: meta.first_cell: expected .*missing" "$d/err" && [[ ! -e "$d/bad.c" ]] ||
  fail "refusal does not name meta.first_cell or left a file: $(cat "$d/err")"
echo "ok: a schedule without its provenance is refused, naming the field, nothing written"

"$T" "${A[@]}" --out "$d/x.c" --max-cells 5 --threads 2 2>>"$d/log" || fail "partial run"
[[ -f "$d/x.ckpt.json" && ! -f "$d/x.c" ]] || fail "a partial run must leave the checkpoint and no table"
"$T" "${A[@]}" --out "$d/x.c" --resume --threads 1 2>>"$d/log" || fail "resume"
cmp -s "$d/x.c" "$d/whole.c" && cmp -s "$d/x.json" "$d/whole.json" || fail "stopped + resumed output differs"
echo "ok: stopped after 5 cells and resumed on 1 thread: identical bytes"
rm -f "$d/x.c" "$d/x.json" "$d/x.ckpt.json"

"$T" "${A[@]}" --out "$d/x.c" 2>>"$d/log" & pid=$!
# SIGINT once the first cell is checkpointed (not after a fixed delay: on a
# loaded machine or under the sanitizers no cell may be done after 1 s, and
# with none done there is no checkpoint to keep).
for ((i = 0; i < 3000; i++)); do
  [[ -f "$d/x.ckpt.json" ]] && break
  kill -0 $pid 2>/dev/null || break
  sleep 0.1
done
kill -INT $pid 2>/dev/null; wait $pid; rc=$?
if [[ $rc -eq 130 ]]; then
  [[ -f "$d/x.ckpt.json" && ! -f "$d/x.c" ]] || fail "interrupted run must keep the checkpoint and write no table"
  echo "ok: SIGINT stopped the run (exit 130) and kept the checkpoint"
elif [[ $rc -eq 0 ]]; then
  echo "note: the run finished before the SIGINT arrived"
else
  fail "interrupted run exited $rc"
fi
"$T" "${A[@]}" --out "$d/x.c" --resume 2>>"$d/log" || fail "resume after SIGINT"
cmp -s "$d/x.c" "$d/whole.c" || fail "interrupted + resumed output differs"
echo "ok: interrupted and resumed: identical bytes"

"$T" "${A[@]}" --out "$d/x.c" --max-cells 2 >/dev/null 2>&1
if "$T" "${A[@]}" --tau 0.5 --out "$d/x.c" --resume 2>"$d/err"; then fail "resume with another tau accepted"; fi
grep -q "settings.tau_s" "$d/err" || fail "refusal does not name settings.tau_s: $(cat "$d/err")"
echo "ok: resume with a changed setting refused, naming settings.tau_s"
if "$T" --spacing -3 2>"$d/err"; then fail "bad spacing accepted"; fi
grep -q "spacing_deg" "$d/err" || fail "bad spacing error does not name the field"
echo "ok: bad option value refused, naming the field"
echo "PASS"
