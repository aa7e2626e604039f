#!/usr/bin/env bash
# Hardware-in-the-loop over a real serial device: arm_hil, in arm_firmware's
# place in arm_sil, opens the pseudo-terminal of QEMU's `-serial pty` with
# termios exactly as it would open a USB-serial adapter, and the STM32F405
# image on QEMU's netduinoplus2 answers on its USART1.
#  - a missing port and a busy one (another program holds it) are refused
#    with the reason, before anything runs;
#  - chapter-8 scenario 1 over the pty: goal reached, no collision, inside
#    the tube, trajectory.csv and telemetry.csv byte-identical to SIL, the
#    link within the 921,600-baud budget (tests/pil/test_pil_matches_sil.sh,
#    run with arm_hil);
#  - free-running at wall-clock 1 kHz: the plant paced to real time
#    (arm_sil --free-run 1 --firmware-own-clock), the firmware on its own
#    SysTick (--tick-source systick); the run ends normally and result.json
#    holds its real-time figures (the firmware's deadline misses, missed_ticks;
#    the plant's ticks without a new actuator and its own late ticks; the
#    target's tick count and the samples the line could not take in time),
#    each consistent with the others.  What they are is reported, not
#    asserted: they measure this machine and QEMU as much as the firmware
#    (docs/target.md, "Free-running PIL");
#  - QEMU killed in the middle of a run: arm_hil reports the hang-up and
#    exits 1.
# QEMU's pty drops what the guest sends while no one has the slave open, and
# the board sends HELLO once, after reset: so QEMU starts paused (-S) with a
# QMP socket and is let go (`cont`) once the bridge has opened the pty, as
# one resets a board after starting the bridge.
set -uo pipefail
B=${ARMSIL_BUILD:-build}
elf=$B/target/armsil_stm32f405.elf
hil=$B/bin/arm_hil
for f in "$elf" "$hil" "$B/bin/arm_sil"; do
  [[ -e "$f" ]] || { echo "FAIL: $f missing (make all)"; exit 1; }
done
dir=$(mktemp -d /tmp/armsil_hil.XXXXXX)
qpid= rpid=
trap '[[ -n "$qpid" ]] && kill -9 $qpid 2>/dev/null; [[ -n "$rpid" ]] && kill $rpid 2>/dev/null; rm -rf "$dir"' EXIT
fails=0
pass() { echo "ok: $*"; }
fail() { echo "FAIL: $*"; fails=$((fails + 1)); }
url="udpm://239.255.76.67:$((20000 + $$ % 20000))?ttl=0"

# start_board: QEMU paused, its USART1 on a new pty ($pty), QMP on $dir/qmp.sock.
start_board() {
  rm -f "$dir/qmp.sock" "$dir/qemu.out"
  qemu-system-arm -M netduinoplus2 -nographic -S -monitor none \
    -qmp "unix:$dir/qmp.sock,server=on,wait=off" -serial pty -kernel "$elf" > "$dir/qemu.out" 2>&1 &
  qpid=$!
  pty=
  for _ in $(seq 100); do
    pty=$(sed -nE 's/.*char device redirected to (\/dev\/pts\/[0-9]+).*/\1/p' "$dir/qemu.out")
    [[ -n "$pty" && -S "$dir/qmp.sock" ]] && break
    sleep 0.05
  done
  [[ -n "$pty" ]] || { echo "FAIL: QEMU gave no pty:"; cat "$dir/qemu.out"; exit 1; }
}

# release_when_opened: in the background, wait until a process has $pty
# open (QEMU itself keeps only the master), then tell QEMU to run.
release_when_opened() {
  python3 - "$pty" "$dir/qmp.sock" <<'PY' &
import glob, json, os, socket, sys, time
pty, qmp = sys.argv[1], sys.argv[2]
def opened():
    for fd in glob.glob("/proc/[0-9]*/fd/*"):
        try:
            if os.readlink(fd) == pty: return True
        except OSError:
            pass
    return False
t = time.time() + 60
while not opened():
    if time.time() > t: sys.exit("nobody opened " + pty)
    time.sleep(0.05)
s = socket.socket(socket.AF_UNIX); s.connect(qmp); f = s.makefile("rw")
f.readline()
for cmd in ("qmp_capabilities", "cont"):
    f.write(json.dumps({"execute": cmd}) + "\n"); f.flush(); f.readline()
PY
  rpid=$!
}

