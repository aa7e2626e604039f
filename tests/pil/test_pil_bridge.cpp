// The PIL bridge against the SIL firmware, message for message.  One
// sequence of LCM messages -- ticks, plans (deferred, duplicate, refused, too
// long, empty, straight-line), heartbeats, and the malformed messages
// hal_lcm.c refuses (wrong fingerprint, truncated, garbage), repeated, stale
// and skipped ticks, and a planner that goes silent -- goes once to the SIL
// firmware node (firmware/hal/lcm/hal_lcm.c over the unchanged core) and once
// through the bridge and the serial protocol to the target's link layer
// compiled for the host.  Both must publish the same messages, byte for
// byte, in the same order.  (The QEMU run, tests/pil/test_pil_matches_sil.sh,
// then only has to show that the cross-compiled code computes the same.)
#include "armpil/pil_host_target.hpp"  // pil_link + fw_node, linked from libarmproto, libarmfw_app

#include <unistd.h>

#include <cmath>
#include <memory>
#include <utility>

#include "armsil/plan_reply_t.hpp"
#include "armsil/plan_t.hpp"
#include "armsil/sensor_t.hpp"
#include "armsil/status_t.hpp"
#include "armsim/sil_firmware.hpp"
#include "armsim/sil_protocol.hpp"

#include "armsil_test.h"

