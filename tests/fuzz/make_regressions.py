#!/usr/bin/env python3
"""Write the hand-made reproducers of tests/fuzz/regressions/ for the
message-handler defects of issue 16 (docs/fuzzing.md, "Findings"):

    tests/fuzz/make_regressions.py build/gen/lcm/python

Each is the smallest input that reached its defect on the code before the
fix, in today's wire format (current LCM fingerprints, room for the
authentication tail, which the harness signs as a trusted sender would),
so that the replay in make test runs the path the fix guards.  The fuzzer's
own reproducers were written in the format of their day and stopped at the
fingerprint check once the types grew their authentication tail.
"""
import os
import struct
import sys

HERE = os.path.dirname(os.path.abspath(__file__))
TAIL = bytes(40)  # auth_seq + auth_mac: filled in by the harness's signer
INT64_MIN = -(1 << 63)


def lcm_bytes(msg):
    return msg.encode()


def plan_reply(types, utime, message="ok"):
    r = types.plan_reply_t()
    r.utime = utime
    r.message = message
    return lcm_bytes(r)


def main():
    sys.path.insert(0, sys.argv[1])
    sys.path.insert(0, HERE)
    import armsil as types
    from make_corpus import HARNESSES, Framer, record

    def ch(harness, channel):
        return HARNESSES[harness][0].index(channel)

    out = {}
    # plant_node: a plan_reply_t whose string length field is 0 (LCM counts
    # the NUL, so no sender writes 0): the generated C++ decoder threw
    # std::length_error out of PlantNode::on_message().
    good = plan_reply(types, 0, "")
    at = 8 + 8 + 4 + 4 + 1  # fingerprint, utime, request_id, plan_id, status
    assert good[at:at + 5] == struct.pack(">i", 1) + b"\0"
    out["plant_node/plan_reply_string_length_0"] = record(
        ch("plant_node", "ARM_PLAN_REPLY"), good[:at] + struct.pack(">i", 0) + good[at + 5:])
    # planner_node: an obstacles_t of 64 bytes claiming INT32_MAX spheres: the
    # generated decoder sized its vector (64 GiB) before it checked the buffer.
    fp = types.obstacles_t._get_packed_fingerprint()
    out["planner_node/obstacles_t_huge_count_allocates_gigabytes"] = record(
        ch("planner_node", "ARM_OBSTACLES"),
        fp + struct.pack(">qii", 0, 1, 0x7FFFFFFF) + TAIL)
    # hal_lcm: a heartbeat one tick ahead (plan_reply_t, utime 1 ms, which
    # the firmware takes), then a first sensor_t with tick INT64_MIN: signed
    # overflow in fw_node.c's watchdog check (in->tick - heartbeat_tick).
    s = types.sensor_t()
    s.tick = INT64_MIN
    out["hal_lcm/heartbeat_then_sensor_tick_int64_min"] = (
        record(ch("hal_lcm", "ARM_PLAN_REPLY"), plan_reply(types, 1000)) +
        record(ch("hal_lcm", "ARM_SENSOR"), lcm_bytes(s)))
    # serial_link: the same over the PIL link (HEARTBEAT then SENSOR frames,
    # armfw/proto/pil_msg.h), reachable on the Cortex-M image; byte 0: the
    # whole input in one read.
    f = Framer()
    out["serial_link/heartbeat_then_sensor_tick_int64_min"] = (
        bytes([0x3F]) + f.frame(0x04, struct.pack("<q", 1000)) +
        f.frame(0x01, struct.pack("<qq3i", 0, INT64_MIN, 0, 0, 0)))
    for name, data in out.items():
        path = os.path.join(HERE, "regressions", name)
        os.makedirs(os.path.dirname(path), exist_ok=True)
        with open(path, "wb") as fh:
            fh.write(data)
        print(f"{path}: {len(data)} bytes")


if __name__ == "__main__":
    main()
