#!/usr/bin/env bash
# Prove the firmware core is heap-free, OS-free and floating-point-free.
#
# The core is compiled with -mgeneral-regs-only (x86-64) or for a core without
# an FPU, so float code cannot compile at all.  This script checks the second
# half: the linked objects reference no symbol outside a small allowlist of
# compiler-emitted libc helpers -- no malloc/free, no printf, no libm, and no
# soft-float helper (__adddf3, __aeabi_dmul, ...).
#   usage: fw-purity.sh LIB.a|OBJ.o...   (NM=tool in the environment, default nm)
# Several libraries (or objects) are checked as one firmware: a symbol one
# of them defines may be referenced by the others (the app layer calls the
# core, the serial link calls the app layer).
set -euo pipefail
nm=${NM:-nm}
allowed='^(memcpy|memset|memmove)$'
defined=$("$nm" --defined-only "$@" | awk 'NF==3{print $3}' | sort -u)
undef=$("$nm" -u "$@" | awk 'NF==2{print $2}' | sort -u)
bad=$(comm -23 <(echo "$undef") <(echo "$defined") | grep -vE "$allowed" | grep -v '^$' || true)
names=$(for lib in "$@"; do basename "$lib"; done | paste -sd' ')
if [[ -n "$bad" ]]; then
  echo "fw-purity: $names reference forbidden symbols:" >&2
  echo "$bad" | sed 's/^/  /' >&2
  exit 1
fi
echo "fw-purity: $names are integer-only and link only memcpy/memset/memmove from libc"
