#!/usr/bin/env bash
# Make sure LCM's UDP multicast stays on this machine (loopback only).
#
# LCM's udpm:// transport needs a route for the multicast group.  We want it
# on the loopback interface, never on a real network, so the route for
# 224.0.0.0/4 must point at `lo`.  As root we add it; otherwise we print the fix.
set -euo pipefail
group=${1:-239.255.76.67}
if ip route get "$group" 2>/dev/null | grep -q ' dev lo '; then
  exit 0
fi
if [[ $(id -u) -eq 0 ]]; then
  ip link set lo multicast on
  ip route replace 224.0.0.0/4 dev lo
  ip route get "$group" | grep -q ' dev lo ' && exit 0
fi
echo "lcm-route: multicast to $group does not go through loopback. Fix (as root):" >&2
echo "  ip link set lo multicast on; ip route add 224.0.0.0/4 dev lo" >&2
exit 1
