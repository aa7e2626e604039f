#!/usr/bin/env bash
# Run every benchmark in BUILD/bench.  A benchmark NAME with a companion
# script tools/bench/NAME.sh is run through that script (which gets the
# binary's path as $1), e.g. to add a callgrind instruction count.
# Output is also saved to BUILD/bench/results.txt.
set -uo pipefail
B=${1:-build}
export ARMSIL_BUILD=$B
out=$B/bench/results.txt
: > "$out"
status=0
for b in "$B"/bench/*; do
  [[ -f "$b" && -x "$b" && "$b" != *.txt ]] || continue
  name=$(basename "$b")
  echo "=== bench $name" | tee -a "$out"
  if [[ -f tools/bench/$name.sh ]]; then
    bash "tools/bench/$name.sh" "$b" 2>&1 | tee -a "$out" || status=1
  else
    "$b" 2>&1 | tee -a "$out" || status=1
  fi
done
echo "bench results saved to $out"
exit $status
