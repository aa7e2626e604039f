#!/usr/bin/env bash
# Issue 16, the run and the loader: bad files, seeds and values the firmware
# would refuse exit 2 with "FILE: FIELD: reason" before anything runs; deep
# or out-of-range JSON is a clear error, not a crash; SIGINT ends a
# single-process run with 130 and a marked result; a killed arm_sil leaves a
# result.json saying "running"; a node that dies on its own fails the run at
# once, naming it.
set -uo pipefail
B=${ARMSIL_BUILD:-build}
sil=$B/bin/arm_sil
tmp=$(mktemp -d); trap 'rm -rf "$tmp"' EXIT
fails=0
check() { if eval "$2"; then echo "ok   $1"; else echo "FAIL $1"; fails=$((fails + 1)); fi; }
sc=host_sim/scenarios/ch8_1_one_sphere.json

# A copy of the scenario with sil.KEY set to VALUE (raw JSON text).
with_sil() {
  python3 - "$sc" "$1" "$2" "$3" <<'PY'
import json, sys
d = json.load(open(sys.argv[1]))
d.setdefault("sil", {})[sys.argv[2]] = json.loads(sys.argv[3]) if sys.argv[3] != "1e-320" else 1e-320
open(sys.argv[4], "w").write(json.dumps(d))
PY
}

for seed in 1e300 18446744073709551615 1.9 -1; do
  "$sil" "$sc" --single-process --quiet --seed "$seed" --out "$tmp/s" > "$tmp/seed.log" 2>&1; rc=$?
  check "--seed $seed is refused (exit 2)" "[[ $rc == 2 ]] && grep -q 'seed' $tmp/seed.log"
done

for v in 180 1e308 1e-320; do
  with_sil tolerance_deg "$v" "$tmp/tol.json"
  "$sil" "$tmp/tol.json" --single-process --quiet --out "$tmp/t" > "$tmp/tol.log" 2>&1; rc=$?
  check "sil.tolerance_deg $v is refused naming file and field" \
    "[[ $rc == 2 ]] && grep -q \"tol.json: sil.tolerance_deg: .*TRACKER_TOL_MAX\" $tmp/tol.log"
done
with_sil shaping '"linear"' "$tmp/lin.json"
python3 - "$tmp/lin.json" <<'PY'
import json, sys
d = json.load(open(sys.argv[1])); d["sil"]["max_joint_velocity_dps"] = [1e9, 30, 30]
json.dump(d, open(sys.argv[1], "w"))
PY
"$sil" "$tmp/lin.json" --single-process --quiet --out "$tmp/v" > "$tmp/vel.log" 2>&1; rc=$?
check "a velocity limit above TRACKER_VEL_MAX is refused" \
  "[[ $rc == 2 ]] && grep -q 'sil.max_joint_velocity_dps\[0\]: .*TRACKER_VEL' $tmp/vel.log"

"$sil" "$sc" --single-process --quiet --plant-substep 1e-9 --out "$tmp/p" > "$tmp/sub.log" 2>&1; rc=$?
check "--plant-substep below 1 us is refused" "[[ $rc == 2 ]] && grep -q 'plant-substep' $tmp/sub.log"
"$sil" "$sc" --single-process --quiet --plant-integrator rk45 --out "$tmp/pi" > "$tmp/pi.log" 2>&1; rc=$?
check "--plant-integrator rk45 is refused naming the option and the choices" \
  "[[ $rc == 2 ]] && grep -q 'plant-integrator' $tmp/pi.log && grep -q \"expected 'fixed' or 'long'\" $tmp/pi.log"
# The option reaches arm_plant in the three-process run and is recorded.
"$sil" host_sim/scenarios/ch8_6_narrow_passage.json --quiet --plant-integrator long --out "$tmp/pl" \
  > "$tmp/pl.log" 2>&1; rc=$?
check "three-process --plant-integrator long reaches the goal and is recorded in result.json" \
  "[[ $rc == 0 ]] && grep -q '\"plant_integrator\": \"long\"' $tmp/pl/result.json"

