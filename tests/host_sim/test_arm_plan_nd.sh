#!/usr/bin/env bash
# arm_plan_nd end to end: a shipped Table B-3 scenario plans, its JSON path
# runs from the start to the goal, the same run gives the same bytes, --seed
# changes the obstacles; a walled-off goal exits 1; bad files and options
# exit 2 naming the file and the field.
set -uo pipefail
B=${ARMSIL_BUILD:-build}
bin=$B/bin/arm_plan_nd
tmp=$(mktemp -d); trap 'rm -rf "$tmp"' EXIT
fails=0; total=0
check() { total=$((total + 1)); if eval "$2"; then echo "ok   $1"; else echo "FAIL $1"; fails=$((fails + 1)); fi; }

out=$("$bin" host_sim/scenarios/nd/table_b3_4d.json --out "$tmp/a.json"); rc=$?
echo "$out"
check "solved scenario exits 0" "[[ $rc == 0 ]]"
check "prints status, grid and times" "grep -q '^status: *solved' <<<\"\$out\" && grep -q '^grid: *4-D, 101 x 101 x 101 x 101' <<<\"\$out\" && grep -q '^times:.*hull.*occupancy.*search' <<<\"\$out\""
check "JSON path runs from start to goal through grid neighbours" "python3 - $tmp/a.json <<'PY'
import json, sys
d = json.load(open(sys.argv[1]))
assert d['status'] == 'solved' and d['dimension'] == 4 and d['objects'] == 100, d['status']
p = d['path']
assert p[0] == [0.0] * 4 and p[-1] == [100.0] * 4, (p[0], p[-1])
assert all(max(abs(a - b) for a, b in zip(u, v)) <= 1.0 + 1e-9 for u, v in zip(p, p[1:]))
assert abs(d['cost'] - d['cost_units'] / 1e6) < 1e-9 and d['counts']['settled'] >= len(p)
assert 'times_s' not in d
PY"
"$bin" host_sim/scenarios/nd/table_b3_4d.json --out "$tmp/b.json" > /dev/null
check "same input, same bytes" "cmp -s $tmp/a.json $tmp/b.json"
"$bin" host_sim/scenarios/nd/table_b3_4d.json --seed 2 --times --occupancy halfspace --out "$tmp/c.json" > /dev/null
check "--seed, --occupancy and --times reach the result" "python3 -c 'import json,sys; d=json.load(open(sys.argv[1])); assert d[\"seed\"]==2 and d[\"occupancy\"]==\"halfspace\" and d[\"times_s\"][\"total\"]>0' $tmp/c.json"

# A wall across the whole 2-D square: no path, exit 1; the result file says so.
cat > "$tmp/wall.json" <<'J'
{"dimension": 2, "lo": 0, "hi": 10, "step": 1, "start": [0, 0], "goal": [10, 10],
 "obstacles": [{"points": [[4.8, -1], [5.2, -1], [4.8, 11], [5.2, 11]]}]}
J
"$bin" "$tmp/wall.json" --planner dijkstra --occupancy halfspace --out "$tmp/w.json" > "$tmp/w.log"; rc=$?
check "no path exits 1" "[[ $rc == 1 ]] && grep -q '^status: *no_path' $tmp/w.log"
check "the result of a failed plan has its status, no path, and the hull it met" "python3 -c 'import json,sys; d=json.load(open(sys.argv[1])); assert d[\"status\"]==\"no_path\" and d[\"path\"]==[] and d[\"counts\"][\"qhull_calls\"]==1 and d[\"counts\"][\"blocked\"]>=11' $tmp/w.json"

bad() {  # name, file contents, expected start of the error
  printf '%s\n' "$2" > "$tmp/bad.json"
  err=$("$bin" "$tmp/bad.json" 2>&1 >/dev/null); rc=$?
  check "$1 exits 2 naming the field" "[[ $rc == 2 ]] && [[ \"\$err\" == 'arm_plan_nd: $tmp/bad.json: $3'* ]]"
  [[ $rc == 2 && "$err" == "arm_plan_nd: $tmp/bad.json: $3"* ]] || echo "     got: $err"
}
base='"lo": 0, "hi": 10, "step": 1'
bad "dimension 1" "{\"dimension\": 1, $base, \"start\": [0], \"goal\": [1]}" "dimension: expected an integer in [2, 9], got 1"
bad "dimension 10" "{\"dimension\": 10, $base}" "dimension: expected an integer in [2, 9], got 10"
bad "a hull of points in a plane" "{\"dimension\": 3, $base, \"start\": [0,0,0], \"goal\": [9,9,9], \"obstacles\": [{\"points\": [[1,1,2],[3,1,2],[1,3,2],[3,3,2]]}]}" "obstacles[0].points: degenerate"
bad "a NaN coordinate" "{\"dimension\": 2, $base, \"start\": [0, \"NaN\"], \"goal\": [9,9]}" "start[1]: expected a finite number"
bad "an overflowing number" "{\"dimension\": 2, $base, \"start\": [0, 1e999], \"goal\": [9,9]}" "not valid JSON"
err=$("$bin" host_sim/scenarios/nd/table_b3_4d.json --max-axes 5 2>&1 >/dev/null); rc=$?
check "--max-axes above the dimension exits 2" "[[ $rc == 2 ]] && grep -q -- '--max-axes: must be in \[1, 4\]' <<<\"\$err\""
"$bin" host_sim/scenarios/nd/table_b3_4d.json --planner bfs > /dev/null 2>&1; rc=$?
check "an unknown planner exits 2" "[[ $rc == 2 ]]"
"$bin" --help > /dev/null; rc=$?
check "--help exits 0" "[[ $rc == 0 ]]"

((fails == 0)) && echo "test_arm_plan_nd: all $total checks passed" || echo "test_arm_plan_nd: $fails of $total checks failed"
((fails == 0))
