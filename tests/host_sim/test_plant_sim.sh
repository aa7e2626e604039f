#!/usr/bin/env bash
# arm_plant_sim end to end: every chapter-4 example runs and shows its
# scenario's behaviour in the CSV; output is byte-identical run to run; bad
# input fails with a message naming file, field and expectation, and writes
# nothing.  Run from the repo root (make test does).
set -uo pipefail
B=${ARMSIL_BUILD:-build}
SIM=$B/bin/arm_plant_sim
EX=host_sim/examples/ch4
[[ -x $SIM ]] || { echo "missing $SIM (make $SIM)"; exit 1; }
tmp=$(mktemp -d); trap 'rm -rf "$tmp"' EXIT
fails=0
pass() { echo "[       OK ] $1"; }
bad() { echo "[  FAILED  ] $1: $2"; fails=$((fails + 1)); }

header='t_s,alpha_deg,sigma_deg,eta_deg,alpha_rate_deg_s,sigma_rate_deg_s,eta_rate_deg_s,voltage1_v,voltage2_v,voltage3_v,current1_a,current2_a,current3_a,torque1_nm,torque2_nm,torque3_nm'

# --- every example runs, with the documented header and row count ----------
for f in "$EX"/s*.json; do
  n=$(basename "$f" .json)
  if ! "$SIM" "$f" --out "$tmp/$n.csv" 2>"$tmp/$n.err"; then bad "$n runs" "$(cat "$tmp/$n.err")"; continue; fi
  [[ $(head -1 "$tmp/$n.csv") == "$header" ]] || { bad "$n header" "$(head -1 "$tmp/$n.csv")"; continue; }
  dur=$(python3 -c "import json; d=json.load(open('$f')); print(round(d['duration_s']*d['output_rate_hz'])+2)")
  [[ $(wc -l < "$tmp/$n.csv") -eq $dur ]] || { bad "$n rows" "$(wc -l < "$tmp/$n.csv") lines, expected $dur"; continue; }
  pass "example $n runs ($dur lines)"
done

# --- behaviour, read back from the CSV (columns: 1 t, 2-4 angles deg,
# 5-7 rates deg/s, 8-10 V, 11-13 A, 14-16 N m) -------------------------------
check() { # name csv awk-program (prints "ok" or a reason)
  local r; r=$(awk -F, "NR>1 { $3 }" "$tmp/$2.csv")
  [[ $r == ok ]] && pass "$1" || bad "$1" "$r"
}
last() { tail -1 "$tmp/$1.csv"; }
row_at() { awk -F, -v t="$2" 'NR>1 && $1+0 >= t-1e-9 { print; exit }' "$tmp/$1.csv"; }
fld() { cut -d, -f"$2" <<< "$1"; }
near() { awk -v a="$1" -v b="$2" -v t="$3" 'BEGIN { d = a - b; exit !(d <= t && -d <= t) }'; }
gt() { awk -v a="$1" -v b="$2" 'BEGIN { exit !(a + 0 > b + 0) }'; }
sum() { awk -v a="$1" -v b="$2" 'BEGIN { printf "%.10g", a + b }'; }

r=$(last s01_rest_horizontal)
near "$(fld "$r" 3)" -90 15 && near "$(sum "$(fld "$r" 3)" "$(fld "$r" 4)")" -90 15 && near "$(fld "$r" 2)" 0 0 \
  && [[ $(fld "$r" 6) == 0 && $(fld "$r" 7) == 0 ]] && pass "s01 settles hanging, at rest" || bad "s01 settles" "$r"
