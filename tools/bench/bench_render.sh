#!/usr/bin/env bash
# Render and report timing (docs/benchmarks.md, Renderer and reports).  $1 = build/bench/bench_render.
# Reports are timed on real SIL runs when arm_sil is built (a fresh run of
# each listed scenario in a temporary directory), else on a fabricated run.
set -euo pipefail
bench=$1
B=${ARMSIL_BUILD:-build}
tmp=$(mktemp -d); trap 'rm -rf "$tmp"' EXIT
args=()
if [[ -x "$B/bin/arm_sil" ]]; then
  for s in ch8_1_one_sphere ch8_5_hole; do
    if "$B/bin/arm_sil" "host_sim/scenarios/$s.json" --out "$tmp/$s" >"$tmp/$s.log" 2>&1; then
      args+=(--run "$tmp/$s")
    else
      echo "bench_render: arm_sil $s failed (see below); skipped"; tail -5 "$tmp/$s.log"
    fi
  done
fi
if ((${#args[@]} == 0)); then
  python3 tests/tools/make_synthetic_run.py "$tmp/synthetic" --rate 1000
  args+=(--run "$tmp/synthetic")
fi
echo "machine: $(nproc) cores, load $(cut -d' ' -f1-3 /proc/loadavg)"
"$bench" "${args[@]}"
