"""arm_campaign_report DIR [--baseline DIR]: DIR/report.html for an arm_campaign run.

Reads DIR/campaign.json (counts, quantiles, failing runs), DIR/results.jsonl
(one record per scene) and DIR/timings.json[l] (wall-clock figures), draws
histograms with matplotlib and writes DIR/report.html (pictures embedded, one
self-contained file, written atomically).  With --baseline the counts and
quantiles of an earlier campaign are shown side by side (before / after) and
the same table is printed on stdout.  Failing runs are linked to
runs/NAME/report.html, which `arm_campaign --out DIR --render-run I` (or
`make campaign-runs CAMPAIGN=DIR`) renders on demand.
"""
import argparse
import base64
import html
import io
import json
import os
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402


class CampaignError(Exception):
    pass


def load_json(path):
    try:
        with open(path) as f:
            return json.load(f)
    except (OSError, ValueError) as e:
        raise CampaignError("%s: %s" % (path, e))


def load_lines(path):
    out = []
    try:
        with open(path) as f:
            for n, line in enumerate(f, 1):
                if line.strip():
                    try:
                        out.append(json.loads(line))
                    except ValueError as e:
                        raise CampaignError("%s:%d: %s" % (path, n, e))
    except OSError as e:
        raise CampaignError("%s: %s" % (path, e))
    return out


class Campaign:
    def __init__(self, d):
        self.dir = d
        self.verdict = load_json(os.path.join(d, "campaign.json"))
        self.records = load_lines(os.path.join(d, "results.jsonl"))
        tj = os.path.join(d, "timings.json")
        self.timing_q = load_json(tj) if os.path.exists(tj) else {}
        tl = os.path.join(d, "timings.jsonl")
        self.timings = load_lines(tl) if os.path.exists(tl) else []


QUANTITIES = [  # (key, where, label)
    ("min_clearance_m", "quantiles", "minimum clearance (m)"),
    ("max_tracking_error_deg", "quantiles", "max tracking error (deg)"),
    ("path_length_rad", "quantiles", "path length (rad)"),
    ("time_to_goal_s", "quantiles", "time to goal (s, sim)"),
    ("plan_time_ms", "timing", "plan time (ms, wall)"),
    ("real_time_factor", "timing", "real-time factor"),
]


def values(c, key):
    if key == "time_to_goal_s":
        return [r["sim_time_s"] for r in c.records if r.get("reached_goal")]
    if key == "path_length_rad":
        return [r[key] for r in c.records if r.get("plan_status") == "solved"]
    if key in ("plan_time_ms", "real_time_factor"):
        return [t[key] for t in c.timings if t.get(key, 0) > 0 or key == "plan_time_ms"]
    return [r[key] for r in c.records if key in r]


def quantile(c, key, where):
    src = c.verdict.get("quantiles", {}) if where == "quantiles" else c.timing_q
    return src.get(key)


