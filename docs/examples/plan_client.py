#!/usr/bin/env python3
"""Ask the planner service (arm_planner --serve) for a plan over LCM.

    plan_client.py --lcm-url URL --key-file KEY --scenario FILE.json [--goal-deg A S E]
                   [--out PLAN.json] [--timeout S]

The request is built from a scenario file: its spheres and boxes, its start
and goal given as joint angles ("joints_deg"), or a goal of --goal-deg.  The
request is signed with the service key (HMAC-SHA256 over every byte before
the tag, docs/security.md); the answer (plan_reply_t) and the path (plan_t)
are accepted only with a right tag under the same key.  The result goes to
stdout and, with --out, to a JSON file:

    {"request_id", "status", "status_name", "message", "plan_id",
     "path_length_rad", "waypoints_deg": [[alpha, sigma, eta], ...]}

Exit status: 0 solved, 3 answered but not solved (the message says why),
1 no answer within --timeout, 2 bad input (key file, scenario, arguments).

Needs the LCM Python module (pip install lcm; tools/install-deps.sh) and the
generated Python types (make puts them in build/gen/lcm/python; pass
--lcm-python DIR when running from elsewhere).
"""
import argparse
import hashlib
import hmac
import json
import os
import stat
import struct
import sys
import time

TAIL = 40  # auth_seq (int64, big-endian) + auth_mac (32 bytes): the last bytes of every signed message
STATUS_NAMES = ["solved", "no_path", "start_in_collision", "goal_in_collision", "goal_out_of_reach",
                "timeout", "bad_request"]


def die(msg, code=2):
    print("plan_client: " + msg, file=sys.stderr)
    sys.exit(code)


def read_key(path):
    """The service key: 64 hex digits in a regular file only its owner may read (as the service checks)."""
    try:
        fd = os.open(path, os.O_RDONLY | os.O_NOFOLLOW)
    except OSError as e:
        die(f"{path}: cannot open the key file: {e.strerror}")
    try:
        st = os.fstat(fd)
        if not stat.S_ISREG(st.st_mode):
            die(f"{path}: not a regular file")
        if st.st_uid != os.geteuid():
            die(f"{path}: owned by uid {st.st_uid}, not by this user")
        if st.st_mode & 0o077:
            die(f"{path}: mode {stat.S_IMODE(st.st_mode):04o} lets other users read or change the key "
                f"(chmod 600 {path})")
        text = os.read(fd, 100).decode("ascii", "replace")
    finally:
        os.close(fd)
    text = text[:-1] if text.endswith("\n") else text
    try:
        key = bytes.fromhex(text)
    except ValueError:
        key = b""
    if len(text) != 64 or len(key) != 32:
        die(f"{path}: expected 64 hexadecimal digits (a 32-byte key) and at most a newline")
    return key


def sign(data, key, seq):
    """Put seq and the HMAC-SHA256 tag into the tail of an encoded message."""
    b = bytearray(data)
    b[-TAIL:-32] = struct.pack(">q", seq)
    b[-32:] = hmac.new(key, bytes(b[:-32]), hashlib.sha256).digest()
    return bytes(b)


def tag_ok(data, key):
    return len(data) >= TAIL and hmac.compare_digest(
        data[-32:], hmac.new(key, data[:-32], hashlib.sha256).digest())