# ---- refusals ---------------------------------------------------------------------
out=$("$hil" --port /dev/ttyARMSIL_NONE --lcm-url "$url" 2>&1); rc=$?
[[ $rc -eq 1 && "$out" == "arm_hil: /dev/ttyARMSIL_NONE: no such serial port" ]] &&
  pass "a missing port is refused: $out" || fail "missing port: exit $rc, '$out'"
out=$("$hil" --port /dev/null --lcm-url "$url" 2>&1); rc=$?
[[ $rc -eq 1 && "$out" == *"/dev/null: not a serial port"* ]] &&
  pass "a device that is no terminal is refused: $out" || fail "/dev/null: exit $rc, '$out'"

start_board
out=$(python3 - "$pty" "$hil" "$url" <<'PY'
import fcntl, os, subprocess, sys
fd = os.open(sys.argv[1], os.O_RDWR | os.O_NOCTTY)
fcntl.flock(fd, fcntl.LOCK_EX)   # what another arm_hil (or minicom, with its lock) holds
r = subprocess.run([sys.argv[2], "--port", sys.argv[1], "--lcm-url", sys.argv[3]], capture_output=True, text=True)
print(r.returncode, r.stderr.strip())
PY
)
[[ "$out" == "1 arm_hil: $pty: busy (another program holds its lock)" ]] &&
  pass "a busy port is refused: ${out#1 }" || fail "busy port: '$out'"

# ---- chapter-8 scenario 1 over the pty -------------------------------------------------
release_when_opened
ARMSIL_PIL_FIRMWARE=$hil ARMSIL_HIL_PORT=$pty ARMSIL_PIL_MACHINE=netduinoplus2 ARMSIL_PIL_ELF=$elf \
  "$(dirname "$0")/test_pil_matches_sil.sh" && pass "ch8_1 over $pty matches SIL" ||
  fail "ch8_1 over $pty (test_pil_matches_sil.sh above)"
kill -9 "$qpid" 2>/dev/null; wait "$qpid" 2>/dev/null; qpid=
kill "$rpid" 2>/dev/null; wait "$rpid" 2>/dev/null; rpid=

# ---- free-running at wall-clock 1 kHz -------------------------------------------------
start_board
release_when_opened
ARMSIL_PIL_TICK_SOURCE=systick ARMSIL_HIL_PORT=$pty "$B/bin/arm_sil" host_sim/scenarios/ch8_1_one_sphere.json \
  --free-run 1 --firmware-own-clock --firmware "$hil" --timeout 20 --out "$dir/free" --quiet
echo "free-running run: arm_sil exit $?"
kill -9 "$qpid" 2>/dev/null; wait "$qpid" 2>/dev/null; qpid=
kill "$rpid" 2>/dev/null; wait "$rpid" 2>/dev/null; rpid=
grep -q "arm_hil: target up .* tick source systick" "$dir/free/logs/arm_firmware.log" &&
  pass "the target ran on its own SysTick" || fail "no SysTick target in $(cat "$dir/free/logs/arm_firmware.log")"
python3 - "$dir/free/result.json" <<'PY' && pass "free-running figures in result.json, consistent" || fail "free-running result.json"
import json, sys
r = json.load(open(sys.argv[1]))
f = r.get("free_run") or {}
print(f"free-running ch8_1: status {r.get('status')}, reached_goal {r.get('reached_goal')}, collision "
      f"{r.get('collision')}, {r.get('ticks')} plant ticks in {r.get('wall_time_s', 0):.1f} s wall; firmware deadline "
      f"misses (missed_ticks) {r.get('missed_ticks')}, target ticks {f.get('target_ticks')}; plant ticks without a "
      f"new actuator {f.get('late_actuator_ticks')}, plant late ticks {f.get('plant_late_ticks')} (max lag "
      f"{f.get('max_plant_lag_ms', 0):.2f} ms); samples late {f.get('samples_late')} of {f.get('samples')}, "
      f"sample to target and back {f.get('sample_latency_mean_ms', 0):.2f} ms mean, "
      f"{f.get('sample_latency_max_ms', 0):.2f} max; tube breaches {r.get('tube_breaches')}, tube_max_ratio {r.get('tube_max_ratio')}, sim {r.get('sim_time_s')} s")
