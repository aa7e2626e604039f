#!/usr/bin/env bash
# arm_plan end to end: plans a shipped scenario and writes CSV + JSON whose
# first/last rows are the scenario's start/goal; the same run gives the same
# bytes; a failed plan writes nothing and exits 1; a bad file exits 2 naming
# the file and the field.
set -uo pipefail
B=${ARMSIL_BUILD:-build}
bin=$B/bin/arm_plan
tmp=$(mktemp -d); trap 'rm -rf "$tmp"' EXIT
fails=0
check() { if eval "$2"; then echo "ok   $1"; else echo "FAIL $1"; fails=$((fails + 1)); fi; }

out=$("$bin" host_sim/scenarios/ch8_1_one_sphere.json --spacing 5 --out "$tmp/a"); rc=$?
echo "$out"
check "solved scenario exits 0" "[[ $rc == 0 ]]"
check "prints the status" "grep -q '^status: *solved' <<<\"\$out\""
check "prints map and plan times" "grep -q '^map:.* ms' <<<\"\$out\" && grep -q '^plan:.*expanded nodes' <<<\"\$out\""
check "writes the CSV" "[[ -s $tmp/a/waypoints.csv ]] && head -1 $tmp/a/waypoints.csv | grep -q '^index,alpha_deg,sigma_deg,eta_deg$'"
check "writes the JSON" "python3 -c 'import json,sys; d=json.load(open(sys.argv[1])); assert d[\"status\"]==\"solved\" and len(d[\"waypoints_deg\"])>=2' $tmp/a/waypoints.json"
n_csv=$(($(wc -l < "$tmp/a/waypoints.csv") - 1))
check "waypoint count printed = rows written" "grep -q \"^waypoints: *$n_csv\$\" <<<\"\$out\""
# ch8_1 gives its start and goal as tip positions: the first and last rows,
# through forward kinematics, must land on them.
check "first and last waypoints reach the scenario's start and goal" "python3 - $tmp/a/waypoints.csv <<'PY'
import csv, math, sys
rows = list(csv.DictReader(open(sys.argv[1])))
def tip(r):
    a, s, e = (math.radians(float(r[k])) for k in ('alpha_deg', 'sigma_deg', 'eta_deg'))
    w = 0.090 + 0.332 * math.cos(s) + 0.538 * math.cos(s + e)
    return (w * math.cos(a), w * math.sin(a), 0.332 * math.sin(s) + 0.538 * math.sin(s + e))
for r, want in ((rows[0], (0.45, 0.55, 0.0)), (rows[-1], (0.45, -0.55, 0.0))):
    assert max(abs(x - y) for x, y in zip(tip(r), want)) < 1e-5, (tip(r), want)
PY"
"$bin" host_sim/scenarios/ch8_1_one_sphere.json --spacing 5 --out "$tmp/b" > /dev/null
check "same input, same bytes" "cmp -s $tmp/a/waypoints.csv $tmp/b/waypoints.csv && cmp -s $tmp/a/waypoints.json $tmp/b/waypoints.json"

"$bin" host_sim/scenarios/ch7_gap_048.json --planner astar --out "$tmp/c" > "$tmp/c.log"; rc=$?
check "no path exits 1" "[[ $rc == 1 ]] && grep -q '^status: *no_path' $tmp/c.log"
check "no path writes nothing" "[[ ! -e $tmp/c/waypoints.csv && ! -e $tmp/c/waypoints.json ]]"

printf '{"name": "x", "obstacles": [], "start": {"joints_deg": [0, 0, 0]}, "goal": {"joints_deg": [0, 0, 0]}, "planer": {}}\n' > "$tmp/bad.json"
"$bin" "$tmp/bad.json" --out "$tmp/d" 2> "$tmp/d.err"; rc=$?
check "bad scenario exits 2" "[[ $rc == 2 ]]"
check "bad scenario names file, field, reason" "grep -q 'bad.json: planer: unknown key' $tmp/d.err"
check "bad scenario writes nothing" "[[ ! -e $tmp/d ]]"
"$bin" host_sim/scenarios/ch8_1_one_sphere.json --planner rrt > /dev/null 2> "$tmp/e.err"; rc=$?
check "bad --planner exits 2" "[[ $rc == 2 ]] && grep -q 'rrt' $tmp/e.err"

((fails == 0)) && echo "test_arm_plan: all passed" || echo "test_arm_plan: $fails failed"
((fails == 0))
