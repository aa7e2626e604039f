#!/usr/bin/env bash
# tools/run-tests.sh against tiny fake test programs in a scratch tree:
# it counts TAP results in order (a program's own "ok" lines do not count),
# names a program that hangs (timed out, even one that ignores SIGTERM) and
# one that is killed by a signal, counts their unfinished tests as failed,
# counts a shell test or a program without TAP as one test (a shell test
# with TAP by its cases), keeps the directory order, stops cleanly when the
# run is interrupted, skips what a skip list names, and ends with the line
# CI reads.  About 5 s.
set -uo pipefail
runner=$(cd "$(dirname "$0")/../.." && pwd)/tools/run-tests.sh
tmp=$(mktemp -d); trap 'rm -rf "$tmp"' EXIT
fails=0
check() { if eval "$2"; then echo "ok   $1"; else echo "FAIL $1"; fails=$((fails + 1)); fi; }
# True when the process whose pid is in file $1 was started and has ended
# (a zombie has ended: its parent is gone and only init has yet to reap it).
ended() {
  local pid state
  pid=$(cat "$1" 2>/dev/null) && [[ -n "$pid" ]] || return 1
  state=$(awk '{print $3}' "/proc/$pid/stat" 2>/dev/null)
  [[ -z "$state" || "$state" == Z ]]
}

mkdir -p "$tmp/fb/tests/firmware" "$tmp/fb/tests/sil" "$tmp/tests/host_sim" "$tmp/tests/pil"
fake() {  # fake DIR/NAME BODY: an executable bash script
  printf '#!/usr/bin/env bash\n%s\n' "$2" >"$tmp/$1"
  chmod +x "$tmp/$1"
}
fake fb/tests/firmware/test_a_pass 'echo "ok 7 - looks like a result"; printf "1..2\nok 1 - one\nok 2 - two\n"'
fake fb/tests/firmware/test_b_fail 'printf "1..4\nok 1 - one\nnot ok 2 - two\n# 1 != 2\nok 3 - three\nnot ok 4 - four\nok 5 - past the plan\n"; exit 1'
fake fb/tests/firmware/test_c_skip 'printf "1..2\nok 1 - one\nnot ok 2 # SKIP two\n"'
fake fb/tests/firmware/test_d_plain 'echo no TAP here'
fake fb/tests/sil/test_e_hang "printf '1..2\\nok 1 - one\\n'; sleep 60 & echo \$! >'$tmp/e_child'; wait"
fake fb/tests/sil/test_f_stubborn 'trap "" TERM; printf "1..1\n"; sleep 60'
fake fb/tests/sil/test_g_crash 'printf "1..3\nok 1 - one\n"; kill -SEGV $$'
fake tests/host_sim/test_h_ok.sh 'echo fine'
fake tests/host_sim/test_h_tap.sh 'printf "1..3\nok 1 - one\nok 2 - two\nok 3 - three\n"'
fake tests/pil/test_i_bad.sh 'exit 3'

