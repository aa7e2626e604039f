#!/usr/bin/env bash
# Run each libFuzzer harness for a bounded time (make fuzz; docs/fuzzing.md).
#
#   tools/run-fuzz.sh FUZZ_BUILD SECONDS NAME...
#
# NAME is fuzz_X: the binary FUZZ_BUILD/fuzz/fuzz_X, started from the
# committed seeds tests/fuzz/corpus/X (read only) and the inputs earlier runs
# found, FUZZ_BUILD/corpus/X (new ones are written there, never into the
# tree).  Each runs SECONDS of wall time, one at a time.  A crash, a
# sanitizer report, a leak, an input slower than ARMSIL_FUZZ_TIMEOUT seconds
# (default 25) or one using more than 2 GB fails the harness; its reproducer
# is left in FUZZ_BUILD/artifacts/X/ and named in the output, with the
# command that replays it.  Prints one line per harness and a closing
# "fuzz: N harnesses, N failed" line; exits non-zero if any failed.
set -uo pipefail
B=$1 secs=$2; shift 2
per_input=${ARMSIL_FUZZ_TIMEOUT:-25}
if ! [[ "$secs" =~ ^[1-9][0-9]*$ ]]; then
  echo "run-fuzz: FUZZ_SECONDS must be a whole number of seconds > 0, got \"$secs\"" >&2
  exit 2
fi
failed=()
for name in "$@"; do
  x=${name#fuzz_}
  bin=$B/fuzz/$name seeds=tests/fuzz/corpus/$x work=$B/corpus/$x art=$B/artifacts/$x
  log=$B/logs/$name.log
  mkdir -p "$work" "$art" "$B/logs"
  [[ -d "$seeds" ]] || { echo "run-fuzz: $seeds: no seed corpus" >&2; failed+=("$name"); continue; }
  start=$SECONDS
  "$bin" -max_total_time="$secs" -timeout="$per_input" -rss_limit_mb=2048 \
         -artifact_prefix="$art/" -print_final_stats=1 "$work" "$seeds" >"$log" 2>&1
  rc=$?
  took=$((SECONDS - start))
  execs=$(awk '/stat::number_of_executed_units/ {print $2}' "$log" | tail -1)
  cov=$(grep -o 'cov: [0-9]*' "$log" | tail -1)
  if ((rc == 0)); then
    echo "fuzz $x: ok, ${execs:-?} inputs in $took s (${cov:-cov: ?})"
  else
    repro=$(grep -o "Test unit written to [^ ]*" "$log" | tail -1 | sed 's/Test unit written to //')
    echo "fuzz $x: FAILED (exit $rc) after $took s; log $log"
    grep -m1 -E "ERROR: (AddressSanitizer|LeakSanitizer|libFuzzer)|runtime error:|SUMMARY:" "$log" | sed 's/^/  /'
    if [[ -n "$repro" ]]; then
      echo "  reproducer: $repro"
      echo "  replay:     $bin $repro   (or $(dirname "$B")/tests/fuzz/replay_$x $repro)"
    fi
    failed+=("$name")
  fi
done
echo "fuzz: $# harnesses, ${#failed[@]} failed${failed:+ (${failed[*]})}"
((${#failed[@]} == 0))
