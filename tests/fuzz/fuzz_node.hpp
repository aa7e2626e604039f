// The C++ node harnesses' driver: one SIL node (armsim/sil_node.hpp) fed the
// records of one fuzz input (fuzz_input.h) through on_message(), the call
// the LCM callback (sil_lcm.cpp) and the in-process bus both make, with no
// bus: a virtual clock, and what the node publishes dropped.
//
// Every payload on a channel the node authenticates (docs/security.md) that
// is long enough for the authentication tail is signed with the node's key
// and a rising sequence number, as a trusted sender would, so the fuzzer
// reaches the decoders and value checks behind the authentication (unsigned,
// every such message would stop at the tag check); the tail's own bytes are
// covered by the short payloads and by tests/firmware/test_msg_auth.c.
#pragma once

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <string>
#include <vector>

#include "armsim/sil_auth.hpp"
#include "armsim/sil_node.hpp"
#include "armsim/sil_protocol.hpp"
#include "fuzz/fuzz_input.h"

namespace armsil_fuzz {

class NullTransport : public armsim::sil::Transport {
public:
    void publish(const std::string&, const void*, size_t) override { ++published; }
    double now() const override { return now_s; }
    double now_s = 0.0;
    long published = 0;
};

// Channels: the node's own, then one pseudo-channel meaning "no message
// came: the clock jumps to the node's next deadline".  Payloads on
// `signed_channels` are signed with `key` (the node's run key).  Stops once
// the node has finished.
inline void feed_node(armsim::sil::SilNode& node, NullTransport& t, const uint8_t* data,
                      size_t size, const armsim::sil::RunKey& key,
                      const std::vector<std::string>& signed_channels) {
    const std::vector<std::string> channels = node.channels();
    fuzz_input_t in{data, size};
    unsigned ch;
    const uint8_t* payload;
    size_t len;
    int64_t seq = 0;
    node.start(t);
    while (!node.finished() &&
           fuzz_next_record(&in, static_cast<unsigned>(channels.size() + 1), &ch, &payload, &len)) {
        if (ch == channels.size()) {
            const double d = node.next_deadline();
            if (std::isfinite(d)) {
                if (d > t.now_s) t.now_s = d;
                node.on_deadline(t);
            }
            continue;
        }
        // An exact-size heap copy, so that a read past the message is caught.
        std::vector<uint8_t> msg(payload, payload + len);
        if (msg.size() >= MSG_AUTH_TAIL_BYTES &&
            std::find(signed_channels.begin(), signed_channels.end(), channels[ch]) !=
                signed_channels.end()) {
            armsim::sil::sign_message(key, msg.data(), msg.size(), ++seq);
        }
        node.on_message(t, channels[ch], msg.data(), msg.size());
    }
    // ARMSIL_FUZZ_VERBOSE=1: say what each input did (for writing seeds).
    if (std::getenv("ARMSIL_FUZZ_VERBOSE") != nullptr) {
        std::fprintf(stderr, "fuzz: %ld messages published, finished %d\n", t.published,
                     node.finished() ? 1 : 0);
    }
}

}  // namespace armsil_fuzz
