#!/usr/bin/env python3
"""Plots of one run (matplotlib, Agg backend: no display needed).

    plots.py RUN_DIR OUT_DIR [--cspace CSPACE_DIR]

writes into OUT_DIR:
  joints.png            per joint: waypoint steps, reference, measured (thesis Fig. 8-1d)
  tracking_error.png    per joint: reference - measured with the waypoint tolerance band
  tube.png              per joint: the true pose's deviation from the planned polyline
                        (independent check) with the certified tube band, and the
                        firmware's speed scale
  voltage.png           per joint: motor voltage with the supply limits
  clearance.png         arm clearance over time with the margin line
  gains.png             per joint: Kp, Ki, Kd in use (thesis Fig. 5-27)
  cspace_projections.png  blocked cells seen along each joint axis, with the
                        planned and executed paths (thesis Figs. 7-3 a-c, 8-1c),
                        when a C-space export is given
The same functions are called by arm_report.
"""
import argparse
import json
import os
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from rundir import JOINTS, Run, RunDirError  # noqa: E402

# One colour per joint everywhere in the report; the arm-picture colours
# (planned dark grey, executed magenta) are reused for paths.
JOINT_COLOUR = {"alpha": "#1c7ed6", "sigma": "#e8590c", "eta": "#2f9e44"}
JOINT_LABEL = {"alpha": r"$\alpha$", "sigma": r"$\sigma$", "eta": r"$\eta$"}
PLANNED = "#343a40"
EXECUTED = "#d6336c"
LIMIT = "#c92a2a"
DPI = 110

STYLE = {
    "figure.facecolor": "white",
    "axes.facecolor": "#fbfbfc",
    "axes.edgecolor": "#adb5bd",
    "axes.grid": True,
    "grid.color": "#e9ecef",
    "grid.linewidth": 0.8,
    "axes.spines.top": False,
    "axes.spines.right": False,
    "axes.titleweight": "bold",
    "axes.titlesize": 11,
    "axes.labelsize": 10,
    "legend.fontsize": 8.5,
    "legend.frameon": False,
    "xtick.labelsize": 9,
    "ytick.labelsize": 9,
    "font.family": "DejaVu Sans",
}


def decimate(t, *ys, max_points=4000):
    """Thin long series for plotting while keeping every bucket's minimum and
    maximum, so error spikes and voltage peaks survive."""
    n = t.size
    if n <= max_points:
        return (t,) + ys
    buckets = max_points // 2
    edges = np.linspace(0, n, buckets + 1).astype(int)
    keep = set()
    for y in ys:
        yy = np.nan_to_num(y, nan=0.0)
        for a, b in zip(edges[:-1], edges[1:]):
            if b > a:
                seg = yy[a:b]
                keep.add(a + int(np.argmin(seg)))
                keep.add(a + int(np.argmax(seg)))
    keep.update((0, n - 1))
    idx = np.array(sorted(keep))
    return (t[idx],) + tuple(y[idx] for y in ys)


def break_wraps(y, jump=180.0):
    """NaN between samples that jump by more than `jump` degrees (alpha
    crossing +/-180), so the line is not drawn across the plot."""
    y = np.asarray(y, dtype=float).copy()
    if y.size < 2:
        return y
    cut = np.abs(np.diff(y)) > jump
    if not cut.any():
        return y
    out = np.insert(y, np.nonzero(cut)[0] + 1, np.nan)
    return out


def break_wraps_t(t, y, jump=180.0):
    y = np.asarray(y, dtype=float)
    cut = np.nonzero(np.abs(np.diff(y)) > jump)[0] + 1 if y.size > 1 else np.array([], int)
    if cut.size == 0:
        return t, y
    tt = np.insert(np.asarray(t, dtype=float), cut, np.nan)
    yy = np.insert(y, cut, np.nan)
    return tt, yy


def wrap180(x):
    return (np.asarray(x) + 180.0) % 360.0 - 180.0


