#!/usr/bin/env python3
"""Check that the message seed corpora of tests/fuzz/corpus/ still speak
today's protocol (run by tests/fuzz/test_fuzz_corpora.sh):

    tests/fuzz/check_corpora.py BUILD/gen/lcm/python

A seed is only worth its bytes while the harness accepts it: once an LCM
type gains a field (its fingerprint changes) or a PIL frame grows, every
old seed stops at the first check (wrong fingerprint, wrong length) and the
fuzzer starts from nothing.  So every LCM record must carry the current
fingerprint of the type its channel carries, and every PIL frame must have
the length armfw/proto/pil_msg.h gives its message id.  The channel lists
are make_corpus.py's (which writes the corpora).  Prints one line per
corpus file that fails and exits 1 if any does.
"""
import os
import re
import sys

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(os.path.dirname(HERE))
TYPE_OF_CHANNEL = {
    "ARM_SENSOR": "sensor_t", "ARM_ACTUATOR": "actuator_t", "ARM_STATUS": "status_t",
    "ARM_PLAN": "plan_t", "ARM_PLAN_REPLY": "plan_reply_t", "ARM_OBSTACLES": "obstacles_t",
}
# PIL message ids -> the name of their PIL_LEN_ constant (pil_msg.h).
PIL_LEN_NAME = {0x01: "SENSOR", 0x02: "PLAN_BEGIN", 0x04: "HEARTBEAT", 0x83: "STATUS"}


def pil_lengths():
    with open(os.path.join(ROOT, "firmware/include/armfw/proto/pil_msg.h")) as f:
        found = dict(re.findall(r"#define PIL_LEN_(\w+) (\d+)u", f.read()))
    return {mid: int(found[name]) for mid, name in PIL_LEN_NAME.items()}


def frames(data, lengths, where):
    """Problems with the PIL frames of `data` (a byte stream)."""
    bad, i = [], 0
    while True:
        i = data.find(b"\xa5\x5a", i)
        if i < 0 or i + 5 > len(data):
            return bad
        n, mid = data[i + 2], data[i + 4]
        if mid in lengths and n != lengths[mid]:
            bad.append(f"{where}: PIL frame 0x{mid:02x} of {n} bytes, pil_msg.h says {lengths[mid]}")
        i += 7 + n


def main():
    sys.path.insert(0, sys.argv[1])
    sys.path.insert(0, HERE)
    import armsil
    import make_corpus
    fingerprint = {ch: getattr(armsil, t)._get_packed_fingerprint()
                   for ch, t in TYPE_OF_CHANNEL.items()}
    lengths = pil_lengths()
    bad = []
    for name, (channels, _deadline) in make_corpus.HARNESSES.items():
        d = os.path.join(HERE, "corpus", name)
        for fname in sorted(os.listdir(d)):
            data = open(os.path.join(d, fname), "rb").read()
            where, i = f"corpus/{name}/{fname}", 0
            while i + 3 <= len(data):
                ch, n = data[i], data[i + 1] | data[i + 2] << 8
                payload = data[i + 3:i + 3 + n]
                i += 3 + n
                if ch < len(channels) and len(payload) >= 8:
                    if payload[:8] != fingerprint[channels[ch]]:
                        bad.append(f"{where}: a record on {channels[ch]} with fingerprint "
                                   f"{payload[:8].hex()}, today's is {fingerprint[channels[ch]].hex()}")
                elif name == "pil_bridge" and ch == len(channels):
                    bad += frames(payload, lengths, where)
    d = os.path.join(HERE, "corpus", "serial_link")
    for fname in sorted(os.listdir(d)):
        bad += frames(open(os.path.join(d, fname), "rb").read()[1:], lengths,
                      f"corpus/serial_link/{fname}")
    for line in bad[:20]:
        print(line)
    if bad:
        print(f"{len(bad)} stale records: rewrite the corpora with tests/fuzz/make_corpus.py "
              "(docs/fuzzing.md)")
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())
