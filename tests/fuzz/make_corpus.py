#!/usr/bin/env python3
"""Write the seed corpora of tests/fuzz/corpus/ from a real SIL run.

    build/bin/arm_sil --single-process --out /tmp/run tests/sil/data/replan_sphere.json
    tests/fuzz/make_corpus.py /tmp/run/lcm.log build/gen/lcm/python

The message harnesses get windows of the run's own messages (its start, the
re-plan around the obstacle event) as records of tests/fuzz/fuzz_input.h,
on the channel numbers each harness uses; the serial-link harness gets the
same messages as the PIL frames of armfw/proto/pil_msg.h.  The file-loader
corpora (scenario, plant_scenario, obj) are copies of committed example
files and hand-written OBJ meshes, made by hand, not by this script.
"""
import os
import struct
import sys


# The LCM channels of each message harness, by record channel number, and its
# "deadline" channel number (keep in step with tests/fuzz/fuzz_*.c[pp];
# check_corpora.py reads them too).
HARNESSES = {
    "hal_lcm": (["ARM_SENSOR", "ARM_PLAN", "ARM_PLAN_REPLY", "ARM_STATUS"], None),
    "plant_node": (["ARM_ACTUATOR", "ARM_STATUS", "ARM_PLAN", "ARM_PLAN_REPLY"], 4),
    "planner_node": (["ARM_STATUS", "ARM_OBSTACLES"], 2),
    "pil_bridge": (["ARM_SENSOR", "ARM_PLAN", "ARM_PLAN_REPLY"], None),
}


def crc16(data):
    """CRC-16/CCITT-FALSE (armfw/proto/frame.h)."""
    crc = 0xFFFF
    for b in data:
        crc ^= b << 8
        for _ in range(8):
            crc = ((crc << 1) ^ 0x1021) if crc & 0x8000 else crc << 1
            crc &= 0xFFFF
    return crc


class Framer:
    def __init__(self):
        self.seq = 0

    def frame(self, msg_id, payload):
        body = bytes([len(payload), self.seq & 0xFF, msg_id]) + payload
        self.seq += 1
        return b"\xa5\x5a" + body + struct.pack("<H", crc16(body))


def record(channel, payload):
    return bytes([channel]) + struct.pack("<H", len(payload)) + payload


def records(events, channels, deadline=None):
    """Records of the events on `channels` (a list of names); a deadline
    record after every status when the harness has a deadline channel."""
    out = b""
    for ch, data in events:
        if ch in channels:
            out += record(channels.index(ch), data)
            if deadline is not None and ch == "ARM_STATUS":
                out += record(deadline, b"")
    return out


def pil_frames(events, types, framer):
    """The PIL frames the bridge would send for these LCM messages."""
    out = b""
    for ch, data in events:
        if ch == "ARM_SENSOR":
            m = types.sensor_t.decode(data)
            out += framer.frame(0x01, struct.pack("<qq3i", m.utime, m.tick, *m.encoder_counts))
        elif ch == "ARM_PLAN":
            m = types.plan_t.decode(data)
            out += framer.frame(0x02, struct.pack("<qibi3i3i3iH", m.utime, m.plan_id, m.shaping,
                                                  m.tolerance_q16, *m.tube_q16,
                                                  *m.max_velocity_q16, *m.max_accel_q16,
                                                  m.count))
            for first in range(0, m.count, 20):
                pts = m.waypoints_q16[first:first + 20]
                p = struct.pack("<iH", m.plan_id, first)
                for w in pts:
                    p += struct.pack("<3i", *w)
                out += framer.frame(0x03, p)
        elif ch == "ARM_PLAN_REPLY":
            m = types.plan_reply_t.decode(data)
            out += framer.frame(0x04, struct.pack("<q", m.utime))
    return out


def status_frame(data, types, framer):
    """A target -> host STATUS frame carrying a real status_t."""
    m = types.status_t.decode(data)
    p = struct.pack("<qqbihh", m.utime, m.tick, m.mode, m.plan_id, m.waypoint_index,
                    m.waypoint_count)
    for arr in (m.reference_q16, m.measured_q16, m.error_q16, m.voltage_q16, m.kp_q16,
                m.ki_q16, m.kd_q16):
        p += struct.pack("<3i", *arr)
    p += struct.pack("<7i", m.fault_flags, m.last_error, m.rejected_plans, m.rejected_messages,
                     m.missed_ticks, m.tube_breaches, m.speed_scale_q16)
    return framer.frame(0x83, p)


def main():
    log_path, py_path = sys.argv[1], sys.argv[2]
    sys.path.insert(0, py_path)
    import lcm
    import armsil as types
    from armsil import plan_reply_t, plan_t, sensor_t, status_t  # noqa: F401 (types.*)

    events = [(ev.channel, ev.data) for ev in lcm.EventLog(log_path, "r")]
    obstacle_at = next(i for i, (ch, _) in enumerate(events) if ch == "ARM_OBSTACLES")
    windows = {
        "start": events[:45],
        "replan": events[obstacle_at - 9:obstacle_at + 30],
        "plans": [e for e in events if e[0] in ("ARM_PLAN", "ARM_PLAN_REPLY")][:6],
    }
    root = os.path.join(os.path.dirname(os.path.abspath(__file__)), "corpus")
    first_status = next(d for ch, d in events if ch == "ARM_STATUS")
    for name, (channels, deadline) in HARNESSES.items():
        os.makedirs(os.path.join(root, name), exist_ok=True)
        for wname, evs in windows.items():
            body = records(evs, channels, deadline)
            if name == "pil_bridge" and wname == "start":
                body += record(3, status_frame(first_status, types, Framer()))
            if body:
                with open(os.path.join(root, name, wname), "wb") as f:
                    f.write(body)
    os.makedirs(os.path.join(root, "serial_link"), exist_ok=True)
    for wname, evs in windows.items():
        for cut, suffix in ((0x3F, ""), (0x40 | 6, "_short_reads_idle")):
            with open(os.path.join(root, "serial_link", wname + suffix), "wb") as f:
                f.write(bytes([cut]) + pil_frames(evs, types, Framer()))


if __name__ == "__main__":
    main()
