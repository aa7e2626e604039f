// A "target" compiled for the host: the same link layer (firmware/proto/
// pil_link.c) and firmware node the Cortex-M image runs, behind a
// TargetPort, with no QEMU in between.  arm_pil --target host uses it to
// tell a protocol difference from a cross-compilation one, and the bridge
// tests use it to compare PIL with SIL message by message.
//
// Include it in ONE translation unit: it compiles pil_link.c there (as C, with
// C linkage).  The firmware node (fw_node.c) comes from libarmsim's in-process
// SIL firmware, or, with ARMSIL_HOST_TARGET_FW_NODE defined, is compiled here
// too (for a program that does not link FirmwareNode).
#pragma once

#include <cstring>
#include <deque>
#include <stdexcept>

#include "armpil/pil_bridge.hpp"

// The firmware headers use C11 _Static_assert, which C++ spells static_assert.
#ifndef _Static_assert
#define _Static_assert static_assert
#define ARMSIL_HOST_TARGET_DEFINED_STATIC_ASSERT
#endif
extern "C" {
#ifdef ARMSIL_HOST_TARGET_FW_NODE
#include "../../firmware/sil/fw_node.c"
#endif
#include "../../firmware/proto/pil_link.c"
}
#ifdef ARMSIL_HOST_TARGET_DEFINED_STATIC_ASSERT
#undef _Static_assert
#endif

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
