#!/usr/bin/env bash
# `make run-all`: every shipped scenario (host_sim/scenarios/*.json), three
# processes over LCM each, then one table.  A run fails the whole command
# when it collides, leaves the certified tube, or ends in anything but
# reaching its goal or the planner's verdict that no path exists (ch7_gap_048
# is built to have none).  dev_deg: the largest per-joint deviation from the
# planned path; tube: that as a fraction of the tube; out: ticks outside.
# Usage: tools/run-all.sh [BUILD] [extra arm_sil options, e.g. --single-process]
set -uo pipefail
B=${1:-build}; shift || true
mkdir -p runs
rows=()
bad=0
for s in host_sim/scenarios/*.json; do
  name=$(basename "$s" .json)
  "$B/bin/arm_sil" "$s" --out "runs/$name" --quiet "$@" >/dev/null 2>"runs/$name.err"
  if [[ -x "$B/bin/arm_report" && -f "runs/$name/result.json" ]]; then
    "$B/bin/arm_report" "runs/$name" >/dev/null 2>&1 || true
  fi
  row=$(python3 - "runs/$name/result.json" "$name" <<'PY'
import json, sys
path, name = sys.argv[1], sys.argv[2]
try:
    r = json.load(open(path))
except Exception as e:
    print(f"{name:<24} {'error':<13} (no result.json: {e})"); sys.exit(3)
ok = (r.get("status") in ("reached_goal", "no_path") and not r.get("collision", True)
      and r.get("tube_breaches", 1) == 0)
col = "YES" if r.get("collision") else "no"
ran = r.get('sim_time_s', 0) >= 0.01  # a run that never moved has no speed to show
rtf = f"{r.get('real_time_factor',0):>7.1f}" if ran else f"{'-':>7}"
print(f"{name:<24} {r.get('status',''):<13} {col:<4} {r.get('min_clearance_m',0):>9.4f} "
      f"{r.get('max_tracking_error_deg',0):>8.2f} {max(r.get('max_path_deviation_deg') or [0]):>8.2f} "
      f"{r.get('tube_max_ratio',0):>5.2f} {r.get('tube_breaches',0):>5} "
      f"{r.get('waypoints_reached',0):>3}/{r.get('waypoints_total',0):<3} {r.get('tolerance_deg',0):>5.2f} "
      f"{r.get('sim_time_s',0):>7.2f} {r.get('wall_time_s',0):>7.2f} {rtf}")
sys.exit(0 if ok else 3)
PY
  ) || bad=$((bad + 1))
  rows+=("$row")
done
printf '%-24s %-13s %-4s %9s %8s %8s %5s %5s %7s %5s %7s %7s %7s\n' scenario status coll clear_m track_dg dev_deg tube out wp tol sim_s wall_s rtf
printf '%s\n' "${rows[@]}"
if [[ -x "$B/bin/arm_report" ]]; then
  "$B/bin/arm_report" --index runs -o runs/index.html >/dev/null 2>&1 &&
    echo "index of every run's report: runs/index.html"
fi
echo "run directories: runs/<scenario>/ (docs/runs.md)"
if ((bad)); then echo "run-all: $bad scenario(s) failed"; exit 1; fi
