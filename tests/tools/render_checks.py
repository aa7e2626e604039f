#!/usr/bin/env python3
"""Checks of build/bin/arm_render against scenes whose picture is known.

Positions are predicted with an independent pinhole projection
(checklib.project) and the arm's forward kinematics from arm_params.h, then
the PNG is read back and pixels are classified by colour: obstacle (coral),
arm (steel blue), neutral (background, ground, shadows).  Run by
tests/tools/test_render.sh.
"""
import json
import os
import sys

import numpy as np

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from checklib import classify, fk, load_rgb, project, run_checks, sh, tool  # noqa: E402

W, H = 320, 240
EYE, TARGET, UP, FOV = (0.3, -2.6, 0.6), (0.3, 0.0, 0.2), (0.0, 0.0, 1.0), 40.0
SPHERE_C, SPHERE_R = (0.55, 0.25, 0.30), 0.15
POSE = (180.0, 30.0, -40.0)  # arm reaching to -X, in the plane y = 0, seen side-on
NO_DISPLAY = {"DISPLAY": None}


def scenario(tmp, obstacles, name="scene"):
    path = os.path.join(tmp, name + ".json")
    doc = {
        "name": name,
        "obstacles": obstacles,
        "start": {"joints_deg": list(POSE)},
        "goal": {"joints_deg": [0.0, 30.0, -40.0]},
    }
    with open(path, "w") as f:
        json.dump(doc, f)
    return path


def sphere(c=SPHERE_C, r=SPHERE_R):
    return {"type": "sphere", "centre": list(c), "radius": r}


def render(tmp, scen, out="out.png", extra=(), env=NO_DISPLAY):
    path = os.path.join(tmp, out)
    cmd = [tool("arm_render"), scen, "-o", path, "--size", "%dx%d" % (W, H), "--ss", "2",
           "--eye", "%g,%g,%g" % EYE, "--target", "%g,%g,%g" % TARGET, "--up", "%g,%g,%g" % UP,
           "--fov", str(FOV)] + list(extra)
    sh(cmd, env=env)
    return load_rgb(path)


def px(point):
    x, y = project(EYE, TARGET, UP, FOV, W, H, point)
    return int(round(x)), int(round(y))


def projected_radius(c, r):
    # Half the distance between the projections of the two points r either
    # side of the centre across the view (right vector = x here).
    a = project(EYE, TARGET, UP, FOV, W, H, np.array(c) + [r, 0, 0])
    b = project(EYE, TARGET, UP, FOV, W, H, np.array(c) - [r, 0, 0])
    return abs(a[0] - b[0]) / 2


def test_render_has_requested_size_and_is_rgb(tmp):
    img = render(tmp, scenario(tmp, [sphere()]))
    assert img.shape == (H, W, 3), "got %s, expected (%d, %d, 3)" % (img.shape, H, W)


def test_sphere_centre_projects_onto_obstacle_colour(tmp):
    cls = classify(render(tmp, scenario(tmp, [sphere()]), extra=["--no-arm", "--no-markers"]))
    x, y = px(SPHERE_C)
    r = projected_radius(SPHERE_C, SPHERE_R)
    assert r > 10, "test camera too far: projected radius %.1f px" % r
    # Every pixel within half the projected radius of the centre is obstacle.
    yy, xx = np.mgrid[0:H, 0:W]
    inner = (xx - x) ** 2 + (yy - y) ** 2 <= (0.5 * r) ** 2
    frac = np.mean(cls[inner] == "O")
    assert frac > 0.97, "only %.0f %% of the sphere's inner disc is obstacle-coloured" % (100 * frac)
    # Just outside the silhouette (1.3 r away, to the right and above) it is not.
    for dx, dy in ((1.3 * r, 0), (0, -1.3 * r)):
        c = cls[int(round(y + dy)), int(round(x + dx))]
        assert c != "O", "obstacle colour outside the sphere at offset (%d, %d)" % (dx, dy)