def _legend_above(ax, ncol, left=False):
    """Legend in the strip above the panel, clear of the data."""
    ax.legend(loc="lower left" if left else "lower right", bbox_to_anchor=(0, 1.0) if left else (1, 1.0),
              ncol=ncol, borderaxespad=0.2)


def _switch_lines(ax, run):
    for ts in run.switch_times():
        ax.axvline(ts, color="#ced4da", lw=0.7, ls=":", zorder=0)


def _finish(fig, path, title):
    fig.suptitle(title, x=0.01, ha="left", fontsize=12, fontweight="bold")
    fig.tight_layout(rect=(0, 0, 1, 0.96))
    tmp = path + ".tmp.png"
    fig.savefig(tmp, dpi=DPI)
    plt.close(fig)
    os.replace(tmp, path)


def plot_joints(run, path):
    t = run.traj["t_s"]
    steps = run.waypoint_steps()
    with plt.rc_context(STYLE):
        fig, axes = plt.subplots(3, 1, figsize=(10, 7.2), sharex=True)
        for j, (ax, name) in enumerate(zip(axes, JOINTS)):
            c = JOINT_COLOUR[name]
            ts, st = break_wraps_t(t, steps[:, j])
            ax.plot(ts, st, color=PLANNED, lw=1.0, drawstyle="steps-post", label="waypoint")
            tr, ref = break_wraps_t(*decimate(t, run.joint("ref", name)))
            ax.plot(tr, ref, color=c, lw=1.3, ls="--", alpha=0.75, label="reference")
            tm, meas = break_wraps_t(*decimate(t, run.joint("meas", name)))
            ax.plot(tm, meas, color=c, lw=1.8, label="measured")
            _switch_lines(ax, run)
            ax.set_ylabel("%s (deg)" % JOINT_LABEL[name])
            if j == 0:
                _legend_above(ax, 3)
        axes[-1].set_xlabel("time (s)")
        axes[-1].set_xlim(t[0], t[-1])
        _finish(fig, path, "Joint angles: waypoint steps, shaped reference and measured angle")


def _band(ax, half, label):
    """A +/-half band (the tolerance or the tube) with dashed edges."""
    ax.axhspan(-half, half, color="#d3f9d8", alpha=0.6, zorder=0, label=label)
    ax.axhline(half, color="#2b8a3e", lw=0.8, ls="--")
    ax.axhline(-half, color="#2b8a3e", lw=0.8, ls="--")


def _mark_max(ax, t, y, what, digits):
    """Circle and label the largest |y|."""
    k = int(np.argmax(np.abs(y)))
    ax.plot(t[k], y[k], "o", ms=5, mfc="white", mec="black", zorder=5)
    ax.annotate("max |%s| %.*f deg" % (what, digits, abs(y[k])), (t[k], y[k]), xytext=(6, 6),
                textcoords="offset points", fontsize=8.5)


def plot_tracking_error(run, path):
    t = run.traj["t_s"]
    tol = run.tolerance_deg
    with plt.rc_context(STYLE):
        fig, axes = plt.subplots(3, 1, figsize=(10, 6.4), sharex=True)
        for j, (ax, name) in enumerate(zip(axes, JOINTS)):
            e = run.joint("ref", name) - run.joint("meas", name)
            if name == "alpha":
                e = wrap180(e)
            td, ed = decimate(t, e)
            ax.plot(td, ed, color=JOINT_COLOUR[name], lw=1.4, label="reference - measured")
            if tol is not None:
                _band(ax, tol, "waypoint tolerance +/-%g deg" % tol)
            _mark_max(ax, t, e, "e", 2)
            _switch_lines(ax, run)
            ax.set_ylabel("%s error (deg)" % JOINT_LABEL[name])
            if j == 0:
                _legend_above(ax, 2)
        axes[-1].set_xlabel("time (s)")
        axes[-1].set_xlim(t[0], t[-1])
        _finish(fig, path, "Tracking error per joint")


