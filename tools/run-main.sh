#!/usr/bin/env bash
# `make run`: the main job.  Until the software-in-the-loop runner exists
# this runs the firmware demo (servo loop against a double integrator).
set -euo pipefail
B=${1:-build}; shift || true
if [[ -x "$B/bin/arm_sil" ]]; then
  exec "$B/bin/arm_sil" "${@:-host_sim/scenarios/ch8_5_hole.json}"
fi
exec "$B/bin/fw_demo"
