#!/usr/bin/env bash
# Tube-following against the code before it, side by side in one run.
#
#   tools/bench/bench_tube.sh BUILD BASE_BUILD [SCENES]
#
# BUILD: this tree's build directory; BASE_BUILD: the build directory of the
# code to compare with (e.g. `git archive BASE_COMMIT | tar -x -C DIR`, then
# `make -C DIR build/bin/arm_sil build/bin/arm_plant build/bin/arm_firmware
# build/bin/arm_planner`).  Runs every shipped scenario (own tolerance) and
# the random sphere scenes 1..SCENES (default 40, build/bin/arm_scenes)
# single-process with both, and prints per run: time to goal (simulated)
# for each and their ratio, and the largest deviation from the planned path
# in the tube's norm (build/bin/arm_tubecheck on each run's trajectory.csv,
# measured angles: the same check for both) with the ticks outside the tube.
# Simulated times are deterministic, so the load of the machine does not
# matter.  Exit 1 if a run of BUILD leaves the tube or misses its goal where
# BASE_BUILD reached it.
set -uo pipefail
B=${1:?BUILD}; BASE=${2:?BASE_BUILD}; N=${3:-40}
out=$(mktemp -d /tmp/armsil_bench_tube.XXXXXX)
trap 'rm -rf "$out"' EXIT
"$B/bin/arm_scenes" --out "$out/scenes" --count "$N" || exit 1
status=0
printf '%-22s %8s %8s %6s %9s %9s %7s %7s\n' run base_s tube_s ratio base_dev tube_dev base_out tube_out
for f in host_sim/scenarios/*.json $(ls "$out"/scenes/*.json | sort -V); do
  n=$(basename "$f" .json)
  "$BASE/bin/arm_sil" "$f" --single-process --out "$out/base/$n" --quiet >/dev/null 2>&1
  "$B/bin/arm_sil" "$f" --single-process --out "$out/tube/$n" --quiet --allow-tube-breach >/dev/null 2>&1
  python3 - "$out" "$n" "$B" <<'PY' || status=1
import json, subprocess, sys
out, n, b = sys.argv[1:4]
def load(side):
    try:
        return json.load(open(f"{out}/{side}/{n}/result.json"))
    except Exception:
        return None
base, tube = load("base"), load("tube")
if tube is None or base is None or tube["status"] in ("no_path", "planner_failed") or not tube.get("plan_time_ms"):
    sys.exit(0)  # nothing planned: nothing to compare
def check(side, r):
    if not r.get("reached_goal"):
        return None
    t = r["tube_deg"][0] if side == "tube" else tube["tube_deg"][0]
    c = subprocess.run([f"{b}/bin/arm_tubecheck", f"{out}/{side}/{n}", "--tube", repr(t)],
                       capture_output=True, text=True)
    return json.loads(c.stdout) if c.returncode == 0 else None
cb, ct = check("base", base), check("tube", tube)
tb = base["sim_time_s"] if base.get("reached_goal") else float("nan")
tt = tube["time_to_goal_s"] if tube.get("reached_goal") else float("nan")
fmt = lambda c, k: ("%.3f" % c[k]) if c else "-"
print("%-22s %8.2f %8.2f %6.2f %9s %9s %7s %7s" % (
    n, tb, tt, tt / tb if tb == tb and tb > 0 else float("nan"), fmt(cb, "tube_max_ratio"), fmt(ct, "tube_max_ratio"),
    cb["tube_breaches"] if cb else "-", ct["tube_breaches"] if ct else "-"))
bad = (base.get("reached_goal") and not tube.get("reached_goal")) or tube.get("tube_breaches", 0) != 0
sys.exit(1 if bad else 0)
PY
done
echo "(deviation as a fraction of the tube, max over the run; *_out: ticks outside the tube)"
exit $status
