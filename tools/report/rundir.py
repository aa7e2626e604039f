"""Reading a run directory (the contract in docs/runs.md) for the report tools.

Everything is validated on the way in; a problem raises RunDirError whose
message names the file, the line or column, and what was expected, so that
`arm_report` can print it and stop before writing anything.
"""
import csv
import json
import math
import os
import re

import numpy as np

REQUIRED_FILES = ("scenario.json", "result.json", "trajectory.csv", "telemetry.csv", "waypoints.csv")

TRAJECTORY_COLUMNS = (
    "t_s", "waypoint_index",
    "ref_alpha_deg", "ref_sigma_deg", "ref_eta_deg",
    "meas_alpha_deg", "meas_sigma_deg", "meas_eta_deg",
    "volt_alpha_V", "volt_sigma_V", "volt_eta_V",
)
TELEMETRY_COLUMNS = (
    "t_s", "mode", "err_alpha_deg", "err_sigma_deg", "err_eta_deg",
    "kp_alpha", "kp_sigma", "kp_eta", "ki_alpha", "ki_sigma", "ki_eta",
    "kd_alpha", "kd_sigma", "kd_eta", "clearance_m",
    "dev_alpha_deg", "dev_sigma_deg", "dev_eta_deg", "tube_ratio", "speed_scale",
)
JOINTS = ("alpha", "sigma", "eta")
TEXT_COLUMNS = ("mode",)


class RunDirError(Exception):
    """A run directory that cannot be reported on; the message says why."""


def repo_root():
    """The repository root: this file lives in ROOT/tools/report/."""
    return os.path.abspath(os.path.join(os.path.dirname(__file__), "..", ".."))


def arm_params():
    """The macros of firmware/include/armfw/arm_params.h (the one source of
    truth for the arm's numbers) as floats."""
    path = os.path.join(repo_root(), "firmware", "include", "armfw", "arm_params.h")
    vals = {}
    with open(path) as f:
        for line in f:
            m = re.match(r"\s*#define\s+(ARM_\w+)\s+\(?(-?[0-9.eE+-]+)\)?", line)
            if m:
                vals[m.group(1)] = float(m.group(2))
    return vals


def read_csv(path, required, text_columns=TEXT_COLUMNS):
    """A CSV with a header row as {column: numpy array}; text columns stay
    lists of strings.  Every column in `required` must be present."""
    if not os.path.exists(path):
        raise RunDirError("%s: missing" % path)
    with open(path, newline="") as f:
        reader = csv.reader(f)
        try:
            header = next(reader)
        except StopIteration:
            raise RunDirError("%s: empty file (expected a header row)" % path)
        missing = [c for c in required if c not in header]
        if missing:
            raise RunDirError("%s: header row lacks column(s) %s (expected %s)"
                              % (path, ", ".join(missing), ",".join(required)))
        cols = {h: [] for h in header}
        for lineno, row in enumerate(reader, start=2):
            if not row:
                continue
            if len(row) != len(header):
                raise RunDirError("%s:%d: expected %d columns, got %d" % (path, lineno, len(header), len(row)))
            for h, v in zip(header, row):
                cols[h].append(v)
    out = {}
    for h, vals in cols.items():
        if h in text_columns:
            out[h] = vals
            continue
        try:
            arr = np.array(vals, dtype=float)
        except ValueError:
            for i, v in enumerate(vals):
                try:
                    float(v)
                except ValueError:
                    raise RunDirError("%s:%d: column '%s': expected a number, got '%s'" % (path, i + 2, h, v))
            raise
        if arr.size and not np.all(np.isfinite(arr)):
            i = int(np.argmax(~np.isfinite(arr)))
            raise RunDirError("%s:%d: column '%s': expected a finite number, got '%s'" % (path, i + 2, h, vals[i]))
        out[h] = arr
    return out


def read_json(path):
    if not os.path.exists(path):
        raise RunDirError("%s: missing" % path)
    try:
        with open(path) as f:
            return json.load(f)
    except json.JSONDecodeError as e:
        raise RunDirError("%s: not valid JSON: %s" % (path, e))