def plot_tube(run, path):
    t = run.tel["t_s"]
    with plt.rc_context(STYLE):
        fig, axes = plt.subplots(4, 1, figsize=(10, 8.0), sharex=True,
                                 gridspec_kw={"height_ratios": [3, 3, 3, 1.6]})
        for j, (ax, name) in enumerate(zip(axes, JOINTS)):
            d = run.tel["dev_%s_deg" % name]
            tube = run.tube_deg[j]
            if tube is not None:
                _band(ax, tube, "certified tube +/-%.3g deg" % tube)
            td, dd = decimate(t, d)
            ax.plot(td, dd, color=JOINT_COLOUR[name], lw=1.4, label="deviation from the planned path (true angle)")
            outside = run.tel["tube_ratio"] > 1.0
            if outside.any():
                ax.plot(t[outside], d[outside], ".", color=LIMIT, ms=3, label="outside the tube")
            _mark_max(ax, t, d, "dev", 3)
            _switch_lines(ax, run)
            ax.set_ylabel("%s dev. (deg)" % JOINT_LABEL[name])
            if j == 0:
                _legend_above(ax, 3)
        ts, ss = decimate(t, run.tel["speed_scale"])
        axes[3].plot(ts, ss, color=PLANNED, lw=1.2)
        axes[3].set_ylim(-0.05, 1.1)
        axes[3].set_ylabel("speed scale")
        axes[3].set_xlabel("time (s)")
        axes[3].set_xlim(t[0], t[-1])
        _finish(fig, path, "Deviation from the planned path per joint, against the certified tube")


def plot_voltage(run, path):
    t = run.traj["t_s"]
    v_lim = run.supply_v
    with plt.rc_context(STYLE):
        fig, axes = plt.subplots(3, 1, figsize=(10, 6.4), sharex=True)
        for j, (ax, name) in enumerate(zip(axes, JOINTS)):
            v = run.traj["volt_%s_V" % name]
            td, vd = decimate(t, v)
            ax.plot(td, vd, color=JOINT_COLOUR[name], lw=1.2, label="motor voltage")
            for s in (1, -1):
                ax.axhline(s * v_lim, color=LIMIT, lw=1.0, ls="--", label="supply limit +/-%g V" % v_lim if s > 0 else None)
            sat = np.abs(v) >= v_lim - 1e-6
            if sat.any():
                ax.fill_between(t, -v_lim, v_lim, where=sat, color=LIMIT, alpha=0.08, step="mid", lw=0)
            ax.set_ylim(-v_lim * 1.15, v_lim * 1.15)
            ax.set_ylabel("%s (V)" % JOINT_LABEL[name])
            ax.set_title("at the limit %.1f %% of the time" % (100.0 * sat.mean()), loc="right", fontsize=8.5,
                         color="#495057", fontweight="normal")
            if j == 0:
                _legend_above(ax, 2, left=True)
        axes[-1].set_xlabel("time (s)")
        axes[-1].set_xlim(t[0], t[-1])
        _finish(fig, path, "Motor voltage per joint")


def plot_clearance(run, path):
    t = run.tel["t_s"]
    c = run.tel["clearance_m"] * 1000.0
    with plt.rc_context(STYLE):
        fig, ax = plt.subplots(1, 1, figsize=(10, 3.6))
        td, cd = decimate(t, c)
        ax.plot(td, cd, color="#1c7ed6", lw=1.6, label="clearance of the arm (executed)")
        ax.axhline(0, color=LIMIT, lw=1.0, label="contact")
        if run.margin_m is not None:
            ax.axhline(run.margin_m * 1000.0, color="#f08c00", lw=1.0, ls="--",
                       label="required margin %.1f mm" % (run.margin_m * 1000.0))
        ax.fill_between(td, np.minimum(cd, 0), 0, color=LIMIT, alpha=0.25, lw=0)
        k = int(np.argmin(c))
        ax.plot(t[k], c[k], "o", ms=6, mfc="white", mec="black", zorder=5)
        ax.annotate("min %.1f mm at %.2f s" % (c[k], t[k]), (t[k], c[k]), xytext=(8, -16), textcoords="offset points",
                    fontsize=9, bbox=dict(boxstyle="round,pad=0.2", fc="white", ec="none", alpha=0.8))
        _switch_lines(ax, run)
        ax.set_xlabel("time (s)")
        ax.set_ylabel("clearance (mm)")
        ax.set_xlim(t[0], t[-1])
        lo = min(0.0, float(np.min(c))) - 5
        ax.set_ylim(lo, max(float(np.max(c)), 10.0) * 1.08)
        _legend_above(ax, 3)
        _finish(fig, path, "Clearance between the arm and the obstacles")


