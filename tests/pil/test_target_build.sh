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
. "$(dirname "$0")/target_image_checks.sh"

# ---- the real image ------------------------------------------------------------
# Built by `make all` (firmware-arm is one of its prerequisites).
for f in "$elf" "$T/armsil_fw.bin" "$T/armsil_bench.elf" "$lib"; do
  [[ -s "$f" ]] || { echo "FAIL: $f missing (make firmware-arm)"; exit 1; }
done
check_image "$elf" "$T/armsil_fw.bin" "$lib"

# It boots: reset, .data/.bss set-up, SysTick, UART -> a HELLO frame.
boot_capture mps2-an386 "$elf" "$tmp/uart.bin"
hello=$(od -An -tx1 -N5 "$tmp/uart.bin" | tr -d ' \n')
[[ "$hello" == "a55a0d0081" ]] && pass "boots on QEMU mps2-an386 and sends HELLO (a5 5a 0d 00 81 ...)" ||
  fail "no HELLO frame from QEMU (got '$hello')"

# ---- the checker catches what it must ------------------------------------------------
CC="arm-none-eabi-gcc -mcpu=cortex-m4 -mthumb -mfloat-abi=soft -Os -ffunction-sections -fdata-sections"
objs=$(ls "$B"/obj/arm/firmware/targets/main.o "$B"/obj/arm/firmware/targets/cortex_m.o "$B"/obj/arm/firmware/app/fw_node.o "$B"/obj/arm/firmware/proto/*.o \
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
read -r text data bss _ < <(arm-none-eabi-size "$elf" | awk 'NR==2{print $1, $2, $3}')
if tools/target-check.sh --elf "$elf" --lib "$lib" --ram-max $((data + bss - 1)) \
  > "$tmp/ram.log" 2>&1; then fail "target-check accepted static RAM one byte over budget"
else grep -q "static RAM .* exceeds the budget" "$tmp/ram.log" && pass "target-check refuses RAM one byte over budget" ||
  fail "RAM budget refusal without its message"; fi
if tools/target-check.sh --elf "$elf" --lib "$lib" --code-max $((text + data - 1)) > "$tmp/code.log" 2>&1; then
  fail "target-check accepted code one byte over budget"
else grep -q "code .* exceeds the budget" "$tmp/code.log" && pass "target-check refuses code one byte over budget" ||
  fail "code budget refusal without its message"; fi

((fails == 0)) && echo "PASS: cross build, size and purity checks" || { echo "$fails failure(s)"; exit 1; }
