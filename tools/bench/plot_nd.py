#!/usr/bin/env python3
"""Figure of the Appendix-B experiment (docs/ndof.md), after thesis Fig. B-26.

    python3 tools/bench/plot_nd.py docs/data/bench_nd.json docs/img/bench_nd.png

(a) every run's planning time against the dimension, A* and Dijkstra;
(b) the mean per dimension, split into hull building, occupancy and search,
    with the thesis's reported trend beside it;
(c) Qhull on one Table B-3 object: facets of the hull of 100 points and
    seconds per hull.

The thesis gives its times in words only ("on the order of seconds" for 2
to 6 DoF, "increases exponentially" after); its numbers are in Fig. B-26
alone, so the thesis is drawn as that band and that statement, not as
points.
"""
import json
import sys
from collections import defaultdict

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402


def by_dim(records, config):
    out = defaultdict(list)
    for r in records:
        if r["config"] == config:
            out[r["dim"]].append(r)
    return dict(sorted(out.items()))


def main():
    if len(sys.argv) != 3:
        sys.exit("usage: plot_nd.py BENCH_ND.json OUT.png")
    doc = json.load(open(sys.argv[1]))
    recs = doc["records"]
    par = doc["parameters"]
    astar = by_dim(recs, "astar")
    dijk = by_dim(recs, "dijkstra")

    fig, ax = plt.subplots(1, 3, figsize=(16, 5.2))

    # (a) every run
    for runs, label, mk, col, dx in ((astar, "A* (this planner)", "o", "tab:blue", -0.08),
                                     (dijk, "Dijkstra (this planner)", "s", "tab:red", 0.08)):
        xs, ys, sx, sy = [], [], [], []
        for d, rs in runs.items():
            for r in rs:
                (sx if r["status"] == "timeout" else xs).append(d + dx)
                (sy if r["status"] == "timeout" else ys).append(r["total_s"])
        ax[0].scatter(xs, ys, marker=mk, s=18, color=col, label=label, alpha=0.7)
        if sx:
            ax[0].scatter(sx, sy, marker="x", s=40, color=col, label=f"{label.split()[0]} stopped at "
                          f"{par['dijkstra_cap']:,} settled nodes")
    ax[0].set_yscale("log")
    ax[0].set_xlabel("dimensions (DoF)")
    ax[0].set_ylabel("planning time per run, s (wall)")
    ax[0].set_title(f"(a) {par['runs']} seeded runs per dimension")
    ax[0].grid(True, which="both", alpha=0.3)
    ax[0].legend(fontsize=8, loc="upper left")

    # (b) means, phases, and the thesis's trend
    dims = list(astar)
    mean = lambda rs, k: sum(r[k] for r in rs) / len(rs)  # noqa: E731
    hull = [mean(astar[d], "hull_s") for d in dims]
    occ = [mean(astar[d], "occupancy_s") for d in dims]
    srch = [mean(astar[d], "search_s") for d in dims]
    tot = [mean(astar[d], "total_s") for d in dims]
    mx = [max(r["total_s"] for r in astar[d]) for d in dims]
    cpu = [mean(astar[d], "child_cpu_s") for d in dims]
    ax[1].plot(dims, tot, "o-", color="tab:blue", label="A* total, mean (wall)")
    ax[1].plot(dims, mx, "v--", color="tab:blue", alpha=0.6, label="A* total, max (wall)")
    ax[1].plot(dims, cpu, "o:", color="tab:cyan", label="A* process CPU, mean")
    shown = lambda v: [x if x >= 1e-6 else float("nan") for x in v]  # noqa: E731  (log axis)
    ax[1].plot(dims, hull, "^-", color="tab:green", ms=4, lw=1, label="hull building (setup + Qhull)")
    ax[1].plot(dims, shown(occ), "d-", color="tab:olive", ms=4, lw=1, label="exact occupancy tests (< 1 us: not drawn)")
    ax[1].plot(dims, srch, "x-", color="tab:purple", ms=4, lw=1, label="search")
    dd = [d for d in dijk if all(r["status"] == "solved" for r in dijk[d])]
    if dd:
        ax[1].plot(dd, [mean(dijk[d], "total_s") for d in dd], "s-", color="tab:red", label="Dijkstra total, mean")
    ax[1].fill_between([2, 6], 1, 10, color="0.6", alpha=0.25, lw=0)
    ax[1].text(4, 3.2, 'thesis (MATLAB), text: "on the order\nof seconds" for 2 to 6 DoF', ha="center", fontsize=8)
    ax[1].annotate('thesis: "increases exponentially";\n7-9 DoF values only in Fig. B-26,\nnot in the text',
                   xy=(8, 10), xytext=(6.3, 30), fontsize=8, arrowprops=dict(arrowstyle="->", color="0.4"))
    ax[1].axhline(1.0, color="0.3", lw=0.6, ls=":")
    ax[1].set_yscale("log")
    ax[1].set_ylim(1e-6, 300)
    ax[1].set_xlabel("dimensions (DoF)")
    ax[1].set_ylabel("s")
    ax[1].set_title("(b) mean per dimension, and the thesis")
    ax[1].grid(True, which="both", alpha=0.3)
    ax[1].legend(fontsize=7, loc="lower right")

    # (c) Qhull facets
    fac = doc.get("facets", [])
    if fac:
        fd = [f["dim"] for f in fac]
        ax[2].plot(fd, [f["facets_mean"] for f in fac], "o-", color="tab:brown", label="facets of the hull of 100 points")
        g = [f for f in fac if f["grown_halfspaces_mean"] > 0]
        ax[2].plot([f["dim"] for f in g], [f["grown_halfspaces_mean"] for f in g], "s--", color="tab:orange",
                   label="half-spaces of the grown hull (step/2)")
        ax[2].set_yscale("log")
        ax[2].set_ylabel("count")
        ax2 = ax[2].twinx()
        ax2.plot(fd, [f["s_per_hull"] for f in fac], "^:", color="k", label="Qhull s per hull (right)")
        ax2.set_yscale("log")
        ax2.set_ylabel("s per hull")
        h1, l1 = ax[2].get_legend_handles_labels()
        h2, l2 = ax2.get_legend_handles_labels()
        ax[2].legend(h1 + h2, l1 + l2, fontsize=8, loc="upper left")
        ax[2].set_xlabel("dimensions")
        ax[2].set_title("(c) Qhull on one Table B-3 object")
        ax[2].grid(True, which="both", alpha=0.3)

    fig.suptitle(f"Thesis Table B-3: {par['objects']} objects x {par['points']} points, spread {par['spread']}, "
                 f"range {par['range']}, step {par['step']} ({par['nodes_per_axis']} nodes per axis), corner to corner",
                 fontsize=10)
    fig.tight_layout()
    fig.savefig(sys.argv[2], dpi=110)
    print("written", sys.argv[2])


if __name__ == "__main__":
    main()