namespace {

using namespace armsim;
using Msg = std::pair<std::string, std::vector<uint8_t>>;

struct Capture : sil::Transport {
    std::vector<Msg> out;
    void publish(const std::string& ch, const void* d, size_t n) override {
        const auto* b = static_cast<const uint8_t*>(d);
        out.emplace_back(ch, std::vector<uint8_t>(b, b + n));
    }
    double now() const override { return 0; }
};

int32_t deg_q16(double deg) { return sil::to_q16(deg * kRadPerDeg); }

// One run key for both firmwares; every message signed with the next number
// of its channel (docs/security.md), as the plant and planner sign theirs.
const sil::RunKey kKey = [] {
    sil::RunKey k{};
    for (size_t i = 0; i < k.size(); ++i) k[i] = static_cast<uint8_t>(7 * i + 3);
    return k;
}();

std::vector<uint8_t> signed_bytes(std::vector<uint8_t> b, sil::ChannelSigner& s) {
    s.sign(kKey, b);
    return b;
}
sil::ChannelSigner g_sensor_seq, g_plan_seq, g_reply_seq;

std::vector<uint8_t> sensor(int64_t tick) {
    armsil::sensor_t m{};
    m.utime = tick * 1000;
    m.tick = tick;
    // A slow sweep of every joint, inside one turn.
    m.encoder_counts[0] = static_cast<int32_t>((tick * 3) % 16384) - 8192;
    m.encoder_counts[1] = 1000 + static_cast<int32_t>(tick % 700);
    m.encoder_counts[2] = -2000 + static_cast<int32_t>((tick * 2) % 900);
    return signed_bytes(sil::encode(m), g_sensor_seq);
}

std::vector<uint8_t> plan(int32_t id, int n, int8_t shaping, int bad_angle_at = -1) {
    armsil::plan_t p{};
    p.utime = 0;
    p.plan_id = id;
    p.shaping = shaping;
    p.tolerance_q16 = deg_q16(2);
    for (int j = 0; j < 3; ++j) {
        p.tube_q16[j] = deg_q16(2);
        p.max_velocity_q16[j] = deg_q16(60);
        p.max_accel_q16[j] = deg_q16(120);
    }
    p.count = static_cast<int16_t>(n);
    for (int i = 0; i < n; ++i) {
        p.waypoints_q16.push_back({deg_q16(-170 + (i * 7) % 340), deg_q16(10 + i % 60),
                                   deg_q16(i == bad_angle_at ? 175 : -10 - i % 90)});
    }
    return signed_bytes(sil::encode(p), g_plan_seq);
}

std::vector<uint8_t> heartbeat(int64_t tick) {
    armsil::plan_reply_t r{};
    r.utime = tick * 1000;
    r.request_id = 0;
    r.plan_id = 1;
    r.status = 0;
    r.message = "heartbeat";
    return signed_bytes(sil::encode(r), g_reply_seq);
}

/** The test's message sequence. */
std::vector<Msg> script() {
    std::vector<Msg> s;
    std::vector<uint8_t> junk(23);
    for (size_t i = 0; i < junk.size(); ++i) junk[i] = static_cast<uint8_t>(i * 37 + 11);
    s.emplace_back("ARM_PLAN", plan(1, 30, armsil::plan_t::SHAPING_LOWPASS));  // before tick 0: deferred
    s.emplace_back("ARM_PLAN_REPLY", heartbeat(0));
    int64_t tick = 0;
    for (int k = 0; k < 3000; ++k, ++tick) {
        if (k == 1000) s.emplace_back("ARM_SENSOR", sensor(tick - 1));   // the same tick again
        if (k == 1100) s.emplace_back("ARM_SENSOR", sensor(tick - 50));  // an old tick
        if (k == 1200) tick += 9;                                        // ticks skipped
        s.emplace_back("ARM_SENSOR", sensor(tick));
        if (k % 200 == 0 && k < 1600) s.emplace_back("ARM_PLAN_REPLY", heartbeat(tick));  // then silence
        switch (k) {
        case 300: s.emplace_back("ARM_PLAN", plan(1, 30, armsil::plan_t::SHAPING_LOWPASS)); break;  // duplicate
        case 400: s.emplace_back("ARM_PLAN", plan(2, 30, armsil::plan_t::SHAPING_LOWPASS, 12)); break;
        case 500: s.emplace_back("ARM_PLAN", plan(3, 300, armsil::plan_t::SHAPING_LOWPASS)); break;
        case 600: s.emplace_back("ARM_PLAN", sensor(tick)); break;  // wrong fingerprint
        case 700: {
            auto p = plan(5, 30, armsil::plan_t::SHAPING_LOWPASS);
            p.resize(p.size() - 5);  // truncated
            s.emplace_back("ARM_PLAN", p);
            break;
        }
        case 800: s.emplace_back("ARM_SENSOR", junk); break;
        case 900: {
            auto h = heartbeat(tick);
            h.resize(h.size() - 3);
            s.emplace_back("ARM_PLAN_REPLY", h);
            break;
        }
        case 950: s.emplace_back("ARM_STATUS", sensor(tick)); break;  // not a firmware input
        case 1300: s.emplace_back("ARM_PLAN", plan(6, 256, armsil::plan_t::SHAPING_LINEAR)); break;
        case 1500: s.emplace_back("ARM_PLAN", plan(7, 0, armsil::plan_t::SHAPING_LOWPASS)); break;
        default: break;
        }
    }
    return s;
}

void test_bridge_publishes_what_the_sil_firmware_publishes(void**) {
    const std::vector<Msg> in = script();

    sil::FirmwareNodeOptions fo;
    fo.key = kKey;
    sil::FirmwareNode sil_fw(fo);
    Capture sil_out;
    sil_fw.start(sil_out);
    for (const auto& [ch, b] : in) sil_fw.on_message(sil_out, ch, b.data(), b.size());

    fw_node_cfg_t cfg;
    fw_node_default_cfg(&cfg);
    pil::HostTarget target(cfg);
    std::vector<Msg> pil_out;
    pil::PilBridge bridge(target, [&](const char* ch, const void* d, size_t n) {
        const auto* b = static_cast<const uint8_t*>(d);
        pil_out.emplace_back(ch, std::vector<uint8_t>(b, b + n));
    }, kKey);
    const pil_config_t pc{cfg.servo.tick_us, cfg.heartbeat_timeout_ticks, PIL_TICK_LOCKSTEP, PIL_FORMAT_COMPACT};
    const pil_hello_t h = bridge.connect(pc, 1.0);
    assert_int_equal(h.queue_capacity, sil::FirmwareNode::queue_capacity());
    for (const auto& [ch, b] : in) bridge.on_lcm(ch, b.data(), b.size());

    // The sequence really went through the paths it was written for.
    armsil::status_t last{};
    int statuses = 0;
    bool ran_linear_plan = false;
    for (const auto& [ch, b] : sil_out.out) {
        if (ch == "ARM_STATUS") {
            assert_true(sil::decode(b.data(), b.size(), &last));
            ++statuses;
            ran_linear_plan |= last.plan_id == 6 && last.waypoint_count == 256;
        }
    }
    assert_true(statuses > 3000);
    assert_true(last.rejected_plans >= 2);      // bad angle, empty
    assert_true(last.rejected_messages >= 5);   // too long, fingerprint, truncated x2, garbage
    assert_true(last.missed_ticks >= 9 + 1);    // skipped and stale ticks
    assert_true((last.fault_flags & ARMFW_FAULT_HEARTBEAT) != 0);  // the planner went silent
    assert_true(ran_linear_plan);  // the full 256-waypoint plan went through

    assert_int_equal(pil_out.size(), sil_out.out.size());
    for (size_t i = 0; i < pil_out.size(); ++i) {
        if (pil_out[i] != sil_out.out[i]) {
            fail_msg("message %zu differs: SIL %s (%zu bytes), PIL %s (%zu bytes)", i,
                     sil_out.out[i].first.c_str(), sil_out.out[i].second.size(), pil_out[i].first.c_str(),
                     pil_out[i].second.size());
        }
    }
    assert_int_equal(bridge.counters().timeouts, 0);
    const pil_link_stats_t ls = bridge.link_stats();
    for (int r = 0; r < FRAME_DROP_COUNT; ++r) assert_int_equal(ls.dropped[r], 0);
    assert_int_equal(ls.plans_abandoned, 0);
}

/** A port that loses bytes: the bridge must give the request up (not hang)
 *  and carry on with the next one. */
class LossyPort : public pil::TargetPort {
public:
    explicit LossyPort(pil::HostTarget& t) : t_(t) {}
    void write(const uint8_t* d, size_t n) override {
        if (drop_next_) {
            drop_next_ = false;
            return;  // the frame never arrives
        }
        t_.write(d, n);
    }
    size_t read(uint8_t* b, size_t cap, double to) override { return t_.read(b, cap, to); }
    bool drop_next_ = false;

private:
    pil::HostTarget& t_;
};

void test_a_frame_lost_on_the_line_costs_one_request_not_the_run(void**) {
    fw_node_cfg_t cfg;
    fw_node_default_cfg(&cfg);
    pil::HostTarget target(cfg);
    LossyPort port(target);
    int actuators = 0;
    pil::PilBridge bridge(port, [&](const char* ch, const void*, size_t) {
        if (std::string(ch) == "ARM_ACTUATOR") ++actuators;
    }, kKey);
    bridge.set_reply_timeout(0.05);
    bridge.connect(pil_config_t{cfg.servo.tick_us, 0, PIL_TICK_LOCKSTEP, PIL_FORMAT_COMPACT}, 1.0);
    auto s0 = sensor(0), s1 = sensor(1);
    bridge.on_lcm("ARM_SENSOR", s0.data(), s0.size());
    port.drop_next_ = true;
    const double t0 = pil::monotonic_s();
    bridge.on_lcm("ARM_SENSOR", s1.data(), s1.size());
    assert_true(pil::monotonic_s() - t0 < 1.0);
    assert_int_equal(bridge.counters().timeouts, 1);
    s1 = sensor(1);  // the plant re-sends it, with a new number
    bridge.on_lcm("ARM_SENSOR", s1.data(), s1.size());
    assert_int_equal(actuators, 2);
}

/** A bridge's publish callback that keeps every message, in order. */
pil::PilBridge::Publish keep_in(std::vector<Msg>& out) {
    return [&out](const char* ch, const void* d, size_t n) {
        const auto* b = static_cast<const uint8_t*>(d);
        out.emplace_back(ch, std::vector<uint8_t>(b, b + n));
    };
}

/** Connect @p bridge in lockstep, compact format, giving requests up after 50 ms. */
void connect_lockstep(pil::PilBridge& bridge, const fw_node_cfg_t& cfg, int32_t heartbeat_timeout_ticks) {
    bridge.set_reply_timeout(0.05);
    bridge.connect(pil_config_t{cfg.servo.tick_us, heartbeat_timeout_ticks, PIL_TICK_LOCKSTEP, PIL_FORMAT_COMPACT},
                   1.0);
}

/** A port whose target answers late: what the target sends is held back
 *  until the host writes again (a host too slow to be scheduled in time). */
class LatePort : public pil::TargetPort {
public:
    explicit LatePort(pil::HostTarget& t) : t_(t) {}
    void write(const uint8_t* d, size_t n) override {
        hold_ = hold_next_;
        hold_next_ = false;
        t_.write(d, n);
    }
    size_t read(uint8_t* b, size_t cap, double to) override { return hold_ ? 0 : t_.read(b, cap, to); }
    bool hold_next_ = false;

private:
    pil::HostTarget& t_;
    bool hold_ = false;
};

fw_status_msg_t last_status_of(const std::vector<Msg>& out) {
    armsil::status_t st{};
    for (const auto& [ch, b] : out)
        if (ch == "ARM_STATUS") assert_true(sil::decode(b.data(), b.size(), &st));
    fw_status_msg_t r{};
    r.tick = st.tick;
    r.fault_flags = st.fault_flags;
    return r;
}

// A HEARTBEAT lost on the line is sent again before the next request: the
// plant's gate saw that heartbeat, so the target must have it before it
// steps on (here the planner's only one for 1100 ticks: lost, the target's
// watchdog would fire at tick 1001 and the arm hold, a trajectory SIL never
// had).  A reply that comes after the bridge gave its request up is still
// taken, and counted as late, not lost.
void test_a_heartbeat_lost_on_the_line_is_sent_again_and_a_late_reply_is_taken(void**) {
    fw_node_cfg_t cfg;
    fw_node_default_cfg(&cfg);
    pil::HostTarget target(cfg);
    LossyPort port(target);
    std::vector<Msg> out;
    pil::PilBridge bridge(port, keep_in(out), kKey);
    connect_lockstep(bridge, cfg, cfg.heartbeat_timeout_ticks);
    for (int64_t t = 0; t < 500; ++t) {
        const auto b = sensor(t);
        bridge.on_lcm("ARM_SENSOR", b.data(), b.size());
    }
    const auto hb = heartbeat(499);
    port.drop_next_ = true;
    bridge.on_lcm("ARM_PLAN_REPLY", hb.data(), hb.size());
    assert_int_equal(bridge.counters().timeouts, 1);
    for (int64_t t = 500; t <= 1100; ++t) {
        const auto b = sensor(t);
        bridge.on_lcm("ARM_SENSOR", b.data(), b.size());
    }
    const fw_status_msg_t st = last_status_of(out);
    std::printf("    tick %lld: fault_flags 0x%x, heartbeats sent again %llu\n", static_cast<long long>(st.tick),
                static_cast<unsigned>(st.fault_flags),
                static_cast<unsigned long long>(bridge.counters().heartbeat_resends));
    assert_int_equal(st.tick, 1100);
    assert_int_equal(st.fault_flags & ARMFW_FAULT_HEARTBEAT, 0);
    assert_int_equal(bridge.counters().heartbeat_resends, 1);
    assert_int_equal(bridge.counters().late_replies, 0);  // it was lost, not late

    pil::HostTarget target2(cfg);
    LatePort late(target2);
    std::vector<Msg> out2;
    pil::PilBridge b2(late, keep_in(out2), kKey);
    connect_lockstep(b2, cfg, 0);
    auto s0 = sensor(0), s1 = sensor(1);
    b2.on_lcm("ARM_SENSOR", s0.data(), s0.size());
    late.hold_next_ = true;
    b2.on_lcm("ARM_SENSOR", s1.data(), s1.size());  // given up: its answer is held back
    assert_int_equal(b2.counters().timeouts, 1);
    assert_int_equal(last_status_of(out2).tick, 0);
    s1 = sensor(1);  // the plant re-sends it
    b2.on_lcm("ARM_SENSOR", s1.data(), s1.size());
    assert_int_equal(b2.counters().late_replies, 1);
    assert_int_equal(b2.counters().unanswered_in_a_row, 0);
    assert_int_equal(last_status_of(out2).tick, 1);
}

// Free-running (the target on its own SysTick): samples are streamed, at
// most two in flight; a newer one while two are is counted late, not
// queued; the DONEs free the slots; a slot whose DONE never comes is freed
// after the reply timeout; the target's own ticks are published as they come.
void test_streamed_samples_keep_at_most_two_in_flight_and_count_the_rest_late(void**) {
    fw_node_cfg_t cfg;
    fw_node_default_cfg(&cfg);
    pil::HostTarget target(cfg);
    int actuators = 0, statuses = 0;
    pil::PilBridge bridge(target, [&](const char* ch, const void*, size_t) {
        ++(std::string(ch) == "ARM_ACTUATOR" ? actuators : statuses);
    }, kKey);
    bridge.set_reply_timeout(0.05);
    bridge.set_stream_sensors(true);
    bridge.connect(pil_config_t{1000000u / ARM_TICK_HZ, 0, PIL_TICK_SYSTICK, PIL_FORMAT_COMPACT}, 1.0);
    for (int64_t t = 0; t < 3; ++t) {
        const auto s = sensor(t);
        bridge.on_lcm("ARM_SENSOR", s.data(), s.size());
    }
    assert_int_equal(bridge.counters().sensor_requests, 2);
    assert_int_equal(bridge.counters().samples_late, 1);
    bridge.poll(0.0);  // the two DONEs
    assert_int_equal(bridge.counters().samples_taken, 2);
    auto s3 = sensor(3);
    bridge.on_lcm("ARM_SENSOR", s3.data(), s3.size());
    assert_int_equal(bridge.counters().sensor_requests, 3);
    assert_int_equal(bridge.counters().samples_late, 1);
    // The target's own ticks, on the newest sample: published unasked (the
    // first as STATUS + ACTUATOR, the base of the TICK frames after it).
    assert_int_equal(pil_link_tick(&target.link(), 1), 1);
    assert_int_equal(pil_link_tick(&target.link(), 1), 1);
    bridge.poll(0.0);
    assert_int_equal(bridge.counters().own_ticks, 1);
    assert_int_equal(actuators, 2);
    assert_int_equal(statuses, 2);
    // Two in flight whose DONEs are never read: after the reply timeout the
    // stream goes on instead of stopping for good.
    for (int64_t t = 4; t < 6; ++t) {
        const auto s = sensor(t);
        bridge.on_lcm("ARM_SENSOR", s.data(), s.size());
    }
    assert_int_equal(bridge.counters().sensor_requests, 5);
    ::usleep(60000);
    auto s6 = sensor(6);
    bridge.on_lcm("ARM_SENSOR", s6.data(), s6.size());
    assert_int_equal(bridge.counters().sensor_requests, 6);
    assert_int_equal(bridge.counters().samples_late, 1);
}

}  // namespace

int main() {
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_bridge_publishes_what_the_sil_firmware_publishes),
        cmocka_unit_test(test_a_frame_lost_on_the_line_costs_one_request_not_the_run),
        cmocka_unit_test(test_a_heartbeat_lost_on_the_line_is_sent_again_and_a_late_reply_is_taken),
        cmocka_unit_test(test_streamed_samples_keep_at_most_two_in_flight_and_count_the_rest_late),
    };
    return cmocka_run_group_tests(tests, nullptr, nullptr);
}
