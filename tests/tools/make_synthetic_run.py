#!/usr/bin/env python3
"""Fabricate a small run directory that follows the run-directory contract
(docs/runs.md): scenario.json, result.json, trajectory.csv, telemetry.csv,
waypoints.csv and lcm.log.

The motion is a stand-in for the SIL loop, simple enough to be obviously
right: the reference is each waypoint step passed through the thesis shaping
filter F(s) = 0.9091 / (s + 0.9091) (docs/arm_model.md section 6), the measured
angle follows the reference through a critically damped second-order lag, and
the tracker switches waypoint when all three joints are within the tolerance
of the waypoint.  Deterministic: the same arguments give the same bytes.

Used by the report tests (tests/tools/test_report.sh) and for developing the
report without a SIL run.

    make_synthetic_run.py OUT_DIR [--duration S] [--rate HZ] [--tolerance DEG]
                                  [--replan] [--omit FILE] [--tube-breach]

The tube columns stand in for the independent check: each joint's deviation
is a tenth of its tracking error (the arm lags along the path, strays little
across it), the tube is 2 deg;
--tube-breach pushes sigma 3 deg off for a second in the middle of the run.
"""
import argparse
import json
import math
import os
import sys

# The thesis's ch. 7 example path (Table 7-1), with sigma clamped to the
# operating range: it crosses alpha = +/-180, which exercises the wrap.
PLAN = [
    (-100.0, 0.0, 0.0),
    (-121.695, -14.1908, 0.1828),
    (-159.75, -40.0, -49.5),
    (165.3354, -27.9574, -49.5),
    (144.0931, -10.6416, -49.5),
    (124.7179, -4.6067, -11.838),
    (100.0, 0.0, 0.0),
]
REPLAN = [  # a second plan from waypoint 4 on, as if an obstacle had moved
    (144.0931, -10.6416, -49.5),
    (130.0, 10.0, -30.0),
    (110.0, 5.0, -10.0),
    (100.0, 0.0, 0.0),
]
SPHERE = {"centre": [0.566, 0.0, 0.0], "radius": 0.3}
LINKS = None  # filled from firmware/include/armfw/arm_params.h


def arm_params(root):
    """Link lengths and radius from the one source of truth."""
    vals = {}
    with open(os.path.join(root, "firmware/include/armfw/arm_params.h")) as f:
        for line in f:
            parts = line.split()
            if len(parts) >= 3 and parts[0] == "#define":
                try:
                    vals[parts[1]] = float(parts[2].strip("()"))
                except ValueError:
                    pass
    return vals


def wrap_deg(a):
    return (a + 180.0) % 360.0 - 180.0


def fk(q_deg, p):
    """Forward kinematics of docs/arm_model.md section 2: shoulder, elbow, tip."""
    a, s, e = (math.radians(v) for v in q_deg)
    u = (math.cos(a), math.sin(a), 0.0)
    p1 = tuple(p["ARM_L1_M"] * c for c in u)
    p2 = tuple(p1[i] + p["ARM_L2_M"] * (math.cos(s) * u[i] + (math.sin(s) if i == 2 else 0.0)) for i in range(3))
    pf = tuple(p2[i] + p["ARM_L3_M"] * (math.cos(s + e) * u[i] + (math.sin(s + e) if i == 2 else 0.0)) for i in range(3))
    return (0.0, 0.0, 0.0), p1, p2, pf


def seg_point_dist(a, b, c):
    ab = [b[i] - a[i] for i in range(3)]
    ac = [c[i] - a[i] for i in range(3)]
    den = sum(x * x for x in ab)
    t = 0.0 if den == 0 else max(0.0, min(1.0, sum(ab[i] * ac[i] for i in range(3)) / den))
    d = [a[i] + t * ab[i] - c[i] for i in range(3)]
    return math.sqrt(sum(x * x for x in d))