def joints_deg(endpoint, what):
    if not isinstance(endpoint, dict) or "joints_deg" not in endpoint:
        die(f"{what}: this example sends joint-angle endpoints only ({{\"joints_deg\": [a, s, e]}})")
    return [float(x) for x in endpoint["joints_deg"]]


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--lcm-url", required=True)
    ap.add_argument("--key-file", required=True)
    ap.add_argument("--scenario", required=True, help="spheres, boxes, start and goal come from here")
    ap.add_argument("--goal-deg", type=float, nargs=3, metavar=("A", "S", "E"), help="instead of the scenario's goal")
    ap.add_argument("--out", help="write the result as JSON here")
    ap.add_argument("--timeout", type=float, default=60.0, help="seconds to wait for the answer")
    ap.add_argument("--resend", type=float, default=1.0,
                    help="send the request again (a new number) after this many seconds without an answer")
    ap.add_argument("--lcm-python", default=os.path.join(os.path.dirname(__file__), "..", "..", "build", "gen",
                                                         "lcm", "python"))
    a = ap.parse_args()
    sys.path.insert(0, a.lcm_python)
    try:
        import lcm
        from armsil import obstacles_t, plan_reply_t, plan_request_t, plan_t
    except ImportError as e:
        die(f"{e} (pip install lcm; make builds the types into build/gen/lcm/python)")

    key = read_key(a.key_file)
    try:
        with open(a.scenario) as f:
            sc = json.load(f)
    except (OSError, ValueError) as e:
        die(f"{a.scenario}: {e}")

    rq = plan_request_t()
    rq.utime = int(time.time() * 1e6)
    rq.request_id = int(time.time()) % 1000000 + 1
    rq.start_kind = plan_request_t.START_JOINTS
    rq.start_deg = joints_deg(sc.get("start"), "start")
    rq.goal_kind = plan_request_t.GOAL_JOINTS
    rq.goal = list(a.goal_deg) if a.goal_deg else joints_deg(sc.get("goal"), "goal")
    ob = obstacles_t()
    for i, o in enumerate(sc.get("obstacles", [])):
        if o.get("type") == "sphere":
            ob.spheres.append(list(map(float, o["centre"])) + [float(o["radius"])])
        elif o.get("type") == "box":
            ob.boxes.append(list(map(float, o["min"])) + list(map(float, o["max"])))
        else:
            die(f"{a.scenario}: obstacles[{i}]: this example sends spheres and boxes only")
    ob.n_spheres, ob.n_boxes = len(ob.spheres), len(ob.boxes)
    rq.obstacles = ob

    lc = lcm.LCM(a.lcm_url)
    got = {"reply": None, "plans": {}}

    def on_reply(channel, data):
        if not tag_ok(data, key):
            return  # not from the service: ignore
        r = plan_reply_t.decode(data)
        if r.request_id == rq.request_id and got["reply"] is None:
            got["reply"] = r

    def on_plan(channel, data):
        if tag_ok(data, key):
            p = plan_t.decode(data)
            got["plans"][p.plan_id] = p

    lc.subscribe("ARM_PLAN_REPLY", on_reply)
    lc.subscribe("ARM_PLAN", on_plan)

    # A number larger than any this key has been used with: microseconds of
    # the wall clock (the service takes only numbers above the last it took).
    seq = 0
    deadline = time.monotonic() + a.timeout
    next_send = 0.0
    while True:
        now = time.monotonic()
        r = got["reply"]
        if r is not None and (r.plan_id == 0 or r.plan_id in got["plans"]):
            break
        if now > deadline:
            die(f"no answer to request {rq.request_id} within {a.timeout} s", 1)
        if now >= next_send:
            seq = max(seq + 1, time.time_ns() // 1000)
            lc.publish("ARM_PLAN_REQUEST", sign(rq.encode(), key, seq))
            next_send = now + a.resend
        lc.handle_timeout(100)

    r = got["reply"]
    out = {"request_id": r.request_id, "status": r.status,
           "status_name": STATUS_NAMES[r.status] if 0 <= r.status < len(STATUS_NAMES) else str(r.status),
           "message": r.message, "plan_id": r.plan_id, "path_length_rad": r.path_length_rad,
           "map_time_ms": r.map_time_ms, "plan_time_ms": r.plan_time_ms, "waypoints_deg": []}
    if r.plan_id:
        out["waypoints_deg"] = [[q / 65536.0 * 180.0 / 3.141592653589793 for q in w]
                                for w in got["plans"][r.plan_id].waypoints_q16]
    text = json.dumps(out, indent=1)
    print(text)
    if a.out:
        with open(a.out, "w") as f:
            f.write(text + "\n")
    return 0 if r.status == plan_reply_t.STATUS_SOLVED else 3


if __name__ == "__main__":
    sys.exit(main())