# The same run with 3 programs at a time and with one at a time.
unset ARMSIL_TEST_TIMEOUT ARMSIL_TEST_SKIP_LIST ARMSIL_TEST_ALONE_LIST
run_fakes() {
  (cd "$tmp" && env ARMSIL_TEST_JOBS="$1" ARMSIL_TEST_TIMEOUT_test_e_hang=1 ARMSIL_TEST_TIMEOUT_test_f_stubborn=1 \
     ARMSIL_TEST_KILL_AFTER=1 "$runner" fb fb/tests/firmware/test_{a_pass,b_fail,c_skip,d_plain} \
     fb/tests/sil/test_{e_hang,f_stubborn,g_crash} 2>&1)
}
out1=$(run_fakes 1)
out=$(run_fakes 3); rc=$?
echo "$out" | sed 's/^/  | /'
# passed+failed: a 2, b 2+2, c 1 (+1 skipped), d 1, e 1+1 unfinished, f 0+1, g 1+2, h 1, h_tap 3, i 0+1
check "last line counts every case" "[[ \$(tail -n 1 <<<\"\$out\") == 'tests: 12 passed, 7 failed' ]]"
check "exits non-zero" "((rc != 0))"
check "a program's own ok line is not a result" "grep -q '^--- test_a_pass: 2 passed, 0 failed ' <<<\"\$out\""
check "a failed case and an unreported one count" "grep -q '^--- test_b_fail: 2 passed, 2 failed (failed: two, four).*exit status 1' <<<\"\$out\""
check "a skipped case counts neither way" "grep -q '^--- test_c_skip: 1 passed, 0 failed, 1 skipped ' <<<\"\$out\""
check "a program without TAP is one test" "grep -q '^--- test_d_plain: passed ' <<<\"\$out\""
check "a hang is named, timed out" "grep -q '^--- test_e_hang: 1 passed, 1 failed; only 1 of 2 tests finished; TIMED OUT after 1 s' <<<\"\$out\""
check "a hang's whole process group is stopped" "ended '$tmp/e_child'"
check "a hang ignoring SIGTERM is killed and named" "grep -q '^--- test_f_stubborn: .*TIMED OUT after 1 s' <<<\"\$out\""
check "a crash is named with its signal" "grep -q '^--- test_g_crash: 1 passed, 2 failed; only 1 of 3 tests finished; CRASHED: killed by signal 11 (SIGSEGV)' <<<\"\$out\""
check "a shell test counts one, or its TAP cases" \
  "grep -q '^--- test_h_ok.sh: passed ' <<<\"\$out\" && grep -q '^--- test_i_bad.sh: FAILED (exit status 3)' <<<\"\$out\" && grep -q '^--- test_h_tap.sh: 3 passed, 0 failed ' <<<\"\$out\""
check "the summary lists the failed programs" \
  "grep -q '^  fb/tests/sil/test_g_crash (CRASHED: killed by signal 11 (SIGSEGV))' <<<\"\$out\" && grep -q '^  tests/pil/test_i_bad.sh (exit status 3)' <<<\"\$out\""
order=$(grep '^=== ' <<<"$out" | sed 's#.*/##' | tr '\n' ' ')
check "order: firmware, host_sim, tools, sil, pil; programs before scripts" \
  "[[ '$order' == 'test_a_pass test_b_fail test_c_skip test_d_plain test_h_ok.sh test_h_tap.sh test_e_hang test_f_stubborn test_g_crash test_i_bad.sh ' ]]"
# Only the seconds in brackets may differ (the hangs' timers ran side by side).
check "3 at a time prints what 1 at a time prints, in the same order" \
  "diff <(sed 's/ \[[0-9]* s\]\$//' <<<\"\$out1\") <(sed 's/ \[[0-9]* s\]\$//' <<<\"\$out\") >&2"

# Programs run at once (ARMSIL_TEST_JOBS), except those of the alone list:
# each fake logs when it starts and ends; p and q pass only if they run at
# the same time (each waits for the other's start), and r, listed to run
# alone, must start after p and q ended and end before s starts.
mkdir -p "$tmp/par/fb/tests/firmware" "$tmp/par/tests"
events=$tmp/par/events
par() {  # par NAME BODY
  printf '#!/usr/bin/env bash\necho "start %s" >>"%s"\n%s || exit 1\necho "end %s" >>"%s"\n' \
    "$1" "$events" "$2" "$1" "$events" >"$tmp/par/fb/tests/firmware/test_$1"
  chmod +x "$tmp/par/fb/tests/firmware/test_$1"
}
await() {  # the shell code that waits up to 5 s for the start of $1
  echo "for i in \$(seq 50); do grep -q 'start $1' '$events' && exit 0; sleep 0.1; done; exit 1"
}
par p "( $(await q) )"
par q "( $(await p) )"
par r "sleep 0.3"
par s "sleep 0.3"
printf 'test_r  checks that it runs alone\n' >"$tmp/par/tests/alone.txt"
out=$(cd "$tmp/par" && ARMSIL_TEST_JOBS=4 ARMSIL_TEST_ALONE_LIST=tests/alone.txt "$runner" fb \
      fb/tests/firmware/test_{p,q,r,s} 2>&1); rc=$?
