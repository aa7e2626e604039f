// A "target" compiled for the host: the same link layer (libarmproto's
// pil_link.c) and firmware node (libarmfw_app's fw_node.c) the Cortex-M
// image runs, behind a TargetPort, with no QEMU in between.  arm_pil
// --target host uses it to tell a protocol difference from a
// cross-compilation one, and the bridge tests use it to compare PIL with SIL
// message by message.  Both libraries are linked, as host C objects.
#pragma once

#include <cstring>
#include <deque>
#include <stdexcept>

#include "armfw/proto/pil_link.h"
#include "armpil/pil_bridge.hpp"

namespace armsim::pil {

/** The target's code, run synchronously on every write(). */
class HostTarget : public TargetPort {
public:
    explicit HostTarget(const fw_node_cfg_t& cfg) {
        if (pil_link_init(&link_, &cfg, &HostTarget::tx, this) != ARMFW_OK) {
            throw std::runtime_error("host target: fw_node_init refused the configuration");
        }
        pil_link_hello(&link_);  // as the board does after reset
    }
    void write(const uint8_t* data, size_t n) override { pil_link_rx(&link_, data, n); }
    size_t read(uint8_t* buf, size_t cap, double) override {
        size_t n = 0;
        while (n < cap && !out_.empty()) {
            buf[n++] = out_.front();
            out_.pop_front();
        }
        return n;
    }
    /** The line went quiet (what the board's idle timer reports). */
    void idle() { pil_link_idle(&link_); }
    pil_link_t& link() { return link_; }

private:
    static void tx(void* ctx, const uint8_t* b, size_t n) {
        auto* self = static_cast<HostTarget*>(ctx);
        self->out_.insert(self->out_.end(), b, b + n);
    }
    pil_link_t link_{};
    std::deque<uint8_t> out_;
};

}  // namespace armsim::pil
