"""arm_report: one HTML page per run directory, and an index of many runs.

    arm_report RUN_DIR [RUN_DIR ...] [--frames N] [--no-cspace] [--no-animation]
    arm_report --index DIR [DIR ...] [-o FILE]

For each run it writes RUN_DIR/report.html and RUN_DIR/report/*.png|gif:
3-D renders (arm_render, OSMesa), an animation, C-space views (arm_cspace
rebuilds the planner's map from the scenario), and plots (plots.py).  The run
directory is checked completely first; a missing or malformed file stops the
report with a message naming it, and nothing is written.  Everything is built
in a temporary directory and moved into place at the end, so a report is never
half-written.

--index writes one page linking the reports of every run found: a DIR is a
run directory or a directory of run directories (such as runs/).
"""
import argparse
import html
import json
import os
import shutil
import subprocess
import sys
import time

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import plots  # noqa: E402
from rundir import REQUIRED_FILES, Run, RunDirError, repo_root  # noqa: E402

RENDER_SIZE = "1280x720"
ANIM_SIZE = "640x360"
# --draft: small, un-antialiased pictures and low-resolution plots, for tests
# and quick looks; the layout and every file are the same.
DRAFT_RENDER = ["--size", "480x270", "--ss", "1"]
DRAFT_ANIM = ["--size", "320x180", "--ss", "1"]


class ToolError(Exception):
    pass


def find_tool(name, bin_dirs):
    """A built program: next to arm_report (build/bin when installed), then
    $ARMSIL_BUILD/bin, or ROOT/build/bin when ARMSIL_BUILD is unset.  Never
    the normal build's when ARMSIL_BUILD names another tree: a program
    missing from the sanitizer tree must fail, not run unsanitized."""
    dirs = list(bin_dirs)
    if os.environ.get("ARMSIL_BUILD"):
        dirs.append(os.path.join(os.environ["ARMSIL_BUILD"], "bin"))
    else:
        dirs.append(os.path.join(repo_root(), "build", "bin"))
    for d in dirs:
        p = os.path.join(d, name)
        if os.path.isfile(p) and os.access(p, os.X_OK):
            return p
    raise ToolError("%s not found in %s (build it: make build/bin/%s)" % (name, ", ".join(dirs), name))


def start(cmd):
    env = dict(os.environ)
    env.pop("DISPLAY", None)  # offscreen only: never try an X server
    return cmd, subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, env=env)


def finish(job):
    cmd, p = job
    out, err = p.communicate()
    if p.returncode != 0:
        raise ToolError("%s failed (exit %d): %s" % (os.path.basename(cmd[0]), p.returncode,
                                                    err.decode(errors="replace").strip()))
    return out.decode(errors="replace")


def make_gif(frames_dir, out_path, fps):
    """Assemble the PNG frames into an animated GIF with Pillow (a matplotlib
    dependency, so always present where the plots work)."""
    from PIL import Image

    names = sorted(n for n in os.listdir(frames_dir) if n.startswith("frame_") and n.endswith(".png"))
    if not names:
        raise ToolError("%s: no frames rendered" % frames_dir)
    frames = []
    for n in names:
        with Image.open(os.path.join(frames_dir, n)) as im:
            frames.append(im.convert("RGB"))
    # One shared adaptive palette (from the last frame, which shows the whole
    # path) keeps the GIF small and stops colours flickering between frames.
    pal = frames[-1].quantize(colors=255, method=Image.Quantize.MEDIANCUT)
    q = [f.quantize(palette=pal, dither=Image.Dither.NONE) for f in frames]
    durations = [int(1000 / fps)] * len(q)
    durations[-1] = 1500  # hold the final pose
    q[0].save(out_path, save_all=True, append_images=q[1:], duration=durations, loop=0, optimize=False)


def thumbnail(src, dst, width=400):
    from PIL import Image

    with Image.open(src) as im:
        h = int(round(im.height * width / im.width))
        im.convert("RGB").resize((width, h), Image.Resampling.LANCZOS).save(dst, optimize=True)


# ---- HTML ----------------------------------------------------------------

