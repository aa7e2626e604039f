#!/usr/bin/env bash
# The cross build of the firmware (make firmware-arm): the image exists, is a
# soft-float Cortex-M4 Thumb image, fits its budget, links no floating-point
# or heap code, and boots on QEMU's mps2-an386 (it says HELLO on its UART).
# The checker itself must catch what it is there to catch: images with a
# soft-float routine, with malloc, with an FPU instruction, or over budget,
# built here on purpose, must each be refused.
set -uo pipefail
B=${ARMSIL_BUILD:-build}
T=$B/target
elf=$T/armsil_fw.elf
lib=$T/libarmfw_arm.a
tmp=$(mktemp -d /tmp/armsil_target_test.XXXXXX)
trap 'rm -rf "$tmp"' EXIT
fails=0
pass() { echo "ok: $*"; }
fail() { echo "FAIL: $*"; fails=$((fails + 1)); }

# ---- the real image ------------------------------------------------------------
# Built by `make all` (firmware-arm is one of its prerequisites); the check
# below is the one firmware-arm runs, with the budget of target.mk.
for f in "$elf" "$T/armsil_fw.bin" "$T/armsil_bench.elf" "$lib"; do
  [[ -s "$f" ]] || { echo "FAIL: $f missing (make firmware-arm)"; exit 1; }
done
budget=$(sed -n 's/^TGT_\(CODE\|RAM\)_MAX *:= *\([0-9]*\)/\1 \2/p' firmware/targets/target.mk)
code_max=$(awk '$1=="CODE"{print $2}' <<< "$budget"); ram_max=$(awk '$1=="RAM"{print $2}' <<< "$budget")
[[ "$code_max" == 32768 && "$ram_max" == 16384 ]] && pass "budget in target.mk: code 32 KB, static RAM 16 KB" ||
  fail "target.mk budget is code '$code_max', RAM '$ram_max'"
tools/target-check.sh --elf "$elf" --lib "$lib" --code-max "$code_max" --ram-max "$ram_max" > "$tmp/check.log" 2>&1
rc=$?
cat "$tmp/check.log"
((rc == 0)) && grep -q "fits its budget and links no floating-point, libm, heap or stdio code" "$tmp/check.log" &&
  pass "the image passes the size and purity check" || fail "the image fails the size and purity check"

arm-none-eabi-readelf -h "$elf" | grep -q "Machine: *ARM" && pass "ELF for ARM" || fail "not an ARM ELF"
arm-none-eabi-readelf -h "$elf" | grep -q "soft-float ABI" && pass "soft-float ABI" || fail "not soft-float"
attrs=$(arm-none-eabi-readelf -A "$elf")
grep -q "Tag_CPU_arch: v7E-M" <<< "$attrs" && grep -q "Tag_CPU_arch_profile: Microcontroller" <<< "$attrs" &&
  grep -q "Tag_THUMB_ISA_use: Thumb-2" <<< "$attrs" && pass "image for Armv7E-M (M profile, Thumb-2)" ||
  fail "wrong CPU attributes: $attrs"
grep -q "Tag_FP_arch" <<< "$attrs" && fail "the image declares an FP architecture" || pass "no FP architecture tag"

