"""Small helpers shared by the tools/ test scripts: a runner that reports in
TAP like CMocka (so tools/run-tests.sh counts each check), image loading and pixel
classification, and a textbook pinhole projection that is independent of the
renderer's own camera code."""
import colorsys
import math
import os
import subprocess
import sys
import tempfile
import traceback

import numpy as np
from PIL import Image

ROOT = os.path.abspath(os.path.join(os.path.dirname(__file__), "..", ".."))
BUILD = os.environ.get("ARMSIL_BUILD", os.path.join(ROOT, "build"))
if not os.path.isabs(BUILD):
    BUILD = os.path.join(ROOT, BUILD)


def tool(name):
    p = os.path.join(BUILD, "bin", name)
    if not os.access(p, os.X_OK):
        raise AssertionError("%s not built (make %s)" % (p, os.path.relpath(p, ROOT)))
    return p


def run_checks(checks):
    """Run each check(tmpdir) and report in TAP, as CMocka does under
    tools/run-tests.sh: the plan "1..N", then "ok K - name" or
    "not ok K - name" with the failure as "# " lines; exit 1 on failure."""
    failed = 0
    print("1..%d" % len(checks), flush=True)
    for k, fn in enumerate(checks, 1):
        with tempfile.TemporaryDirectory(prefix="armsil_tools_") as tmp:
            try:
                fn(tmp)
                print("ok %d - %s" % (k, fn.__name__), flush=True)
            except Exception:  # noqa: BLE001 -- report any failure of the check
                failed += 1
                print("not ok %d - %s" % (k, fn.__name__))
                for line in traceback.format_exc().splitlines():
                    print("# " + line)
                sys.stdout.flush()
    if failed:
        sys.exit(1)


def sh(cmd, env=None, expect_ok=True):
    """Run cmd; return (returncode, stdout, stderr)."""
    e = dict(os.environ)
    if env:
        for k, v in env.items():
            if v is None:
                e.pop(k, None)
            else:
                e[k] = v
    p = subprocess.run(cmd, capture_output=True, text=True, env=e, cwd=ROOT)
    if expect_ok and p.returncode != 0:
        raise AssertionError("%s failed (exit %d):\n%s\n%s" % (" ".join(cmd), p.returncode, p.stdout, p.stderr))
    return p.returncode, p.stdout, p.stderr


def load_rgb(path):
    with Image.open(path) as im:
        assert im.mode == "RGB", "%s: mode %s, expected RGB" % (path, im.mode)
        return np.asarray(im, dtype=np.uint8).copy()


def classify(rgb):
    """Per pixel: 'O' obstacle (coral), 'A' arm (steel blue), 'N' neutral
    (background, ground, base, grid, shadows), '?' anything else."""
    f = rgb.astype(float) / 255.0
    mx = f.max(axis=2)
    mn = f.min(axis=2)
    sat = np.where(mx > 0, (mx - mn) / np.maximum(mx, 1e-9), 0)
    r, g, b = f[..., 0], f[..., 1], f[..., 2]
    hue = np.zeros(mx.shape)
    d = np.maximum(mx - mn, 1e-9)
    hue = np.where(mx == r, ((g - b) / d) % 6, hue)
    hue = np.where(mx == g, (b - r) / d + 2, hue)
    hue = np.where(mx == b, (r - g) / d + 4, hue)
    hue = hue * 60.0
    out = np.full(mx.shape, "?", dtype="<U1")
    out[sat < 0.14] = "N"
    out[(sat >= 0.22) & (hue >= 3) & (hue <= 38)] = "O"
    out[(sat >= 0.30) & (hue >= 195) & (hue <= 230)] = "A"
    return out


def arm_params():
    vals = {}
    with open(os.path.join(ROOT, "firmware/include/armfw/arm_params.h")) as f:
        for line in f:
            p = line.split()
            if len(p) >= 3 and p[0] == "#define":
                try:
                    vals[p[1]] = float(p[2].strip("()"))
                except ValueError:
                    pass
    return vals


def fk(q_deg):
    """Base, shoulder, elbow, tip (docs/arm_model.md section 2), base at the origin."""
    p = arm_params()
    a, s, e = (math.radians(v) for v in q_deg)
    u = np.array([math.cos(a), math.sin(a), 0.0])
    z = np.array([0.0, 0.0, 1.0])
    p0 = np.zeros(3)
    p1 = p0 + p["ARM_L1_M"] * u
    p2 = p1 + p["ARM_L2_M"] * (math.cos(s) * u + math.sin(s) * z)
    pf = p2 + p["ARM_L3_M"] * (math.cos(s + e) * u + math.sin(s + e) * z)
    return p0, p1, p2, pf


def project(eye, target, up, fov_y_deg, width, height, point):
    """Pixel (x right, y down) of a world point for a pinhole camera at eye
    looking at target (the gluLookAt / gluPerspective model)."""
    eye, target, up, point = (np.asarray(v, dtype=float) for v in (eye, target, up, point))
    f = target - eye
    f /= np.linalg.norm(f)
    s = np.cross(f, up)
    s /= np.linalg.norm(s)
    u = np.cross(s, f)
    d = point - eye
    xc, yc, zc = d @ s, d @ u, d @ f  # zc: depth along the view direction
    t = math.tan(math.radians(fov_y_deg) / 2)
    aspect = width / height
    ndc_x = xc / (zc * t * aspect)
    ndc_y = yc / (zc * t)
    return (ndc_x + 1) * 0.5 * width, (1 - ndc_y) * 0.5 * height