CSS = """
:root { --ok:#2b8a3e; --bad:#c92a2a; --ink:#212529; --mute:#6c757d; --line:#e9ecef; }
* { box-sizing: border-box; }
body { font: 15px/1.5 -apple-system, "Segoe UI", Roboto, "DejaVu Sans", sans-serif; color: var(--ink);
       margin: 0; background: #f6f7f9; }
main { max-width: 1320px; margin: 0 auto; padding: 24px 28px 60px; }
header { display: flex; align-items: center; gap: 18px; flex-wrap: wrap; }
h1 { font-size: 26px; margin: 0; }
h2 { font-size: 19px; margin: 34px 0 10px; padding-bottom: 4px; border-bottom: 1px solid var(--line); }
.badge { font-weight: 700; font-size: 18px; padding: 4px 16px; border-radius: 6px; color: white; }
.pass { background: var(--ok); } .fail { background: var(--bad); } .no_path { background: #e67700; }
.sub { color: var(--mute); margin: 4px 0 0; }
.desc { max-width: 980px; margin: 8px 0 16px; }
details summary { cursor: pointer; color: var(--mute); margin-top: 8px; }
.card { background: white; border: 1px solid var(--line); border-radius: 8px; padding: 14px; }
table.summary { border-collapse: collapse; width: 100%; }
table.summary td, table.summary th { padding: 5px 10px; border-bottom: 1px solid var(--line); text-align: left; }
table.summary td.v { font-variant-numeric: tabular-nums; }
td.ok::before { content: "\\2714  "; color: var(--ok); }
td.bad { color: var(--bad); font-weight: 600; } td.bad::before { content: "\\2718  "; }
.grid2 { display: grid; grid-template-columns: 1fr 1fr; gap: 14px; }
.grid3 { display: grid; grid-template-columns: 2fr 1fr; gap: 14px; align-items: start; }
img { max-width: 100%; height: auto; display: block; border-radius: 4px; }
figure { margin: 0; } figcaption { color: var(--mute); font-size: 13px; margin-top: 6px; }
pre { background: #1f2328; color: #e6edf3; padding: 12px 14px; border-radius: 6px; overflow-x: auto;
      font-size: 13px; }
.error { background: #fff5f5; border: 1px solid #ffc9c9; color: var(--bad); padding: 10px 14px; border-radius: 6px; }
.legend span { display: inline-flex; align-items: center; margin-right: 16px; font-size: 13px; }
.legend i { display: inline-block; width: 22px; height: 6px; border-radius: 3px; margin-right: 6px; }
table.index { border-collapse: collapse; width: 100%; background: white; }
table.index td, table.index th { padding: 8px 10px; border-bottom: 1px solid var(--line); text-align: left;
      vertical-align: middle; }
table.index img { width: 220px; }
a { color: #1c7ed6; }
"""

LEGEND = (
    ("#e8704a", "obstacle"), ("#2f6db5", "arm (links as capsules of the link radius)"),
    ("#343a40", "planned tip path (dashed), waypoints"), ("#d6336c", "executed tip path"),
    ("#e599b7", "executed elbow path"), ("#2f9e44", "start"), ("#7048e8", "goal"),
)

BADGE = {"pass": "PASS", "fail": "FAIL", "no_path": "NO PATH"}

SUMMARY_FIELDS = (
    # key, label, unit, check(value, result) -> True ok / False bad / None neutral
    ("status", "status", "", lambda v, r: v == "reached_goal"),
    ("reached_goal", "reached goal", "", lambda v, r: v is True),
    ("collision", "collision (independent exact check)", "", lambda v, r: v is False),
    ("min_clearance_m", "minimum clearance", "mm", lambda v, r: v is not None and v > 0),
    ("waypoints_reached", "waypoints reached", "", lambda v, r: v == r.get("waypoints_total")),
    ("tube_breaches", "ticks outside the certified tube (independent check)", "",
     lambda v, r: v == 0),
    ("max_path_deviation_deg", "max deviation from the planned path, per joint", "deg", None),
    ("tube_deg", "certified tube, per joint", "deg", None),
    ("max_tracking_error_deg", "max tracking error", "deg", None),
    ("time_to_goal_s", "time to goal", "s", None),
    ("time_scaled_s", "time slowed by the tube", "s", None),
    ("tolerance_deg", "waypoint tolerance", "deg", None),
    ("shaping", "reference shaping", "", None),
    ("map_time_ms", "C-space map build time", "ms", None),
    ("plan_time_ms", "plan time", "ms", None),
    ("sim_time_s", "simulated time", "s", None),
    ("wall_time_s", "wall time", "s", None),
    ("real_time_factor", "real-time factor", "x", None),
    ("seed", "seed", "", None),
)


