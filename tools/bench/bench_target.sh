#!/usr/bin/env bash
# Cost of the firmware on the target: instructions per servo_step() and per
# whole lockstep tick on the Cortex-M4, counted by QEMU, and what they mean
# at 1 kHz on a 168 MHz Cortex-M4; plus the image's code and RAM size.
#   usage: bench_target.sh BUILD/bench/bench_target
# Method: build/target/armsil_bench.elf (firmware/targets/bench_main.c) runs
# servo_step() 3000 times on each shaping and the whole PIL tick (decode a
# SENSOR frame, fw_node_on_sensor, encode STATUS/ACTUATOR/DONE) 3000 times,
# reading SysTick around each call, under `qemu-system-arm -icount shift=6`
# (64 ns of virtual time per instruction, so SysTick's 25 MHz clock advances
# 1.6 counts per instruction; the image calibrates that with 1000 NOPs).
# QEMU counts instructions, not cycles: the Cortex-M4 needs 1 cycle for most
# instructions, 2 for loads, 2-4 for taken branches, so the load is given
# for 1.0 and 2.0 cycles per instruction.
set -euo pipefail
bin=$1
B=${ARMSIL_BUILD:-build}
elf=$B/target/armsil_bench.elf
fw=$B/target/armsil_fw.elf
[[ -f "$elf" && -f "$fw" ]] || { echo "bench_target: $elf or $fw missing (make firmware-arm)" >&2; exit 1; }

tools/target-check.sh --elf "$fw" --lib "$B/target/libarmfw_arm.a"
out=$(mktemp)
trap 'rm -f "$out"' EXIT
timeout 120 qemu-system-arm -M mps2-an386 -nographic -monitor none -serial stdio \
  -semihosting-config enable=on,target=native -icount shift=6,align=off,sleep=off \
  -kernel "$elf" > "$out"
grep -q '^done' "$out" || { echo "bench_target: the benchmark image did not finish:" >&2; cat "$out" >&2; exit 1; }
echo "QEMU -icount shift=6, $(qemu-system-arm --version | head -1), image $(basename "$elf"):"
"$bin" 168e6 1000 < "$out"
