#!/usr/bin/env bash
# Check a cross-compiled firmware image: size report, budget, and proof that
# no floating-point or heap code is in it.
#
#   target-check.sh --elf IMAGE.elf [--lib CORE.a] [--prefix arm-none-eabi-]
#                   [--code-max BYTES] [--ram-max BYTES]
#                   [--pil-log LOG [--stack-max BYTES]]
#                   [--bench-log OUT [--step-max N] [--tick-max N]]
#
# 1. Size report (Berkeley `size`): text (code + constants), data
#    (initialised RAM, also stored in flash), bss (zeroed RAM, including the
#    .stack reservation).  Code = text + data (what the flash holds);
#    static RAM = data + bss.  Over budget -> exit 1.
# 2. The firmware core archive (--lib), built for the target: every symbol it
#    needs from outside must be one of memcpy/memset/memmove or a libgcc
#    integer helper (64-bit division and shifts).  This is fw-purity.sh's
#    rule plus the integer helpers a 32-bit core needs for int64 arithmetic.
# 3. The linked image: no soft-float routine (__aeabi_f*, __aeabi_d*,
#    __addsf3, __fixdfsi, ...), no libm function, no heap (malloc, free,
#    _sbrk, ...), no stdio; and its disassembly holds no VFP/FPU instruction
#    (it is built -mfloat-abi=soft and the FPU is never enabled).
# 4. --pil-log: the log of a PIL or HIL run of this image (the run
#    directory's logs/arm_firmware.log, which ends with the target's
#    LINK_STATS, "... stack used N bytes"): the deepest stack use over the run
#    must be <= --stack-max (default 3/4 of the stack reservation, so a
#    quarter is left for interrupt nesting and paths the run did not take).
# 5. --bench-log: what the benchmark image (firmware/targets/bench_main.c)
#    of the same board printed under QEMU -icount: instructions per
#    servo_step() (the worst call of each shaping) <= --step-max (default
#    4,200: 5 % of a 1 ms tick on a 168 MHz Cortex-M4 at 2 cycles an
#    instruction) and per whole lockstep tick, full and compact link format
#    (decode SENSOR, step, encode the answer) <= --tick-max (default 12,600:
#    15 % of the tick at 2 cycles an instruction).  QEMU counts
#    instructions, not cycles; the image calibrates the SysTick counts per
#    instruction with 1,000 NOPs, and cycles are given for 1 and 2 cycles an
#    instruction (Cortex-M4: 1 for most, 2 for loads, 2-4 for taken branches).
# Exit status 0 if all pass, 1 otherwise (each failure is explained).
set -euo pipefail

elf=""; lib=""; prefix="arm-none-eabi-"; code_max=32768; ram_max=16384
pil_log=""; stack_max=""; bench_log=""; step_max=4200; tick_max=12600
while (($#)); do
  case $1 in
    --elf) elf=$2; shift 2 ;;
    --pil-log) pil_log=$2; shift 2 ;;
    --stack-max) stack_max=$2; shift 2 ;;
    --bench-log) bench_log=$2; shift 2 ;;
    --step-max) step_max=$2; shift 2 ;;
    --tick-max) tick_max=$2; shift 2 ;;
    --lib) lib=$2; shift 2 ;;
    --prefix) prefix=$2; shift 2 ;;
    --code-max) code_max=$2; shift 2 ;;
    --ram-max) ram_max=$2; shift 2 ;;
    *) echo "target-check: unknown argument '$1'" >&2; exit 2 ;;
  esac
done
[[ -n "$elf" ]] || { echo "target-check: --elf is required" >&2; exit 2; }
[[ -f "$elf" ]] || { echo "target-check: $elf: no such file" >&2; exit 2; }
nm=${prefix}nm; size=${prefix}size; objdump=${prefix}objdump
status=0
fail() { echo "target-check: FAIL: $*" >&2; status=1; }

