#!/usr/bin/env python3
"""Checks of build/bin/arm_report on fabricated run directories
(make_synthetic_run.py follows the run-directory contract of docs/runs.md):
every image and plot the page links exists and is a non-empty PNG/GIF, the
summary shows pass/fail, a run directory missing a file or holding a bad
value is refused with the file named and nothing written, and the index links
every run.  Run by tests/tools/test_report.sh.
"""
import os
import re
import shutil
import sys
from html.parser import HTMLParser

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from checklib import run_checks, sh, tool  # noqa: E402

HERE = os.path.dirname(os.path.abspath(__file__))
FAST = ["--frames", "4", "--draft"]


def synthetic(tmp, name="run", *args):
    d = os.path.join(tmp, name)
    sh([sys.executable, os.path.join(HERE, "make_synthetic_run.py"), d, "--rate", "50", "--name", name] + list(args))
    return d


class Links(HTMLParser):
    def __init__(self):
        super().__init__()
        self.srcs, self.hrefs = [], []

    def handle_starttag(self, tag, attrs):
        a = dict(attrs)
        if tag == "img" and "src" in a:
            self.srcs.append(a["src"])
        if tag == "a" and "href" in a:
            self.hrefs.append(a["href"])


def links_of(html_path):
    p = Links()
    with open(html_path) as f:
        p.feed(f.read())
    return p


def is_image(path):
    with open(path, "rb") as f:
        head = f.read(8)
    return head.startswith(b"\x89PNG\r\n\x1a\n") or head.startswith(b"GIF89a") or head.startswith(b"GIF87a")


def test_report_links_only_existing_non_empty_images(tmp):
    run = synthetic(tmp)
    _, out, _ = sh([tool("arm_report"), run] + FAST, env={"DISPLAY": None})
    page = os.path.join(run, "report.html")
    assert page in out, "arm_report did not print the report's path: %s" % out
    links = links_of(page)
    # The renders (3 views), the animation, the C-space views and the 5 plots.
    want = {"iso.png", "top.png", "side.png", "animation.gif", "cspace_3d.png", "cspace_zoom.png",
            "cspace_projections.png",
            "joints.png", "tracking_error.png", "tube.png", "voltage.png", "clearance.png", "gains.png"}
    got = {os.path.basename(s) for s in links.srcs}
    assert want <= got, "report lacks %s" % sorted(want - got)
    for ref in set(links.srcs) | {h for h in links.hrefs if not h.startswith(("http", "#"))}:
        p = os.path.join(run, ref)
        assert os.path.isfile(p), "linked file missing: %s" % ref
        assert os.path.getsize(p) > 0, "linked file empty: %s" % ref
        if ref.endswith((".png", ".gif")):
            assert is_image(p), "%s is not a PNG/GIF" % ref
    # No temporary directory left behind.
    assert not [n for n in os.listdir(run) if n.startswith(".report.tmp")]


def test_summary_shows_pass_and_the_reproducing_command(tmp):
    run = synthetic(tmp)
    sh([tool("arm_report"), run, "--no-animation", "--no-cspace", "--draft"])
    with open(os.path.join(run, "report.html")) as f:
        html = f.read()
    assert 'class="badge pass">PASS<' in html
    assert "tests/tools/make_synthetic_run.py" in html, "the command from result.json is not shown"
    assert "scenario.json" in html and "thesis scenario 1" in html, "the scenario is not shown"
    assert re.search(r"min(imum)? clearance</th><td class=\"v ok\">", html), "clearance row not marked ok"


def test_failed_run_is_marked_fail_with_its_error(tmp):
    run = synthetic(tmp, "short", "--duration", "3")  # ends before the goal
    sh([tool("arm_report"), run, "--no-animation", "--no-cspace", "--draft"])
    with open(os.path.join(run, "report.html")) as f:
        html = f.read()
    assert 'class="badge fail">FAIL<' in html
    assert "goal not reached" in html, "result.json's error is not shown"
    assert re.search(r"reached goal</th><td class=\"v bad\">no<", html), "reached_goal row not marked bad"


def test_goal_reached_outside_the_tube_is_marked_fail(tmp):
    run = synthetic(tmp, "breach", "--tube-breach")
    sh([tool("arm_report"), run, "--no-animation", "--no-cspace", "--draft"])
    with open(os.path.join(run, "report.html")) as f:
        html = f.read()
    assert re.search(r"reached goal</th><td class=\"v ok\">yes<", html), "the goal was reached"
    assert 'class="badge fail">FAIL<' in html, "a run that left the tube must not pass"
    assert re.search(r"outside the certified tube \(independent check\)</th><td class=\"v bad\">[1-9]", html), \
        "tube row not marked bad"
    assert "tube.png" in html