def histogram(c, base, key, label):
    fig, ax = plt.subplots(figsize=(4.2, 2.8), dpi=90)
    v = values(c, key)
    if v:
        ax.hist(v, bins=min(40, max(5, len(v) // 4)), color="#4878a8", alpha=0.8, label="this campaign")
    if base is not None:
        b = values(base, key)
        if b:
            ax.hist(b, bins=min(40, max(5, len(b) // 4)), histtype="step", color="#c04040", label="baseline")
            ax.legend(fontsize=7)
    ax.set_xlabel(label)
    ax.set_ylabel("runs")
    fig.tight_layout()
    buf = io.BytesIO()
    fig.savefig(buf, format="png")
    plt.close(fig)
    return base64.b64encode(buf.getvalue()).decode()


def fmt(x):
    if x is None:
        return "-"
    if isinstance(x, float):
        return "%.6g" % x
    return str(x)


def count_rows(c):
    k = c.verdict["counts"]
    rows = [(name, k.get(name)) for name in
            ("scenes", "solved", "no_path", "reached_goal", "collisions", "tube_breaches", "timeouts", "errors")]
    for reason, n in sorted(k.get("refused", {}).items()):
        rows.append(("refused: " + reason, n))
    return rows


def comparison(c, base):
    """Rows (name, before, after) of counts and p50/p95 of every quantity."""
    rows = []
    before = dict(count_rows(base))
    after = dict(count_rows(c))
    for name in list(dict.fromkeys(list(before) + list(after))):
        rows.append((name, before.get(name, 0), after.get(name, 0)))
    for key, where, label in QUANTITIES:
        qb, qa = quantile(base, key, where), quantile(c, key, where)
        for p in ("p50", "p95"):
            rows.append(("%s %s" % (label, p), (qb or {}).get(p), (qa or {}).get(p)))
    return rows


def build(d, baseline=None):
    c = Campaign(d)
    base = Campaign(baseline) if baseline else None
    v = c.verdict
    s = v["settings"]
    parts = ["<!DOCTYPE html><html><head><meta charset='utf-8'><title>campaign %s</title>"
             "<style>body{font-family:sans-serif;margin:2em}table{border-collapse:collapse}"
             "td,th{border:1px solid #bbb;padding:2px 8px;text-align:right}"
             ".bad{color:#b00;font-weight:bold}.ok{color:#070;font-weight:bold}</style></head><body>"
             % html.escape(os.path.basename(os.path.abspath(d)))]
    verdict_cls = "bad" if v["verdict"] == "collision" else "ok"
    parts.append("<h1>Campaign: %d scenes, seed %d</h1><p class='%s'>verdict: %s</p>"
                 % (s["scenes"], s["seed"], verdict_cls, html.escape(v["verdict"])))
    parts.append("<h2>Counts</h2><table><tr><th>what</th><th>runs</th></tr>")
    for name, n in count_rows(c):
        parts.append("<tr><td style='text-align:left'>%s</td><td>%s</td></tr>"
                     % (html.escape(name), "not measured" if n is None else n))
    parts.append("</table>")
    parts.append("<h2>Quantiles</h2><table><tr><th>quantity</th><th>min</th><th>p05</th><th>p50</th>"
                 "<th>p95</th><th>max</th><th>mean</th><th>n</th></tr>")
    for key, where, label in QUANTITIES:
        q = quantile(c, key, where) or {}
        parts.append("<tr><td style='text-align:left'>%s</td>%s</tr>" % (
            html.escape(label), "".join("<td>%s</td>" % fmt(q.get(p)) for p in
                                        ("min", "p05", "p50", "p95", "max", "mean", "n"))))
    parts.append("</table><p>Wall-clock figures (plan time, real-time factor) come from timings.json; "
                 "they are not part of the compared files.</p>")
    if base is not None:
        parts.append("<h2>Before / after</h2><p>baseline: %s</p><table><tr><th>what</th><th>before</th>"
                     "<th>after</th></tr>" % html.escape(baseline))
        for name, b, a in comparison(c, base):
            parts.append("<tr><td style='text-align:left'>%s</td><td>%s</td><td>%s</td></tr>"
                         % (html.escape(name), fmt(b), fmt(a)))
        parts.append("</table>")
    parts.append("<h2>Histograms</h2>")
    for key, _, label in QUANTITIES:
        parts.append("<img alt='%s' src='data:image/png;base64,%s'>" % (html.escape(label),
                                                                      histogram(c, base, key, label)))
    fails = v.get("failing_runs", [])
    parts.append("<h2>Failing runs (%d)</h2>" % len(fails))
    if fails:
        parts.append("<p>Reports are rendered on demand: <code>arm_campaign --out %s --render-run I</code> "
                     "for one, <code>make campaign-runs CAMPAIGN=%s</code> for all.</p><table><tr><th>scene</th>"
                     "<th>status</th><th>collision</th><th>report</th></tr>" % (html.escape(d), html.escape(d)))
        for f in fails:
            link = "runs/%s/report.html" % f["name"]
            have = os.path.exists(os.path.join(d, link))
            parts.append("<tr><td>%d</td><td>%s</td><td class='%s'>%s</td><td><a href='%s'>%s</a>%s</td></tr>" % (
                f["index"], html.escape(f["status"]), "bad" if f["collision"] else "", "yes" if f["collision"]
                else "no", html.escape(link), html.escape(f["name"]), "" if have else " (not rendered yet)"))
        parts.append("</table>")
    parts.append("</body></html>\n")
    out = os.path.join(d, "report.html")
    tmp = out + ".tmp"
    with open(tmp, "w") as f:
        f.write("".join(parts))
    os.replace(tmp, out)
    if base is not None:
        print("%-40s %14s %14s" % ("", "before", "after"))
        for name, b, a in comparison(c, base):
            print("%-40s %14s %14s" % (name, fmt(b), fmt(a)))
    return out


def main(argv, bin_dirs=()):
    ap = argparse.ArgumentParser(prog="arm_campaign_report", description=__doc__,
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("dir", metavar="DIR")
    ap.add_argument("--baseline", metavar="DIR", help="an earlier campaign to compare with")
    ap.add_argument("--failing", action="store_true", help="print the failing scene indices, one a line, and exit")
    args = ap.parse_args(argv)
    try:
        if args.failing:
            for f in load_json(os.path.join(args.dir, "campaign.json")).get("failing_runs", []):
                print(f["index"])
            return 0
        build(args.dir, args.baseline)
    except (CampaignError, KeyError) as e:
        print("arm_campaign_report: %s" % e, file=sys.stderr)
        return 1
    return 0
