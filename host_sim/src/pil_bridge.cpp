// The host half of the PIL serial link.  The LCM-side checks below are
// those of firmware/sil/hal_lcm.c, line for line and with the same generated
// C decoders and encoders, because a PIL run must publish the bytes a SIL
// run publishes: any difference between the two has to come from the
// target, never from the bridge.
#include "armsim/pil_bridge.hpp"

#include <time.h>

#include <climits>
#include <cstring>
#include <string>

#include "armfw/status.h"
#include "armsil_actuator_t.h"
#include "armsil_plan_reply_t.h"
#include "armsil_plan_t.h"
#include "armsil_sensor_t.h"
#include "armsil_status_t.h"

namespace armsim::pil {

namespace {

constexpr const char* kChSensor = "ARM_SENSOR";
constexpr const char* kChActuator = "ARM_ACTUATOR";
constexpr const char* kChPlan = "ARM_PLAN";
constexpr const char* kChStatus = "ARM_STATUS";
constexpr const char* kChPlanReply = "ARM_PLAN_REPLY";

// plan_t and plan_reply_t wire offsets, as in hal_lcm.c.
constexpr int kPlanCountOffset = 61;
constexpr int kPlanHeaderBytes = 63;
constexpr int kPlanWaypointBytes = 12;
constexpr int kReplyStringOffset = 25;
constexpr int kReplyFixedBytes = 59;

constexpr int32_t kTimedOut = INT32_MIN;

uint32_t be32(const uint8_t* p) {
    return (uint32_t(p[0]) << 24) | (uint32_t(p[1]) << 16) | (uint32_t(p[2]) << 8) | p[3];
}

int64_t be64(const uint8_t* p) {
    uint64_t v = 0;
    for (int i = 0; i < 8; ++i) v = (v << 8) | p[i];
    return static_cast<int64_t>(v);
}

}  // namespace

double monotonic_s() {
    timespec ts{};
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return static_cast<double>(ts.tv_sec) + 1e-9 * static_cast<double>(ts.tv_nsec);
}

PilBridge::PilBridge(TargetPort& port, Publish publish)
    : port_(port), publish_(std::move(publish)), tx_(FRAME_MAX_SIZE), enc_(512) {
    frame_decoder_init(&dec_, pil_rules_to_host, pil_rules_to_host_count, &PilBridge::frame_cb,
                       nullptr, this);
}

void PilBridge::frame_cb(void* ctx, const frame_t* f) { static_cast<PilBridge*>(ctx)->on_frame(*f); }

void PilBridge::on_frame(const frame_t& f) {
    ++counters_.frames_in;
    switch (f.id) {
    case PIL_MSG_STATUS: {
        pil_status_t s;
        pil_unpack_status(f.payload, f.len, &s);
        armsil_status_t m;
        std::memset(&m, 0, sizeof m);
        m.utime = s.utime;
        m.tick = s.tick;
        m.mode = s.mode;
        m.plan_id = s.plan_id;
        m.waypoint_index = s.waypoint_index;
        m.waypoint_count = s.waypoint_count;
        for (int j = 0; j < 3; ++j) {
            m.reference_q16[j] = s.reference_q16[j];
            m.measured_q16[j] = s.measured_q16[j];
            m.error_q16[j] = s.error_q16[j];
            m.voltage_q16[j] = s.voltage_q16[j];
            m.kp_q16[j] = s.kp_q16[j];
            m.ki_q16[j] = s.ki_q16[j];
            m.kd_q16[j] = s.kd_q16[j];
        }
        m.fault_flags = s.fault_flags;
        m.last_error = s.last_error;
        m.rejected_plans = s.rejected_plans;
        m.rejected_messages = s.rejected_messages;
        m.missed_ticks = s.missed_ticks;
        m.tube_breaches = s.tube_breaches;
        m.speed_scale_q16 = s.speed_scale_q16;
        const int n = armsil_status_t_encode(enc_.data(), 0, static_cast<int>(enc_.size()), &m);
        if (n > 0) {
            publish_(kChStatus, enc_.data(), static_cast<size_t>(n));
            ++counters_.published;
        }
        break;
    }
    case PIL_MSG_ACTUATOR: {
        pil_actuator_t a;
        pil_unpack_actuator(f.payload, f.len, &a);
        armsil_actuator_t m;
        std::memset(&m, 0, sizeof m);
        m.utime = a.utime;
        m.tick = a.tick;
        for (int j = 0; j < 3; ++j) m.voltage_q16[j] = a.voltage_q16[j];
        m.mode = a.mode;
        const int n = armsil_actuator_t_encode(enc_.data(), 0, static_cast<int>(enc_.size()), &m);
        if (n > 0) {
            publish_(kChActuator, enc_.data(), static_cast<size_t>(n));
            ++counters_.published;
        }
        break;
    }
    case PIL_MSG_DONE:
        pil_unpack_done(f.payload, f.len, &done_);
        have_done_ = true;
        break;
    case PIL_MSG_HELLO:
        pil_unpack_hello(f.payload, f.len, &hello_);
        have_hello_ = true;
        break;
    case PIL_MSG_LINK_STATS:
        pil_unpack_link_stats(f.payload, f.len, &stats_);
        have_stats_ = true;
        break;
    default:
        break;
    }
}

bool PilBridge::pump(double timeout_s) {
    uint8_t buf[512];
    const size_t n = port_.read(buf, sizeof buf, timeout_s);
    if (n > 0) frame_decoder_feed(&dec_, buf, n);
    return n > 0;
}

void PilBridge::poll(double timeout_s) {
    if (pump(timeout_s)) {
        while (pump(0.0)) {
        }
    }
}

int32_t PilBridge::request(uint8_t id, const uint8_t* payload, size_t len) {
    const uint8_t seq = tx_seq_++;
    const int n = frame_encode(tx_.data(), tx_.size(), seq, id, payload, len);
    if (n <= 0) throw std::logic_error("pil bridge: frame_encode failed for id " + std::to_string(id));
    have_done_ = false;
    port_.write(tx_.data(), static_cast<size_t>(n));
    ++counters_.requests;
    const double deadline = monotonic_s() + reply_timeout_s_;
    for (;;) {
        // A DONE for an older request (one that timed out) is skipped.
        if (have_done_ && done_.seq == seq) return done_.result;
        have_done_ = false;
        const double left = deadline - monotonic_s();
        if (left <= 0) {
            ++counters_.timeouts;
            return kTimedOut;
        }
        pump(left);
    }
}

void PilBridge::reject(int32_t code) {
    uint8_t p[PIL_LEN_REJECT];
    const size_t len = pil_pack_reject(p, code);
    ++counters_.host_rejects;
    request(PIL_MSG_REJECT, p, len);
}

pil_hello_t PilBridge::connect(const pil_config_t& cfg, double timeout_s) {
    const double deadline = monotonic_s() + timeout_s;
    while (!have_hello_) {
        const double left = deadline - monotonic_s();
        if (left <= 0) {
            throw std::runtime_error("pil bridge: no HELLO from the target within " +
                                     std::to_string(timeout_s) + " s");
        }
        pump(left);
    }
    if (hello_.protocol != PIL_PROTOCOL_VERSION) {
        throw std::runtime_error("pil bridge: target speaks protocol " + std::to_string(hello_.protocol) +
                                 ", this host " + std::to_string(PIL_PROTOCOL_VERSION));
    }
    if (hello_.points_per_frame < 1 || hello_.points_per_frame > PIL_POINTS_PER_FRAME) {
        throw std::runtime_error("pil bridge: target HELLO: points per frame " +
                                 std::to_string(hello_.points_per_frame) + " outside [1, " +
                                 std::to_string(PIL_POINTS_PER_FRAME) + "]");
    }
    uint8_t p[PIL_LEN_CONFIG];
    const size_t len = pil_pack_config(p, &cfg);
    const int32_t r = request(PIL_MSG_CONFIG, p, len);
    if (r == kTimedOut) throw std::runtime_error("pil bridge: the target did not answer CONFIG");
    if (r != 0) {
        throw std::runtime_error("pil bridge: the target refused CONFIG (tick_us " +
                                 std::to_string(cfg.tick_us) + ", heartbeat timeout " +
                                 std::to_string(cfg.heartbeat_timeout_ticks) + " ticks): code " +
                                 std::to_string(r));
    }
    hello_.tick_us = cfg.tick_us;
    hello_.heartbeat_timeout_ticks = cfg.heartbeat_timeout_ticks;
    return hello_;
}

pil_link_stats_t PilBridge::link_stats() {
    have_stats_ = false;
    if (request(PIL_MSG_STATS_REQUEST, nullptr, 0) == kTimedOut || !have_stats_) {
        throw std::runtime_error("pil bridge: the target did not answer STATS_REQUEST");
    }
    return stats_;
}

void PilBridge::on_lcm(const std::string& channel, const uint8_t* data, size_t size) {
    if (channel == kChSensor) {
        ++counters_.lcm_messages;
        on_sensor(data, size);
    } else if (channel == kChPlan) {
        ++counters_.lcm_messages;
        on_plan(data, size);
    } else if (channel == kChPlanReply) {
        ++counters_.lcm_messages;
        on_plan_reply(data, size);
    }
}

void PilBridge::on_sensor(const uint8_t* data, size_t size) {
    armsil_sensor_t m;
    if (armsil_sensor_t_decode(data, 0, static_cast<int>(size), &m) != static_cast<int>(size)) {
        reject(ARMFW_E_MESSAGE);
        return;
    }
    pil_sensor_t s;
    s.utime = m.utime;
    s.tick = m.tick;
    for (int j = 0; j < 3; ++j) s.encoder_counts[j] = m.encoder_counts[j];
    uint8_t p[PIL_LEN_SENSOR];
    const size_t len = pil_pack_sensor(p, &s);
    const double t0 = monotonic_s();
    if (request(PIL_MSG_SENSOR, p, len) != kTimedOut) {
        const double dt = monotonic_s() - t0;
        ++counters_.sensor_requests;
        counters_.sensor_time_s += dt;
        if (dt > counters_.sensor_max_s) counters_.sensor_max_s = dt;
    }
}

void PilBridge::on_plan(const uint8_t* b, size_t usize) {
    const int size = static_cast<int>(usize);
    if (size < 8 || be64(b) != __armsil_plan_t_get_hash()) {
        reject(ARMFW_E_MESSAGE);  // wrong fingerprint: not a plan_t
        return;
    }
    if (size < kPlanHeaderBytes) {
        reject(ARMFW_E_MESSAGE);  // truncated header
        return;
    }
    const int count = static_cast<int16_t>((unsigned(b[kPlanCountOffset]) << 8) | b[kPlanCountOffset + 1]);
    if (count < 0 || size != kPlanHeaderBytes + kPlanWaypointBytes * count) {
        reject(ARMFW_E_MESSAGE);  // truncated, or bytes after the message
        return;
    }
    if (count > hello_.queue_capacity) {
        reject(ARMFW_E_PLAN_TOO_LONG);
        return;
    }
    armsil_plan_t m;
    if (armsil_plan_t_decode(b, 0, size, &m) != size) {
        reject(ARMFW_E_MESSAGE);  // cannot happen after the checks above (fixed layout)
        return;
    }
    pil_plan_begin_t h;
    h.utime = m.utime;
    h.plan_id = m.plan_id;
    h.shaping = m.shaping;
    h.tolerance_q16 = m.tolerance_q16;
    for (int j = 0; j < 3; ++j) {
        h.tube_q16[j] = m.tube_q16[j];
        h.max_velocity_q16[j] = m.max_velocity_q16[j];
        h.max_accel_q16[j] = m.max_accel_q16[j];
    }
    h.count = static_cast<uint16_t>(m.count);
    uint8_t p[FRAME_MAX_PAYLOAD];
    size_t len = pil_pack_plan_begin(p, &h);
    const unsigned per = hello_.points_per_frame;
    if (request(PIL_MSG_PLAN_BEGIN, p, len) != kTimedOut) {
        for (int first = 0; first < m.count; first += static_cast<int>(per)) {
            pil_plan_points_t pts;
            pts.plan_id = m.plan_id;
            pts.first = static_cast<uint16_t>(first);
            const int k = m.count - first < static_cast<int>(per) ? m.count - first : static_cast<int>(per);
            pts.count = static_cast<uint8_t>(k);
            for (int i = 0; i < k; ++i)
                for (int j = 0; j < 3; ++j) pts.waypoints_q16[i][j] = m.waypoints_q16[first + i][j];
            len = pil_pack_plan_points(p, &pts);
            if (request(PIL_MSG_PLAN_POINTS, p, len) == kTimedOut) break;
        }
    }
    armsil_plan_t_decode_cleanup(&m);
}

void PilBridge::on_plan_reply(const uint8_t* b, size_t usize) {
    const int size = static_cast<int>(usize);
    if (size < 8 || be64(b) != __armsil_plan_reply_t_get_hash() || size < kReplyStringOffset + 4) {
        reject(ARMFW_E_MESSAGE);
        return;
    }
    const int32_t len = static_cast<int32_t>(be32(b + kReplyStringOffset));
    if (len < 1 || len > size || size != kReplyFixedBytes + len) {
        reject(ARMFW_E_MESSAGE);
        return;
    }
    armsil_plan_reply_t m;
    const int n = armsil_plan_reply_t_decode(b, 0, size, &m);
    if (n < 0) {
        reject(ARMFW_E_MESSAGE);
        return;
    }
    const int64_t utime = m.utime;
    armsil_plan_reply_t_decode_cleanup(&m);
    if (n != size) {
        reject(ARMFW_E_MESSAGE);  // bytes after the message
        return;
    }
    uint8_t p[PIL_LEN_HEARTBEAT];
    const size_t plen = pil_pack_heartbeat(p, utime);
    request(PIL_MSG_HEARTBEAT, p, plen);
}

}  // namespace armsim::pil
