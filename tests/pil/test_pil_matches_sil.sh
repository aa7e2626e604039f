#!/usr/bin/env bash
# Processor-in-the-loop against software-in-the-loop, chapter-8 scenario 1
# (one sphere): the same scenario is run once with the SIL firmware process
# (arm_firmware) and once with the cross-compiled image on QEMU's Cortex-M4
# (arm_pil, through arm_sil --firmware).  The PIL run must reach the goal
# without collision and inside the certified tube, and its trajectory.csv (and telemetry.csv) must be
# byte-identical to the SIL run's: it is the same code doing the same
# fixed-point arithmetic, so any difference is a bug.  The link must fit a
# 921,600-baud UART, and the image's stack high-water over the run its
# budget (tools/target-check.sh --pil-log).
# The board is the MPS2 AN386 image unless ARMSIL_PIL_MACHINE and
# ARMSIL_PIL_ELF (read by arm_pil) name another (tests/pil/test_stm32_pil.sh);
# the firmware node is arm_pil unless ARMSIL_PIL_FIRMWARE names another
# (arm_hil, over a serial device: tests/pil/test_hil_pty.sh, which starts
# the board itself).
set -uo pipefail
B=${ARMSIL_BUILD:-build}
firmware=${ARMSIL_PIL_FIRMWARE:-$B/bin/arm_pil}
prog=$(basename "$firmware")
export ARMSIL_PIL_MACHINE=${ARMSIL_PIL_MACHINE:-mps2-an386}
export ARMSIL_PIL_ELF=${ARMSIL_PIL_ELF:-$B/target/armsil_fw.elf}
scenario=host_sim/scenarios/ch8_1_one_sphere.json
out=$(mktemp -d /tmp/armsil_pil_test.XXXXXX)
trap 'rm -rf "$out"' EXIT
fails=0
fail() { echo "FAIL: $*"; fails=$((fails + 1)); }

for f in "$B/bin/arm_sil" "$firmware" "$ARMSIL_PIL_ELF"; do
  [[ -e "$f" ]] || { echo "FAIL: $f missing (make all)"; exit 1; }
done

t0=$(date +%s.%N)
"$B/bin/arm_sil" "$scenario" --out "$out/sil" --quiet || fail "SIL run failed (exit $?)"
t1=$(date +%s.%N)
"$B/bin/arm_sil" "$scenario" --out "$out/pil" --firmware "$firmware" --quiet ||
  fail "PIL run failed (exit $?); see $out/pil/logs/arm_firmware.log"
t2=$(date +%s.%N)
awk -v a="$t0" -v b="$t1" -v c="$t2" 'BEGIN{printf "SIL run %.1f s, PIL run %.1f s (wall)\n", b - a, c - b}'

python3 - "$out/pil/result.json" <<'PY' || fail "PIL result.json"
import json, sys
r = json.load(open(sys.argv[1]))
ok = (r.get("reached_goal") is True and r.get("collision") is False and r.get("min_clearance_m", -1) > 0
      and r.get("tube_breaches") == 0 and r.get("firmware_tube_breaches") == 0)
print(f"PIL result: status {r.get('status')}, reached_goal {r.get('reached_goal')}, "
      f"collision {r.get('collision')}, min clearance {r.get('min_clearance_m')} m, "
      f"waypoints {r.get('waypoints_reached')}/{r.get('waypoints_total')}, sim {r.get('sim_time_s')} s, "
      f"tube {r.get('tube_deg')} deg: deviation {r.get('max_path_deviation_deg')} deg, "
      f"{r.get('tube_breaches')} tick(s) outside")
sys.exit(0 if ok else 1)
PY

log="$out/pil/logs/arm_firmware.log"
# The firmware of the PIL run really was the image on QEMU, and its link was clean.
if [[ "$prog" == arm_pil ]]; then
  grep -q "qemu-system-arm -M $ARMSIL_PIL_MACHINE .* -kernel .*$(basename "$ARMSIL_PIL_ELF")" "$log" ||
    fail "arm_pil did not start QEMU -M $ARMSIL_PIL_MACHINE with $ARMSIL_PIL_ELF"