class Run:
    """One run directory, loaded and checked.

    Attributes: path, name, result (dict), scenario (dict), scenario_text,
    traj and tel ({column: array}), plans (list of (n, 3) arrays, degrees),
    supply_v, tolerance_deg, tube_deg (per joint, None where unknown),
    margin_m (or None).
    """

    def __init__(self, path):
        self.path = os.path.abspath(path)
        if not os.path.isdir(self.path):
            raise RunDirError("%s: not a run directory" % path)
        missing = [f for f in REQUIRED_FILES if not os.path.exists(os.path.join(self.path, f))]
        if missing:
            raise RunDirError("%s: missing from the run directory %s (a run directory holds %s; see docs/runs.md)"
                              % (os.path.join(path, missing[0]), path, ", ".join(REQUIRED_FILES)))
        self.result = read_json(self.file("result.json"))
        if not isinstance(self.result, dict):
            raise RunDirError("%s: expected a JSON object" % self.file("result.json"))
        for key in ("status",):
            if key not in self.result:
                raise RunDirError("%s: missing field '%s'" % (self.file("result.json"), key))
        with open(self.file("scenario.json")) as f:
            self.scenario_text = f.read()
        try:
            self.scenario = json.loads(self.scenario_text)
        except json.JSONDecodeError as e:
            raise RunDirError("%s: not valid JSON: %s" % (self.file("scenario.json"), e))
        self.traj = read_csv(self.file("trajectory.csv"), TRAJECTORY_COLUMNS)
        self.tel = read_csv(self.file("telemetry.csv"), TELEMETRY_COLUMNS)
        self.plans = self._read_plans()
        self.has_motion = self.traj["t_s"].size >= 2 and self.tel["t_s"].size >= 2
        self.name = str(self.result.get("scenario") or self.scenario.get("name") or os.path.basename(self.path))
        params = arm_params()
        arm = self.scenario.get("arm") if isinstance(self.scenario.get("arm"), dict) else {}
        self.supply_v = float(arm.get("supply_v", params["ARM_SUPPLY_V"]))
        self.tolerance_deg = self._number(self.result.get("tolerance_deg"))
        tube = self.result.get("tube_deg")
        self.tube_deg = ([self._number(v) for v in tube] if isinstance(tube, list) and len(tube) == 3
                         else [None, None, None])
        self.margin_m = self._margin()

    def file(self, name):
        return os.path.join(self.path, name)

    @staticmethod
    def _number(v):
        try:
            v = float(v)
            return v if math.isfinite(v) else None
        except (TypeError, ValueError):
            return None

    def _read_plans(self):
        w = read_csv(self.file("waypoints.csv"), ("alpha_deg", "sigma_deg", "eta_deg"))
        if w["alpha_deg"].size == 0:
            return []  # nothing was planned (e.g. status no_path)
        q = np.stack([w["alpha_deg"], w["sigma_deg"], w["eta_deg"]], axis=1)
        if "plan_id" not in w:
            return [q]
        plans, order = {}, []
        for pid, row in zip(w["plan_id"], q):
            if pid not in plans:
                plans[pid] = []
                order.append(pid)
            plans[pid].append(row)
        return [np.array(plans[p]) for p in order]

    def _margin(self):
        """The clearance the plan had to keep beyond the link radius (m), if
        the run or the scenario states it."""
        for key in ("required_clearance_m", "margin_m", "clearance_margin_m"):
            v = self._number(self.result.get(key))
            if v is not None:
                return v
        m = self.scenario.get("margin")
        if isinstance(m, dict):
            total = 0.0
            found = False
            for key, v in m.items():
                if key.endswith("_m") and self._number(v) is not None:
                    total += float(v)
                    found = True
            if found:
                return total
        return None

    def joint(self, prefix, j):
        """Column prefix_<joint>_deg of the trajectory, e.g. joint('meas', 'sigma')."""
        return self.traj["%s_%s_deg" % (prefix, j)]

    def waypoint_steps(self):
        """The commanded waypoint (deg) at every trajectory row, shape (n, 3).
        waypoint_index counts within the current plan; a drop in the index
        marks the switch to the next plan of waypoints.csv."""
        idx = self.traj["waypoint_index"].astype(int)
        out = np.full((idx.size, 3), np.nan)
        if not self.plans:
            return out
        plan = 0
        for i in range(idx.size):
            if i > 0 and idx[i] < idx[i - 1] and plan + 1 < len(self.plans):
                plan += 1
            p = self.plans[plan]
            k = min(max(idx[i], 0), len(p) - 1)
            out[i] = p[k]
        return out

    def switch_times(self):
        """Times (s) at which the tracker moved to another waypoint."""
        idx = self.traj["waypoint_index"]
        t = self.traj["t_s"]
        return t[1:][np.diff(idx) != 0]

    def verdict(self):
        """'pass', 'fail', or 'no_path' (the planner proved there is no path and
        nothing moved into collision: the right answer for a scene built to
        have none, such as the 0.48 m gap test)."""
        if self.passed():
            return "pass"
        if self.result.get("status") == "no_path" and self.result.get("collision") is not True:
            return "no_path"
        return "fail"

    def passed(self):
        """Pass at a glance: goal reached, every waypoint reached, no collision, clearance > 0, and
        the arm inside the certified tube all the way (tube_breaches 0, independent check)."""
        r = self.result
        ok = r.get("status") == "reached_goal" and r.get("reached_goal") is True and r.get("collision") is False
        ok = ok and r.get("tube_breaches") == 0
        mc = self._number(r.get("min_clearance_m"))
        ok = ok and mc is not None and mc > 0
        wr, wt = r.get("waypoints_reached"), r.get("waypoints_total")
        if wr is not None and wt is not None:
            ok = ok and wr == wt
        return bool(ok)