def esc(x):
    return html.escape(str(x), quote=True)


def fmt(v, unit=""):
    if isinstance(v, bool):
        return "yes" if v else "no"
    if isinstance(v, list) and v and all(isinstance(x, (int, float)) and not isinstance(x, bool) for x in v):
        return " / ".join(("%.4g" % x) for x in v) + (" " + unit if unit else "")
    if isinstance(v, float):
        if unit == "mm":
            return "%.1f mm" % (v * 1000.0)
        s = ("%.4g" % v) if abs(v) < 1e4 else ("%.0f" % v)
        return s + (" " + unit if unit else "")
    if v is None:
        return "&mdash;"
    return esc(v) + (" " + unit if unit and not isinstance(v, str) else "")


def summary_rows(result):
    """The headline fields as table rows, and every other field of
    result.json for the collapsible 'all fields' table."""
    rows, more = [], []
    seen = set()
    for key, label, unit, check in SUMMARY_FIELDS:
        if key not in result:
            continue
        seen.add(key)
        v = result[key]
        if key == "waypoints_reached" and "waypoints_total" in result:
            text = "%s of %s" % (esc(v), esc(result["waypoints_total"]))
            seen.add("waypoints_total")
        elif key == "min_clearance_m" and isinstance(v, (int, float)):
            text = "%.1f mm" % (float(v) * 1000.0)
            if isinstance(result.get("min_clearance_t_s"), (int, float)):
                text += " at %.2f s" % result["min_clearance_t_s"]
                seen.add("min_clearance_t_s")
        else:
            text = fmt(v, unit)
        cls = ""
        if check is not None:
            cls = "ok" if check(v, result) else "bad"
        rows.append('<tr><th>%s</th><td class="v %s">%s</td></tr>' % (esc(label), cls, text))
    for key in sorted(result):
        if key in seen or key in ("command", "scenario"):
            continue
        v = result[key]
        if isinstance(v, list) and all(isinstance(x, str) for x in v):
            text = "<br>".join(esc(x) for x in v) or "&mdash;"
        elif isinstance(v, (dict, list)):
            text = esc(json.dumps(v))
        else:
            text = fmt(v)
        more.append('<tr><th>%s</th><td class="v">%s</td></tr>' % (esc(key), text))
    return "\n".join(rows), "\n".join(more)


def figure(src, caption, alt=None):
    return '<figure><a href="%s"><img src="%s" alt="%s" loading="lazy"></a><figcaption>%s</figcaption></figure>' % (
        esc(src), esc(src), esc(alt or caption), caption)


