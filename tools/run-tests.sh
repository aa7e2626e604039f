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
# Parallel.  ARMSIL_TEST_JOBS programs (default: the number of cores) run
# at once, started in the order above.  Each one's output is kept in a file
# and printed whole with its verdict once it and every program before it
# have finished, so the output reads as a run one at a time (only the
# seconds differ).  ARMSIL_TEST_JOBS=1 runs one at a time.
#
# Running alone.  ARMSIL_TEST_ALONE_LIST=FILE (default tests/run_alone.txt
# where it exists; empty: none) names programs that run with no other test
# program beside them, because what they check depends on wall-clock time;
# same format and checks as the skip list below.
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
# read_list VAR FILE ARRAY: the "name why" lines of FILE (named by the
# environment variable VAR) into the associative ARRAY; a name that is no
# test program of the run is an error (a stale list would hide nothing).
read_list() {
  local var=$1 file=$2 name why t found
  local -n list=$3
  if [[ ! -r "$file" ]]; then
    echo "run-tests: $var: cannot read $file" >&2
    exit 2
  fi
  while read -r name why; do
    [[ -z "$name" || "$name" == \#* ]] && continue
    list[$name]=${why:-no reason given}
  done <"$file"
  for name in "${!list[@]}"; do
    found=0
    for t in "${bins[@]}" tests/*/test_*.sh; do [[ "${t##*/}" == "$name" ]] && found=1; done
    if ((!found)); then
      echo "run-tests: $file names $name, which is no test program here" >&2
      exit 2
    fi
  done
}
declare -A skip_why=() alone_why=()
skipped=()
[[ -n "${ARMSIL_TEST_SKIP_LIST:-}" ]] && read_list ARMSIL_TEST_SKIP_LIST "$ARMSIL_TEST_SKIP_LIST" skip_why
alone_list=${ARMSIL_TEST_ALONE_LIST-tests/run_alone.txt}
if [[ -n "${ARMSIL_TEST_ALONE_LIST:-}" || ( -n "$alone_list" && -e "$alone_list" ) ]]; then
  read_list ARMSIL_TEST_ALONE_LIST "$alone_list" alone_why
fi

# Parallel runs (see the file comment): each program's output in $logs/I.log.
jobs=${ARMSIL_TEST_JOBS:-$(nproc 2>/dev/null || echo 1)}
if ! [[ "$jobs" =~ ^[1-9][0-9]*$ ]]; then
  echo "run-tests: ARMSIL_TEST_JOBS must be a whole number > 0, got \"$jobs\"" >&2
  exit 2
fi
logs=$(mktemp -d); trap 'rm -rf "$logs"' EXIT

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

# The run, in order: unit tests first, programs before scripts.
progs=()
for d in "${order[@]}"; do
  for t in "${bins[@]}"; do
    [[ "$t" == "$B/tests/$d/"* && -x "$t" ]] && progs+=("$t")
  done
  for t in tests/"$d"/test_*.sh; do
    [[ -f "$t" ]] && progs+=("$t")
  done
done
n=${#progs[@]}
# Per program i: limit[i], state[i] (empty: not started, run, done),
# start[i] and took[i] (seconds), rc[i]; pid_idx maps a running pid to i.
declare -a limit=() state=() start=() took=() rc=()
declare -A pid_idx=()
for ((i = 0; i < n; i++)); do
  limit[i]=$(limit_of "${progs[i]##*/}") || exit 2
done

# Stopping.  timeout(1) runs each program in a process group of its own,
# out of reach of the terminal's Ctrl-C, so the runner passes a stop on as
# SIGTERM (which timeout sends to the whole group; background children of a
# script ignore SIGINT) to every running program, lets them clean up, and
# stops after them.  stop_signal is the number of the signal that stopped
# the run.
# stopped_during names the programs that were running then.
stop_signal=0 stopped_during=
stop() {
  stop_signal=$1
  local pid i
  for pid in "${!pid_idx[@]}"; do kill -TERM "$pid" 2>/dev/null; done
  for ((i = 0; i < ${#progs[@]}; i++)); do
    [[ "${state[i]:-}" == run ]] && stopped_during+="${stopped_during:+, }${progs[i]}"
  done
}
trap 'stop 2' INT
trap 'stop 15' TERM

# Start program i in the background under its limit, its output in
# $logs/i.log.
start_one() {
  local i=$1 t=${progs[$1]}
  if [[ "$t" == *.sh ]]; then
    timeout --kill-after="$kill_after" "${limit[i]}" env CMOCKA_MESSAGE_OUTPUT=TAP "$t" \
      >"$logs/$i.log" 2>&1 </dev/null &
  else
    # Line-buffered stdout, so that the results of a program that hangs or
    # dies are in the log up to that point.
    timeout --kill-after="$kill_after" "${limit[i]}" env CMOCKA_MESSAGE_OUTPUT=TAP stdbuf -oL "$t" \
      >"$logs/$i.log" 2>&1 </dev/null &
  fi
  pid_idx[$!]=$i
  state[i]=run
  start[i]=$SECONDS
}

# Wait until at least one running program has ended and record the exit
# status of each that has (timeout's 124 or 137 when it ran out).  It polls:
# bash's wait -n misses a job that ended while the runner was busy printing.
# The pause is read's timeout on a pipe no one writes, so no process is
# started for it.
exec {pause_fd}<> <(:)
reap_ended() {
  local pid i status ended=0
  while :; do
    for pid in "${!pid_idx[@]}"; do
      kill -0 "$pid" 2>/dev/null && continue
      wait "$pid"; status=$?
      i=${pid_idx[$pid]}
      unset "pid_idx[$pid]"
      rc[i]=$status
      took[i]=$((SECONDS - start[i]))
      state[i]=done
      [[ -n "${alone_why[${progs[i]##*/}]+set}" ]] && alone=0
      ended=1
    done
    ((ended || ${#pid_idx[@]} == 0)) && return 0
    read -r -t 0.1 -u "$pause_fd"
  done
}

# "plan finished passed failed skipped first_failures" of the TAP in file $1.
tap_counts() {
  awk '
    !plan && /^1\.\.[0-9]+[[:space:]]*$/ { plan = substr($0, 4) + 0; next }
    plan && seen < plan && $0 ~ ("^(not )?ok " (seen + 1) "( |$)") {
      seen++
      if ($1 == "ok") p++
      else if ($0 ~ /^not ok [0-9]+ # SKIP/) s++
      else { f++; if (f <= 3) { sub(/^not ok [0-9]+ (- )?/, ""); names = names (f > 1 ? ", " : "") $0 } }
    }
    END { printf "%d %d %d %d %d %s\n", plan, seen, p, f, s, names }' "$1"
}

# Print program i (finished) whole: its name, its output, its verdict; count it.
report_one() {
  local i=$1 t=${progs[$1]} name plan seen p f s names why verdict
  name=${t##*/}
  echo "=== $t"
  if [[ -n "${skip_why[$name]+set}" ]]; then
    echo "--- $name: SKIPPED (${skip_why[$name]})"
    skipped+=("$t (${skip_why[$name]})")
    return
  fi
  cat "$logs/$i.log"
  read -r plan seen p f s names < <(tap_counts "$logs/$i.log")
  local code=${rc[i]} lim=${limit[i]}
  why=
  if ((stop_signal && code != 0)); then
    why="stopped: the run was interrupted"
  elif (( (code == 124 || code == 137) && took[i] >= lim )); then
    why="TIMED OUT after $lim s"
  elif ((code > 128)); then
    why="CRASHED: killed by signal $((code - 128)) (SIG$(kill -l $((code - 128)) 2>/dev/null || echo '?'))"
  elif ((code != 0)); then
    why="exit status $code"
  fi
  if ((plan == 0)); then
    if ((code == 0)); then p=1; f=0; else p=0; f=1; fi
    verdict=$([[ -z "$why" ]] && echo "passed" || echo "FAILED ($why)")
  else
    f=$((f + plan - seen))
    ((code != 0 && f == 0)) && f=1
    verdict="$p passed, $f failed"
    ((s)) && verdict+=", $s skipped"
    [[ -n "$names" ]] && verdict+=" (failed: $names)"
    ((seen < plan)) && verdict+="; only $seen of $plan tests finished"
    [[ -n "$why" ]] && verdict+="; $why"
  fi
  echo "--- $name: $verdict [${took[i]} s]"
  passed=$((passed + p)); failed=$((failed + f))
  ((code != 0 || f > 0)) && failures+=("$t (${why:-$f failed})")
}

# Start programs in order while there is room: at most $jobs at once, and a
# program of the alone list only when nothing else runs (and nothing beside
# it).  Print the finished ones in order.  What was running when a stop came
# is named in the runner's last message.
# bash reports a background program killed by a signal ("Segmentation
# fault", "Killed") on its own stderr whenever it notices, not only in wait;
# the verdict says it, so the loop runs with the runner's stderr on
# /dev/null and its own messages go to runner_err.
exec {runner_err}>&2 2>/dev/null
next=0 shown=0 alone=0
while ((shown < n)); do
  while ((!stop_signal && next < n)); do
    name=${progs[next]##*/}
    if [[ -n "${skip_why[$name]+set}" ]]; then
      state[next]=done; next=$((next + 1)); continue
    fi
    running=${#pid_idx[@]}
    ((running >= jobs || alone)) && break
    if [[ -n "${alone_why[$name]+set}" ]]; then
      ((running > 0)) && break
      alone=1
    fi
    start_one "$next"; next=$((next + 1))
  done
  while ((shown < n)) && [[ "${state[shown]:-}" == done ]]; do
    report_one "$shown"
    shown=$((shown + 1))
  done
  ((shown < n)) || break
  if ((stop_signal)); then
    if ((${#pid_idx[@]} == 0)); then
      # Nothing left running: the run ends here.
      [[ -n "$stopped_during" ]] && where="during $stopped_during" || where="before ${progs[next]}"
      echo "run-tests: stopped by SIG$(kill -l "$stop_signal") $where" >&"$runner_err"
      exit $((128 + stop_signal))
    fi
  fi
  reap_ended
done
exec 2>&"$runner_err" {runner_err}>&-
if ((stop_signal)); then
  [[ -n "$stopped_during" ]] && where="during $stopped_during" || where="after the last program"
  echo "run-tests: stopped by SIG$(kill -l "$stop_signal") $where" >&2
  exit $((128 + stop_signal))
fi
echo
if ((${#skipped[@]})); then
  echo "skipped test programs (ARMSIL_TEST_SKIP_LIST):"; printf '  %s\n' "${skipped[@]}"
fi
if ((${#failures[@]})); then
  echo "failed test programs:"; printf '  %s\n' "${failures[@]}"
fi
echo "tests: $passed passed, $failed failed"
((${#failures[@]} == 0))