def test_run_without_a_path_reports_no_path_with_the_cspace_map(tmp):
    run = synthetic(tmp, "nopath", "--no-path")
    sh([tool("arm_report"), run] + FAST)
    page = os.path.join(run, "report.html")
    with open(page) as f:
        html = f.read()
    assert 'class="badge no_path">NO PATH<' in html
    assert "No motion was recorded" in html
    srcs = {os.path.basename(s) for s in links_of(page).srcs}
    assert {"iso.png", "cspace_3d.png", "cspace_projections.png"} <= srcs, srcs
    assert "joints.png" not in srcs and "animation.gif" not in srcs
    for s in links_of(page).srcs:
        assert os.path.getsize(os.path.join(run, s)) > 0


def test_missing_file_is_refused_naming_it_and_nothing_is_written(tmp):
    for missing in ("telemetry.csv", "trajectory.csv", "scenario.json", "result.json", "waypoints.csv"):
        run = synthetic(tmp, "m_" + missing.split(".")[0], "--omit", missing)
        rc, out, err = sh([tool("arm_report"), run] + FAST, expect_ok=False)
        assert rc != 0, "arm_report accepted a run without %s" % missing
        assert missing in err and "missing" in err, "error does not name %s: %s" % (missing, err)
        assert not os.path.exists(os.path.join(run, "report.html")), "report.html written for a bad run"
        assert not os.path.exists(os.path.join(run, "report")), "report/ written for a bad run"


def test_bad_value_is_refused_with_file_line_and_column(tmp):
    run = synthetic(tmp)
    path = os.path.join(run, "trajectory.csv")
    with open(path) as f:
        lines = f.readlines()
    cells = lines[3].split(",")
    cells[6] = "abc"  # meas_sigma_deg on line 4
    lines[3] = ",".join(cells)
    with open(path, "w") as f:
        f.writelines(lines)
    rc, _, err = sh([tool("arm_report"), run] + FAST, expect_ok=False)
    assert rc != 0
    assert "trajectory.csv:4" in err and "meas_sigma_deg" in err and "abc" in err, err
    assert not os.path.exists(os.path.join(run, "report.html"))


def test_a_new_report_replaces_the_old_one_whole(tmp):
    run = synthetic(tmp)
    sh([tool("arm_report"), run, "--no-cspace"] + FAST)
    stale = os.path.join(run, "report", "stale.png")
    with open(stale, "wb") as f:
        f.write(b"x")
    sh([tool("arm_report"), run, "--no-cspace", "--no-animation", "--draft"])
    assert not os.path.exists(stale), "files of the previous report survived"
    assert not os.path.exists(os.path.join(run, "report", "animation.gif"))
    assert "animation.gif" not in open(os.path.join(run, "report.html")).read()


def test_index_links_every_run_with_its_verdict(tmp):
    runs = os.path.join(tmp, "runs")
    os.makedirs(runs)
    good = synthetic(runs, "good")
    bad = synthetic(runs, "bad", "--duration", "3")
    sh([tool("arm_report"), good, "--no-cspace", "--no-animation", "--draft"])
    _, out, _ = sh([tool("arm_report"), "--index", runs])
    index = os.path.join(runs, "index.html")
    assert index in out
    with open(index) as f:
        html = f.read()
    assert "1 / 2 pass" in html
    assert html.count('class="badge pass">PASS<') == 1 and html.count('class="badge fail">FAIL<') == 1
    links = links_of(index)
    assert "good/report.html" in links.hrefs
    assert "bad" in html and "no report yet" in html
    for ref in links.srcs + [h for h in links.hrefs]:
        assert os.path.isfile(os.path.join(runs, ref)), "index links a missing file: %s" % ref
    shutil.rmtree(bad)
    rc, _, err = sh([tool("arm_report"), "--index", os.path.join(tmp, "empty_dir_that_is_missing")], expect_ok=False)
    assert rc != 0 and "empty_dir_that_is_missing" in err


def test_plots_script_runs_standalone_without_a_display(tmp):
    run = synthetic(tmp)
    out = os.path.join(tmp, "plots")
    _, stdout, _ = sh([sys.executable, os.path.join(HERE, "..", "..", "tools", "report", "plots.py"), run, out],
                      env={"DISPLAY": None, "MPLBACKEND": None})
    names = sorted(os.listdir(out))
    assert names == sorted(["clearance.png", "gains.png", "joints.png", "tracking_error.png", "tube.png",
                            "voltage.png"]), names
    for n in names:
        assert is_image(os.path.join(out, n)) and os.path.getsize(os.path.join(out, n)) > 10000


if __name__ == "__main__":
    run_checks([
        test_report_links_only_existing_non_empty_images,
        test_summary_shows_pass_and_the_reproducing_command,
        test_failed_run_is_marked_fail_with_its_error,
        test_run_without_a_path_reports_no_path_with_the_cspace_map,
        test_missing_file_is_refused_naming_it_and_nothing_is_written,
        test_bad_value_is_refused_with_file_line_and_column,
        test_a_new_report_replaces_the_old_one_whole,
        test_index_links_every_run_with_its_verdict,
        test_goal_reached_outside_the_tube_is_marked_fail,
        test_plots_script_runs_standalone_without_a_display,
    ])
