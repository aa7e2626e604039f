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