r=$(awk -F, 'NR>1 && ($2!=0 || $3!=90 || $4!=0) {print; exit}' "$tmp/s02_straight_up.csv")
[[ -z $r ]] && pass "s02 never moves" || bad "s02 never moves" "$r"
r=$(awk -F, 'NR>1 && ($2!=0 || $3!=-90 || $4!=0) {print; exit}' "$tmp/s03_straight_down.csv")
[[ -z $r ]] && pass "s03 never moves" || bad "s03 never moves" "$r"
r=$(last s04_spin_10nm_horizontal)   # 25 rad/s = 1432.39 deg/s
near "$(fld "$r" 5)" 1432.39 1 && near "$(fld "$r" 3)" 0 10 && pass "s04 alpha at 10/0.4 rad/s, links near horizontal" || bad "s04" "$r"
r=$(row_at s04_spin_10nm_horizontal 0.2)
gt 0 "$(fld "$r" 3)" && gt "$(fld "$r" 2)" 0 && pass "s04 links drop first while alpha turns" || bad "s04 first" "$r"
r=$(last s04b_spin_then_stop)
[[ $(fld "$r" 5) == 0 ]] && near "$(fld "$r" 3)" -90 15 && pass "s04b alpha stops, links drop back" || bad "s04b" "$r"
r=$(last s05_spin_7nm_hanging)
near "$(fld "$r" 5)" 1002.68 1 && near "$(fld "$r" 3)" 0 15 && pass "s05 links flung out from hanging" || bad "s05" "$r"
r=$(row_at s06_hold_joint2_only 0.1)
gt 0 "$(fld "$r" 4)" && pass "s06 link 3 falls first" || bad "s06 first" "$r"
r=$(last s06_hold_joint2_only)
gt "$(fld "$r" 3)" 90 && pass "s06 arm then accelerates upwards" || bad "s06" "$r"
r=$(awk -F, 'NR>1 && ($2!=0 || $3!=0 || $4!=0) {print; exit}' "$tmp/s07_hold_both.csv")
[[ -z $r ]] && pass "s07 holding torques hold the arm" || bad "s07" "$r"
r=$(last s08_hold_torques_45deg)
gt 0 "$(fld "$r" 3)" && gt "$(fld "$r" 3)" -60 && pass "s08 falls part way and stops" || bad "s08" "$r"
r=$(row_at s09_ramp_horizontal 10)
near "$(fld "$r" 14)" 10 1e-9 && pass "s09 ramp torque 1 N m/s" || bad "s09 ramp" "$r"
s04min=$(awk -F, 'NR>1 {if (m=="" || $3<m) m=$3} END{print m}' "$tmp/s04_spin_10nm_horizontal.csv")
s09min=$(awk -F, 'NR>1 {if (m=="" || $3<m) m=$3} END{print m}' "$tmp/s09_ramp_horizontal.csv")
gt "$s04min" "$s09min" && pass "s09 drops further than s04 ($s09min < $s04min deg)" || bad "s09 vs s04" "$s09min vs $s04min"
r=$(last s10_ramp_hanging)
near "$(fld "$r" 3)" 0 15 && [[ $(awk -F, 'NR>1 && ($3>90 || $3<-180) {print "x"; exit}' "$tmp/s10_ramp_hanging.csv") == "" ]] \
  && pass "s10 ramp lifts hanging links without a runaway" || bad "s10" "$r"

# --- determinism ------------------------------------------------------------
"$SIM" "$EX/s04_spin_10nm_horizontal.json" --out "$tmp/a.csv" && \
"$SIM" "$EX/s04_spin_10nm_horizontal.json" --out "$tmp/b.csv" && \
"$SIM" "$EX/s04_spin_10nm_horizontal.json" > "$tmp/c.csv" && \
cmp -s "$tmp/a.csv" "$tmp/b.csv" && cmp -s "$tmp/a.csv" "$tmp/c.csv" \
  && pass "same JSON gives byte-identical CSV (file and stdout)" || bad "determinism" "outputs differ"

# --- voltage-driven run: motor columns ---------------------------------------
cat > "$tmp/volt.json" <<'J'
{"duration_s": 0.5, "output_rate_hz": 1000, "q0_deg": [0, -90, 0],
 "joints": [{"voltage_v": 80}, {"voltage_v": {"table": [[0, 0], [0.2, 10]]}}, {"voltage_v": 0}]}
J
"$SIM" "$tmp/volt.json" --out "$tmp/volt.csv" 2>"$tmp/volt.err" || bad "voltage run" "$(cat "$tmp/volt.err")"
r=$(row_at volt 0.1)
[[ $(fld "$r" 8) == 55 ]] && near "$(fld "$r" 9)" 5 1e-9 && pass "voltage clamp and table in the CSV" || bad "voltage columns" "$r"