def report_html(run, images, extras):
    r = run.result
    verdict = run.verdict()
    badge = '<span class="badge %s">%s</span>' % (verdict, BADGE[verdict])
    sub = []
    if "sim_time_s" in r:
        sub.append("%s s simulated" % fmt(r["sim_time_s"]))
    if "wall_time_s" in r:
        sub.append("%s s wall" % fmt(r["wall_time_s"]))
    if "real_time_factor" in r:
        sub.append("%s&times; real time" % fmt(r["real_time_factor"]))
    desc = run.scenario.get("description") if isinstance(run.scenario.get("description"), str) else ""
    out = ['<!DOCTYPE html><html lang="en"><head><meta charset="utf-8">',
           '<meta name="viewport" content="width=device-width, initial-scale=1">',
           "<title>%s &mdash; armsil run report</title><style>%s</style></head><body><main>" % (esc(run.name), CSS),
           "<header><h1>%s</h1>%s</header>" % (esc(run.name), badge),
           '<p class="sub">%s</p>' % " &middot; ".join(sub)]
    if desc:
        out.append('<p class="desc">%s</p>' % esc(desc))
    if r.get("error"):
        out.append('<p class="error"><b>error:</b> %s</p>' % esc(r["error"]))

    out.append('<div class="grid3"><div>')
    if "iso" in images:
        out.append(figure(images["iso"], "The run in 3-D: the arm at the end of the run, faint poses along the way, "
                          "planned (dashed) and executed tip and elbow paths."))
    head_rows, more_rows = summary_rows(r)
    out.append('</div><div class="card"><table class="summary">%s</table>' % head_rows)
    if more_rows:
        out.append('<details><summary>all fields of result.json</summary><table class="summary">%s</table>'
                   "</details>" % more_rows)
    out.append("</div></div>")
    out.append('<p class="legend">%s</p>' % "".join(
        '<span><i style="background:%s"></i>%s</span>' % (c, esc(t)) for c, t in LEGEND))

    views = [(k, cap) for k, cap in (("top", "Top view (orthographic, looking down)"),
                                      ("side", "Side view (orthographic, from -Y)")) if k in images]
    if views:
        out.append("<h2>Views</h2><div class=\"grid2\">%s</div>" % "".join(figure(images[k], c) for k, c in views))
    if "animation" in images:
        out.append("<h2>Animation</h2>%s" % figure(
            images["animation"], "The whole run, %d frames evenly spaced in simulated time; the executed path is "
            "drawn up to each frame." % extras.get("frames", 0)))

    if "cspace_3d" in images or "cspace_projections" in images:
        out.append("<h2>Configuration space</h2>")
        if "cspace_3d" in images:
            out.append(figure(images["cspace_3d"], "Blocked cells of the planner's map, rebuilt from the scenario "
                              "(%s), as translucent voxels, with the planned (dashed) and executed joint-space "
                              "paths. alpha wraps at &plusmn;180&deg;: a path leaving one face re-enters at the "
                              "opposite one." % esc(extras.get("cspace_note", ""))))
        if "cspace_zoom" in images:
            out.append(figure(images["cspace_zoom"], "The same map around the paths only, each axis stretched "
                              "to the same length; cut faces are left open so the obstacles' inner surfaces "
                              "show."))
        if "cspace_projections" in images:
            out.append(figure(images["cspace_projections"], "The map seen along each joint axis: shade = fraction "
                              "of cells blocked along the hidden joint, outline = blocked for some value of it."))

    out.append("<h2>Joints over time</h2>")
    if not run.has_motion:
        out.append('<p class="error">No motion was recorded (trajectory.csv / telemetry.csv have fewer than two '
                   'samples), so there are no time plots.</p>')
    for key, cap in (("joints", "Per joint: the commanded waypoint (steps), the shaped reference the PID tracks and "
                      "the measured angle. Dotted verticals mark waypoint switches."),
                     ("tracking_error", "Tracking error (reference minus measured) with the waypoint tolerance "
                      "band."),
                     ("tube", "The certificate: per joint, the true angle's deviation from the nearest point of "
                      "the planned polyline (in the tube's norm, the independent check of result.json) inside "
                      "the certified tube band e_ss + e_s; red dots: outside. Below: the firmware's speed scale "
                      "(1 = the profile's full speed)."),
                     ("voltage", "Motor voltage with the supply limits."),
                     ("clearance", "Clearance between the arm's capsules and the obstacles over time."),
                     ("gains", "PID gains in use, from the gain schedule.")):
        if key in images:
            out.append(figure(images[key], cap))

    out.append("<h2>Reproduce</h2>")
    if r.get("command"):
        out.append("<pre>%s</pre>" % esc(r["command"]))
    else:
        out.append('<p class="error">result.json has no "command" field</p>')
    out.append("<details><summary>scenario.json</summary><pre>%s</pre></details>" % esc(run.scenario_text))
    files = [f for f in REQUIRED_FILES + ("lcm.log",) if os.path.exists(run.file(f))]
    out.append("<p>Files: %s</p>" % " &middot; ".join('<a href="%s">%s</a>' % (esc(f), esc(f)) for f in files))
    out.append("</main></body></html>\n")
    return "\n".join(out)


# ---- one report ------------------------------------------------------------

