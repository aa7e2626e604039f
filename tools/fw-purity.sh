#!/usr/bin/env bash
# Prove the firmware core is heap-free, OS-free and floating-point-free.
#
# The core is compiled with -mgeneral-regs-only (x86-64) or for a core without
# an FPU, so float code cannot compile at all.  This script checks the second
# half: the linked objects reference no symbol outside a small allowlist of
# compiler-emitted libc helpers -- no malloc/free, no printf, no libm, and no
# soft-float helper (__adddf3, __aeabi_dmul, ...).
#   usage: fw-purity.sh LIB.a [NM]
set -euo pipefail
lib=$1
nm=${2:-nm}
allowed='^(memcpy|memset|memmove)$'
defined=$("$nm" --defined-only "$lib" | awk 'NF==3{print $3}' | sort -u)
undef=$("$nm" -u "$lib" | awk 'NF==2{print $2}' | sort -u)
bad=$(comm -23 <(echo "$undef") <(echo "$defined") | grep -vE "$allowed" | grep -v '^$' || true)
if [[ -n "$bad" ]]; then
  echo "fw-purity: $lib references forbidden symbols:" >&2
  echo "$bad" | sed 's/^/  /' >&2
  exit 1
fi
echo "fw-purity: $(basename "$lib") is integer-only and links only memcpy/memset/memmove from libc"
