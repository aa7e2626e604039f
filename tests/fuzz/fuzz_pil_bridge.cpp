// Harness: the PIL bridge (tools/pil/pil_bridge.cpp) both ways.  Records on
// ARM_SENSOR, ARM_PLAN and ARM_PLAN_REPLY go through on_lcm(), the call the
// bridge's LCM callback makes, to the real target code compiled for the host
// (armpil/pil_host_target.hpp); records on the fourth channel are bytes that
// arrive from the serial line as if the target (or noise) had sent them,
// handled by poll().
#include <deque>
#include <string>
#include <vector>

#include "armfw/hal/lcm_wire.h"
#include "armpil/pil_bridge.hpp"
#include "armsim/sil_auth.hpp"
#include "armpil/pil_host_target.hpp"
#include "fuzz/fuzz_input.h"

using namespace armsim::pil;

namespace {

// The host target, with hostile bytes queued ahead of what it answers.
class NoisyPort : public TargetPort {
public:
    explicit NoisyPort(const fw_node_cfg_t& cfg) : target_(cfg) {}
    void write(const uint8_t* d, size_t n) override { target_.write(d, n); }
    size_t read(uint8_t* buf, size_t cap, double timeout_s) override {
        size_t n = 0;
        while (n < cap && !noise_.empty()) {
            buf[n++] = noise_.front();
            noise_.pop_front();
        }
        return n + target_.read(buf + n, cap - n, timeout_s);
    }
    void inject(const uint8_t* d, size_t n) { noise_.insert(noise_.end(), d, d + n); }

private:
    HostTarget target_;
    std::deque<uint8_t> noise_;
};

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
    static const char* const kChannels[] = {LCM_WIRE_CH_SENSOR, LCM_WIRE_CH_PLAN,
                                            LCM_WIRE_CH_PLAN_REPLY};
    fw_node_cfg_t cfg;
    fw_node_default_cfg(&cfg);
    NoisyPort port(cfg);
    // Payloads are signed with the bridge's key (a trusted sender), so the
    // fuzzer reaches the checks behind the authentication.
    const armsim::sil::RunKey key{1, 2, 3, 4, 5, 6, 7, 8};
    int64_t seq = 0;
    PilBridge bridge(port, [](const char*, const void*, size_t) {}, key);
    pil_config_t pc{};
    pc.tick_us = 1000;
    pc.heartbeat_timeout_ticks = FW_NODE_HEARTBEAT_TIMEOUT_TICKS_DEFAULT;
    pc.tick_source = PIL_TICK_LOCKSTEP;
    bridge.connect(pc, 1.0);
    // The host target answers synchronously: a DONE that has not come at
    // once never comes (a wait would only slow the fuzzer down).
    bridge.set_reply_timeout(0.0);
    fuzz_input_t in{data, size};
    unsigned ch;
    const uint8_t* payload;
    size_t len;
    while (fuzz_next_record(&in, 4, &ch, &payload, &len)) {
        std::vector<uint8_t> msg(payload, payload + len);  // exact size: overreads are caught
        if (ch < 3) {
            if (msg.size() >= MSG_AUTH_TAIL_BYTES) armsim::sil::sign_message(key, msg.data(), msg.size(), ++seq);
            bridge.on_lcm(kChannels[ch], msg.data(), msg.size());
        } else {
            port.inject(msg.data(), msg.size());
            bridge.poll(0.0);
        }
    }
    return 0;
}
