#!/usr/bin/env bash
# The STM32F405 image (make firmware-stm32): the checks every target image
# passes (budget, no float/libm/heap/stdio, soft-float Armv7E-M, reset
# vectors, .bin = text + data), then what is particular to the chip: linked
# for its memory map (flash at 0x08000000, SRAM at 0x20000000, the stack at
# the bottom of SRAM), a full 98-entry vector table with USART1 at IRQ 37,
# an Intel HEX file holding the same bytes as the .bin at the flash address,
# and it boots on QEMU's netduinoplus2: one ASCII line naming the clock it
# found, then the HELLO frame on USART1.
set -uo pipefail
B=${ARMSIL_BUILD:-build}
T=$B/target
elf=$T/armsil_stm32f405.elf
bin=$T/armsil_stm32f405.bin
hex=$T/armsil_stm32f405.hex
lib=$T/libarmfw_arm.a
tmp=$(mktemp -d /tmp/armsil_stm32_test.XXXXXX)
trap 'rm -rf "$tmp"' EXIT
. "$(dirname "$0")/target_image_checks.sh"

for f in "$elf" "$bin" "$hex" "$lib"; do
  [[ -s "$f" ]] || { echo "FAIL: $f missing (make firmware-stm32)"; exit 1; }
done
check_image "$elf" "$bin" "$lib"

# ---- the memory map ------------------------------------------------------------
FLASH=$((0x08000000)); FLASH_END=$((0x08000000 + 1024 * 1024))
SRAM=$((0x20000000)); SRAM_END=$((0x20000000 + 128 * 1024))
in_range() { (($2 <= $1 && $1 < $3)); }
bad=""
while read -r name size vma lma; do
  case $name in
    .text | .ARM.exidx) in_range $((16#$vma)) $FLASH $FLASH_END && in_range $((16#$vma + 16#$size - 1)) $FLASH $FLASH_END ||
      bad+=" $name@0x$vma" ;;
    .data) ((16#$size == 0)) || { in_range $((16#$vma)) $SRAM $SRAM_END && in_range $((16#$lma)) $FLASH $FLASH_END; } ||
      bad+=" $name@0x$vma/0x$lma" ;; # (an empty .data has no load address to check)
    .bss | .stack) in_range $((16#$vma)) $SRAM $SRAM_END && in_range $((16#$vma + 16#$size)) $SRAM $((SRAM_END + 1)) ||
      bad+=" $name@0x$vma" ;;
  esac
done < <(arm-none-eabi-objdump -h "$elf" | awk '$1 ~ /^[0-9]+$/ {print $2, $3, $4, $5}')
[[ -z "$bad" ]] && pass "code and constants in flash (0x08000000, 1 MB), data, bss and stack in SRAM (0x20000000, 128 KB)" ||
  fail "sections outside the STM32F405 memory map:$bad"
[[ $((16#$(elf_sym "$elf" __stack_limit__))) -eq $SRAM ]] &&
  pass "the stack starts at the bottom of SRAM (an overflow faults below 0x20000000)" ||
  fail "__stack_limit__ is 0x$(elf_sym "$elf" __stack_limit__), not 0x20000000"
[[ $((16#$(elf_sym "$elf" cm_vector_table))) -eq $FLASH ]] && pass "vector table at 0x08000000 (aliased at 0 to boot)" ||
  fail "cm_vector_table at 0x$(elf_sym "$elf" cm_vector_table)"

# ---- the vector table: 16 system + 82 external entries -----------------------------
mapfile -t vec < <(od -An -v -tx4 -N $((98 * 4)) "$bin" | tr -s ' ' '\n' | grep -v '^$')
thumb() { printf '%08x' $((16#$(elf_sym "$elf" "$1") | 1)); }
dflt=$(thumb cm_default_handler)
bad=""
for i in 2 3 4 5 6 11 12 14; do [[ ${vec[$i]} == "$dflt" ]] || bad+=" $i"; done
for i in 7 8 9 10 13; do [[ ${vec[$i]} == 00000000 ]] || bad+=" $i(reserved)"; done
[[ ${vec[15]} == "$(thumb cm_systick_handler)" ]] || bad+=" 15(SysTick)"
[[ ${vec[16 + 37]} == "$(thumb USART1_IRQHandler)" ]] || bad+=" IRQ37(USART1)"
for ((irq = 0; irq < 82; irq++)); do
  ((irq == 37)) || [[ ${vec[16 + irq]} == "$dflt" ]] || bad+=" IRQ$irq"
done
size=$(arm-none-eabi-nm -S "$elf" | awk '$4=="cm_vector_table"{print $2}')
((16#${size:-0} == 98 * 4)) && [[ -z "$bad" ]] &&
  pass "98 vectors: SysTick, USART1 at IRQ 37, every other exception and IRQ on the default handler" ||
  fail "vector table (size 0x$size) wrong at:$bad"

# ---- the Intel HEX file ------------------------------------------------------------------
arm-none-eabi-objcopy -I ihex -O binary "$hex" "$tmp/from_hex.bin"
first=$(head -1 "$hex" | tr -d '\r')
cmp -s "$tmp/from_hex.bin" "$bin" && [[ "$first" == ":020000040800F2" ]] &&
  pass ".hex holds the .bin's $(stat -c %s "$bin") bytes, from 0x08000000 (first record $first)" ||
  fail ".hex differs from .bin or does not start at 0x08000000 (first record $first)"

# ---- it boots on QEMU netduinoplus2 ------------------------------------------------------
boot_capture netduinoplus2 "$elf" "$tmp/uart.bin"
banner=$(head -c 200 "$tmp/uart.bin" | tr -d '\r' | head -1)
want="armsil stm32f405: RCC does not respond (emulator): nominal 168 MHz assumed; USART1 PA9/PA10 921600 8N1"
[[ "$banner" == "$want" ]] && pass "boots on QEMU netduinoplus2 and names its clock: '$banner'" ||
  fail "banner is '$banner', expected '$want'"
hello=$(od -An -tx1 -j $((${#want} + 2)) -N5 "$tmp/uart.bin" | tr -d ' \n')
[[ "$hello" == "a55a0d0081" ]] && pass "then sends HELLO on USART1 (a5 5a 0d 00 81 ...)" ||
  fail "no HELLO frame after the banner (got '$hello')"

((fails == 0)) && echo "PASS: STM32F405 image: build, memory map, vectors, hex, boot" || { echo "$fails failure(s)"; exit 1; }
