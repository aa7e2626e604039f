#!/usr/bin/env bash
# `make run [SCENARIO=path]`: the main job.  Runs one scenario software-in-
# the-loop (three processes over LCM, see docs/runs.md), prints the summary
# and where the outputs are, and writes the report if arm_report is built.
# Default scenario: the chapter-8 "hole" (the arm must reach through a
# 0.1 x 0.1 m opening between four spheres): the most telling one.
set -euo pipefail
B=${1:-build}; shift || true
scenario=${1:-host_sim/scenarios/ch8_5_hole.json}
name=$(basename "$scenario" .json)
out=runs/$name
rc=0
"$B/bin/arm_sil" "$scenario" --out "$out" || rc=$?
if [[ -x "$B/bin/arm_report" && -f "$out/result.json" ]]; then
  "$B/bin/arm_report" "$out" && echo "report: $out/report.html"
fi
echo "run directory: $out/ (result.json, trajectory.csv, telemetry.csv, waypoints.csv, lcm.log; docs/runs.md explains them)"
exit $rc
