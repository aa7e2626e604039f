#!/bin/sh
# Bench-only dependencies of `make bench-peer` (OMPL 1.5 from Debian); not
# part of tools/install-deps.sh, so `make test` never needs them.
set -e
pkgs="libompl-dev libboost-serialization-dev libboost-filesystem-dev libboost-system-dev"
missing=""
for p in $pkgs; do dpkg -s "$p" >/dev/null 2>&1 || missing="$missing $p"; done
if [ -n "$missing" ]; then
    echo "bench-peer: installing$missing"
    DEBIAN_FRONTEND=noninteractive apt-get install -y $missing
fi