def build_report(run_dir, bin_dirs, frames=40, cspace=True, animation=True, draft=False, log=print):
    t0 = time.monotonic()
    if draft:
        plots.DPI = 50
    run = Run(run_dir)  # validates everything before anything is written
    render = find_tool("arm_render", bin_dirs)
    cspace_tool = find_tool("arm_cspace", bin_dirs) if cspace else None

    final_dir = run.file("report")
    tmp = run.file(".report.tmp.%d" % os.getpid())
    shutil.rmtree(tmp, ignore_errors=True)
    os.makedirs(tmp)
    try:
        images, extras = {}, {}
        still = DRAFT_RENDER if draft else ["--size", RENDER_SIZE]
        # The hero picture with 3x3 supersampling; the orthographic views,
        # shown half-width on the page, with 2x2 (half the cost).
        jobs = [start([render, run.path, "--view", "iso", "--ghosts", "7",
                       "-o", os.path.join(tmp, "{view}.png")] + still),
                start([render, run.path, "--view", "top,side", "--ghosts", "7",
                       "-o", os.path.join(tmp, "{view}.png")] + (still if draft else still + ["--ss", "2"]))]
        animation = animation and run.has_motion
        if animation:
            anim = DRAFT_ANIM if draft else ["--size", ANIM_SIZE, "--ss", "2"]
            jobs.append(start([render, run.path, "--view", "iso", "--frames", os.path.join(tmp, "frames"),
                               "--count", str(frames)] + anim))
        cs_dir = os.path.join(tmp, "cspace")
        cs_job = None
        if cspace_tool:
            cs_job = start([cspace_tool, run.path, "--out", cs_dir])

        # Plots run here while the renderers work in their own processes.
        for name in plots.write_all(run, tmp):
            images[name[:-4]] = "report/" + name

        if cs_job:
            info = finish(cs_job).strip()
            extras["cspace_note"] = info.splitlines()[-1] if info else ""
            meta, blocked = plots.read_cspace(cs_dir)
            cs_jobs = []
            for tag, extra in (("cspace_3d", []), ("cspace_zoom", ["--cspace-zoom"])):
                cs_jobs.append((tag, start([render, "--cspace", cs_dir, "-o", os.path.join(tmp, tag + "_raw.png"),
                                            "--camera-json", os.path.join(tmp, tag + "_camera.json")]
                                           + still + extra)))
            plots.plot_cspace_projections(meta, blocked, os.path.join(tmp, "cspace_projections.png"))
            images["cspace_projections"] = "report/cspace_projections.png"
            for tag, job in cs_jobs:
                finish(job)
                raw, camj = os.path.join(tmp, tag + "_raw.png"), os.path.join(tmp, tag + "_camera.json")
                plots.label_cspace_render(raw, camj, meta, os.path.join(tmp, tag + ".png"))
                images[tag] = "report/%s.png" % tag
                os.remove(raw)
                os.remove(camj)
            shutil.rmtree(cs_dir)

        for job in jobs:
            finish(job)
        for v in ("iso", "top", "side"):
            images[v] = "report/%s.png" % v
        thumbnail(os.path.join(tmp, "iso.png"), os.path.join(tmp, "thumb.png"))
        if animation:
            make_gif(os.path.join(tmp, "frames"), os.path.join(tmp, "animation.gif"), fps=12)
            shutil.rmtree(os.path.join(tmp, "frames"))
            images["animation"] = "report/animation.gif"
            extras["frames"] = frames

        page = report_html(run, images, extras)
        # Every linked image must exist and be non-empty before the page is published.
        for rel in images.values():
            p = os.path.join(tmp, os.path.basename(rel))
            if not os.path.isfile(p) or os.path.getsize(p) == 0:
                raise ToolError("%s: was not produced" % p)
        shutil.rmtree(final_dir, ignore_errors=True)
        os.replace(tmp, final_dir)
        with open(run.file("report.html.tmp"), "w") as f:
            f.write(page)
        os.replace(run.file("report.html.tmp"), run.file("report.html"))
    except BaseException:
        shutil.rmtree(tmp, ignore_errors=True)
        raise
    log("arm_report: %s (%.1f s)" % (run.file("report.html"), time.monotonic() - t0))
    return run.file("report.html")


# ---- index -----------------------------------------------------------------

def find_runs(dirs):
    runs = []
    for d in dirs:
        if not os.path.isdir(d):
            raise RunDirError("%s: not a directory" % d)
        if os.path.exists(os.path.join(d, "result.json")):
            runs.append(os.path.abspath(d))
            continue
        for name in sorted(os.listdir(d)):
            sub = os.path.join(d, name)
            if os.path.isdir(sub) and os.path.exists(os.path.join(sub, "result.json")):
                runs.append(os.path.abspath(sub))
    return runs


