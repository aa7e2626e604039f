#!/usr/bin/env bash
# arm_tune on MPI: the cells of each wavefront level are spread over the
# ranks, so the table is byte-identical for 1, 2 and 3 ranks (threads inside
# a rank stay); a run stopped after 6 cells on 3 ranks and resumed on 2 gives
# the same bytes as the whole run on 1.
set -uo pipefail
B=$(cd "${ARMSIL_BUILD:-build}" && pwd)
T=$B/bin/arm_tune
d=$(mktemp -d /tmp/armsil_tune_mpi_XXXXXX); trap 'rm -rf "$d"' EXIT
echo "1..3"
fail() { echo "not ok - $*"; cat "$d/log" 2>/dev/null | tail -20; exit 1; }
MPI=(mpirun --allow-run-as-root --oversubscribe)
# 24 cells (60 deg spacing), a tiny GA budget.
A=(--spacing 60 --horizon 0.5 --population 10 --first-restarts 1 --first-generations 2 --generations 2 --progress none)
# The command (with --out) is recorded in the table: every run writes x.c in its own directory.
run() { local dir=$1; shift; mkdir -p "$d/$dir" && (cd "$d/$dir" && "$@" >>"$d/log" 2>&1); }

run r1 "$T" "${A[@]}" --threads 2 --out x.c || fail "1 rank"
run r3 "${MPI[@]}" -np 3 "$T" "${A[@]}" --threads 1 --out x.c || fail "3 ranks"
run r2 "${MPI[@]}" -np 2 "$T" "${A[@]}" --threads 2 --out x.c || fail "2 ranks"
grep -q "n_sigma" "$d/r1/x.c" || fail "no table written"
for r in r2 r3; do
  cmp -s "$d/r1/x.c" "$d/$r/x.c" && cmp -s "$d/r1/x.json" "$d/$r/x.json" || fail "table on $r differs from 1 rank"
done
echo "ok 1 - 24-cell table byte-identical on 1, 2 and 3 ranks"

run part "${MPI[@]}" -np 3 "$T" "${A[@]}" --threads 1 --out x.c --max-cells 6 || fail "stopped run"
[[ -f "$d/part/x.ckpt.json" && ! -f "$d/part/x.c" ]] || fail "a run stopped after 6 cells must leave the checkpoint only"
n=$(python3 -c 'import json,sys; print(len(json.load(open(sys.argv[1]))["done"]))' "$d/part/x.ckpt.json")
[[ $n -eq 6 ]] || fail "the checkpoint holds $n cells, not 6"
echo "ok 2 - stopped after 6 cells on 3 ranks: checkpoint of 6 cells, no table"

run part "${MPI[@]}" -np 2 "$T" "${A[@]}" --threads 1 --out x.c --resume || fail "resume on 2 ranks"
cmp -s "$d/r1/x.c" "$d/part/x.c" && cmp -s "$d/r1/x.json" "$d/part/x.json" || fail "resumed table differs"
echo "ok 3 - resumed on 2 ranks: the same table as one rank in one go"
