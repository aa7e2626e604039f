#!/usr/bin/env bash
# Write the STM32F405 image to a board through an ST-LINK probe (`make flash`).
#
#   flash.sh [--tool st-flash|openocd] --elf IMAGE.elf --bin IMAGE.bin
#
# 1. The tool is installed on first use (Debian: stlink-tools gives st-flash
#    and st-info, openocd gives openocd); make test does not need it, so
#    tools/install-deps.sh does not install it.
# 2. The probe is looked for: `st-info --probe` (it must find exactly one
#    ST-LINK, and behind it an STM32F405/407, chip id 0x413), or for openocd
#    an `init` with the ST-LINK interface and the stm32f4x target.
# 3. Found: the command is printed and run; its exit status is this script's.
#    Not found: the exact command it would have run is printed, with
#    "no probe found", and the exit status is 1.
# $ARMSIL_FLASH_SERIAL picks one of several ST-LINKs (st-flash only).
# Exit status: 0 flashed, 1 no probe / wrong chip / the tool failed,
# 2 bad arguments, missing image or tool that cannot be installed.
set -uo pipefail

tool=st-flash; elf=""; bin=""
while (($#)); do
  case $1 in
    --tool) tool=${2:-}; shift 2 ;;
    --elf) elf=${2:-}; shift 2 ;;
    --bin) bin=${2:-}; shift 2 ;;
    *) echo "flash: unknown argument '$1'" >&2; exit 2 ;;
  esac
done
say() { echo "flash: $*" >&2; }
[[ "$tool" == st-flash || "$tool" == openocd ]] || { say "--tool: expected st-flash or openocd, got '$tool'"; exit 2; }
for f in "$elf" "$bin"; do
  [[ -n "$f" && -s "$f" ]] || { say "image '$f' missing (make firmware-stm32)"; exit 2; }
done

# The image starts at the first byte of flash (the linker script), which the
# chip maps at 0 when it boots from flash (BOOT0 low).
FLASH_BASE=0x08000000
STM32F40X_CHIPID=0x0413
serial_opt=()
[[ -n "${ARMSIL_FLASH_SERIAL:-}" ]] && serial_opt=(--serial "$ARMSIL_FLASH_SERIAL")
if [[ "$tool" == st-flash ]]; then
  package=stlink-tools; needs=(st-flash st-info)
  cmd=(st-flash "${serial_opt[@]}" --reset write "$bin" "$FLASH_BASE")
else
  package=openocd; needs=(openocd)
  cmd=(openocd -f interface/stlink.cfg -f target/stm32f4x.cfg -c "program $elf verify reset exit")
fi
printable() { local w out=""; for w in "$@"; do [[ "$w" =~ [[:space:]] ]] && out+=" \"$w\"" || out+=" $w"; done; echo "${out# }"; }

missing=()
for t in "${needs[@]}"; do command -v "$t" > /dev/null || missing+=("$t"); done
if ((${#missing[@]})); then
  say "${missing[*]} not installed: installing the Debian package $package"
  if ! { command -v apt-get > /dev/null && ((EUID == 0)); }; then
    say "cannot install $package here (needs apt-get as root): install it, then run make flash again"
    exit 2
  fi
  if ! apt-get install -y "$package" > /tmp/armsil_flash_apt.log 2>&1; then
    apt-get update > /dev/null 2>&1
    apt-get install -y "$package" > /tmp/armsil_flash_apt.log 2>&1 ||
      { say "apt-get install $package failed (see /tmp/armsil_flash_apt.log)"; exit 2; }
  fi
fi

no_probe() {
  say "no probe found ($1)"
  say "connect an ST-LINK to the board's SWD header (SWDIO PA13, SWCLK PA14, GND, VDD 3.3 V sense), power the board, and run make flash again; it would run:"
  echo "  $(printable "${cmd[@]}")" >&2
  exit 1
}

if [[ "$tool" == st-flash ]]; then
  probe=$(st-info --probe 2>&1)
  count=$(grep -oE 'Found [0-9]+ stlink' <<< "$probe" | grep -oE '[0-9]+' | head -1)
  ((${count:-0} > 0)) || no_probe "st-info --probe: $(head -1 <<< "$probe")"
  if ((count > 1)) && [[ -z "${ARMSIL_FLASH_SERIAL:-}" ]]; then
    say "$count ST-LINK probes found; choose one with ARMSIL_FLASH_SERIAL=<serial>:"
    grep -E 'serial' <<< "$probe" >&2
    exit 1
  fi
  chipid=$(grep -oE 'chipid: *0x[0-9a-fA-F]+' <<< "$probe" | grep -oE '0x[0-9a-fA-F]+' | head -1)
  if [[ -n "$chipid" ]] && ((chipid != STM32F40X_CHIPID)); then
    say "the probe sees chip id $chipid ($(sed -nE 's/.*descr: *//p' <<< "$probe" | head -1)), not an STM32F405/407 ($STM32F40X_CHIPID): not flashing"
    ((chipid == 0)) && say "(chip id 0: no target answers; check the SWD wiring and the board's power)"
    exit 1
  fi
  say "probe: $(grep -E 'serial|descr' <<< "$probe" | tr -s ' \n' ' ')"
else
  probe=$(timeout 20 openocd -f interface/stlink.cfg -f target/stm32f4x.cfg -c "init" -c "exit" 2>&1) ||
    no_probe "openocd init: $(grep -m1 -E 'Error' <<< "$probe" || echo "exit status $?")"
fi

echo "  $(printable "${cmd[@]}")"
"${cmd[@]}"
rc=$?
((rc == 0)) && say "done: $(basename "$bin") written at $FLASH_BASE and the board reset" ||
  say "$tool failed (exit $rc)"
((rc == 0)) || exit 1