def plot_gains(run, path):
    t = run.tel["t_s"]
    with plt.rc_context(STYLE):
        fig, axes = plt.subplots(3, 1, figsize=(10, 6.4), sharex=True)
        styles = (("kp", "-", "Kp"), ("ki", "--", "Ki"), ("kd", ":", "Kd"))
        for j, (ax, name) in enumerate(zip(axes, JOINTS)):
            c = JOINT_COLOUR[name]
            for key, ls, label in styles:
                td, gd = decimate(t, run.tel["%s_%s" % (key, name)])
                ax.plot(td, gd, color=c, ls=ls, lw=1.5, label=label)
            _switch_lines(ax, run)
            ax.set_ylabel("%s gains" % JOINT_LABEL[name])
            lo = min(float(np.min(run.tel["%s_%s" % (k, name)])) for k, _, _ in styles)
            if lo >= 0:
                ax.set_ylim(bottom=0)
            if j == 0:
                _legend_above(ax, 3)
        axes[-1].set_xlabel("time (s)")
        axes[-1].set_xlim(t[0], t[-1])
        _finish(fig, path, "PID gains in use (gain schedule)")


# ---- C-space -------------------------------------------------------------

def read_cspace(cs_dir):
    jpath = os.path.join(cs_dir, "cspace.json")
    if not os.path.exists(jpath):
        raise RunDirError("%s: missing (write it with arm_cspace)" % jpath)
    with open(jpath) as f:
        meta = json.load(f)
    n = [int(x) for x in meta["n"]]
    occ = os.path.join(cs_dir, meta.get("occupancy", "cspace_blocked.u8"))
    raw = np.fromfile(occ, dtype=np.uint8)
    if raw.size != n[0] * n[1] * n[2]:
        raise RunDirError("%s: expected %d bytes, got %d" % (occ, n[0] * n[1] * n[2], raw.size))
    return meta, raw.reshape(n).astype(bool)


def _axis_values(meta, k):
    return meta["lo_deg"][k] + meta["spacing_deg"] * np.arange(meta["n"][k])


