#!/usr/bin/env bash
# The STM32F405 image's CPU budget (tools/target-check.sh --bench-log): the
# benchmark image of the same board (armsil_stm32f405_bench.elf, the same
# core, node, protocol and board objects) runs on QEMU's netduinoplus2 under
# -icount, and the instructions per servo_step() and per whole lockstep tick
# (full and compact link format) must be within target-check's budget; the
# check must refuse a budget one instruction below what was measured, and a
# PIL run's stack high-water over its budget.  (Each PIL and HIL run checks
# its own stack high-water: tests/pil/test_pil_matches_sil.sh.)
set -uo pipefail
B=${ARMSIL_BUILD:-build}
elf=$B/target/armsil_stm32f405.elf
bench=$B/target/armsil_stm32f405_bench.elf
for f in "$elf" "$bench"; do [[ -f "$f" ]] || { echo "FAIL: $f missing (make firmware-stm32)"; exit 1; }; done
tmp=$(mktemp -d /tmp/armsil_budget.XXXXXX)
trap 'rm -rf "$tmp"' EXIT
fails=0
pass() { echo "ok: $*"; }
fail() { echo "FAIL: $*"; fails=$((fails + 1)); }

# -icount shift=6: every instruction advances virtual time by 64 ns, and
# SysTick counts the 168 MHz core clock of that time (10.752 counts an
# instruction; the image measures it with 1,000 NOPs).
timeout 120 qemu-system-arm -M netduinoplus2 -nographic -monitor none -serial stdio \
  -semihosting-config enable=on,target=native -icount shift=6,align=off,sleep=off \
  -kernel "$bench" > "$tmp/bench.out" 2>&1
grep -q '^done' "$tmp/bench.out" && pass "the benchmark image ran to the end on netduinoplus2" ||
  { fail "the benchmark image did not finish:"; cat "$tmp/bench.out"; exit 1; }
grep -q "^armsil stm32f405: " "$tmp/bench.out" && pass "it booted through the STM32 board code (clock line)" ||
  fail "no clock line: not the STM32 board code"

tools/target-check.sh --elf "$elf" --bench-log "$tmp/bench.out" > "$tmp/check.log" 2>&1
rc=$?
cat "$tmp/check.log"
((rc == 0)) && pass "servo_step and whole ticks within the instruction budget" || fail "over the CPU budget"
for kind in step tick; do
  max=$(awk -v re="^$([[ $kind == step ]] && echo servo_step || echo pil_tick)" \
    '$1 ~ re && $4 == "mean," && $6 == "max" {print $5}' "$tmp/check.log" |
    sort -n | tail -1)
  [[ "$max" =~ ^[0-9]+$ ]] || { fail "no $kind figure in the check's report"; continue; }
  ((max > 100)) || fail "implausible $kind figure: $max instructions"
  if tools/target-check.sh --elf "$elf" --bench-log "$tmp/bench.out" --$kind-max $((max - 1)) > "$tmp/over.log" 2>&1; then
    fail "target-check accepted a $kind budget of $((max - 1)) instructions, one below the measured $max"
  else
    grep -q "takes up to $max instructions, over the budget of $((max - 1))" "$tmp/over.log" &&
      pass "a $kind budget one instruction below the measured $max is refused" ||
      fail "$kind refusal without its message: $(cat "$tmp/over.log")"
  fi
done

stack=$(( $(arm-none-eabi-nm "$elf" | awk '$3=="__stack_top__"{print "0x"$1}') - \
          $(arm-none-eabi-nm "$elf" | awk '$3=="__stack_limit__"{print "0x"$1}') ))
printf 'arm_hil: target link: 9 frames, dropped crc 0 length 0 truncated 0 id 0, seq gaps 0, skipped bytes 0, UART overruns 0, plans abandoned 0, stack used %d bytes\n' \
  $((stack * 3 / 4 + 4)) > "$tmp/run.log"
if tools/target-check.sh --elf "$elf" --pil-log "$tmp/run.log" > "$tmp/stack.log" 2>&1; then
  fail "target-check accepted a run whose stack high-water is over 3/4 of the $stack-byte reservation"
else
  grep -q "stack high-water $((stack * 3 / 4 + 4)) bytes over the run exceeds the budget of $((stack * 3 / 4))" "$tmp/stack.log" &&
    pass "a run's stack high-water over 3/4 of the reservation is refused" || fail "stack refusal: $(cat "$tmp/stack.log")"
fi
((fails == 0)) && echo "PASS: STM32F405 CPU and stack budget checks" || exit 1
