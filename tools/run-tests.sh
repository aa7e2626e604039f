#!/usr/bin/env bash
# Run the test programs the Makefile built (passed as arguments after BUILD,
# so a stale binary whose source was removed is never run) and every
# tests/DIR/test_*.sh script, unit tests first
# (firmware, host_sim, tools), then the in-the-loop tests (sil, pil).
# Prints each test's own output and a closing "tests: N passed, N failed"
# line, counting CMocka test cases (a program without CMocka output counts as
# one test); exits non-zero if any test program failed.
set -uo pipefail
B=${1:-build}; shift || true
bins=("$@")
export ARMSIL_BUILD=$B
order=(firmware host_sim tools sil pil)
passed=0; failed=0; failures=()
log=$(mktemp); trap 'rm -f "$log"' EXIT
run_one() {
  local t=$1 rc p f
  echo "=== $t"
  "$t" 2>&1 | tee "$log"; rc=${PIPESTATUS[0]}
  p=$(grep -aoE '^\[  PASSED  \] [0-9]+' "$log" | awk '{s+=$NF} END{print s+0}')
  f=$(grep -aoE '^\[  FAILED  \] [0-9]+ test' "$log" | awk '{s+=$(NF-1)} END{print s+0}')
  if ((p + f == 0)); then if ((rc == 0)); then p=1; else f=1; fi; fi
  ((rc != 0 && f == 0)) && f=1
  passed=$((passed + p)); failed=$((failed + f))
  ((rc != 0)) && failures+=("$t (exit $rc)")
}
for d in "${order[@]}"; do
  for t in "${bins[@]}"; do
    [[ "$t" == "$B/tests/$d/"* && -x "$t" ]] && run_one "$t"
  done
  for t in tests/"$d"/test_*.sh; do
    [[ -f "$t" ]] && run_one "$t"
  done
done
echo
if ((${#failures[@]})); then
  echo "failed test programs:"; printf '  %s\n' "${failures[@]}"
fi
echo "tests: $passed passed, $failed failed"
((${#failures[@]} == 0))