def build_index(dirs, out_path=None, log=print):
    runs = find_runs(dirs)
    if not runs:
        raise RunDirError("no run directories (with result.json) under %s" % ", ".join(dirs))
    if out_path is None:
        base = os.path.abspath(dirs[0]) if len(dirs) == 1 and os.path.abspath(dirs[0]) not in runs \
            else os.path.commonpath([os.path.dirname(r) for r in runs])
        out_path = os.path.join(base, "index.html")
    base = os.path.dirname(os.path.abspath(out_path))
    rows = []
    n_pass = n_nopath = 0
    for rd in runs:
        try:
            with open(os.path.join(rd, "result.json")) as f:
                r = json.load(f)
        except (OSError, json.JSONDecodeError) as e:
            r = {"status": "unreadable result.json: %s" % e}
        passed = (r.get("status") == "reached_goal" and r.get("reached_goal") is True and r.get("collision") is False
                  and isinstance(r.get("min_clearance_m"), (int, float)) and r["min_clearance_m"] > 0
                  and r.get("waypoints_reached", 0) == r.get("waypoints_total", 0))
        verdict = "pass" if passed else ("no_path" if r.get("status") == "no_path" and r.get("collision") is not True
                                         else "fail")
        n_pass += passed
        n_nopath += verdict == "no_path"
        rel = os.path.relpath(rd, base)
        has_report = os.path.exists(os.path.join(rd, "report.html"))
        thumb = os.path.join(rd, "report", "thumb.png")
        link = '<a href="%s/report.html">%s</a>' % (esc(rel), esc(r.get("scenario") or os.path.basename(rd))) \
            if has_report else esc(r.get("scenario") or os.path.basename(rd)) + " <small>(no report yet)</small>"
        img = '<a href="%s/report.html"><img src="%s/report/thumb.png" alt=""></a>' % (esc(rel), esc(rel)) \
            if os.path.exists(thumb) else ""
        mc = r.get("min_clearance_m")
        rows.append("<tr><td>%s</td><td>%s</td><td><span class=\"badge %s\">%s</span></td><td>%s</td><td>%s</td>"
                    "<td>%s</td><td>%s</td><td>%s</td><td>%s</td></tr>" % (
                        img, link, verdict, BADGE[verdict], esc(r.get("status")),
                        "%.1f mm" % (mc * 1000) if isinstance(mc, (int, float)) else "&mdash;",
                        fmt(r.get("max_tracking_error_deg"), "deg"),
                        "%s / %s" % (esc(r.get("waypoints_reached", "?")), esc(r.get("waypoints_total", "?"))),
                        fmt(r.get("sim_time_s"), "s"), fmt(r.get("wall_time_s"), "s")))
    page = ['<!DOCTYPE html><html lang="en"><head><meta charset="utf-8"><title>armsil runs</title>',
            "<style>%s</style></head><body><main>" % CSS,
            "<header><h1>armsil runs</h1><span class=\"badge %s\">%d / %d pass</span>%s</header>" % (
                "pass" if n_pass + n_nopath == len(runs) else "fail", n_pass, len(runs),
                ' <span class="badge no_path">%d no path</span>' % n_nopath if n_nopath else ""),
            '<table class="index"><tr><th></th><th>scenario</th><th></th><th>status</th><th>min clearance</th>'
            "<th>max tracking error</th><th>waypoints</th><th>sim time</th><th>wall time</th></tr>",
            "\n".join(rows), "</table></main></body></html>\n"]
    tmp = out_path + ".tmp"
    with open(tmp, "w") as f:
        f.write("\n".join(page))
    os.replace(tmp, out_path)
    log("arm_report: %s (%d runs, %d pass)" % (out_path, len(runs), n_pass))
    return out_path


def main(argv, bin_dirs=()):
    ap = argparse.ArgumentParser(prog="arm_report", description=__doc__,
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("dirs", nargs="+", metavar="DIR")
    ap.add_argument("--index", action="store_true", help="write an index page of the runs under DIR...")
    ap.add_argument("-o", "--out", help="index page path (default DIR/index.html)")
    ap.add_argument("--frames", type=int, default=40, help="animation frames (default 40)")
    ap.add_argument("--no-cspace", action="store_true", help="skip the C-space views")
    ap.add_argument("--no-animation", action="store_true", help="skip the animation")
    ap.add_argument("--draft", action="store_true", help="small, fast pictures (tests, quick looks)")
    args = ap.parse_args(argv)
    if args.frames < 2:
        ap.error("--frames must be at least 2")
    try:
        if args.index:
            build_index(args.dirs, args.out)
        else:
            for d in args.dirs:
                build_report(d, bin_dirs, frames=args.frames, cspace=not args.no_cspace,
                             animation=not args.no_animation, draft=args.draft)
    except (RunDirError, ToolError) as e:
        print("arm_report: %s" % e, file=sys.stderr)
        return 1
    return 0