# --- bad input: exit 1, message names file + field + expectation, nothing written
bad_case() { # name json expected-substring...
  local name=$1 json=$2; shift 2
  printf '%s' "$json" > "$tmp/$name.json"
  echo "previous" > "$tmp/$name.out"
  "$SIM" "$tmp/$name.json" --out "$tmp/$name.out" 2>"$tmp/$name.err" >/dev/null; local rc=$?
  local err; err=$(cat "$tmp/$name.err")
  [[ $rc -eq 1 ]] || { bad "bad input $name" "exit $rc ($err)"; return; }
  [[ $(cat "$tmp/$name.out") == previous ]] || { bad "bad input $name" "output file touched"; return; }
  ls "$tmp/$name.out".tmp.* >/dev/null 2>&1 && { bad "bad input $name" "temporary file left"; return; }
  for want in "$tmp/$name.json" "$@"; do
    [[ $err == *"$want"* ]] || { bad "bad input $name" "message lacks '$want': $err"; return; }
  done
  pass "bad input $name: $err"
}
ok='"duration_s": 1, "q0_deg": [0, 0, 0], "joints": [{"torque_nm": 0}, {"torque_nm": 0}, {"torque_nm": 0}]'
bad_case malformed '{"duration_s": 1, "q0_deg": [0, 0, 0' "not valid JSON"
bad_case unknown_model "{\"model\": \"quantum\", $ok}" "model" "\"rigid\", \"thesis\" or \"thesis_signfix\"" "quantum"
bad_case negative_mass "{\"arm\": {\"mass_kg\": [0.184, -0.5, 1.021]}, $ok}" "arm.mass_kg[1]" ">= 0" "-0.5"
bad_case missing_duration '{"q0_deg": [0, 0, 0], "joints": [{"torque_nm": 0}, {"torque_nm": 0}, {"torque_nm": 0}]}' "duration_s" "missing"
bad_case short_q0 '{"duration_s": 1, "q0_deg": [0, 0], "joints": [{"torque_nm": 0}, {"torque_nm": 0}, {"torque_nm": 0}]}' "q0_deg" "array of 3"
bad_case two_joints '{"duration_s": 1, "q0_deg": [0, 0, 0], "joints": [{"torque_nm": 0}, {"torque_nm": 0}]}' "joints" "array of 3"
bad_case both_drives '{"duration_s": 1, "q0_deg": [0, 0, 0], "joints": [{"torque_nm": 0, "voltage_v": 1}, {"torque_nm": 0}, {"torque_nm": 0}]}' "joints[0]" "exactly one"
bad_case table_backwards '{"duration_s": 1, "q0_deg": [0, 0, 0], "joints": [{"torque_nm": {"table": [[0, 1], [2, 1], [1, 0]]}}, {"torque_nm": 0}, {"torque_nm": 0}]}' "joints[0].torque_nm.table[2]" "previous point"
bad_case typo_field "{\"frictoin\": false, $ok}" "frictoin" "unknown field"
bad_case odd_rate "{\"output_rate_hz\": 3000, $ok}" "output_rate_hz" "whole number of substeps"
bad_case thesis_diverges "{\"model\": \"thesis\", \"duration_s\": 5, \"q0_deg\": [0, 0, 0], \"joints\": [{\"torque_nm\": 0}, {\"torque_nm\": 0}, {\"torque_nm\": 0}]}" "diverged"
"$SIM" >/dev/null 2>&1; rc=$?
[[ $rc -eq 2 ]] && pass "no arguments: usage, exit 2" || bad "usage" "exit $rc"
"$SIM" "$tmp/does_not_exist.json" 2>"$tmp/nx.err"; rc=$?
[[ $rc -eq 1 && $(cat "$tmp/nx.err") == *does_not_exist.json*"cannot open"* ]] && pass "missing file named" || bad "missing file" "$(cat "$tmp/nx.err")"

echo
((fails == 0)) && echo "test_plant_sim: all passed" || echo "test_plant_sim: $fails failed"
((fails == 0))