n = f.get("ticks", 0)
SAMPLE_LATE = 1 << 5  # ARMFW_FAULT_SAMPLE_LATE (armfw/status.h)
held = r.get("status") == "fault" and (r.get("fault_flags", 0) & SAMPLE_LATE) != 0
print(f"  fault_flags {r.get('fault_flags')} ({'held: sample late' if held else 'no sample-late fault'})")
checks = [
    # The first rule: whatever the line does, the arm never collides; it reaches the goal
    # or the firmware's sample-freshness guard holds it (fw_node.h).
    (r.get("collision") is False, "no collision (the plant's independent check)"),
    (r.get("reached_goal") is True or held, "goal reached, or held by ARMFW_FAULT_SAMPLE_LATE"),
    (r.get("status") in ("reached_goal", "timeout", "fault"), "the run ended normally (goal, sim timeout or fault)"),
    (n > 1000 and n <= r.get("ticks", 0), "free-running ticks counted"),
    (0 <= f.get("late_actuator_ticks", -1) <= n, "late actuator ticks within [0, ticks]"),
    (0 <= f.get("plant_late_ticks", -1) <= n and f.get("max_plant_lag_ms", -1) >= 0, "plant lateness counted"),
    (isinstance(r.get("missed_ticks"), int) and r["missed_ticks"] >= 0, "firmware deadline misses counted"),
    (f.get("target_ticks", 0) > 0, "the target's own ticks counted"),
    (0 <= f.get("samples_late", -1) <= f.get("samples", -1), "late samples within the samples"),
    (0 < f.get("sample_latency_mean_ms", 0) <= f.get("sample_latency_max_ms", 0), "sample latency measured"),
    # The plant published a sample every tick; the bridge saw (sent or counted late) most of
    # them (LCM over UDP drops some when the host stalls).
    (n // 2 < f.get("samples", 0) <= r.get("ticks", 0) + 250, "the plant's samples reached the bridge"),
]
bad = [w for ok, w in checks if not ok]
for w in bad: print("  not so:", w)
sys.exit(1 if bad else 0)
PY

# ---- hang-up ---------------------------------------------------------------------------
start_board
release_when_opened
ARMSIL_KEY_FD=3 "$hil" --port "$pty" --lcm-url "$url" > "$dir/hil.log" 2>&1 3< <(head -c 32 /dev/urandom) &
hpid=$!
for _ in $(seq 200); do grep -q "target up" "$dir/hil.log" && break; sleep 0.05; done
grep -q "arm_hil: target up" "$dir/hil.log" && pass "the board said HELLO over $pty" ||
  fail "no HELLO over $pty: $(cat "$dir/hil.log")"
kill -9 "$qpid"; wait "$qpid" 2>/dev/null; qpid=
t0=$(date +%s.%N)
for _ in $(seq 100); do kill -0 "$hpid" 2>/dev/null || break; sleep 0.05; done
if kill -0 "$hpid" 2>/dev/null; then
  fail "arm_hil still running 5 s after QEMU was killed"; kill "$hpid"
fi
wait "$hpid"; rc=$?
msg=$(grep "hang-up" "$dir/hil.log")
[[ $rc -eq 1 && "$msg" == "arm_hil: $pty: hang-up"* ]] &&
  pass "QEMU killed: arm_hil exits 1 within $(awk -v a="$t0" -v b="$(date +%s.%N)" 'BEGIN{printf "%.2f", b - a}') s saying '$msg'" ||
  fail "after QEMU was killed: exit $rc, log: $(cat "$dir/hil.log")"

((fails == 0)) && echo "PASS: hardware-in-the-loop over a pseudo-terminal" || exit 1