def plot_cspace_projections(meta, blocked, path, title_suffix=""):
    """Three views along the joint axes.  Each pixel's shade is the fraction
    of cells blocked along the hidden axis: white = free for every value of
    the hidden joint, full coral = blocked for all."""
    planes = ((0, 1, 2, "alpha", "sigma"), (0, 2, 1, "alpha", "eta"), (1, 2, 0, "sigma", "eta"))
    plans = [np.array(p, dtype=float) for p in meta.get("plans_deg", []) if len(p)]
    executed = np.array(meta.get("executed_deg", []), dtype=float)
    cmap = matplotlib.colors.LinearSegmentedColormap.from_list("blocked", ["#ffffff", "#fbd3c4", "#e8704a", "#a8401f"])
    with plt.rc_context(STYLE):
        fig, axes = plt.subplots(1, 3, figsize=(15, 5.0))
        for ax, (i, j, hidden, ni, nj) in zip(axes, planes):
            frac = blocked.mean(axis=hidden)
            if i > j:
                frac = frac.T
            vi, vj = _axis_values(meta, i), _axis_values(meta, j)
            h = meta["spacing_deg"] / 2.0
            im = ax.imshow(frac.T, origin="lower", cmap=cmap, vmin=0, vmax=1, aspect="auto",
                           extent=(vi[0] - h, vi[-1] + h, vj[0] - h, vj[-1] + h), interpolation="nearest")
            if frac.max() > 0:
                # Outline of everything blocked for some value of the hidden joint.
                ax.contour(vi, vj, (frac > 0).T.astype(float), levels=[0.5], colors="#a8401f", linewidths=0.6)
            if executed.size:
                xs, ys = _wrap_segments(executed, i, j, step=None)
                ax.plot(xs, ys, color=EXECUTED, lw=2.2, alpha=0.9, label="executed")
            for p in plans:
                xs, ys = _wrap_segments(p, i, j)
                ax.plot(xs, ys, color=PLANNED, lw=1.2, ls=(0, (4, 3)), label="planned")
                ax.plot(p[:, i], p[:, j], "o", color=PLANNED, ms=3.5)
            if meta.get("start_deg"):
                ax.plot(meta["start_deg"][i], meta["start_deg"][j], "o", ms=9, color="#2f9e44", mec="white", label="start")
            if meta.get("goal_deg"):
                ax.plot(meta["goal_deg"][i], meta["goal_deg"][j], "o", ms=9, color="#7048e8", mec="white", label="goal")
            ax.set_xlabel("%s (deg)" % JOINT_LABEL[JOINTS[i]])
            ax.set_ylabel("%s (deg)" % JOINT_LABEL[JOINTS[j]])
            ax.set_title("%s-%s plane (along %s)" % (JOINT_LABEL[JOINTS[i]], JOINT_LABEL[JOINTS[j]],
                                                      JOINT_LABEL[JOINTS[hidden]]))
            ax.grid(False)
        handles, labels = axes[0].get_legend_handles_labels()
        uniq = dict(zip(labels, handles))
        fig.legend(uniq.values(), uniq.keys(), loc="lower center", ncol=len(uniq), bbox_to_anchor=(0.47, 0.0))
        fig.suptitle("C-space map, %g deg cells%s" % (meta["spacing_deg"], title_suffix), x=0.01, ha="left",
                     fontsize=12, fontweight="bold")
        fig.subplots_adjust(left=0.05, right=0.91, bottom=0.2, top=0.86, wspace=0.28)
        cax = fig.add_axes((0.925, 0.2, 0.012, 0.66))
        cb = fig.colorbar(im, cax=cax)
        cb.set_label("fraction blocked along the hidden joint")
        tmp = path + ".tmp.png"
        fig.savefig(tmp, dpi=DPI)
        plt.close(fig)
        os.replace(tmp, path)


def _wrap_segments(q, i, j, step=1.0):
    """Columns i, j of a joint path (deg) for plotting.  Planned paths
    (step given) are straight joint-space segments with alpha taken the short
    way: they are sampled every `step` deg so a segment that crosses
    +/-180 is drawn to the edge and continues from the other side.  Executed
    samples are dense already.  NaN separates the pieces."""
    q = np.asarray(q, dtype=float)
    if step is not None and len(q) > 1:
        pts = [q[0]]
        for a, b in zip(q[:-1], q[1:]):
            d = b - a
            d[0] = wrap180(d[0])
            n = max(1, int(np.ceil(np.max(np.abs(d)) / step)))
            for k in range(1, n + 1):
                pts.append(a + d * k / n)
        q = np.array(pts)
        q[:, 0] = wrap180(q[:, 0])
    x, y = q[:, i], q[:, j]
    wrap_axis = [k for k in (i, j) if k == 0]
    if not wrap_axis:
        return x, y
    w = q[:, 0]
    cut = np.nonzero(np.abs(np.diff(w)) > 180.0)[0] + 1
    if cut.size == 0:
        return x, y
    return np.insert(x, cut, np.nan), np.insert(y, cut, np.nan)


