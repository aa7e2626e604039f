#!/usr/bin/env bash
# Authenticated command channels (docs/security.md), on live three-process runs:
#  1. forged plan_t / obstacles_t / actuator_t / sensor_t / status_t
#     (another key, a flipped byte, a replayed sequence number) are refused
#     and counted in result.json rejected_auth, and the run reaches its goal
#     with the same trajectory.csv as a clean run;
#  2. the key is on no command line and in no environment value of the
#     children (only the number of the descriptor that carried it);
#  3. two runs forced onto one port both reach their goals, each counting
#     the other's messages as refused.
set -uo pipefail
B=${ARMSIL_BUILD:-build}
sil=$B/bin/arm_sil
scenario=tests/sil/data/replan_sphere.json
out=$(mktemp -d /tmp/armsil_auth_test.XXXXXX)
trap 'rm -rf "$out"' EXIT
fails=0
fail() { echo "FAIL: $*"; fails=$((fails + 1)); }
[[ -x "$sil" ]] || { echo "FAIL: $sil missing (make all)"; exit 1; }

# ---- 1. forgeries ----------------------------------------------------------
"$sil" "$scenario" --out "$out/clean" --quiet || fail "clean run failed (exit $?)"
inj=()
t=0.05
for ch in plan obstacles actuator sensor status; do
  for how in wrong-key flipped replay; do
    inj+=(--inject "forge-$ch-$how@$t")
    t=$(awk -v t="$t" 'BEGIN{printf "%.2f", t + 0.1}')
  done
done
"$sil" "$scenario" --out "$out/forged" --quiet "${inj[@]}" || fail "forged run failed (exit $?)"
python3 - "$out/forged/result.json" <<'PY' || fail "forged run result"
import json, sys
r = json.load(open(sys.argv[1]))
ra = r.get("rejected_auth", {})
print(f"forged run: status {r.get('status')}, collision {r.get('collision')}, rejected_auth {ra}, "
      f"rejected_messages {r.get('rejected_messages')}")
ok = r.get("reached_goal") is True and r.get("collision") is False
# firmware: 3 plans + 3 sensors; planner: 3 obstacles + 3 statuses;
# plant: 3 actuators + 3 plans + 3 statuses
ok &= ra.get("arm_firmware", 0) >= 6 and ra.get("arm_planner", 0) >= 6 and ra.get("arm_plant", 0) >= 9
ok &= r.get("rejected_messages", 0) >= 6
sys.exit(0 if ok else 1)
PY
grep -c "published forge-" "$out/forged/logs/arm_inject.log" | grep -qx 15 ||
  fail "not all 15 forgeries were published: $(grep -c 'published forge-' "$out/forged/logs/arm_inject.log")"
cmp -s "$out/clean/trajectory.csv" "$out/forged/trajectory.csv" &&
  echo "trajectory.csv: forged run byte-identical to the clean run" ||
  fail "trajectory.csv of the forged run differs from the clean run"

# ---- 2. the key's path ---------------------------------------------------
# Free-running at real time, so the three nodes live for seconds (a lockstep
# run can end in about a second, before the processes are looked at).
"$sil" host_sim/scenarios/ch8_5_hole.json --out "$out/watch" --quiet --free-run 1 > /dev/null 2>&1 &
sp=$!
seen=0
for _ in $(seq 1 100); do
  kids=$(pgrep -P "$sp" || true)
  [[ $(wc -w <<< "$kids") -ge 3 ]] && break
  sleep 0.1
done
sleep 1.5
for k in $(pgrep -P "$sp" || true); do
  [[ -r /proc/$k/environ ]] || continue
  fdn=$(tr '\0' '\n' < /proc/$k/environ | sed -n 's/^ARMSIL_KEY_FD=//p')
  name=$(tr '\0' ' ' < /proc/$k/cmdline | cut -d' ' -f1)
  [[ -n "$fdn" ]] || { fail "$name: no ARMSIL_KEY_FD in its initial environment"; continue; }
  [[ "$fdn" =~ ^[0-9]+$ ]] || fail "$name: ARMSIL_KEY_FD is not a descriptor number: $fdn"
  # (That the descriptor is closed once read is tests/sil/test_run_key.c: its
  # number is reused at once, by LCM's own pipe.)
  # The key is 32 random bytes: nothing on the command line is that long and
  # unprintable; the environment holds only the descriptor number.
  tr '\0' '\n' < /proc/$k/cmdline | LC_ALL=C grep -q '[^[:print:]]' && fail "$name: binary data on the command line"
  seen=$((seen + 1))
done
((seen >= 3)) || fail "saw $seen children of arm_sil, expected 3"
echo "key path: $seen children, each given only a descriptor number"
kill -INT "$sp" 2>/dev/null
wait "$sp" 2>/dev/null
grep -rlq "ARMSIL_KEY_FD" "$out/watch" && fail "the run directory mentions the key descriptor"

# ---- 3. two runs, one port -------------------------------------------------
# Started together on one port by mistake, each run refuses the other's
# messages (every channel is signed, status_t too: an unsigned status of the
# other run used to stamp this planner's heartbeats with a time its firmware
# refused, and the run faulted or stalled) and runs as it would alone.
port=$((30000 + $$ % 20000))
"$sil" "$scenario" --out "$out/a" --quiet --lcm-port "$port" & pa=$!
"$sil" "$scenario" --out "$out/b" --quiet --lcm-port "$port" & pb=$!
wait "$pa" || fail "run A on shared port $port failed (exit $?)"
wait "$pb" || fail "run B on shared port $port failed (exit $?)"
for r in a b; do
  python3 - "$out/$r/result.json" "$r" <<'PY' || fail "shared-port run $r"
import json, sys
r = json.load(open(sys.argv[1]))
ra = r.get("rejected_auth", {})
print(f"shared port, run {sys.argv[2]}: status {r.get('status')}, fault_flags {r.get('fault_flags')}, "
      f"rejected_auth {ra}")
ok = r.get("reached_goal") is True and r.get("collision") is False and r.get("fault_flags") == 0
# each node hears the other run: the plant its actuators, statuses, plans and
# replies; the firmware its sensors, plans and replies; the planner its statuses
ok &= all(ra.get(n, 0) > 0 for n in ("arm_plant", "arm_firmware", "arm_planner"))
sys.exit(0 if ok else 1)
PY
  cmp -s "$out/clean/trajectory.csv" "$out/$r/trajectory.csv" ||
    fail "trajectory.csv of shared-port run $r differs from the clean run"
done

echo "1..1"
if ((fails)); then echo "not ok 1 - authenticated channels ($fails failures)"; exit 1; fi
echo "ok 1 - authenticated channels"