# ---- 1. size and budget ------------------------------------------------------
read -r text data bss _ < <("$size" "$elf" | awk 'NR==2{print $1, $2, $3}')
sym_addr() { "$nm" "$elf" | awk -v s="$1" '$3==s{print $1}'; }
stack_lo=$(sym_addr __stack_limit__); stack_hi=$(sym_addr __stack_top__)
stack=$(( ${stack_hi:+16#$stack_hi} - ${stack_lo:+16#$stack_lo} ))
code=$((text + data)); ram=$((data + bss))
name=$(basename "$elf")
printf 'size %s: text %d, data %d, bss %d bytes\n' "$name" "$text" "$data" "$bss"
printf '  code (flash) %6d of %d bytes (%d%%)\n' "$code" "$code_max" $((100 * code / code_max))
printf '  static RAM   %6d of %d bytes (%d%%), of which stack reservation %d\n' \
  "$ram" "$ram_max" $((100 * ram / ram_max)) "$stack"
echo "  largest RAM objects:"
"$nm" --size-sort -S "$elf" | awk '$3 ~ /^[bBdD]$/ {print $2, $4}' | tail -n 4 |
  while read -r sz sym; do printf '    %6d  %s\n' $((16#$sz)) "$sym"; done | sort -rn
((code <= code_max)) || fail "code $code bytes exceeds the budget of $code_max"
((ram <= ram_max)) || fail "static RAM $ram bytes exceeds the budget of $ram_max"

# ---- 2. the core archive: external references --------------------------------
if [[ -n "$lib" ]]; then
  allowed='^(memcpy|memset|memmove|__aeabi_(memcpy|memcpy4|memcpy8|memset|memset4|memset8|memclr|memclr4|memclr8|memmove|ldivmod|uldivmod|llsl|llsr|lasr|lmul|lcmp|ulcmp|idiv|uidiv|idivmod|uidivmod)|__(clz|ctz|popcount)[sd]i2|__(ash|lsh)[lr]di3|__(u)?(div|mod)di3|__udivmoddi4)$'
  defined=$("$nm" --defined-only "$lib" | awk 'NF==3{print $3}' | sort -u)
  undef=$("$nm" -u "$lib" | awk 'NF==2{print $2}' | sort -u)
  external=$(comm -23 <(echo "$undef") <(echo "$defined") | grep -v '^$' || true)
  bad=$(echo "$external" | grep -vE "$allowed" | grep -v '^$' || true)
  if [[ -n "$bad" ]]; then
    fail "$(basename "$lib") references symbols outside the allowlist:"
    echo "$bad" | sed 's/^/    /' >&2
  else
    echo "  core $(basename "$lib"): external references only $(echo "$external" | tr '\n' ' ')"
  fi
fi

# ---- 3. the image: forbidden routines and FPU instructions -------------------
float_re='^(__aeabi_[fd][a-z0-9]+|__aeabi_(u?i|u?l)2[fd]|__aeabi_[fd]2(u?iz|u?lz|[fd]|h)|__aeabi_h2f|__(add|sub|mul|div|neg|cmp|eq|ne|lt|le|gt|ge|unord)[sdtx]f[23]|__(fix|fixuns)[sdtx]f[sdt]i|__float(un)?[sdt]i[sdtx]f|__(extend|trunc)[sdtx]f[sdth]f2|__pow[sdx]i2|__mul[sdx]c3|__div[sdx]c3)$'
libm_re='^(sin|cos|tan|asin|acos|atan|atan2|sinh|cosh|tanh|exp|exp2|expm1|log|log2|log10|log1p|pow|sqrt|cbrt|hypot|floor|ceil|round|lround|trunc|fmod|fabs|fmin|fmax|ldexp|frexp|modf|scalbn|nan|rint|lrint|nearbyint)[fl]?$'
heap_re='^(_?malloc|_?free|_?calloc|_?realloc|_malloc_r|_free_r|_calloc_r|_realloc_r|__malloc_lock|__malloc_unlock|memalign|posix_memalign|aligned_alloc|_sbrk|sbrk|_sbrk_r|__sbrk)$'
stdio_re='^(_?printf|_?sprintf|_?snprintf|_?vprintf|_?vsnprintf|_?puts|_?fputs|_?putchar|_?fopen|_?fwrite|_write|_read|_open|_close|_lseek|_fstat|_isatty|__sinit|_impure_ptr)$'
syms=$("$nm" "$elf" | awk '{print $NF}' | sort -u)
for kind in float libm heap stdio; do
  re_var="${kind}_re"
  hits=$(echo "$syms" | grep -E "${!re_var}" || true)
  [[ -z "$hits" ]] || fail "$name contains $kind routines: $(echo "$hits" | tr '\n' ' ')"
done
fpu=$("$objdump" -d --no-show-raw-insn "$elf" | awk -F'\t' 'NF>=2 && $2 ~ /^(v[a-z0-9]+|vpush|vpop|fmxr|fmrx|vmrs|vmsr)(\.[a-z0-9.]+)?$/ {print}' | head -n 5)
[[ -z "$fpu" ]] || fail "$name contains FPU instructions:"$'\n'"$fpu"

# ---- 4. stack high-water over a PIL run ----------------------------------------
if [[ -n "$pil_log" ]]; then
  [[ -n "$stack_max" ]] || stack_max=$((stack * 3 / 4))
  used=$(sed -nE 's/.*target link: .*stack used ([0-9]+) bytes.*/\1/p' "$pil_log" 2>/dev/null | tail -n 1)
  if [[ -z "$used" ]]; then
    fail "$pil_log: no target LINK_STATS line (\"stack used N bytes\") in the run's log"
  else
    printf '  stack high-water over the run %d of %d bytes budget (%d%% of the %d-byte reservation)\n' \
      "$used" "$stack_max" $((100 * used / stack)) "$stack"
    ((used <= stack_max)) || fail "stack high-water $used bytes over the run exceeds the budget of $stack_max"
  fi
fi

# ---- 5. instructions per servo_step() and per tick ---------------------------------
if [[ -n "$bench_log" ]]; then
  if ! grep -q '^done' "$bench_log" 2>/dev/null; then
    fail "$bench_log: not the complete output of the benchmark image (no 'done' line)"
  else
    # kind name max-instructions for each row: (counts - overhead) / (counts per instruction)
    rows=$(awk '
      { for (i = 2; i <= NF; i++) { split($i, kv, "="); v[$1, kv[1]] = kv[2] } names[NR] = $1 }
      END {
        per = (v["nop1000", "min"] - v["overhead", "min"]) / 1000
        if (per <= 0) { print "bad"; exit }
        for (k = 1; k <= NR; k++) {
          n = names[k]
          kind = n ~ /^servo_step/ ? "step" : n ~ /^pil_tick/ ? "tick" : ""
          if (kind != "") printf "%s %s %.0f %.0f\n", kind, n, (v[n, "mean"] - v["overhead", "min"]) / per,
                                 (v[n, "max"] - v["overhead", "min"]) / per
        }
      }' "$bench_log")
    if [[ "$rows" == bad || -z "$rows" ]]; then
      fail "$bench_log: no calibration (overhead, nop1000) or no servo_step/pil_tick rows"
    else
      while read -r kind row mean max; do
        lim=$([[ $kind == step ]] && echo "$step_max" || echo "$tick_max")
        printf '  %-20s %6d instructions mean, %6d max of %d budget; %d-%d cycles max at 1-2 cycles/instruction\n' \
          "$row" "$mean" "$max" "$lim" "$max" $((2 * max))
        ((max <= lim)) || fail "$row takes up to $max instructions, over the budget of $lim"
      done <<< "$rows"
      grep -q '^servo_step' <<< "$(awk '{print $2}' <<< "$rows")" || fail "$bench_log: no servo_step row"
      grep -q '^pil_tick' <<< "$(awk '{print $2}' <<< "$rows")" || fail "$bench_log: no pil_tick row"
    fi
  fi
fi

if ((status == 0)); then
  echo "target-check: $name fits its budget and links no floating-point, libm, heap or stdio code"
fi
exit $status