def label_cspace_render(png_in, camera_json, meta, png_out):
    """Axis names and tick values drawn over the 3-D C-space render, placed by
    projecting their world positions with the camera arm_render used."""
    import matplotlib.image as mpimg

    img = mpimg.imread(png_in)
    with open(camera_json) as f:
        cam = json.load(f)
    P = np.array(cam["projection_matrix"]) @ np.array(cam["view_matrix"])
    W, H = cam["width"], cam["height"]

    w_off = np.array(cam.get("cspace_world_offset_deg", [0.0, 0.0, 0.0]), dtype=float)
    w_scale = np.array(cam.get("cspace_world_scale", [0.01, 0.01, 0.01]), dtype=float)

    def px(p_deg):
        w = np.append((np.asarray(p_deg, dtype=float) - w_off) * w_scale, 1.0)
        c = P @ w
        return ((c[0] / c[3] + 1) * 0.5 * W, (1 - c[1] / c[3]) * 0.5 * H)

    s = meta["spacing_deg"]
    lo = np.array(cam.get("cspace_box_lo_deg", np.array(meta["lo_deg"], dtype=float) - s / 2), dtype=float)
    hi = np.array(cam.get("cspace_box_hi_deg", lo + np.array(meta["n"], dtype=float) * s), dtype=float)
    ticks = np.broadcast_to(np.array(cam.get("cspace_tick_deg", 45.0), dtype=float), (3,))
    ext = hi - lo  # label offsets are a fraction of each axis (the picture may stretch axes)
    fig = plt.figure(figsize=(W / 100.0, H / 100.0), dpi=100)
    ax = fig.add_axes((0, 0, 1, 1))
    ax.imshow(img)
    ax.set_xlim(0, W)
    ax.set_ylim(H, 0)
    ax.axis("off")
    for axis in range(3):
        # Ticks lie on the edge starting at lo, offset along the next axis (as drawn by arm_render).
        tick = ticks[axis]
        first = np.ceil(lo[axis] / tick - 1e-9) * tick
        u = (axis + 1) % 3
        for deg in np.arange(first, hi[axis] + 1e-9, 2 * tick):
            if deg - lo[axis] < 0.12 * (hi[axis] - lo[axis]):
                continue  # the corner where three axes meet: labels would collide
            p = lo.copy()
            p[axis] = deg
            p[u] -= 0.045 * ext[u] * (np.max(ext * w_scale) / (ext[u] * w_scale[u]))
            x, y = px(p)
            ax.text(x, y, "%g" % (deg + 0.0), fontsize=9, color="#495057", ha="center", va="center")
        # The axis name just beyond the far end of its tick row.
        end = lo.copy()
        end[axis] = hi[axis] + 0.12 * (hi[axis] - lo[axis])
        end[u] -= 0.045 * ext[u] * (np.max(ext * w_scale) / (ext[u] * w_scale[u]))
        x, y = px(end)
        ax.text(x, y, "%s (deg)" % JOINT_LABEL[JOINTS[axis]], fontsize=13, color="#212529", ha="center",
                va="center", fontweight="bold")
    tmp = png_out + ".tmp.png"
    fig.savefig(tmp, dpi=100)
    plt.close(fig)
    os.replace(tmp, png_out)


ALL_PLOTS = (
    ("joints.png", plot_joints),
    ("tracking_error.png", plot_tracking_error),
    ("tube.png", plot_tube),
    ("voltage.png", plot_voltage),
    ("clearance.png", plot_clearance),
    ("gains.png", plot_gains),
)


def write_all(run, out_dir, cspace_dir=None):
    """Every plot of the run into out_dir; returns the file names written."""
    os.makedirs(out_dir, exist_ok=True)
    written = []
    for name, fn in (ALL_PLOTS if run.has_motion else ()):
        fn(run, os.path.join(out_dir, name))
        written.append(name)
    if cspace_dir:
        meta, blocked = read_cspace(cspace_dir)
        plot_cspace_projections(meta, blocked, os.path.join(out_dir, "cspace_projections.png"))
        written.append("cspace_projections.png")
    return written


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("run_dir")
    ap.add_argument("out_dir")
    ap.add_argument("--cspace", help="directory with cspace.json (from arm_cspace)")
    args = ap.parse_args()
    try:
        run = Run(args.run_dir)
        for name in write_all(run, args.out_dir, args.cspace):
            print(os.path.join(args.out_dir, name))
    except RunDirError as e:
        print("plots.py: %s" % e, file=sys.stderr)
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())
