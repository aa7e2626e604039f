#!/usr/bin/env bash
# `make bench` runs bench_nd short (3 runs per dimension, no Qhull facet
# table); the full Appendix-B experiment with its JSON and figure is
# `make bench-nd`.
set -euo pipefail
"$1" --runs 3 --no-facets