def clearance(q_deg, p):
    pts = fk(q_deg, p)
    d = min(seg_point_dist(pts[i], pts[i + 1], SPHERE["centre"]) for i in range(3))
    return d - SPHERE["radius"] - p["ARM_LINK_RADIUS_M"]


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("out")
    ap.add_argument("--duration", type=float, default=40.0, help="maximum simulated time (s)")
    ap.add_argument("--rate", type=float, default=200.0, help="rows per simulated second")
    ap.add_argument("--tolerance", type=float, default=2.0, help="waypoint tolerance (deg)")
    ap.add_argument("--replan", action="store_true", help="switch to a second plan at waypoint 4")
    ap.add_argument("--omit", action="append", default=[], help="leave this file out")
    ap.add_argument("--name", default="synthetic_one_sphere")
    ap.add_argument("--tube-breach", action="store_true", help="sigma leaves the 2 deg tube for a second")
    ap.add_argument("--no-path", action="store_true",
                    help="a run where the planner found no path: nothing planned, nothing moved")
    args = ap.parse_args()

    root = os.path.abspath(os.path.join(os.path.dirname(__file__), "..", ".."))
    p = arm_params(root)
    os.makedirs(args.out, exist_ok=True)

    scenario = {
        "name": args.name,
        "description": "Synthetic run for the report tests: thesis scenario 1 sphere, thesis Table 7-1 path.",
        "obstacles": [{"type": "sphere", "centre": SPHERE["centre"], "radius": SPHERE["radius"]}],
        "start": {"joints_deg": list(PLAN[0])},
        "goal": {"joints_deg": list(PLAN[-1])},
    }

    dt = 1.0 / args.rate
    wn = 4.0  # rad/s, measured-angle lag
    kf = 0.9091  # shaping filter pole (thesis)
    plans = [PLAN]
    wps = list(PLAN)
    ref = list(PLAN[0])
    meas = list(PLAN[0])
    vel = [0.0, 0.0, 0.0]
    k = 1
    rows, tel = [], []
    min_clear = float("inf")
    max_err = 0.0
    tube = 2.0
    max_dev = [0.0, 0.0, 0.0]
    breaches = 0
    t = 0.0
    n_steps = int(round(args.duration * args.rate))
    reached = 1
    for step in range(n_steps + 1):
        t = step * dt
        target = wps[min(k, len(wps) - 1)]
        # Reference: waypoint step through F(s); alpha the short way round.
        for j in range(3):
            d = target[j] - ref[j]
            if j == 0:
                d = wrap_deg(d)
            ref[j] += kf * d * dt
        volts = []
        errs = []
        for j in range(3):
            e = ref[j] - meas[j]
            if j == 0:
                e = wrap_deg(e)
            acc = wn * wn * e - 2.0 * wn * vel[j]
            vel[j] += acc * dt
            meas[j] += vel[j] * dt
            errs.append(ref[j] - meas[j])
            volts.append(max(-55.0, min(55.0, 3.0 * acc)))
        ref[0] = wrap_deg(ref[0])
        meas[0] = wrap_deg(meas[0])
        max_err = max(max_err, max(abs(wrap_deg(x)) for x in errs))
        c = clearance(meas, p)
        min_clear = min(min_clear, c)
        rows.append("%.6f,%d,%.6f,%.6f,%.6f,%.6f,%.6f,%.6f,%.4f,%.4f,%.4f" % (
            t, k, ref[0], ref[1], ref[2], meas[0], meas[1], meas[2], volts[0], volts[1], volts[2]))
        sched = 1.0 + 0.3 * math.cos(math.radians(meas[1]))
        dev = [-0.1 * wrap_deg(errs[0]), -0.1 * errs[1], -0.1 * errs[2]]
        if args.tube_breach and 5.0 <= t < 6.0:
            dev[1] += 3.0
        ratio = max(abs(x) for x in dev) / tube
        breaches += ratio > 1.0
        max_dev = [max(m, abs(x)) for m, x in zip(max_dev, dev)]
        tel.append("%.6f,%s,%.6f,%.6f,%.6f,%.4f,%.4f,%.4f,%.4f,%.4f,%.4f,%.4f,%.4f,%.4f,%.6f,%.4f,%.4f,%.4f,%.4f,%.4f" % (
            t, "track", wrap_deg(errs[0]), errs[1], errs[2], 30 * sched, 40 * sched, 20 * sched,
            2.0, 3.0, 1.5, 4 * sched, 5 * sched, 2 * sched, c, dev[0], dev[1], dev[2], ratio, 1.0))
        # Switch when all three joints are inside the tolerance of the waypoint.
        wp_err = [abs(wrap_deg(target[j] - meas[j])) if j == 0 else abs(target[j] - meas[j]) for j in range(3)]
        if max(wp_err) < args.tolerance:
            if k == len(wps) - 1:
                reached = len(wps)
                break
            k += 1
            reached = k
            if args.replan and len(plans) == 1 and k == 4:
                plans.append(REPLAN)
                wps = list(REPLAN)
                k = 1
    goal = (k == len(wps) - 1 and reached == len(wps))
    total = len(PLAN) if not args.replan else 4 + len(REPLAN) - 1

    result = {
        "status": "reached_goal" if goal else "failed",
        "reached_goal": goal,
        "collision": min_clear < 0,
        "min_clearance_m": round(min_clear, 6),
        "max_tracking_error_deg": round(max_err, 4),
        "max_path_deviation_deg": [round(x, 4) for x in max_dev],
        "max_path_deviation_euclid_deg": round(max_err * 0.8, 4),
        "tube_deg": [tube, tube, tube],
        "tube_breaches": breaches,
        "firmware_tube_breaches": breaches,
        "time_scaled_s": 0.0,
        "time_to_goal_s": round(t, 6) if goal else None,
        "waypoints_reached": total if goal else reached,
        "waypoints_total": total,
        "plan_time_ms": 12.5,
        "map_time_ms": 85.0,
        "sim_time_s": round(t, 6),
        "wall_time_s": round(t / 150.0, 3),
        "real_time_factor": 150.0,
        "seed": 1,
        "scenario": args.name,
        "tolerance_deg": args.tolerance,
        "shaping": "thesis",
        "command": "tests/tools/make_synthetic_run.py " + " ".join(sys.argv[1:]),
    }
    if not goal:
        result["error"] = "goal not reached within %.1f s" % args.duration

    if args.no_path:
        rows, tel, plans = [], [], [[]]
        result.update({"status": "no_path", "reached_goal": False, "collision": False, "waypoints_reached": 0,
                       "waypoints_total": 0, "sim_time_s": 0.0, "max_tracking_error_deg": 0.0,
                       "max_path_deviation_deg": [0.0, 0.0, 0.0], "tube_breaches": 0, "time_to_goal_s": None,
                       "error": "planner: no path between start and goal"})
        result.pop("min_clearance_m")

    def write(name, text):
        if name in args.omit:
            return
        with open(os.path.join(args.out, name), "w") as f:
            f.write(text)

    write("scenario.json", json.dumps(scenario, indent=2) + "\n")
    write("result.json", json.dumps(result, indent=2) + "\n")
    write("trajectory.csv", "t_s,waypoint_index,ref_alpha_deg,ref_sigma_deg,ref_eta_deg,"
          "meas_alpha_deg,meas_sigma_deg,meas_eta_deg,volt_alpha_V,volt_sigma_V,volt_eta_V\n" + "".join(r + "\n" for r in rows))
    write("telemetry.csv", "t_s,mode,err_alpha_deg,err_sigma_deg,err_eta_deg,kp_alpha,kp_sigma,kp_eta,"
          "ki_alpha,ki_sigma,ki_eta,kd_alpha,kd_sigma,kd_eta,clearance_m,dev_alpha_deg,dev_sigma_deg,"
          "dev_eta_deg,tube_ratio,speed_scale\n" + "".join(r + "\n" for r in tel))
    if len(plans) == 1:
        wtxt = "index,alpha_deg,sigma_deg,eta_deg\n" + "".join(
            "%d,%.4f,%.4f,%.4f\n" % (i, *q) for i, q in enumerate(plans[0]))
    else:
        wtxt = "plan_id,index,alpha_deg,sigma_deg,eta_deg\n" + "".join(
            "%d,%d,%.4f,%.4f,%.4f\n" % (pid, i, *q) for pid, pl in enumerate(plans) for i, q in enumerate(pl))
    write("waypoints.csv", wtxt)
    if "lcm.log" not in args.omit:
        # A real LCM log (lcm-logger format) with one event, so tools that
        # open the log see a valid file; the SIL runner records every channel.
        import lcm
        log = lcm.EventLog(os.path.join(args.out, "lcm.log"), "w", overwrite=True)
        log.write_event(0, "SYNTHETIC_RUN", json.dumps({"note": "fabricated by make_synthetic_run.py"}).encode())
        log.close()


if __name__ == "__main__":
    main()