echo "$out" | sed 's/^/  | /'; sed 's/^/  | events: /' "$events"
check "two programs run at the same time" "((rc == 0)) && [[ \$(tail -n 1 <<<\"\$out\") == 'tests: 4 passed, 0 failed' ]]"
check "a program of the alone list runs with nothing beside it" \
  "[[ \$(grep -n 'start r' '$events' | cut -d: -f1) == 5 && \$(sed -n 6p '$events') == 'end r' ]]"
: >"$events"
out=$(cd "$tmp/par" && ARMSIL_TEST_JOBS=1 "$runner" fb fb/tests/firmware/test_{p,q} 2>&1); rc=$?
check "one at a time, they do not (ARMSIL_TEST_JOBS=1)" "((rc != 0)) && grep -q '^--- test_p: FAILED (exit status 1)' <<<\"\$out\""
printf 'test_gone  stale\n' >"$tmp/par/tests/stale.txt"
out=$(cd "$tmp/par" && ARMSIL_TEST_ALONE_LIST=tests/stale.txt "$runner" fb fb/tests/firmware/test_r 2>&1); rc=$?
check "an alone list naming no program is an error" "((rc == 2)) && grep -q 'names test_gone, which is no test program' <<<\"\$out\""
out=$(cd "$tmp/par" && ARMSIL_TEST_JOBS=two "$runner" fb fb/tests/firmware/test_r 2>&1); rc=$?
check "a bad ARMSIL_TEST_JOBS is an error" "((rc == 2)) && grep -q 'ARMSIL_TEST_JOBS must be a whole number' <<<\"\$out\""

# A skip list (ARMSIL_TEST_SKIP_LIST, make test-sanitize's): the programs it
# names are shown as skipped with the reason, not run, not counted; a name
# that is no program of the run is an error.
printf '# comment\ntest_b_fail   fails on purpose\ntest_i_bad.sh  exits 3\n' >"$tmp/skip.txt"
out=$(cd "$tmp" && ARMSIL_TEST_SKIP_LIST="$tmp/skip.txt" "$runner" fb \
      fb/tests/firmware/test_{a_pass,b_fail} 2>&1); rc=$?
echo "$out" | sed 's/^/  | /'
check "skipped programs are named with their reason and not run" \
  "grep -q '^--- test_b_fail: SKIPPED (fails on purpose)' <<<\"\$out\" && grep -q '^--- test_i_bad.sh: SKIPPED (exits 3)' <<<\"\$out\" && grep -q '^  fb/tests/firmware/test_b_fail (fails on purpose)' <<<\"\$out\""
check "skipped programs count neither way" "((rc == 0)) && [[ \$(tail -n 1 <<<\"\$out\") == 'tests: 6 passed, 0 failed' ]]"
printf 'test_nowhere  gone\n' >"$tmp/stale.txt"
out=$(cd "$tmp" && ARMSIL_TEST_SKIP_LIST="$tmp/stale.txt" "$runner" fb fb/tests/firmware/test_a_pass 2>&1); rc=$?
check "a skip list naming no program is an error" "((rc == 2)) && grep -q 'names test_nowhere, which is no test program' <<<\"\$out\""

# Stopping the runner (Ctrl-C reaches the runner, not the program's own
# process group): the program and its children stop, the runner exits 130.
mkdir -p "$tmp/stop/fb/tests/firmware"
printf '#!/usr/bin/env bash\nsleep 60 & echo $! >"%s"; wait\n' "$tmp/stop_child" >"$tmp/stop/fb/tests/firmware/test_wait"
chmod +x "$tmp/stop/fb/tests/firmware/test_wait"
(cd "$tmp/stop" && exec timeout --preserve-status -s INT 1 "$runner" fb fb/tests/firmware/test_wait) >"$tmp/stop.out" 2>&1; rc=$?
sed 's/^/  | /' "$tmp/stop.out"
check "a stopped run exits 130 and names the program" "((rc == 130)) && grep -q 'stopped by SIGINT during fb/tests/firmware/test_wait' \"$tmp/stop.out\""
check "a stopped run leaves no process behind" "ended '$tmp/stop_child'"
((fails == 0))
