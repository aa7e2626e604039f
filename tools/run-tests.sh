#!/usr/bin/env bash
# Run the test programs the Makefile built (passed as arguments after BUILD,
# so a stale binary whose source was removed is never run) and every
# tests/DIR/test_*.sh script, unit tests first (firmware, host_sim, tools,
# the fuzz corpora replayed),
# then the in-the-loop tests (sil, pil).  Prints each test's own output, one
# verdict line per program, and a closing "tests: N passed, N failed" line
# (CI reads it); exits non-zero if any test program failed.
#
# Counting.  Every program runs with CMOCKA_MESSAGE_OUTPUT=TAP and is counted
# from its TAP lines (CMocka's, or tests/tools/checklib.py's in the Python
# checks): the plan "1..N", then "ok K - name", "not ok K - name" or
# "not ok K # SKIP name" for K = 1, 2, ... in order.  Only the line numbered
# K counts as the K-th result, so a program's own output cannot pass for a
# result.  Skipped tests count neither way.  Tests that never reported (the
# program hung or died part way) count as failed; a program that exits
# non-zero with nothing else failed counts one failure.  A program without a
# TAP plan (most shell tests) counts as one test, passed when it exits 0.
#
# Time limit.  Each program runs under timeout(1): after its limit it gets
# SIGTERM, ARMSIL_TEST_KILL_AFTER seconds later (default 10) SIGKILL, sent to
# its whole process group.  The limit is, first found:
#   ARMSIL_TEST_TIMEOUT_<name>   one program; <name> is the file name with
#                                every character outside [A-Za-z0-9_] as "_"
#                                (ARMSIL_TEST_TIMEOUT_test_arm_plan_sh=900)
#   ARMSIL_TEST_TIMEOUT          every program
#   600 s
# A program that runs out of time is reported "TIMED OUT after N s"; one
# killed by a signal "CRASHED: killed by signal N (SIGNAME)", each with the
# number of its tests that had finished.
#
# Skip list.  ARMSIL_TEST_SKIP_LIST=FILE (make test-sanitize sets it; make
# test does not) names programs this run does not run, one a line: the file
# name, then why (lines starting with # are comments).  Each is shown as
# "--- NAME: SKIPPED (why)" where it would have run and listed before the
# closing line; it counts neither way.  A name in FILE that is no test
# program of the run is an error (a stale list would hide nothing).
set -uo pipefail
B=${1:-build}; shift || true
bins=("$@")
export ARMSIL_BUILD=$B
order=(firmware host_sim tools fuzz sil pil)
default_limit=${ARMSIL_TEST_TIMEOUT:-600}
kill_after=${ARMSIL_TEST_KILL_AFTER:-10}
passed=0; failed=0; failures=()
declare -A skip_why=()
skipped=()
if [[ -n "${ARMSIL_TEST_SKIP_LIST:-}" ]]; then
  if [[ ! -r "$ARMSIL_TEST_SKIP_LIST" ]]; then
    echo "run-tests: ARMSIL_TEST_SKIP_LIST: cannot read $ARMSIL_TEST_SKIP_LIST" >&2
    exit 2
  fi
  while read -r name why; do
    [[ -z "$name" || "$name" == \#* ]] && continue
    skip_why[$name]=${why:-no reason given}
  done <"$ARMSIL_TEST_SKIP_LIST"
  for name in "${!skip_why[@]}"; do
    found=0
    for t in "${bins[@]}" tests/*/test_*.sh; do [[ "${t##*/}" == "$name" ]] && found=1; done
    if ((!found)); then
      echo "run-tests: $ARMSIL_TEST_SKIP_LIST names $name, which is no test program here" >&2
      exit 2
    fi
  done
fi
log=$(mktemp); trap 'rm -f "$log"' EXIT

# Stopping.  timeout(1) runs each program in a process group of its own,
# out of reach of the terminal's Ctrl-C, so the runner passes a stop on as
# SIGTERM (which timeout sends to the whole group; background children of a
# script ignore SIGINT), lets the program clean up, and stops after it.
# stop_signal is the number of the signal that stopped the run.
stop_signal=0
child=
stop() {
  stop_signal=$1
  [[ -n "$child" ]] && kill -TERM "$child" 2>/dev/null
}
trap 'stop 2' INT
trap 'stop 15' TERM

# The program's limit in seconds (see the file comment).
limit_of() {
  local var=ARMSIL_TEST_TIMEOUT_${1//[^A-Za-z0-9_]/_} limit
  limit=${!var:-$default_limit}
  if ! [[ "$limit" =~ ^[1-9][0-9]*$ ]]; then
    echo "run-tests: the time limit of $1 must be a whole number of seconds > 0, got \"$limit\"" \
         "(ARMSIL_TEST_TIMEOUT${!var+_${1//[^A-Za-z0-9_]/_}})" >&2
    return 1
  fi
  echo "$limit"
}

# Run "$@" under its limit with its output in $log, shown as it comes;
# returns the program's exit status (timeout's 124 or 137 when it ran out).
run_limited() {
  local limit=$1 rc; shift
  : >"$log"
  timeout --kill-after="$kill_after" "$limit" "$@" >"$log" 2>&1 </dev/null &
  child=$!
  tail -n +1 -s 0.1 -f --pid="$child" "$log" &
  local shower=$!
  while :; do
    wait "$child" 2>/dev/null; rc=$?  # no "Killed" job notice: the verdict says it
    kill -0 "$child" 2>/dev/null || break
  done
  child=
  wait "$shower" 2>/dev/null
  return "$rc"
}

# "plan finished passed failed skipped first_failures" of the TAP in $log.
tap_counts() {
  awk '
    !plan && /^1\.\.[0-9]+[[:space:]]*$/ { plan = substr($0, 4) + 0; next }
    plan && seen < plan && $0 ~ ("^(not )?ok " (seen + 1) "( |$)") {
      seen++
      if ($1 == "ok") p++
      else if ($0 ~ /^not ok [0-9]+ # SKIP/) s++
      else { f++; if (f <= 3) { sub(/^not ok [0-9]+ (- )?/, ""); names = names (f > 1 ? ", " : "") $0 } }
    }
    END { printf "%d %d %d %d %d %s\n", plan, seen, p, f, s, names }' "$log"
}

stop_if_asked() {
  if ((stop_signal)); then
    echo "run-tests: stopped by SIG$(kill -l "$stop_signal") $1" >&2
    exit $((128 + stop_signal))
  fi
}

run_one() {
  local t=$1 name limit rc start took plan seen p f s names why verdict
  stop_if_asked "before $t"
  name=${t##*/}
  if [[ -n "${skip_why[$name]+set}" ]]; then
    echo "=== $t"
    echo "--- $name: SKIPPED (${skip_why[$name]})"
    skipped+=("$t (${skip_why[$name]})")
    return
  fi
  limit=$(limit_of "$name") || exit 2
  echo "=== $t"
  start=$SECONDS
  if [[ "$t" == *.sh ]]; then
    run_limited "$limit" env CMOCKA_MESSAGE_OUTPUT=TAP "$t"; rc=$?
  else
    # Line-buffered stdout, so that the results of a program that hangs or
    # dies are in the log up to that point.
    run_limited "$limit" env CMOCKA_MESSAGE_OUTPUT=TAP stdbuf -oL "$t"; rc=$?
  fi
  read -r plan seen p f s names < <(tap_counts)
  took=$((SECONDS - start))
  why=
  if ((stop_signal)); then
    why="stopped: the run was interrupted"
  elif (( (rc == 124 || rc == 137) && took >= limit )); then
    why="TIMED OUT after $limit s"
  elif ((rc > 128)); then
    why="CRASHED: killed by signal $((rc - 128)) (SIG$(kill -l $((rc - 128)) 2>/dev/null || echo '?'))"
  elif ((rc != 0)); then
    why="exit status $rc"
  fi
  if ((plan == 0)); then
    if ((rc == 0)); then p=1; f=0; else p=0; f=1; fi
    verdict=$([[ -z "$why" ]] && echo "passed" || echo "FAILED ($why)")
  else
    f=$((f + plan - seen))
    ((rc != 0 && f == 0)) && f=1
    verdict="$p passed, $f failed"
    ((s)) && verdict+=", $s skipped"
    [[ -n "$names" ]] && verdict+=" (failed: $names)"
    ((seen < plan)) && verdict+="; only $seen of $plan tests finished"
    [[ -n "$why" ]] && verdict+="; $why"
  fi
  echo "--- $name: $verdict [${took} s]"
  passed=$((passed + p)); failed=$((failed + f))
  ((rc != 0 || f > 0)) && failures+=("$t (${why:-$f failed})")
  stop_if_asked "during $t"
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
if ((${#skipped[@]})); then
  echo "skipped test programs (ARMSIL_TEST_SKIP_LIST):"; printf '  %s\n' "${skipped[@]}"
fi
if ((${#failures[@]})); then
  echo "failed test programs:"; printf '  %s\n' "${failures[@]}"
fi
echo "tests: $passed passed, $failed failed"
((${#failures[@]} == 0))
