#!/usr/bin/env bash
# Cost of one servo_step() and size of the firmware library.
#   usage: bench_servo_step.sh BUILD/bench/bench_servo_step
# 1. wall-clock ns/step (the binary's own timing);
# 2. instructions/step: callgrind run of a fixed number of steps with
#    collection switched on only inside servo_step (callees included), so the
#    set-up and the benchmark's plant are not counted;
# 3. code and data size of libarmfw.a (size -t), and the same split into
#    machine code (.text), constant tables (.rodata) and RAM (.data/.bss).
# Exits non-zero if a target is missed: < 2000 instructions/step, < 16 KB code.
set -euo pipefail
bin=$1
B=${ARMSIL_BUILD:-build}
lib=$B/lib/libarmfw.a
status=0

"$bin"

if command -v valgrind >/dev/null 2>&1; then
  n=100000
  out=$(mktemp)
  trap 'rm -f "$out"' EXIT
  valgrind --tool=callgrind --callgrind-out-file="$out" --toggle-collect=servo_step \
    "$bin" "$n" >/dev/null 2>&1
  ir=$(awk '/^(summary|totals):/ {print $2; exit}' "$out")
  per=$((ir / n))
  echo "servo_step: $per instructions/step (callgrind, $n steps while tracking, callees included; target < 2000)"
  ((per < 2000)) || { echo "  OVER TARGET"; status=1; }
  valgrind --tool=callgrind --callgrind-out-file="$out" --toggle-collect=servo_step \
    "$bin" "$n" worst >/dev/null 2>&1
  ir=$(awk '/^(summary|totals):/ {print $2; exit}' "$out")
  echo "servo_step: $((ir / n)) instructions/step when every tick starts a new straight-line segment (worst case)"
else
  echo "servo_step: valgrind not installed, instruction count skipped"
fi

echo "firmware library, size -t $lib:"
size -t "$lib" | sed 's/^/  /'
size -A "$lib" | awk '
  /^\.text/                  { text += $2 }
  /^\.rodata|^\.data\.rel\.ro/ { rodata += $2 }   # const tables (the gain table struct holds a pointer)
  /^\.data[ \t]/             { data += $2 }
  /^\.bss/                   { bss += $2 }
  /^\.eh_frame/              { eh += $2 }
  END {
    printf "  machine code (.text) %d B, constant tables (.rodata) %d B, .data %d B, .bss %d B", text, rodata, data, bss
    printf " (+ %d B of x86-64 unwind tables, .eh_frame, which size -t counts as text)\n", eh
    printf "  code %.1f KB (target < 16 KB); code + tables %.1f KB of flash; static RAM in the library: %d B\n", text / 1024, (text + rodata) / 1024, data + bss
    exit (text < 16384 ? 0 : 1)
  }' || { echo "  CODE OVER TARGET"; status=1; }
exit $status
