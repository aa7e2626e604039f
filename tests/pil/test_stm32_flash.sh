#!/usr/bin/env bash
# `make flash` (tools/flash.sh) for the STM32F405 image.
# 1. On this machine, with no ST-LINK attached: make flash installs
#    stlink-tools if it is missing, finds no probe with the real st-info,
#    says "no probe found", prints the exact command it would have run and
#    fails.
# 2. With stand-in st-info / st-flash / openocd programs on PATH that play a
#    probe: it runs exactly the command it prints; it refuses another chip,
#    a probe with no target, several probes unless one is named; it reports
#    a failing st-flash; openocd is driven the same way.
set -uo pipefail
B=${ARMSIL_BUILD:-build}
elf=$B/target/armsil_stm32f405.elf
bin=$B/target/armsil_stm32f405.bin
[[ -s "$elf" && -s "$bin" ]] || { echo "FAIL: $elf missing (make firmware-stm32)"; exit 1; }
tmp=$(mktemp -d /tmp/armsil_flash_test.XXXXXX)
trap 'rm -rf "$tmp"' EXIT
fails=0
pass() { echo "ok: $*"; }
fail() { echo "FAIL: $*"; fails=$((fails + 1)); }
want="st-flash --reset write $bin 0x08000000"

# ---- 1. the real thing, no probe ---------------------------------------------------
make -s B="$B" flash > "$tmp/make.log" 2>&1
rc=$?
sed 's/^/  | /' "$tmp/make.log" | grep -v "^  | *[0-9]* *s_\|largest" | tail -n 6
((rc != 0)) && pass "make flash without a probe fails (exit $rc)" || fail "make flash without a probe succeeded"
grep -q "^flash: no probe found (st-info --probe: Found 0 stlink programmers)" "$tmp/make.log" &&
  pass "it says: no probe found (from the real st-info --probe)" || fail "no 'no probe found' message"
grep -qxF "  $want" "$tmp/make.log" && pass "it prints the exact command: $want" ||
  fail "the command '$want' is not printed"

# ---- 2. stand-in tools play a probe ------------------------------------------------------
mkdir -p "$tmp/bin"
probe_says() { # st-info --probe output: COUNT [CHIPID]
  {
    echo "Found $1 stlink programmers"
    for ((i = 0; i < $1; i++)); do
      printf '  version:    V2J37S7\n  serial:     0668FF5550%04d\n  flash:      1048576 (pagesize: 16384)\n' "$i"
      printf '  sram:       196608\n  chipid:     %s\n  descr:      %s\n' "${2:-0x0413}" "${3:-F4xx}"
    done
  } > "$tmp/probe.txt"
}
cat > "$tmp/bin/st-info" <<EOF
#!/bin/sh
cat "$tmp/probe.txt"
EOF
cat > "$tmp/bin/st-flash" <<EOF
#!/bin/sh
echo "st-flash \$*" >> "$tmp/calls"
exit \${FAKE_ST_FLASH_RC:-0}
EOF
cat > "$tmp/bin/openocd" <<EOF
#!/bin/sh
for a in "\$@"; do printf '[%s]' "\$a"; done >> "$tmp/calls"; echo >> "$tmp/calls"
case "\$*" in *"init exit"*|*"-c init -c exit"*) [ -n "\$FAKE_OPENOCD_PROBE" ] || { echo "Error: open failed" >&2; exit 1; } ;; esac
exit 0
EOF
chmod +x "$tmp/bin/"*
flash() { rm -f "$tmp/calls"; PATH="$tmp/bin:$PATH" tools/flash.sh --elf "$elf" --bin "$bin" "$@" > "$tmp/out" 2>&1; }
calls() { cat "$tmp/calls" 2> /dev/null; }

probe_says 1
flash; rc=$?
((rc == 0)) && [[ "$(calls)" == "$want" ]] && grep -qxF "  $want" "$tmp/out" &&
  pass "with a probe it runs exactly the command it prints, and succeeds" ||
  fail "with a probe: exit $rc, ran '$(calls)'; output: $(cat "$tmp/out")"

probe_says 1 0x0431 F411
flash; rc=$?
((rc == 1)) && [[ -z "$(calls)" ]] && grep -q "chip id 0x0431 (F411), not an STM32F405/407" "$tmp/out" &&
  pass "refuses another chip behind the probe (0x0431, F411), writes nothing" || fail "another chip: exit $rc, ran '$(calls)'"

probe_says 1 0x0000 unknown
flash; rc=$?
((rc == 1)) && [[ -z "$(calls)" ]] && grep -q "no target answers" "$tmp/out" &&
  pass "refuses a probe with no target behind it (chip id 0)" || fail "no target: exit $rc, ran '$(calls)'"

probe_says 2
flash; rc=$?
((rc == 1)) && [[ -z "$(calls)" ]] && grep -q "2 ST-LINK probes found; choose one with ARMSIL_FLASH_SERIAL" "$tmp/out" &&
  pass "two probes: refuses to guess" || fail "two probes: exit $rc, ran '$(calls)'"
ARMSIL_FLASH_SERIAL=0668FF55500001 flash; rc=$?
((rc == 0)) && [[ "$(calls)" == "st-flash --serial 0668FF55500001 --reset write $bin 0x08000000" ]] &&
  pass "two probes and ARMSIL_FLASH_SERIAL: flashes that one" || fail "named probe: exit $rc, ran '$(calls)'"

probe_says 1
FAKE_ST_FLASH_RC=255 flash; rc=$?
((rc == 1)) && grep -q "st-flash failed (exit 255)" "$tmp/out" && pass "a failing st-flash is reported (exit 255)" ||
  fail "failing st-flash: exit $rc; $(cat "$tmp/out")"

want_ocd="openocd -f interface/stlink.cfg -f target/stm32f4x.cfg -c \"program $elf verify reset exit\""
flash --tool openocd; rc=$?
((rc == 1)) && grep -q "^flash: no probe found (openocd init: Error: open failed)" "$tmp/out" &&
  grep -qxF "  $want_ocd" "$tmp/out" && pass "openocd without a probe: no probe found, prints: $want_ocd" ||
  fail "openocd without a probe: exit $rc; $(cat "$tmp/out")"
FAKE_OPENOCD_PROBE=1 flash --tool openocd; rc=$?
((rc == 0)) && tail -1 "$tmp/calls" | grep -qxF "[-f][interface/stlink.cfg][-f][target/stm32f4x.cfg][-c][program $elf verify reset exit]" &&
  pass "openocd with a probe: programs, verifies and resets" || fail "openocd with a probe: exit $rc; $(calls)"

tools/flash.sh --elf "$tmp/none.elf" --bin "$bin" > "$tmp/out" 2>&1; rc=$?
((rc == 2)) && grep -q "missing (make firmware-stm32)" "$tmp/out" && pass "a missing image: exit 2 with the make target to build it" ||
  fail "missing image: exit $rc"

((fails == 0)) && echo "PASS: make flash" || { echo "$fails failure(s)"; exit 1; }