fi
grep -q "$prog: target up" "$log" || fail "the target never said HELLO to $prog"
# A clean link loses nothing.  On a loaded machine QEMU may stall past the
# bridge's reply timeout: such a reply comes late (counted apart, "answered
# late"), and the lockstep protocol takes it as it comes (the plant re-sends,
# the target answers from its cache) without changing a byte, so late
# replies are reported, not limited.  A frame truly lost (a stall that cuts a
# frame on the target's idle timer) costs one re-sent request: a few are
# tolerated and reported, not more.
link=$(grep -E "target link: [0-9]+ frames" "$log" || true)
[[ -n "$link" ]] || fail "the target's link counters are missing (no LINK_STATS at the end)"
drops=$(sed -nE 's/.*dropped crc ([0-9]+) length ([0-9]+) truncated ([0-9]+) id ([0-9]+).*/\1 \2 \3 \4/p' <<< "$link" |
  awk '{print $1 + $2 + $3 + $4}')
timeouts=$(sed -nE 's/.* ([0-9]+) timeouts \(([0-9]+) answered late.*/\1/p' "$log" | head -1)
late=$(sed -nE 's/.* ([0-9]+) timeouts \(([0-9]+) answered late.*/\2/p' "$log" | head -1)
[[ "${drops:-x}" =~ ^[0-9]+$ && "${timeouts:-x}" =~ ^[0-9]+$ && "${late:-x}" =~ ^[0-9]+$ ]] ||
  fail "cannot read drops/timeouts from $log"
lost=$((${timeouts:-99} - ${late:-0}))
((${drops:-99} <= 3 && lost <= 3)) || fail "link trouble: $drops dropped frames, $lost requests unanswered"
echo "link: $drops dropped frames, $timeouts request timeouts ($late answered late, $lost unanswered)"

# Bytes per tick in both directions, every frame of the run counted (plans,
# heartbeats, acknowledgements): within a 921,600-baud 8N1 line (10 bits a
# byte: 92.16 bytes per 1 ms tick) with 20 % headroom, 73.73 bytes a tick.
rate=$(sed -nE 's/.*link bytes per tick over ([0-9]+) ticks: to target ([0-9.]+), from target ([0-9.]+).*/\1 \2 \3/p' "$log")
read -r nticks to_target from_target <<< "$rate"
budget=$(awk 'BEGIN{printf "%.2f", 921600 / 10 / 1000 * 0.8}')
if [[ -z "$rate" ]]; then fail "arm_pil did not report the link's bytes per tick"
elif awk -v a="$to_target" -v b="$from_target" -v m="$budget" 'BEGIN{exit !(a <= m && b <= m)}'; then
  echo "link: $to_target bytes/tick to the target, $from_target from it over $nticks ticks (budget $budget)"
else fail "link needs $to_target bytes/tick to the target, $from_target from it: over the budget $budget"; fi

# The image's stack high-water over the whole run, within its budget.
if tools/target-check.sh --elf "$ARMSIL_PIL_ELF" --pil-log "$log" > "$out/check.log" 2>&1; then
  echo "stack: $(grep 'stack high-water' "$out/check.log" | sed 's/^ *//')"
else
  fail "the image's stack budget over the run:"; grep -E "FAIL|stack" "$out/check.log"
fi

for f in trajectory.csv telemetry.csv; do
  if cmp -s "$out/sil/$f" "$out/pil/$f"; then
    echo "$f: SIL and PIL byte-identical ($(wc -l < "$out/pil/$f") lines)"
  else
    fail "$f differs between SIL and PIL:"
    cmp "$out/sil/$f" "$out/pil/$f" | head -1
    diff <(head -n 5000 "$out/sil/$f") <(head -n 5000 "$out/pil/$f") | head -6
  fi
done
lines=$(wc -l < "$out/pil/trajectory.csv")
((lines > 1000)) || fail "PIL trajectory has only $lines lines"
grep -E "round trip|target link" "$log" | sed 's/^/  /'

((fails == 0)) && echo "PASS: PIL run of $scenario on $ARMSIL_PIL_MACHINE through $prog matches SIL" || exit 1
