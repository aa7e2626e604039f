#!/usr/bin/env bash
# The image on QEMU with the SysTick tick source: after CONFIG (SysTick) and
# one SENSOR sample, the target steps on its own, once per 1 ms SysTick
# period, sending STATUS and ACTUATOR frames no one asked for; its tick
# numbers follow the (virtual) time that passed, and a new SENSOR sample is
# used by the next ticks.  The frames are built and checked here with an
# independent Python implementation of the framing (CRC-16/CCITT-FALSE).
# The board is the MPS2 AN386 image unless ARMSIL_PIL_MACHINE and
# ARMSIL_PIL_ELF (as for arm_pil) name another (tests/pil/test_stm32_systick.sh).
set -uo pipefail
B=${ARMSIL_BUILD:-build}
machine=${ARMSIL_PIL_MACHINE:-mps2-an386}
elf=${ARMSIL_PIL_ELF:-$B/target/armsil_fw.elf}
[[ -f "$elf" ]] || { echo "FAIL: $elf missing (make firmware-arm firmware-stm32)"; exit 1; }
echo "board: qemu-system-arm -M $machine -kernel $elf"
dir=$(mktemp -d /tmp/armsil_systick.XXXXXX)
trap 'kill $qpid 2>/dev/null; rm -rf "$dir"' EXIT
qemu-system-arm -M "$machine" -nographic -monitor none \
  -chardev "socket,id=u,path=$dir/uart.sock,server=on,wait=on" -serial chardev:u \
  -kernel "$elf" > "$dir/qemu.log" 2>&1 &
qpid=$!
python3 - "$dir/uart.sock" <<'PY'
import socket, struct, sys, time

def crc_entry(i):
    c = i << 8
    for _ in range(8):
        c = ((c << 1) ^ 0x1021) & 0xFFFF if c & 0x8000 else (c << 1) & 0xFFFF
    return c
TABLE = [crc_entry(i) for i in range(256)]
assert TABLE[1] == 0x1021

def crc16(data):
    c = 0xFFFF
    for b in data:
        c = ((c << 8) & 0xFFFF) ^ TABLE[(c >> 8) ^ b]
    return c
assert crc16(b"123456789") == 0x29B1  # the CRC-16/CCITT-FALSE check value

def frame(seq, mid, payload):
    body = bytes([len(payload), seq & 0xFF, mid]) + payload
    return b"\xA5\x5A" + body + struct.pack("<H", crc16(body))

for _ in range(100):
    try:
        s = socket.socket(socket.AF_UNIX); s.connect(sys.argv[1]); break
    except OSError:
        time.sleep(0.05)
else:
    print("FAIL: cannot connect to QEMU's UART socket"); sys.exit(1)
s.settimeout(0.05)
buf = b""
def receive(seconds):
    global buf
    t = time.time() + seconds
    while True:
        try:
            d = s.recv(65536)
            if not d: break
            buf += d
        except socket.timeout:
            pass
        if time.time() >= t: break

def frames(seconds=0.0):
    """Every complete, CRC-correct frame received so far (after reading for `seconds`)."""
    global buf
    receive(seconds)
    out = []
    while True:
        i = buf.find(b"\xA5\x5A")
        if i < 0 or len(buf) < i + 7: break
        n = buf[i + 2]
        if len(buf) < i + 7 + n: break
        body = buf[i + 2:i + 5 + n]
        if crc16(body) == struct.unpack("<H", buf[i + 5 + n:i + 7 + n])[0]:
            out.append((body[2], body[3:]))
            buf = buf[i + 7 + n:]
        else:
            buf = buf[i + 1:]
    return out

fails = 0
def check(ok, what):
    global fails
    print(("ok: " if ok else "FAIL: ") + what)
    fails += 0 if ok else 1

def wait_for(mid, timeout=5.0):
    got = []
    t = time.time() + timeout
    while time.time() < t:
        got += frames()
        if any(m == mid for m, _ in got): return got
    return got

got = wait_for(0x81)
check(any(m == 0x81 for m, _ in got), "HELLO after reset")
s.sendall(frame(0, 0x07, struct.pack("<IiBB", 1000, 0, 1, 0)))    # CONFIG: SysTick source, full frames
got = wait_for(0x84)
done = [p for m, p in got if m == 0x84]
check(bool(done) and struct.unpack("<Bi", done[0])[1] == 0, "CONFIG with the SysTick tick source accepted")
COUNTS_30 = 16384 * 30 // 360
s.sendall(frame(1, 0x01, struct.pack("<qq3i", 0, 0, 0, COUNTS_30, -1000)))  # one sample
t0 = time.time()
got = frames(1.0)  # read for one second, then decode
elapsed_ms = (time.time() - t0) * 1000
acts = [struct.unpack("<qq3ib", p) for m, p in got if m == 0x82]
stats = [p for m, p in got if m == 0x83]
ticks = [a[1] for a in acts]
check(len(acts) >= 50, f"{len(acts)} ACTUATOR frames in {elapsed_ms:.0f} ms with no further request")
check(bool(ticks) and ticks[0] == 0 and all(b > a for a, b in zip(ticks, ticks[1:])),
      "tick numbers start at 0 and increase")
# QEMU's SysTick runs on the host clock; a loaded host may drop periods, never add them.
check(bool(ticks) and 0.25 * elapsed_ms <= ticks[-1] <= 1.5 * elapsed_ms,
      f"last tick {ticks[-1] if ticks else None} after {elapsed_ms:.0f} ms: one tick per 1 ms SysTick period")
check(bool(acts) and all(a[0] == a[1] * 1000 for a in acts), "utime = tick x 1000 us")
# measured sigma (Q16.16 rad) of the newest status follows the sample: 30 deg, then 45 deg
def sigma(p): return struct.unpack_from("<3i", p, 8 + 8 + 1 + 4 + 2 + 2 + 12)[1] / 65536 * 57.29578
check(bool(stats) and abs(sigma(stats[-1]) - 30) < 0.1, f"measured sigma {sigma(stats[-1]) if stats else None:.2f} deg from the sample")
s.sendall(frame(2, 0x01, struct.pack("<qq3i", 0, 0, 0, 16384 * 45 // 360, -1000)))
stats = [p for m, p in frames(0.2) if m == 0x83]
check(bool(stats) and abs(sigma(stats[-1]) - 45) < 0.1, "the next ticks use the new sample (45 deg)")
sys.exit(1 if fails else 0)
PY
rc=$?
((rc == 0)) && echo "PASS: SysTick-driven control tick on QEMU" || { echo "FAIL"; cat "$dir/qemu.log"; exit 1; }
