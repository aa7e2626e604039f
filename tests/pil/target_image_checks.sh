# Checks every cross-built target image must pass, sourced by
# tests/pil/test_target_build.sh (MPS2 AN386) and test_stm32_build.sh
# (STM32F405).  The caller defines $tmp, a scratch directory; each check
# prints one line, and $fails counts the failed ones.

fails=0
pass() { echo "ok: $*"; }
fail() { echo "FAIL: $*"; fails=$((fails + 1)); }

# check_image ELF BIN LIB: the size and purity check with the budget of
# target.mk (the one `make firmware-*` runs), a soft-float Armv7E-M Thumb-2
# ELF with no FP architecture, vector 0 = top of the stack reservation,
# vector 1 = the reset handler, and a .bin that is exactly text + data.
check_image() {
  local elf=$1 bin=$2 lib=$3 budget code_max ram_max rc attrs w0 w1 text data name
  name=$(basename "$elf")
  budget=$(sed -n 's/^TGT_\(CODE\|RAM\)_MAX *:= *\([0-9]*\)/\1 \2/p' firmware/targets/target.mk)
  code_max=$(awk '$1=="CODE"{print $2}' <<< "$budget"); ram_max=$(awk '$1=="RAM"{print $2}' <<< "$budget")
  [[ "$code_max" == 32768 && "$ram_max" == 16384 ]] && pass "budget in target.mk: code 32 KB, static RAM 16 KB" ||
    fail "target.mk budget is code '$code_max', RAM '$ram_max'"
  tools/target-check.sh --elf "$elf" --lib "$lib" --code-max "$code_max" --ram-max "$ram_max" > "$tmp/check.log" 2>&1
  rc=$?
  cat "$tmp/check.log"
  ((rc == 0)) && grep -q "fits its budget and links no floating-point, libm, heap or stdio code" "$tmp/check.log" &&
    pass "$name passes the size and purity check" || fail "$name fails the size and purity check"

  arm-none-eabi-readelf -h "$elf" | grep -q "Machine: *ARM" && pass "ELF for ARM" || fail "not an ARM ELF"
  arm-none-eabi-readelf -h "$elf" | grep -q "soft-float ABI" && pass "soft-float ABI" || fail "not soft-float"
  attrs=$(arm-none-eabi-readelf -A "$elf")
  grep -q "Tag_CPU_arch: v7E-M" <<< "$attrs" && grep -q "Tag_CPU_arch_profile: Microcontroller" <<< "$attrs" &&
    grep -q "Tag_THUMB_ISA_use: Thumb-2" <<< "$attrs" && pass "image for Armv7E-M (M profile, Thumb-2)" ||
    fail "wrong CPU attributes: $attrs"
  grep -q "Tag_FP_arch" <<< "$attrs" && fail "the image declares an FP architecture" || pass "no FP architecture tag"

  read -r w0 w1 < <(od -An -tx4 -N8 "$bin")
  [[ $((16#$w0)) -eq $((16#$(elf_sym "$elf" __stack_top__))) ]] && pass "vector 0 = __stack_top__ (0x$w0)" ||
    fail "vector 0 is 0x$w0, __stack_top__ is 0x$(elf_sym "$elf" __stack_top__)"
  [[ $((16#$w1)) -eq $((16#$(elf_sym "$elf" cm_reset_handler) | 1)) ]] &&
    pass "vector 1 = cm_reset_handler | 1 (0x$w1)" ||
    fail "vector 1 is 0x$w1, cm_reset_handler is 0x$(elf_sym "$elf" cm_reset_handler)"
  read -r text data _ < <(arm-none-eabi-size "$elf" | awk 'NR==2{print $1, $2, $3}')
  [[ $(stat -c %s "$bin") -eq $((text + data)) ]] && pass ".bin is text + data ($((text + data)) bytes)" ||
    fail ".bin size $(stat -c %s "$bin") != text + data $((text + data))"
}

# elf_sym ELF NAME: the symbol's address, hex without 0x (empty if absent).
elf_sym() { arm-none-eabi-nm "$1" | awk -v s="$2" '$3==s{print $1}'; }

# boot_capture MACHINE ELF OUT: run the image on QEMU for a moment and keep
# what its first serial port sent in OUT.
boot_capture() {
  local qpid
  timeout 5 qemu-system-arm -M "$1" -nographic -monitor none -serial "file:$3" -kernel "$2" > /dev/null 2>&1 &
  qpid=$!
  for _ in $(seq 50); do [[ -s "$3" ]] && break; sleep 0.1; done
  sleep 0.3
  kill "$qpid" 2> /dev/null; wait "$qpid" 2> /dev/null
}