# Vector table at 0: initial SP = top of the stack reservation, reset vector =
# cm_reset_handler with the Thumb bit.
sym() { arm-none-eabi-nm "$elf" | awk -v s="$1" '$3==s{print $1}'; }
read -r w0 w1 < <(od -An -tx4 -N8 "$T/armsil_fw.bin")
[[ $((16#$w0)) -eq $((16#$(sym __stack_top__))) ]] && pass "vector 0 = __stack_top__ (0x$w0)" ||
  fail "vector 0 is 0x$w0, __stack_top__ is 0x$(sym __stack_top__)"
[[ $((16#$w1)) -eq $((16#$(sym cm_reset_handler) | 1)) ]] && pass "vector 1 = cm_reset_handler | 1 (0x$w1)" ||
  fail "vector 1 is 0x$w1, cm_reset_handler is 0x$(sym cm_reset_handler)"
read -r text data _ < <(arm-none-eabi-size "$elf" | awk 'NR==2{print $1, $2, $3}')
[[ $(stat -c %s "$T/armsil_fw.bin") -eq $((text + data)) ]] && pass ".bin is text + data ($((text + data)) bytes)" ||
  fail ".bin size $(stat -c %s "$T/armsil_fw.bin") != text + data $((text + data))"

# It boots: reset, .data/.bss set-up, SysTick, UART -> a HELLO frame.
timeout 5 qemu-system-arm -M mps2-an386 -nographic -monitor none -serial "file:$tmp/uart.bin" \
  -kernel "$elf" > /dev/null 2>&1 &
qpid=$!
for _ in $(seq 50); do [[ -s "$tmp/uart.bin" ]] && break; sleep 0.1; done
sleep 0.2
kill "$qpid" 2> /dev/null; wait "$qpid" 2> /dev/null
hello=$(od -An -tx1 -N5 "$tmp/uart.bin" | tr -d ' \n')
[[ "$hello" == "a55a0d0081" ]] && pass "boots on QEMU mps2-an386 and sends HELLO (a5 5a 0d 00 81 ...)" ||
  fail "no HELLO frame from QEMU (got '$hello')"

# ---- the checker catches what it must ------------------------------------------------
CC="arm-none-eabi-gcc -mcpu=cortex-m4 -mthumb -mfloat-abi=soft -Os -ffunction-sections -fdata-sections"
objs=$(ls "$B"/obj/arm/firmware/targets/main.o "$B"/obj/arm/firmware/targets/cortex_m.o "$B"/obj/arm/firmware/sil/fw_node.o "$B"/obj/arm/firmware/proto/*.o \
  "$B"/obj/arm/firmware/targets/mps2_an386/*.o)
link() { # link the real image plus one extra object that must be kept
  arm-none-eabi-gcc -mcpu=cortex-m4 -mthumb -mfloat-abi=soft -nostdlib \
    -T firmware/targets/mps2_an386/mps2_an386.ld -Wl,--gc-sections -Wl,--defsym=STACK_SIZE=2048 \
    -Wl,--no-warn-rwx-segments -Wl,--undefined="$2" $objs "$1" "$lib" \
    -Wl,--start-group -lc_nano -lgcc -Wl,--end-group -o "$3"
}
expect_refused() { # name elf what
  if tools/target-check.sh --elf "$2" --lib "$lib" > "$tmp/$1.log" 2>&1; then
    fail "target-check accepted an image with $3"
  elif grep -q "$4" "$tmp/$1.log"; then
    pass "target-check refuses an image with $3 ($(grep -o "$4[^ ]*" "$tmp/$1.log" | head -1))"
  else
    fail "target-check refused the image with $3 for another reason: $(cat "$tmp/$1.log")"
  fi
}
printf 'float scale(float a, float b);\nfloat scale(float a, float b) { return a * b + 0.5f; }\n' > "$tmp/f.c"
$CC -c "$tmp/f.c" -o "$tmp/f.o" && link "$tmp/f.o" scale "$tmp/float.elf" &&
  expect_refused float "$tmp/float.elf" "a soft-float routine" "__aeabi_f" || fail "could not build the float image"
printf '#include <stdlib.h>\n#include <stddef.h>\nvoid *grab(size_t n);\nvoid *grab(size_t n) { return malloc(n); }\nvoid *_sbrk(ptrdiff_t d);\nvoid *_sbrk(ptrdiff_t d) { (void)d; return (void *)-1; }\n' > "$tmp/h.c"
$CC -c "$tmp/h.c" -o "$tmp/h.o" && link "$tmp/h.o" grab "$tmp/heap.elf" &&
  expect_refused heap "$tmp/heap.elf" "malloc" "heap routines" || fail "could not build the heap image"
printf 'void fpu_touch(void);\nvoid fpu_touch(void) { __asm volatile(".fpu fpv4-sp-d16\\n\\tvmov s0, r0" ::: "memory"); }\n' > "$tmp/v.c"
$CC -c "$tmp/v.c" -o "$tmp/v.o" && link "$tmp/v.o" fpu_touch "$tmp/fpu.elf" &&
  expect_refused fpu "$tmp/fpu.elf" "an FPU instruction" "FPU instructions" || fail "could not build the FPU image"
if tools/target-check.sh --elf "$elf" --lib "$lib" --ram-max $((data + $(arm-none-eabi-size "$elf" | awk 'NR==2{print $3}') - 1)) \
  > "$tmp/ram.log" 2>&1; then fail "target-check accepted static RAM one byte over budget"
else grep -q "static RAM .* exceeds the budget" "$tmp/ram.log" && pass "target-check refuses RAM one byte over budget" ||
  fail "RAM budget refusal without its message"; fi
if tools/target-check.sh --elf "$elf" --lib "$lib" --code-max $((text + data - 1)) > "$tmp/code.log" 2>&1; then
  fail "target-check accepted code one byte over budget"
else grep -q "code .* exceeds the budget" "$tmp/code.log" && pass "target-check refuses code one byte over budget" ||
  fail "code budget refusal without its message"; fi

((fails == 0)) && echo "PASS: cross build, size and purity checks" || { echo "$fails failure(s)"; exit 1; }
