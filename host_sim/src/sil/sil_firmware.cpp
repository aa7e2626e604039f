// The firmware's SIL HAL is C (firmware/hal/lcm/).  libarmsim runs it in-process
// by linking the same C objects that arm_firmware links (libarmfw_hal_lcm.a), so
// the single-process and three-process runs execute identical code.
#include "armsim/sil_firmware.hpp"

#include <stdexcept>

#include "armfw/hal/hal_lcm.h"  // firmware/hal/lcm: C, linked from libarmfw_hal_lcm.a

#include "armsim/sil_protocol.hpp"

namespace armsim::sil {

struct FirmwareNode::Impl {
    hal_lcm_t hal;
    Transport* t = nullptr;
    int32_t hb_timeout = 0;
    static void publish(void* ctx, const char* channel, const void* data, int size) {
        auto* self = static_cast<Impl*>(ctx);
        self->t->publish(channel, data, static_cast<size_t>(size));
    }
};

FirmwareNode::FirmwareNode(FirmwareNodeOptions opt) : impl_(std::make_unique<Impl>()) {
    fw_node_cfg_t cfg;
    fw_node_default_cfg(&cfg);
    if (opt.heartbeat_timeout_ticks >= 0) cfg.heartbeat_timeout_ticks = opt.heartbeat_timeout_ticks;
    if (opt.tick_us > 0) cfg.servo.tick_us = opt.tick_us;
    if (opt.gain_table) cfg.servo.gain_table = static_cast<const gain_table_t*>(opt.gain_table);
    const int rc = hal_lcm_init(&impl_->hal, &cfg, opt.key.data(), &Impl::publish, impl_.get());
    if (rc != ARMFW_OK) {
        throw std::runtime_error("firmware node: init refused the configuration (code " +
                                 std::to_string(rc) + ")");
    }
    impl_->hb_timeout = cfg.heartbeat_timeout_ticks;
}

FirmwareNode::~FirmwareNode() = default;

std::vector<std::string> FirmwareNode::channels() const {
    return {kChSensor, kChPlan, kChPlanReply};
}

void FirmwareNode::start(Transport& t) { impl_->t = &t; }

void FirmwareNode::on_message(Transport& t, const std::string& channel, const uint8_t* data,
                              size_t size) {
    impl_->t = &t;
    hal_lcm_receive(&impl_->hal, channel.c_str(), data, static_cast<int>(size));
}

int32_t FirmwareNode::heartbeat_timeout_ticks() const { return impl_->hb_timeout; }

int32_t FirmwareNode::default_heartbeat_timeout_ticks() {
    return FW_NODE_HEARTBEAT_TIMEOUT_TICKS_DEFAULT;
}

uint64_t FirmwareNode::rejected_auth() const { return impl_->hal.rejected_auth; }

int FirmwareNode::queue_capacity() { return static_cast<int>(TRACKER_CAPACITY); }

}  // namespace armsim::sil
