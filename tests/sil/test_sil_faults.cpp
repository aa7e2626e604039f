// SIL fault behaviour, on the deterministic in-process bus: the same plant,
// firmware (core + LCM HAL) and planner nodes as the three-process run, with
// a process "dying" (its node stops answering) or a bad message injected at
// an exact tick.
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <set>
#include <string>
#include <vector>

#include "armfw/status.h"
#include "armsil/actuator_t.hpp"
#include "armsil/obstacles_t.hpp"
#include "armsil/plan_reply_t.hpp"
#include "armsil/plan_t.hpp"
#include "armsil/sensor_t.hpp"
#include "armsil/status_t.hpp"
#include "armsim/plan_service.hpp"
#include "armsim/sil_batch.hpp"
#include "armsim/sil_firmware.hpp"
#include "armsim/sil_node.hpp"
#include "armsim/sil_protocol.hpp"

#include "armsil_test.h"  // last: CMocka's fail() macro clashes with <ios>

using namespace armsim;
using namespace armsim::sil;

namespace {

const char* const kScenario = "host_sim/scenarios/ch8_2_two_spheres.json";

// A node that stops receiving (as if its process were killed) once a
// message on `watch` carries a tick >= die_at.
class Mortal : public SilNode {
public:
    Mortal(SilNode* inner, std::string watch, int64_t die_at)
        : inner_(inner), watch_(std::move(watch)), die_at_(die_at) {}
    std::vector<std::string> channels() const override { return inner_->channels(); }
    void start(Transport& t) override { inner_->start(t); }
    void on_message(Transport& t, const std::string& ch, const uint8_t* d, size_t n) override {
        if (dead_) return;
        if (ch == watch_) {
            int64_t tick = -1;
            armsil::sensor_t s;
            armsil::status_t st;
            if (ch == kChSensor && decode(d, n, &s)) tick = s.tick;
            if (ch == kChStatus && decode(d, n, &st)) tick = st.tick;
            if (tick >= die_at_) {
                dead_ = true;
                return;
            }
        }
        inner_->on_message(t, ch, d, n);
    }
    double next_deadline() const override { return dead_ ? 1e300 : inner_->next_deadline(); }
    void on_deadline(Transport& t) override {
        if (!dead_) inner_->on_deadline(t);
    }
    bool finished() const override { return dead_ || inner_->finished(); }

private:
    SilNode* inner_;
    std::string watch_;
    int64_t die_at_;
    bool dead_ = false;
};

// Publishes `bytes` on ARM_PLAN right after the status of tick `at`, signed
// with the run key (the nodes' default) and numbered after the planner's last
// plan, as a trusted but faulty sender would (unless `sign` is false: a forgery).
class Injector : public SilNode {
public:
    Injector(int64_t at, std::vector<uint8_t> bytes, bool sign = true)
        : at_(at), bytes_(std::move(bytes)), sign_(sign) {}
    std::vector<std::string> channels() const override { return {kChStatus, kChPlan}; }
    void start(Transport&) override {}
    void on_message(Transport& t, const std::string& ch, const uint8_t* d, size_t n) override {
        if (ch == kChPlan) {
            if (n >= MSG_AUTH_TAIL_BYTES) last_seq_ = std::max(last_seq_, msg_auth_seq(d, n));
            return;
        }
        armsil::status_t st;
        if (done_ || !decode(d, n, &st) || st.tick < at_) return;
        done_ = true;
        if (sign_ && bytes_.size() >= MSG_AUTH_TAIL_BYTES)
            sign_message(RunKey{}, bytes_.data(), bytes_.size(), last_seq_ + 1);
        t.publish(kChPlan, bytes_);
    }
    bool finished() const override { return false; }

private:
    int64_t at_;
    std::vector<uint8_t> bytes_;
    bool sign_;
    int64_t last_seq_ = 0;
    bool done_ = false;
};

struct World {
    Scenario sc;
    SilSetup setup;
    std::unique_ptr<PlantNode> plant;
    std::unique_ptr<FirmwareNode> fw;
    std::unique_ptr<PlannerNode> planner;
    InProcBus bus;
    explicit World(double timeout_s = 0, const char* scenario = kScenario, const RunKey& key = {}) {
        sc = load_scenario(scenario);
        SilOverrides ov;
        if (timeout_s > 0) ov.timeout_s = timeout_s;
        PreparedRun run = prepare_sil_run(sc, ov);
        setup = run.setup;
        PlantNodeOptions pn;
        pn.key = key;
        plant = std::make_unique<PlantNode>(setup, make_arm_plant(setup), pn);
        FirmwareNodeOptions fo;
        fo.key = key;
        fw = std::make_unique<FirmwareNode>(fo);
        PlannerNodeOptions po;
        po.queue_capacity = FirmwareNode::queue_capacity();
        po.key = key;
        planner = std::make_unique<PlannerNode>(setup, run.plan, po);
    }
    // The three nodes on `b` (the plant essential).
    void attach_to(InProcBus& b) {
        b.attach(plant.get());
        b.attach(fw.get(), false);
        b.attach(planner.get(), false);
    }
};

std::string clean_trajectory() {
    World w;
    w.bus.attach(w.plant.get());
    w.bus.attach(w.fw.get(), false);
    w.bus.attach(w.planner.get(), false);
    w.bus.run();
    return trajectory_csv(w.setup, w.plant->record());
}

armsil::plan_t plan(int32_t id, int count, double sigma_deg) {
    armsil::plan_t p;
    p.utime = 0;
    p.plan_id = id;
    p.shaping = armsil::plan_t::SHAPING_LOWPASS;
    p.tolerance_q16 = to_q16(2.0 * kRadPerDeg);
    for (int j = 0; j < 3; ++j) {
        p.tube_q16[j] = to_q16(2.0 * kRadPerDeg);
        p.max_velocity_q16[j] = to_q16(1.0);
        p.max_accel_q16[j] = to_q16(2.0);
    }
    p.count = static_cast<int16_t>(count);
    for (int i = 0; i < count; ++i) p.waypoints_q16.push_back({0, to_q16(sigma_deg * kRadPerDeg), 0});
    return p;
}

// A bad plan at tick 1500: rejected and counted, and the motion is exactly
// the motion of the run without it.
void expect_rejected_and_motion_kept(const std::vector<uint8_t>& bad, bool counts_as_plan,
                                     int expected_code, bool sign = true) {
    static const std::string clean = clean_trajectory();
    World w;
    Injector inj(1500, bad, sign);
    w.bus.attach(w.plant.get());
    w.bus.attach(w.fw.get(), false);
    w.bus.attach(w.planner.get(), false);
    w.bus.attach(&inj, false);
    w.bus.run();
    const RunRecord& rec = w.plant->record();
    const auto& last = rec.ticks.back().status;
    std::printf("    rejected_plans %d rejected_messages %d last_error %d\n", last.rejected_plans,
                last.rejected_messages, last.last_error);
    assert_string_equal(rec.status.c_str(), "reached_goal");
    assert_int_equal(last.rejected_plans, counts_as_plan ? 1 : 0);
    assert_int_equal(last.rejected_messages, counts_as_plan ? 0 : 1);
    assert_int_equal(last.last_error, expected_code);
    assert_int_equal(last.plan_id, rec.plans.back().plan_id);
    // Before the injection the counters were clean.
    assert_int_equal(rec.ticks.at(1400).status.rejected_plans + rec.ticks.at(1400).status.rejected_messages, 0);
    assert_true(trajectory_csv(w.setup, rec) == clean);
}

void test_plan_with_out_of_range_angle_is_rejected_and_motion_kept(void** state) {
    (void)state;
    expect_rejected_and_motion_kept(encode(plan(900001, 2, 200.0)), true, ARMFW_E_ANGLE_RANGE);
}

// docs/security.md: a plan that would move the arm, but not signed with the
// run key (here: another key), is refused by authentication before any check.
void test_plan_signed_with_another_key_is_rejected_and_motion_kept(void** state) {
    (void)state;
    std::vector<uint8_t> b = encode(plan(900004, 2, 10.0));
    RunKey other{};
    other[0] = 1;
    sign_message(other, b.data(), b.size(), 1000);
    expect_rejected_and_motion_kept(b, false, ARMFW_E_AUTH, false);
}

void test_message_with_wrong_fingerprint_is_rejected_and_motion_kept(void** state) {
    (void)state;
    armsil::sensor_t s;
    s.utime = 0;
    s.tick = 0;
    s.encoder_counts[0] = s.encoder_counts[1] = s.encoder_counts[2] = 0;
    expect_rejected_and_motion_kept(encode(s), false, ARMFW_E_MESSAGE);
}

void test_truncated_plan_is_rejected_and_motion_kept(void** state) {
    (void)state;
    std::vector<uint8_t> b = encode(plan(900002, 3, 10.0));
    b.resize(b.size() - 5);
    expect_rejected_and_motion_kept(b, false, ARMFW_E_MESSAGE);
}

void test_plan_longer_than_the_queue_is_rejected_and_motion_kept(void** state) {
    (void)state;
    expect_rejected_and_motion_kept(encode(plan(900003, FirmwareNode::queue_capacity() + 44, 10.0)),
                                    false, ARMFW_E_PLAN_TOO_LONG);
}

void test_planner_death_makes_firmware_hold_its_pose_and_report_the_fault(void** state) {
    (void)state;
    World w;
    const int64_t die_at = 2000;
    Mortal planner(w.planner.get(), kChStatus, die_at);
    w.bus.attach(w.plant.get());
    w.bus.attach(w.fw.get(), false);
    w.bus.attach(&planner, false);
    w.bus.run();
    const RunRecord& rec = w.plant->record();
    assert_string_equal(rec.status.c_str(), "fault");
    // Find the fault onset: within the firmware's timeout after the last heartbeat.
    size_t onset = 0;
    while (onset < rec.ticks.size() && rec.ticks[onset].status.mode != armsil::status_t::MODE_FAULT) ++onset;
    assert_true(onset < rec.ticks.size());
    const int64_t timeout = FirmwareNode::default_heartbeat_timeout_ticks();
    assert_true(static_cast<int64_t>(onset) > die_at);
    assert_true(static_cast<int64_t>(onset) <= die_at + timeout + 1);
    const auto& st = rec.ticks.back().status;
    assert_true((static_cast<uint32_t>(st.fault_flags) & ARMFW_FAULT_HEARTBEAT) != 0);
    // The plant stays within 1 deg of the pose at the fault for 2 s of sim time.
    const size_t hold = static_cast<size_t>(2.0 / w.setup.tick_s());
    assert_true(rec.ticks.size() >= onset + hold);
    const JointVec q0 = rec.ticks[onset].q_true;
    double worst = 0;
    for (size_t i = onset; i < onset + hold; ++i) {
        worst = std::max(worst, (rec.ticks[i].q_true - q0).cwiseAbs().maxCoeff());
    }
    std::printf("    fault at tick %zu, largest joint motion over 2 s: %.4f deg\n", onset, worst * kDegPerRad);
    assert_true(worst * kDegPerRad < 1.0);
}

// The planner of a loaded machine: its socket overflows and it loses the
// first copy of every status with a tick in [lose_from, lose_to) (a copy
// sent again gets through); and from the status of tick mute_from to that
// of tick mute_to it is not scheduled at all, hearing and sending nothing.
class LossyPlanner : public SilNode {
public:
    LossyPlanner(SilNode* inner, int64_t lose_from, int64_t lose_to, int64_t mute_from = -1,
                 int64_t mute_to = -1)
        : inner_(inner), lose_from_(lose_from), lose_to_(lose_to), mute_from_(mute_from), mute_to_(mute_to) {}
    std::vector<std::string> channels() const override { return inner_->channels(); }
    void start(Transport& t) override { inner_->start(t); }
    void on_message(Transport& t, const std::string& ch, const uint8_t* d, size_t n) override {
        armsil::status_t st;
        if (ch == kChStatus && decode(d, n, &st)) {
            if (st.tick >= mute_from_ && st.tick < mute_to_) muted_ = true;
            if (st.tick >= mute_to_) muted_ = false;
            if (st.tick >= lose_from_ && st.tick < lose_to_ && lost_.insert(st.tick).second) return;
        }
        if (!muted_) inner_->on_message(t, ch, d, n);
    }
    double next_deadline() const override { return muted_ ? 1e300 : inner_->next_deadline(); }
    void on_deadline(Transport& t) override {
        if (!muted_) inner_->on_deadline(t);
    }
    bool finished() const override { return inner_->finished(); }

private:
    SilNode* inner_;
    int64_t lose_from_, lose_to_, mute_from_, mute_to_;
    bool muted_ = false;
    std::set<int64_t> lost_;
};

bool any_note_has(const RunRecord& rec, const char* what) {
    for (const auto& n : rec.notes)
        if (n.find(what) != std::string::npos) return true;
    return false;
}

// Lost statuses are not a dead planner.  The planner heartbeats on the
// statuses it sees; it lost all of ticks 1000..1799, so it had nothing to
// heartbeat on at the gates of ticks 1250, 1500 and 1750, and (the plant
// making no new status while it waits) never would have: the gate used to
// give up after 2 s, the plant ran on and the firmware faulted at tick
// 1751.  The plant now repeats its last sensor_t while it waits, the
// repeated status reaches the planner, and the run is the clean run.
void test_planner_that_lost_a_window_of_statuses_is_waited_for_not_faulted(void** state) {
    (void)state;
    static const std::string clean = clean_trajectory();
    World w;
    LossyPlanner planner(w.planner.get(), 1000, 1800);
    w.bus.attach(w.plant.get());
    w.bus.attach(w.fw.get(), false);
    w.bus.attach(&planner, false);
    w.bus.run();
    const RunRecord& rec = w.plant->record();
    std::printf("    %s after %lld gate waits; notes %zu\n", rec.status.c_str(),
                static_cast<long long>(rec.heartbeat_gate_waits), rec.notes.size());
    assert_string_equal(rec.status.c_str(), "reached_goal");
    assert_int_equal(rec.ticks.back().status.fault_flags, 0);
    assert_true(rec.heartbeat_gate_waits >= 3);
    assert_false(any_note_has(rec, "gate dropped"));
    assert_true(trajectory_csv(w.setup, rec) == clean);
}

// A planner silent for longer than heartbeat_wait_s is taken for dead (the
// gate is dropped, noted); heard again, the gate is back.  Here it is not
// scheduled from status 1000 to status 1260: the plant gives up on it after
// 2 s at the gate of tick 1250 and runs on under the firmware's own timeout
// (1000 ticks past the newest heartbeat, 750); the planner heartbeats on
// status 1260, in time, and the gate is restored, which the run needs: the
// planner later loses the statuses of ticks 3000..3799, which a dropped
// gate would have let the firmware fault on (at tick 3751).
void test_gate_dropped_for_a_silent_planner_comes_back_when_it_is_heard(void** state) {
    (void)state;
    static const std::string clean = clean_trajectory();
    World w;
    LossyPlanner planner(w.planner.get(), 3000, 3800, 1000, 1260);
    w.bus.attach(w.plant.get());
    w.bus.attach(w.fw.get(), false);
    w.bus.attach(&planner, false);
    w.bus.run();
    const RunRecord& rec = w.plant->record();
    for (const auto& n : rec.notes) std::printf("    note: %s\n", n.c_str());
    assert_string_equal(rec.status.c_str(), "reached_goal");
    assert_true(any_note_has(rec, "heartbeat gate dropped at tick 1250: planner silent for 2.0 s"));
    assert_true(any_note_has(rec, "heartbeat gate restored"));
    assert_true(trajectory_csv(w.setup, rec) == clean);
}

void test_firmware_death_ends_the_run_with_an_error_naming_the_missing_tick(void** state) {
    (void)state;
    World w;
    Mortal fw(w.fw.get(), kChSensor, 1234);
    w.bus.attach(w.plant.get());
    w.bus.attach(&fw, false);
    w.bus.attach(w.planner.get(), false);
    w.bus.run();  // returns: the plant gives up after its re-sends (no hang)
    const RunRecord& rec = w.plant->record();
    std::printf("    %s\n", rec.error.c_str());
    assert_string_equal(rec.status.c_str(), "no_reply");
    assert_non_null(std::strstr(rec.error.c_str(), "tick 1234"));
    assert_int_equal(static_cast<int>(rec.ticks.size()), 1234);
    assert_int_equal(rec.sensor_resends, PlantNodeOptions{}.reply_max_resends);
}

// A transport that only records (node-level tests of the handlers).
class Recorder : public Transport {
public:
    void publish(const std::string& channel, const void*, size_t) override { sent.push_back(channel); }
    double now() const override { return 0.0; }
    std::vector<std::string> sent;
};

// A trusted sender's mistake: the message signed with the in-process run
// key (all zero) and a fresh sequence number, so it passes authentication
// and reaches the receiver's value checks (an unsigned one is refused before
// them, as rejected_auth).
std::vector<uint8_t> trusted(std::vector<uint8_t> b) {
    static int64_t seq = 1000000;
    sign_message(RunKey{}, b.data(), b.size(), ++seq);
    return b;
}

std::vector<uint8_t> reply_bytes(int32_t request_id, int64_t utime) {
    armsil::plan_reply_t r;
    r.utime = utime;
    r.request_id = request_id;
    r.plan_id = 1;
    r.status = armsil::plan_reply_t::STATUS_SOLVED;
    r.message = "forged";
    return encode(r);
}

void test_plan_reply_with_string_length_zero_is_dropped_not_thrown(void** state) {
    (void)state;
    World w;
    Recorder t;
    w.plant->start(t);
    std::vector<uint8_t> b = reply_bytes(0, 0);
    for (int k = 0; k < 4; ++k) b[LCM_WIRE_REPLY_STRING_OFFSET + k] = 0;
    // The generated decoder throws std::length_error on it: it killed arm_plant.
    b = trusted(b);
    w.plant->on_message(t, kChPlanReply, b.data(), b.size());
    b = trusted(b);
    w.plant->deliver(t, kChPlanReply, b.data(), b.size());
    assert_int_equal(w.plant->dropped_messages(), 2);
    assert_false(w.plant->finished());
}

void test_replies_to_revisions_never_published_are_dropped_so_memory_stays_bounded(void** state) {
    (void)state;
    World w;
    Recorder t;
    w.plant->start(t);
    // Distinct request ids used to be kept forever (PlantNode::replies_).
    for (int32_t id = 1; id <= 100000; ++id) {
        const std::vector<uint8_t> b = trusted(reply_bytes(id, 0));
        w.plant->deliver(t, kChPlanReply, b.data(), b.size());
    }
    // A heartbeat from the future, too.
    const std::vector<uint8_t> f = trusted(reply_bytes(0, INT64_MAX));
    w.plant->deliver(t, kChPlanReply, f.data(), f.size());
    assert_int_equal(w.plant->dropped_messages(), 100001);
}

void test_actuator_for_another_tick_or_out_of_range_is_dropped(void** state) {
    (void)state;
    World w;
    Recorder t;
    w.plant->start(t);
    armsil::actuator_t a{};
    a.tick = 0;
    a.utime = 0;
    a.voltage_q16[0] = to_q16(1e4);  // far above the supply
    std::vector<uint8_t> b = trusted(encode(a));
    w.plant->deliver(t, kChActuator, b.data(), b.size());
    a.voltage_q16[0] = 0;
    a.tick = 5;  // not the tick sent
    a.utime = 5000;
    b = trusted(encode(a));
    w.plant->deliver(t, kChActuator, b.data(), b.size());
    a.tick = 0;
    a.utime = 123;  // not the time of tick 0
    b = trusted(encode(a));
    w.plant->deliver(t, kChActuator, b.data(), b.size());
    assert_int_equal(w.plant->dropped_messages(), 3);
}

void test_forged_obstacles_are_dropped_and_later_real_updates_still_apply(void** state) {
    (void)state;
    World w;
    int plans = 0;
    PlannerNodeOptions po;
    po.queue_capacity = FirmwareNode::queue_capacity();
    PlannerNode planner(
        w.setup,
        [&](const ObstacleSet&, const JointVec& start, const Endpoint&) {
            ++plans;
            PlanOutcome o;
            o.waypoints = {start};
            return o;
        },
        po);
    Recorder t;
    planner.start(t);
    assert_int_equal(plans, 1);
    auto forged = [](int32_t revision, std::vector<double> sphere) {
        armsil::obstacles_t o{};
        o.revision = revision;
        o.n_spheres = 1;
        o.spheres = {sphere};
        return trusted(encode(o));
    };
    const double nan = std::nan(""), inf = INFINITY;
    for (const auto& b : {forged(INT32_MAX, {0.5, 0, 0.5, 0.1}), forged(1, {nan, 0, 0, 0.1}),
                          forged(1, {inf, 0, 0, 0.1}), forged(1, {1e308, 0, 0, 0.1}), forged(1, {0.5, 0, 0.5, -1})}) {
        planner.deliver(t, kChObstacles, b.data(), b.size());
    }
    // A count far beyond the bytes: refused before the decoder allocates.
    std::vector<uint8_t> big = forged(1, {0.5, 0, 0.5, 0.1});
    big[8 + 8 + 4] = 0x7f;
    big = trusted(big);
    planner.deliver(t, kChObstacles, big.data(), big.size());
    assert_int_equal(planner.dropped_messages(), 6);
    assert_int_equal(plans, 1);  // nothing re-planned
    const std::vector<uint8_t> real = forged(1, {0.5, 0, 0.5, 0.1});
    planner.deliver(t, kChObstacles, real.data(), real.size());
    assert_int_equal(plans, 2);
    assert_int_equal(planner.dropped_messages(), 6);
}

// Two runs on one bus by mistake (as two arm_sil runs on one LCM port): each
// hears every message of the other, and only its run key tells them apart.
// Both must run exactly as they would alone.  With status_t unsigned, one
// run's planner took the other's status: its heartbeats and replies were
// stamped with the other run's sim time (refused by its own firmware and
// plant: a heartbeat fault or a stalled re-plan), and its plant could record
// the other run's status as its own.
void test_two_runs_on_one_bus_are_kept_apart_by_their_run_keys(void** state) {
    (void)state;
    const char* const scenarios[2] = {kScenario, "tests/sil/data/replan_sphere.json"};
    RunKey keys[2] = {};
    keys[0][0] = 0xa;
    keys[1][0] = 0xb;
    std::string alone[2];
    for (int r = 0; r < 2; ++r) {
        World w(0, scenarios[r], keys[r]);
        w.attach_to(w.bus);
        w.bus.run();
        assert_string_equal(w.plant->record().status.c_str(), "reached_goal");
        alone[r] = trajectory_csv(w.setup, w.plant->record());
    }
    World a(0, scenarios[0], keys[0]), b(0, scenarios[1], keys[1]);
    InProcBus shared;
    a.attach_to(shared);
    b.attach_to(shared);
    shared.run();
    for (World* w : {&a, &b}) {
        const RunRecord& rec = w->plant->record();
        std::printf("    %s: %s%s%s, refused by authentication: plant %llu, firmware %llu, planner %llu\n",
                    w->setup.name.c_str(), rec.status.c_str(), rec.error.empty() ? "" : ": ",
                    rec.error.c_str(),
                    static_cast<unsigned long long>(rec.rejected_auth.at("arm_plant")),
                    static_cast<unsigned long long>(w->fw->rejected_auth()),
                    static_cast<unsigned long long>(w->planner->rejected_auth()));
        assert_string_equal(rec.status.c_str(), "reached_goal");
        assert_int_equal(rec.ticks.back().status.fault_flags, 0);
        assert_true(rec.rejected_auth.at("arm_plant") > 0);
        assert_true(w->fw->rejected_auth() > 0);
        assert_true(w->planner->rejected_auth() > 0);
    }
    assert_true(trajectory_csv(a.setup, a.plant->record()) == alone[0]);
    assert_true(trajectory_csv(b.setup, b.plant->record()) == alone[1]);
}

armsil::plan_request_t goal_request(int32_t id, double goal_alpha_deg) {
    return plan_request_msg(std::nullopt, Endpoint::joints(JointVec(goal_alpha_deg, 20, 40) * kRadPerDeg),
                            ObstacleSet{}, id, 0);
}

// A set_goal request (plan_request_t) in a run: another key is refused and
// counted, bad values and an array count beyond the bytes are dropped and
// counted, nothing re-plans; the real one re-plans to its goal, and that
// goal stays for the next obstacle re-plan.
void test_bad_plan_requests_are_dropped_and_a_real_one_moves_the_goal(void** state) {
    (void)state;
    World w;
    std::vector<Endpoint> goals;
    PlannerNodeOptions po;
    po.queue_capacity = FirmwareNode::queue_capacity();
    PlannerNode planner(
        w.setup,
        [&](const ObstacleSet&, const JointVec& start, const Endpoint& goal) {
            goals.push_back(goal);
            PlanOutcome o;
            o.waypoints = {start};
            return o;
        },
        po);
    Recorder t;
    planner.start(t);
    assert_int_equal(static_cast<int>(goals.size()), 1);
    std::vector<uint8_t> other = encode(goal_request(1, 30));
    RunKey k2{};
    k2[0] = 1;
    sign_message(k2, other.data(), other.size(), 1);
    planner.deliver(t, kChPlanRequest, other.data(), other.size());
    assert_int_equal(static_cast<int>(planner.rejected_auth()), 1);
    armsil::plan_request_t bad_goal = goal_request(1, 30), bad_start = goal_request(1, 30);
    bad_goal.goal_kind = 7;
    bad_start.start_kind = armsil::plan_request_t::START_JOINTS;
    bad_start.start_deg[1] = std::nan("");
    std::vector<uint8_t> big = encode(goal_request(1, 30));
    big[82] = 0x7f;  // the nested n_spheres: after 8 + 8 + 4 + 1 + 24 + 1 + 24 bytes and the nested utime, revision
    for (const auto& b : {trusted(encode(bad_goal)), trusted(encode(bad_start)), trusted(big),
                          trusted(encode(goal_request(INT32_MAX, 30)))}) {
        planner.deliver(t, kChPlanRequest, b.data(), b.size());
    }
    assert_int_equal(planner.dropped_messages(), 4);
    assert_int_equal(static_cast<int>(goals.size()), 1);
    const std::vector<uint8_t> real = trusted(encode(goal_request(1, 30)));
    planner.deliver(t, kChPlanRequest, real.data(), real.size());
    assert_int_equal(static_cast<int>(goals.size()), 2);
    assert_true((goals[1].q - JointVec(30, 20, 40) * kRadPerDeg).norm() < 1e-12);
    armsil::obstacles_t o{};
    o.revision = 2;
    const std::vector<uint8_t> ob = trusted(encode(o));
    planner.deliver(t, kChObstacles, ob.data(), ob.size());
    assert_int_equal(static_cast<int>(goals.size()), 3);
    assert_true((goals[2].q - goals[1].q).norm() == 0.0);
    assert_int_equal(planner.dropped_messages(), 4);
}

class BytesRecorder : public Transport {
public:
    void publish(const std::string& channel, const void* d, size_t n) override {
        const auto* b = static_cast<const uint8_t*>(d);
        sent.emplace_back(channel, std::vector<uint8_t>(b, b + n));
    }
    double now() const override { return 0.0; }
    std::vector<std::pair<std::string, std::vector<uint8_t>>> sent;
};

// The service: a request under another key, or replayed, is not answered;
// a signed request with a bad value is answered STATUS_BAD_REQUEST naming
// it, START_MEASURED too (no arm to measure); a good one gets its plan_t
// and then its reply, both signed with the service key.
void test_plan_service_names_bad_values_and_answers_only_its_key(void** state) {
    (void)state;
    World w;
    PlanServiceNode svc(w.setup, [](const ObstacleSet&, const JointVec& start, const Endpoint& goal) {
        PlanOutcome o;
        o.waypoints = {start, goal.q};
        return o;
    }, RunKey{});
    BytesRecorder t;
    auto reply = [&](size_t i) {
        armsil::plan_reply_t r;
        assert_true(i < t.sent.size() && t.sent[i].first == kChPlanReply);
        assert_true(message_tag_ok(RunKey{}, t.sent[i].second.data(), t.sent[i].second.size()));
        assert_true(decode(t.sent[i].second.data(), t.sent[i].second.size(), &r));
        return r;
    };
    std::vector<uint8_t> other = encode(plan_request_msg(JointVec::Zero(), Endpoint::joints(JointVec::Zero()),
                                                         ObstacleSet{}, 5, 0));
    RunKey k2{};
    k2[3] = 9;
    sign_message(k2, other.data(), other.size(), 1);
    svc.deliver(t, kChPlanRequest, other.data(), other.size());
    assert_int_equal(static_cast<int>(t.sent.size()), 0);
    armsil::plan_request_t bad = plan_request_msg(JointVec::Zero(), Endpoint::joints(JointVec::Zero()),
                                                  ObstacleSet{}, 6, 0);
    bad.goal[2] = INFINITY;
    const std::vector<uint8_t> b1 = trusted(encode(bad));
    svc.deliver(t, kChPlanRequest, b1.data(), b1.size());
    armsil::plan_reply_t r = reply(0);
    assert_int_equal(r.request_id, 6);
    assert_int_equal(r.status, armsil::plan_reply_t::STATUS_BAD_REQUEST);
    assert_int_equal(r.plan_id, 0);
    assert_true(r.message.find("goal[2]") != std::string::npos);
    svc.deliver(t, kChPlanRequest, b1.data(), b1.size());  // replayed: not answered again
    assert_int_equal(static_cast<int>(t.sent.size()), 1);
    assert_int_equal(static_cast<int>(svc.rejected_auth()), 2);
    const std::vector<uint8_t> b2 = trusted(encode(goal_request(7, 10)));  // START_MEASURED
    svc.deliver(t, kChPlanRequest, b2.data(), b2.size());
    r = reply(1);
    assert_int_equal(r.status, armsil::plan_reply_t::STATUS_BAD_REQUEST);
    assert_true(r.message.find("START_MEASURED") != std::string::npos);
    const std::vector<uint8_t> b3 = trusted(encode(plan_request_msg(
        JointVec(0.1, 0.2, 0.3), Endpoint::joints(JointVec(0.4, 0.5, 0.6)), ObstacleSet{}, 8, 0)));
    svc.deliver(t, kChPlanRequest, b3.data(), b3.size());
    assert_true(t.sent.size() == 4 && t.sent[2].first == kChPlan);
    armsil::plan_t p;
    assert_true(message_tag_ok(RunKey{}, t.sent[2].second.data(), t.sent[2].second.size()));
    assert_true(decode(t.sent[2].second.data(), t.sent[2].second.size(), &p));
    r = reply(3);
    assert_int_equal(r.status, armsil::plan_reply_t::STATUS_SOLVED);
    assert_int_equal(r.request_id, 8);
    assert_int_equal(r.plan_id, p.plan_id);
    assert_int_equal(p.count, 2);
    assert_true(std::abs(p.waypoints_q16[1][2] - to_q16(0.6)) == 0);
    assert_int_equal(static_cast<int>(svc.answered()), 3);
}

}  // namespace

