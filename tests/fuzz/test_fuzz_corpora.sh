#!/usr/bin/env bash
# Every fuzz harness (tests/fuzz/fuzz_*.c[pp]) replays its committed seed
# corpus (tests/fuzz/corpus/NAME) and its committed reproducers of defects
# found by fuzzing (tests/fuzz/regressions/NAME, if any) without a crash, an
# abort or (in make test-sanitize's build) a sanitizer report; the seed
# corpora stay small, and their messages are of today's format (a stale
# seed stops at the first check and seeds nothing).  TAP output, one test per harness.  Run from the repo
# root (make test does).
set -uo pipefail
B=${ARMSIL_BUILD:-build}
names=()
for src in tests/fuzz/fuzz_*.c tests/fuzz/fuzz_*.cpp; do
  [[ -f "$src" ]] || continue
  n=$(basename "$src"); n=${n%.*}; names+=("${n#fuzz_}")
done
echo "1..$((${#names[@]} + 2))"
k=0
for x in "${names[@]}"; do
  k=$((k + 1))
  bin=$B/tests/fuzz/replay_$x
  inputs=(tests/fuzz/corpus/"$x")
  [[ -d tests/fuzz/regressions/$x ]] && inputs+=(tests/fuzz/regressions/"$x")
  if [[ ! -x "$bin" ]]; then
    echo "not ok $k - $x corpus replays cleanly ($bin missing)"
  elif [[ ! -d tests/fuzz/corpus/$x ]] || [[ -z "$(ls -A tests/fuzz/corpus/"$x")" ]]; then
    echo "not ok $k - $x corpus replays cleanly (tests/fuzz/corpus/$x is empty or missing)"
  elif out=$("$bin" "${inputs[@]}" 2>&1); then
    echo "ok $k - $x corpus replays cleanly ($(tail -1 <<<"$out"))"
  else
    rc=$?
    echo "$out" | tail -20 | sed 's/^/# /'
    echo "not ok $k - $x corpus replays cleanly (exit $rc on ${inputs[*]})"
  fi
done
k=$((k + 1))
kb=$(( $(find tests/fuzz/corpus -type f -exec cat {} + | wc -c) / 1024 ))
if ((kb < 200)); then
  echo "ok $k - seed corpora are small ($kb KB < 200 KB)"
else
  echo "not ok $k - seed corpora are small ($kb KB, limit 200 KB)"
fi
k=$((k + 1))
if out=$(python3 tests/fuzz/check_corpora.py "$B/gen/lcm/python" 2>&1); then
  echo "ok $k - message seed corpora speak today's protocol (LCM fingerprints, PIL frame lengths)"
else
  echo "$out" | sed 's/^/# /'
  echo "not ok $k - message seed corpora speak today's protocol (tests/fuzz/check_corpora.py)"
fi