python3 -c "print('[' * 100000 + ']' * 100000)" > "$tmp/deep.json"
# arm_plan exits 2 on bad input, arm_plant_sim 1 (docs/plant.md); both used to segfault.
for prog in arm_plan:2 arm_plant_sim:1; do
  "$B/bin/${prog%:*}" "$tmp/deep.json" > "$tmp/deep.log" 2>&1; rc=$?
  check "${prog%:*}: 100,000-deep JSON is a clear error (exit ${prog#*:}, no crash)" \
    "[[ $rc == ${prog#*:} ]] && grep -q 'deep.json: nested deeper than' $tmp/deep.log"
done
echo '{"name": "x", "seed": 1e309}' > "$tmp/big.json"
"$B/bin/arm_plan" "$tmp/big.json" > "$tmp/big.log" 2>&1; rc=$?
check "1e309 names the file" "[[ $rc == 2 ]] && grep -q 'big.json: not valid JSON' $tmp/big.log"
mkdir -p "$tmp/adir.json"
"$sil" "$tmp/adir.json" --single-process --quiet --out "$tmp/d" > "$tmp/dir.log" 2>&1; rc=$?
check "a directory as the scenario is a clear error" "[[ $rc == 2 ]] && grep -q 'adir.json: not a regular file' $tmp/dir.log"

ex=host_sim/examples/ch4/$(ls host_sim/examples/ch4 | grep json | head -1)
python3 - "$ex" "$tmp/q0.json" <<'PY'
import json, sys
d = json.load(open(sys.argv[1])); d["q0_deg"] = [1e308, 0, 0]
json.dump(d, open(sys.argv[2], "w"))
PY
"$B/bin/arm_plant_sim" "$tmp/q0.json" --out "$tmp/q0.csv" > "$tmp/q0.log" 2>&1; rc=$?
check "arm_plant_sim: q0_deg 1e308 is refused" "[[ $rc == 1 ]] && grep -q 'q0_deg' $tmp/q0.log && [[ ! -s $tmp/q0.csv ]]"

# SIGINT ends a single-process run: exit 130, result marked.  (Tolerance
# 0.001 deg never lets the tracker switch: the run would go on for 1e5 s sim.)
"$sil" host_sim/scenarios/ch8_5_hole.json --single-process --quiet --tolerance 0.001 --timeout 100000 --out "$tmp/int" \
  > /dev/null 2>&1 & pid=$!
sleep 3; kill -INT $pid; wait $pid; rc=$?
check "SIGINT ends --single-process with exit 130" "[[ $rc == 130 ]]"
check "... and result.json says aborted" \
  "python3 -c 'import json,sys; assert json.load(open(sys.argv[1]))[\"status\"]==\"aborted\"' $tmp/int/result.json"

# A killed arm_sil leaves a result.json that says the run never finished.
"$sil" host_sim/scenarios/ch8_5_hole.json --single-process --quiet --tolerance 0.001 --timeout 100000 --out "$tmp/kill" \
  > /dev/null 2>&1 & pid=$!
sleep 2; kill -KILL $pid; wait $pid 2>/dev/null
check "SIGKILL of arm_sil leaves result.json with status running" \
  "python3 -c 'import json,sys; assert json.load(open(sys.argv[1]))[\"status\"]==\"running\"' $tmp/kill/result.json"

# A node that dies on its own (here at once) fails the run at once, naming it.
start=$(date +%s)
"$sil" "$sc" --quiet --firmware /bin/false --out "$tmp/dead" > /dev/null 2>&1; rc=$?
took=$(( $(date +%s) - start ))
check "a firmware that dies at once fails the run within 5 s (took ${took} s)" "[[ $rc == 1 && $took -lt 5 ]]"
check "... naming the node" \
  "python3 -c 'import json,sys; r=json.load(open(sys.argv[1])); assert r[\"status\"]==\"failed\" and \"arm_firmware\" in r[\"error\"], r[\"error\"]' $tmp/dead/result.json"

echo "tests: $fails failed"
[[ $fails == 0 ]]