int main() {
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_plan_with_out_of_range_angle_is_rejected_and_motion_kept),
        cmocka_unit_test(test_plan_signed_with_another_key_is_rejected_and_motion_kept),
        cmocka_unit_test(test_message_with_wrong_fingerprint_is_rejected_and_motion_kept),
        cmocka_unit_test(test_truncated_plan_is_rejected_and_motion_kept),
        cmocka_unit_test(test_plan_longer_than_the_queue_is_rejected_and_motion_kept),
        cmocka_unit_test(test_planner_death_makes_firmware_hold_its_pose_and_report_the_fault),
        cmocka_unit_test(test_planner_that_lost_a_window_of_statuses_is_waited_for_not_faulted),
        cmocka_unit_test(test_gate_dropped_for_a_silent_planner_comes_back_when_it_is_heard),
        cmocka_unit_test(test_firmware_death_ends_the_run_with_an_error_naming_the_missing_tick),
        cmocka_unit_test(test_plan_reply_with_string_length_zero_is_dropped_not_thrown),
        cmocka_unit_test(test_replies_to_revisions_never_published_are_dropped_so_memory_stays_bounded),
        cmocka_unit_test(test_actuator_for_another_tick_or_out_of_range_is_dropped),
        cmocka_unit_test(test_forged_obstacles_are_dropped_and_later_real_updates_still_apply),
        cmocka_unit_test(test_two_runs_on_one_bus_are_kept_apart_by_their_run_keys),
        cmocka_unit_test(test_bad_plan_requests_are_dropped_and_a_real_one_moves_the_goal),
        cmocka_unit_test(test_plan_service_names_bad_values_and_answers_only_its_key),
    };
    return cmocka_run_group_tests(tests, nullptr, nullptr);
}
