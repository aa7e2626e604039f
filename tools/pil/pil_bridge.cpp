// The host half of the PIL serial link.  The LCM-side checks are those of
// firmware/hal/lcm/hal_lcm.c: the same raw checks (armfw/hal/lcm_wire.h) and
// the same generated C decoders and encoders, because a PIL run must publish
// the bytes a SIL run publishes: any difference between the two has to come
// from the target, never from the bridge.
#include "armpil/pil_bridge.hpp"

#include <time.h>

#include <climits>
#include <cstring>
#include <string>

#include "armfw/hal/lcm_wire.h"
#include "armfw/proto/pil_link.h"
#include "armfw/status.h"
#include "armsil_actuator_t.h"
#include "armsil_plan_reply_t.h"
#include "armsil_plan_t.h"
#include "armsil_sensor_t.h"
#include "armsil_status_t.h"

namespace armsim::pil {

namespace {

constexpr int32_t kTimedOut = INT32_MIN;

}  // namespace

double monotonic_s() {
    timespec ts{};
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return static_cast<double>(ts.tv_sec) + 1e-9 * static_cast<double>(ts.tv_nsec);
}

PilBridge::PilBridge(TargetPort& port, Publish publish, const sil::RunKey& key)
    : port_(port), publish_(std::move(publish)), tx_(FRAME_MAX_SIZE), enc_(512), key_(key) {
    frame_decoder_init(&dec_, pil_rules_to_host, pil_rules_to_host_count, &PilBridge::frame_cb,
                       nullptr, this);
}

void PilBridge::frame_cb(void* ctx, const frame_t* f) { static_cast<PilBridge*>(ctx)->on_frame(*f); }

void PilBridge::on_frame(const frame_t& f) {
    ++counters_.frames_in;
    switch (f.id) {
    case PIL_MSG_STATUS:
    case PIL_MSG_STATUS_BASE: {
        pil_status_t s;
        pil_unpack_status(f.payload, f.len, &s);
        // Either restarts the TICK differences (pil_msg.h): prev = prev2 = it.
        st_prev_ = st_prev2_ = s;
        st_seq_ = f.seq;
        st_valid_ = true;
        if (f.id == PIL_MSG_STATUS) publish_status(s);
        break;
    }
    case PIL_MSG_ACTUATOR: {
        pil_actuator_t a;
        pil_unpack_actuator(f.payload, f.len, &a);
        publish_actuator(a);
        break;
    }
    case PIL_MSG_TICK: {
        pil_tick_t h;
        pil_status_t s;
        if (!st_valid_ || f.payload[3] != st_seq_ ||
            pil_unpack_tick(f.payload, f.len, &h, &s, &st_prev_, &st_prev2_) != 0) {
            // Its base was lost (or it does not decode against the base this
            // side has): this tick's status and actuator are lost, the
            // request still done; the next request first asks for the base.
            ++counters_.tick_gaps;
            st_valid_ = false;
            need_resync_ = true;
            if ((f.payload[2] & (PIL_TICK_DONE_FOLLOWS | PIL_TICK_OWN)) == 0) {
                done_.seq = f.payload[0];
                done_.result = static_cast<int8_t>(f.payload[1]);
                on_done(done_.seq);
            }
            break;
        }
        st_prev2_ = st_prev_;
        st_prev_ = s;
        st_seq_ = f.seq;
        publish_status(s);
        // The actuator of the tick is the status's (the target sends the
        // full frames whenever it is not).
        pil_actuator_t a;
        a.utime = s.utime;
        a.tick = s.tick;
        for (int j = 0; j < 3; ++j) a.voltage_q16[j] = s.voltage_q16[j];
        a.mode = s.mode;
        publish_actuator(a);
        if ((h.flags & (PIL_TICK_DONE_FOLLOWS | PIL_TICK_OWN)) == 0) {
            done_.seq = h.seq;
            done_.result = h.result;
            on_done(done_.seq);
        }
        if (h.flags & PIL_TICK_OWN) ++counters_.own_ticks;
        break;
    }
    case PIL_MSG_DONE:
        pil_unpack_done(f.payload, f.len, &done_);
        on_done(done_.seq);
        if (done_.result == PIL_LINK_SAMPLED && samples_done_ < samples_sent_) {
            const double dt = monotonic_s() - in_flight_at_[0];
            in_flight_at_[0] = in_flight_at_[1];
            ++samples_done_;
            ++counters_.samples_taken;
            counters_.sample_latency_s += dt;
            if (dt > counters_.sample_latency_max_s) counters_.sample_latency_max_s = dt;
        }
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

void PilBridge::on_done(uint8_t seq) {
    have_done_ = true;
    // Any answer shows the target alive; one to a request given up was late.
    counters_.unanswered_in_a_row = 0;
    for (size_t i = 0; i < gave_up_n_; ++i) {
        if (gave_up_[i] == seq) {
            ++counters_.late_replies;
            gave_up_[i] = gave_up_[--gave_up_n_];
            break;
        }
    }
}

void PilBridge::publish_status(const pil_status_t& s) {
    armsil_status_t m;
    std::memset(&m, 0, sizeof m);
    // Field for field from the one list (hal_lcm.c checks at compile time
    // that the generated status_t has exactly its fields, types and order,
    // then the authentication tail, which is signed here as hal_lcm.c signs it).
    const pil_status_t* src = &s;
    armsil_status_t* dst = &m;
    ARMFW_STATUS_COPY_FIELDS(ARMFW_STATUS_MSG_FIELDS);
    const int n = armsil_status_t_encode(enc_.data(), 0, static_cast<int>(enc_.size()), &m);
    if (n > 0) {
        key_.sign(enc_.data(), static_cast<size_t>(n), ++status_seq_);
        publish_(LCM_WIRE_CH_STATUS, enc_.data(), static_cast<size_t>(n));
        ++counters_.published;
    }
}

void PilBridge::publish_actuator(const pil_actuator_t& a) {
    armsil_actuator_t m;
    std::memset(&m, 0, sizeof m);
    m.utime = a.utime;
    m.tick = a.tick;
    for (int j = 0; j < 3; ++j) m.voltage_q16[j] = a.voltage_q16[j];
    m.mode = a.mode;
    const int n = armsil_actuator_t_encode(enc_.data(), 0, static_cast<int>(enc_.size()), &m);
    if (n > 0) {
        key_.sign(enc_.data(), static_cast<size_t>(n), ++actuator_seq_);
        publish_(LCM_WIRE_CH_ACTUATOR, enc_.data(), static_cast<size_t>(n));
        ++counters_.published;
    }
}

bool PilBridge::pump(double timeout_s) {
    uint8_t buf[512];
    const size_t n = port_.read(buf, sizeof buf, timeout_s);
    counters_.bytes_in += n;
    if (n > 0) frame_decoder_feed(&dec_, buf, n);
    return n > 0;
}

void PilBridge::poll(double timeout_s) {
    if (pump(timeout_s)) {
        while (pump(0.0)) {
        }
    }
}

uint8_t PilBridge::send(uint8_t id, const uint8_t* payload, size_t len) {
    if (need_resync_ && id != PIL_MSG_RESYNC) {
        need_resync_ = false;
        if (request(PIL_MSG_RESYNC, nullptr, 0) == kTimedOut) need_resync_ = true;
    }
    if (heartbeat_pending_ && id != PIL_MSG_HEARTBEAT && id != PIL_MSG_RESYNC) {
        ++counters_.heartbeat_resends;
        send_heartbeat();
    }
    const uint8_t seq = tx_seq_++;
    const int n = frame_encode(tx_.data(), tx_.size(), seq, id, payload, len);
    if (n <= 0) throw std::logic_error("pil bridge: frame_encode failed for id " + std::to_string(id));
    port_.write(tx_.data(), static_cast<size_t>(n));
    counters_.bytes_out += static_cast<uint64_t>(n);
    ++counters_.requests;
    return seq;
}

int32_t PilBridge::request(uint8_t id, const uint8_t* payload, size_t len) {
    have_done_ = false;
    const uint8_t seq = send(id, payload, len);
    have_done_ = have_done_ && done_.seq == seq;  // (a RESYNC's DONE is not this one)
    const double deadline = monotonic_s() + reply_timeout_s_;
    for (;;) {
        // A DONE for an older request (one that timed out) is skipped.
        if (have_done_ && done_.seq == seq) {
            // The target answers in order: no request before this one can
            // be answered now (and their SEQs come round again).
            gave_up_n_ = 0;
            return done_.result;
        }
        have_done_ = false;
        const double left = deadline - monotonic_s();
        if (left <= 0) {
            ++counters_.timeouts;
            ++counters_.unanswered_in_a_row;
            if (gave_up_n_ == sizeof gave_up_) {
                std::memmove(gave_up_, gave_up_ + 1, sizeof gave_up_ - 1);
                --gave_up_n_;
            }
            gave_up_[gave_up_n_++] = seq;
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
    // Sent again while unanswered, until the connect deadline: the line may
    // not carry host bytes yet when HELLO arrives (QEMU's pty starts reading
    // only once it has noticed the slave open).  CONFIG before the first
    // tick only restarts the firmware with it, so a repeat changes nothing.
    int32_t r = request(PIL_MSG_CONFIG, p, len);
    while (r == kTimedOut && monotonic_s() < deadline) {
        --counters_.timeouts;  // counted as a re-sent CONFIG, not as a lost reply of the run
        --gave_up_n_;          // nor its answer, should it come, as a late one
        ++counters_.config_resends;
        r = request(PIL_MSG_CONFIG, p, len);
    }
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
    if (channel == LCM_WIRE_CH_SENSOR) {
        ++counters_.lcm_messages;
        on_sensor(data, size);
    } else if (channel == LCM_WIRE_CH_PLAN) {
        ++counters_.lcm_messages;
        on_plan(data, size);
    } else if (channel == LCM_WIRE_CH_PLAN_REPLY) {
        ++counters_.lcm_messages;
        on_plan_reply(data, size);
    }
}

bool PilBridge::authentic(sil::ChannelGuard& g, const uint8_t* data, size_t size) {
    if (g.accept(key_, data, size)) return true;
    ++counters_.auth_rejects;
    reject(ARMFW_E_AUTH);
    return false;
}

void PilBridge::on_sensor(const uint8_t* data, size_t size) {
    armsil_sensor_t m;
    if (!authentic(sensor_guard_, data, size)) return;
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
    if (stream_sensors_) {
        // A DONE lost on the line must not stop the stream for good.
        if (monotonic_s() - sample_sent_at_ > reply_timeout_s_) samples_done_ = samples_sent_;
        if (samples_sent_ - samples_done_ >= 2) {
            ++counters_.samples_late;
            return;
        }
        send(PIL_MSG_SENSOR, p, len);
        sample_sent_at_ = monotonic_s();
        in_flight_at_[samples_sent_ - samples_done_] = sample_sent_at_;
        ++samples_sent_;
        ++counters_.sensor_requests;
        return;
    }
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
    // The target's queue, as HELLO announced it, stands for TRACKER_CAPACITY.
    const int rc = lcm_wire_check_plan(b, usize, __armsil_plan_t_get_hash(), hello_.queue_capacity, nullptr);
    if (rc != ARMFW_OK) {
        reject(rc);
        return;
    }
    if (!authentic(plan_guard_, b, usize)) return;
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
    if (lcm_wire_check_plan_reply(b, usize, __armsil_plan_reply_t_get_hash()) != ARMFW_OK) {
        reject(ARMFW_E_MESSAGE);
        return;
    }
    if (!authentic(reply_guard_, b, usize)) return;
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
    if (!heartbeat_pending_ || utime > heartbeat_utime_) heartbeat_utime_ = utime;
    send_heartbeat();
}

int32_t PilBridge::send_heartbeat() {
    uint8_t p[PIL_LEN_HEARTBEAT];
    const size_t plen = pil_pack_heartbeat(p, heartbeat_utime_);
    const int32_t r = request(PIL_MSG_HEARTBEAT, p, plen);
    heartbeat_pending_ = r == kTimedOut;
    return r;
}

}  // namespace armsim::pil
