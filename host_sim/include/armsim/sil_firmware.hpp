/**
 * @file sil_firmware.hpp
 * @brief The firmware node in-process: the unchanged firmware core behind
 *        the same LCM HAL (firmware/hal/lcm/hal_lcm.c) that arm_firmware runs,
 *        attached to a Transport instead of a UDP socket.
 *
 * Used by the single-process batch mode, so both modes run the same C code
 * on the same encoded bytes.
 */
#pragma once

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "armsim/sil_auth.hpp"
#include "armsim/sil_node.hpp"

namespace armsim::sil {

/** Configuration of the firmware node (defaults = arm_firmware's defaults). */
struct FirmwareNodeOptions {
    int32_t heartbeat_timeout_ticks = -1;  ///< -1: the firmware's default (1000 ticks)
    uint32_t tick_us = 0;                  ///< 0: the firmware's default (1 kHz)
    /// A `const gain_table_t*` (armfw/gain_schedule.h) to run instead of the
    /// built-in schedule, e.g. a candidate from the gain tuner; it must
    /// outlive the node.  nullptr: gain_table_default.  (void* because the
    /// firmware's C headers are not C++ headers.)
    const void* gain_table = nullptr;
    RunKey key{};  ///< the run key (docs/security.md)
};

class FirmwareNode : public SilNode {
public:
    /** @throws std::runtime_error if the firmware refuses the configuration. */
    explicit FirmwareNode(FirmwareNodeOptions opt = {});
    ~FirmwareNode() override;

    std::vector<std::string> channels() const override;
    void start(Transport& t) override;
    void on_message(Transport& t, const std::string& channel, const uint8_t* data,
                    size_t size) override;
    bool finished() const override { return false; }

    /** Firmware heartbeat timeout in use (ticks). */
    int32_t heartbeat_timeout_ticks() const;
    /** The firmware's default heartbeat timeout (ticks). */
    static int32_t default_heartbeat_timeout_ticks();
    /** The firmware's waypoint queue capacity. */
    static int queue_capacity();
    /** Messages the firmware refused by authentication. */
    uint64_t rejected_auth() const;

private:
    struct Impl;
    std::unique_ptr<Impl> impl_;
};

}  // namespace armsim::sil