def test_arm_colour_along_projected_links(tmp):
    cls = classify(render(tmp, scenario(tmp, [sphere()]), extra=["--pose", "%g,%g,%g" % POSE, "--no-markers"]))
    p0, p1, p2, pf = fk(POSE)
    misses = []
    n = 0
    for a, b in ((p1, p2), (p2, pf)):
        for s in np.linspace(0.15, 0.85, 15):
            x, y = px(a + s * (b - a))
            n += 1
            win = cls[max(0, y - 1):y + 2, max(0, x - 1):x + 2]
            if not (win == "A").any():
                misses.append((round(s, 2), x, y, cls[y, x]))
    assert not misses, "%d of %d link samples not arm-coloured: %s" % (len(misses), n, misses)
    # And the arm is where the links are, not everywhere: far from them, none.
    assert (cls[:, W * 3 // 4:] == "A").sum() == 0, "arm colour in the right quarter (the arm reaches left)"


def test_moving_a_sphere_moves_its_pixels(tmp):
    c2 = (SPHERE_C[0], SPHERE_C[1], SPHERE_C[2] + 0.25)
    a = classify(render(tmp, scenario(tmp, [sphere()], "a"), "a.png", ["--no-arm", "--no-markers"])) == "O"
    b = classify(render(tmp, scenario(tmp, [sphere(c2)], "b"), "b.png", ["--no-arm", "--no-markers"])) == "O"
    assert a.sum() > 100 and b.sum() > 100

    def centroid(m):
        yy, xx = np.nonzero(m)
        return xx.mean(), yy.mean()

    (ax, ay), (bx, by) = centroid(a), centroid(b)
    (pax, pay), (pbx, pby) = px(SPHERE_C), px(c2)
    moved = by - ay
    expected = pby - pay
    assert expected < -10, "test geometry: the sphere should move up the picture"
    assert abs(moved - expected) < 0.15 * abs(expected) + 2, \
        "obstacle pixels moved %.1f px vertically, projection says %.1f" % (moved, expected)
    assert abs((bx - ax) - (pbx - pax)) < 3, "obstacle pixels moved sideways by %.1f px" % (bx - ax)
    assert (a & ~b).sum() > 100, "no pixels left the old position"


def test_empty_scene_has_no_obstacle_or_arm_pixels(tmp):
    cls = classify(render(tmp, scenario(tmp, []), extra=["--no-arm", "--no-markers"]))
    assert (cls == "O").sum() == 0, "%d obstacle-coloured pixels in an empty scene" % (cls == "O").sum()
    assert (cls == "A").sum() == 0, "%d arm-coloured pixels with the arm hidden" % (cls == "A").sum()
    assert (cls == "N").mean() > 0.99, "empty scene is not all background/ground"


def test_renders_with_no_display_on_the_software_rasterizer(tmp):
    # OSMesa never needs an X server; softpipe is Mesa's plain software
    # rasterizer (no LLVM JIT), the most basic path there is.
    env = {"DISPLAY": None, "GALLIUM_DRIVER": "softpipe", "LIBGL_ALWAYS_SOFTWARE": "1"}
    _, out, _ = sh([tool("arm_render"), "--info"], env=env)
    assert "softpipe" in out, "expected the softpipe rasterizer, got: %s" % out.strip()
    cls = classify(render(tmp, scenario(tmp, [sphere()]), extra=["--no-arm"], env=env))
    x, y = px(SPHERE_C)
    assert cls[y, x] == "O"
    _, out, _ = sh([tool("arm_render"), "--info"], env=NO_DISPLAY)
    assert "llvmpipe" in out or "softpipe" in out, "default renderer is not Mesa software: %s" % out.strip()


def test_same_scene_renders_the_same_bytes(tmp):
    s = scenario(tmp, [sphere()])
    a = render(tmp, s, "one.png")
    b = render(tmp, s, "two.png")
    assert np.array_equal(a, b), "two renders of one scene differ"


def test_camera_json_matches_the_independent_projection(tmp):
    s = scenario(tmp, [sphere()])
    cam = os.path.join(tmp, "cam.json")
    render(tmp, s, extra=["--camera-json", cam])
    with open(cam) as f:
        c = json.load(f)
    m = np.array(c["projection_matrix"]) @ np.array(c["view_matrix"])
    h = m @ np.append(SPHERE_C, 1.0)
    got = ((h[0] / h[3] + 1) * 0.5 * W, (1 - h[1] / h[3]) * 0.5 * H)
    want = project(EYE, TARGET, UP, FOV, W, H, SPHERE_C)
    assert abs(got[0] - want[0]) < 0.01 and abs(got[1] - want[1]) < 0.01, "%s vs %s" % (got, want)


def test_bad_input_is_rejected_with_the_file_named(tmp):
    rc, _, err = sh([tool("arm_render"), os.path.join(tmp, "nope.json"), "-o", os.path.join(tmp, "x.png")],
                    env=NO_DISPLAY, expect_ok=False)
    assert rc != 0 and "nope.json" in err, err
    assert not os.path.exists(os.path.join(tmp, "x.png"))
    bad = scenario(tmp, [{"type": "sphere", "centre": [0, 0, 1], "radius": -0.3}], "bad")
    rc, _, err = sh([tool("arm_render"), bad, "-o", os.path.join(tmp, "x.png")], env=NO_DISPLAY, expect_ok=False)
    assert rc != 0 and "bad.json" in err and "radius" in err, err
    assert not os.path.exists(os.path.join(tmp, "x.png"))
    rc, _, err = sh([tool("arm_render"), bad, "--view", "diagonal"], env=NO_DISPLAY, expect_ok=False)
    assert rc != 0 and "diagonal" in err, err


def test_frame_sequence_of_a_run(tmp):
    run = os.path.join(tmp, "run")
    sh([sys.executable, os.path.join(os.path.dirname(__file__), "make_synthetic_run.py"), run, "--rate", "50"])
    frames = os.path.join(tmp, "frames")
    sh([tool("arm_render"), run, "--frames", frames, "--count", "5", "--size", "160x90", "--ss", "1"], env=NO_DISPLAY)
    names = sorted(os.listdir(frames))
    assert names == ["frame_%04d.png" % k for k in range(5)], names
    imgs = [load_rgb(os.path.join(frames, n)) for n in names]
    assert all(i.shape == (90, 160, 3) for i in imgs)
    # The arm moves during the run, so the first and last frames differ.
    assert not np.array_equal(imgs[0], imgs[-1])


def test_sphere_added_mid_run_appears_at_its_time(tmp):
    run = os.path.join(tmp, "run")
    sh([sys.executable, os.path.join(os.path.dirname(__file__), "make_synthetic_run.py"), run, "--rate", "50"])
    with open(os.path.join(run, "scenario.json")) as f:
        doc = json.load(f)
    doc["obstacles"] = []
    doc["sil"] = {"events": [{"t_s": 2.0, "add_sphere": {"centre": list(SPHERE_C), "radius": SPHERE_R}}]}
    with open(os.path.join(run, "scenario.json"), "w") as f:
        json.dump(doc, f)
    x, y = px(SPHERE_C)
    common = ["--no-arm", "--no-markers", "--no-planned", "--no-executed"]
    before = classify(render(tmp, run, "before.png", common + ["--time", "1.0"]))
    after = classify(render(tmp, run, "after.png", common + ["--time", "3.0"]))
    assert (before == "O").sum() == 0, "the sphere is drawn before the event that adds it"
    assert after[y, x] == "O", "the sphere added at t = 2 s is missing at t = 3 s"


def test_cspace_voxels_appear_where_the_blocked_cells_project(tmp):
    # A hand-made export: one 20-degree block of blocked cells.
    d = os.path.join(tmp, "cs")
    os.makedirs(d)
    n = (36, 23, 33)  # 10 deg cells over the default ranges
    occ = np.zeros(n, dtype=np.uint8)
    occ[20:22, 10:12, 20:22] = 1  # alpha 20..30, sigma 60..70, eta 20..30 deg (node values)
    occ.tofile(os.path.join(d, "cspace_blocked.u8"))
    with open(os.path.join(d, "cspace.json"), "w") as f:
        json.dump({"spacing_deg": 10, "lo_deg": [-180, -40, -180], "n": list(n), "wrap_alpha": True,
                   "occupancy": "cspace_blocked.u8", "plans_deg": [], "executed_deg": []}, f)
    out, cam = os.path.join(tmp, "cs.png"), os.path.join(tmp, "cs_cam.json")
    sh([tool("arm_render"), "--cspace", d, "-o", out, "--camera-json", cam, "--size", "%dx%d" % (W, H), "--ss", "2"],
       env=NO_DISPLAY)
    cls = classify(load_rgb(out))
    with open(cam) as f:
        c = json.load(f)
    m = np.array(c["projection_matrix"]) @ np.array(c["view_matrix"])
    centre_deg = np.array([25.0, 65.0, 25.0])  # middle of the block (cells span node +- 5 deg)
    h = m @ np.append(centre_deg / 100.0, 1.0)
    x, y = int((h[0] / h[3] + 1) * 0.5 * W), int((1 - h[1] / h[3]) * 0.5 * H)
    assert (cls[y - 1:y + 2, x - 1:x + 2] == "O").any(), "no voxel colour at the block's projection (%d, %d)" % (x, y)
    # Only one small block: obstacle colour covers a small part of the picture.
    frac = (cls == "O").mean()
    assert 0 < frac < 0.02, "obstacle colour covers %.1f %% of the picture" % (100 * frac)


if __name__ == "__main__":
    run_checks([
        test_render_has_requested_size_and_is_rgb,
        test_sphere_centre_projects_onto_obstacle_colour,
        test_arm_colour_along_projected_links,
        test_moving_a_sphere_moves_its_pixels,
        test_empty_scene_has_no_obstacle_or_arm_pixels,
        test_renders_with_no_display_on_the_software_rasterizer,
        test_same_scene_renders_the_same_bytes,
        test_camera_json_matches_the_independent_projection,
        test_bad_input_is_rejected_with_the_file_named,
        test_frame_sequence_of_a_run,
        test_sphere_added_mid_run_appears_at_its_time,
        test_cspace_voxels_appear_where_the_blocked_cells_project,
    ])
