#include "armsim/sil_plant_node.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <limits>
#include <stdexcept>

#include "armsil/obstacles_t.hpp"
#include "armsil/sensor_t.hpp"
#include "armfw/arm_params.h"
#include "armfw/hal/lcm_wire.h"
#include "armfw/tracker.h"
#include "armsim/sil_protocol.hpp"

namespace armsim::sil {

namespace {
constexpr double kInf = std::numeric_limits<double>::infinity();
constexpr size_t kMaxNotes = 50;
constexpr size_t kMaxPlansSeen = 64;

// Wall-clock accounting uses the real clock even on the in-process bus,
// whose Transport::now() is virtual.
double real_now() {
    return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count();
}

std::string fmt(const char* f, double v) {
    char b[64];
    std::snprintf(b, sizeof b, f, v);
    return b;
}

std::string reply_status_name(int8_t s) {
    switch (s) {
        case armsil::plan_reply_t::STATUS_SOLVED: return "solved";
        case armsil::plan_reply_t::STATUS_NO_PATH: return "no path";
        case armsil::plan_reply_t::STATUS_START_IN_COLLISION: return "start in collision";
        case armsil::plan_reply_t::STATUS_GOAL_IN_COLLISION: return "goal in collision";
        case armsil::plan_reply_t::STATUS_GOAL_OUT_OF_REACH: return "goal out of reach";
        case armsil::plan_reply_t::STATUS_TIMEOUT: return "timeout";
        case armsil::plan_reply_t::STATUS_BAD_REQUEST: return "bad request";
        default: return "status " + std::to_string(s);
    }
}

// The external torque on the joints over the step that starts at t_s: the
// sum of the torque pulses in force then.
JointVec disturbance_at(const SilSetup& setup, double t_s) {
    JointVec tau = JointVec::Zero();
    for (const TorquePulse& p : setup.disturbances) {
        if (t_s >= p.t_s - 1e-12 && t_s < p.t_s + p.duration_s - 1e-12) tau += p.torque_nm;
    }
    return tau;
}

// True once every torque pulse is over: the run may end only then.
bool disturbances_over(const SilSetup& setup, double t_s) {
    for (const TorquePulse& p : setup.disturbances) {
        if (t_s < p.t_s + p.duration_s) return false;
    }
    return true;
}
}  // namespace

PlantNode::PlantNode(const SilSetup& setup, std::unique_ptr<PlantModel> plant,
                     PlantNodeOptions opt)
    : setup_(setup), plant_(std::move(plant)), opt_(opt), mac_(opt_.key), deadline_(kInf) {
    if (!plant_) throw std::invalid_argument("PlantNode: no plant model");
    planner_view_ = setup_.planner_obstacles;
    gate_configured_ = gate_enabled_ = opt_.lockstep && opt_.heartbeat_period_ticks > 0;
    rec_.rejected_auth["arm_plant"] = 0;
}

std::vector<std::string> PlantNode::channels() const {
    return {kChActuator, kChStatus, kChPlan, kChPlanReply};
}

void PlantNode::start(Transport& t) {
    tp_ = &t;
    loop_start_ = real_now();
    tick_ = 0;
    phase_ = Phase::kStartup;
    publish_sensor(t);
    deadline_ = t.now() + opt_.startup_resend_s;
}

void PlantNode::publish_sensor(Transport& t) {
    armsil::sensor_t s;
    s.utime = tick_ * setup_.tick_us;
    s.tick = tick_;
    const auto c = plant_->encoder_counts();
    for (int j = 0; j < 3; ++j) s.encoder_counts[j] = c[static_cast<size_t>(j)];
    sensor_bytes_ = encode(s);
    sensor_signer_.sign(mac_, sensor_bytes_);
    t.publish(kChSensor, sensor_bytes_);
    sends_ = 1;
    sent_at_ = first_sent_at_ = t.now();
    have_act_ = have_status_ = false;
}

void PlantNode::resend_sensor(Transport& t) {
    sensor_signer_.sign(mac_, sensor_bytes_);
    t.publish(kChSensor, sensor_bytes_);
}

bool PlantNode::authentic(ChannelGuard& g, const uint8_t* data, size_t size) {
    if (g.accept(mac_, data, size)) return true;
    ++rec_.rejected_auth["arm_plant"];
    return false;
}

bool PlantNode::answers_tick(int64_t tick) const {
    // A firmware on its own clock answers the sensor_t with the tick it
    // stepped next, numbered by itself.
    return opt_.firmware_own_clock ? tick >= tick_ : tick == tick_;
}

bool PlantNode::actuator_valid(const armsil::actuator_t& a) const {
    // The firmware answers a sensor_t with its tick and utime, a mode of
    // status_t and a voltage within the supply clamp.
    const int32_t vmax = to_q16(ARM_SUPPLY_V);
    if (a.tick < 0 || (a.tick > tick_ && !opt_.firmware_own_clock) || a.utime != a.tick * setup_.tick_us)
        return false;
    if (a.mode < armsil::status_t::MODE_IDLE || a.mode > armsil::status_t::MODE_FAULT) return false;
    for (int32_t v : a.voltage_q16)
        if (v < -vmax || v > vmax) return false;
    return true;
}

bool PlantNode::status_valid(const armsil::status_t& s) const {
    if (s.tick < 0 || (s.tick > tick_ && !opt_.firmware_own_clock) || s.utime != s.tick * setup_.tick_us)
        return false;
    if (s.mode < armsil::status_t::MODE_IDLE || s.mode > armsil::status_t::MODE_FAULT) return false;
    return s.plan_id >= 0 && s.waypoint_count >= 0 && s.waypoint_index >= 0 &&
           s.rejected_plans >= 0 && s.rejected_messages >= 0 && s.missed_ticks >= 0;
}

void PlantNode::on_message(Transport& t, const std::string& channel, const uint8_t* data,
                           size_t size) {
    if (phase_ == Phase::kDone) return;
    if (channel == kChActuator) {
        armsil::actuator_t a;
        if (!authentic(actuator_guard_, data, size)) return;
        // Only the answer to the tick sent counts (stamped with its tick and
        // time); anything else on the channel is dropped and counted.
        if (!decode(data, size, &a) || !actuator_valid(a)) {
            count_dropped();
            return;
        }
        if (phase_ == Phase::kFreeRun) {
            act_ = a;
            ++actuators_since_tick_;
            return;
        }
        if ((phase_ == Phase::kStartup || phase_ == Phase::kAwaitReply) && answers_tick(a.tick) &&
            !have_act_) {
            act_ = a;
            have_act_ = true;
            if (have_status_) tick_complete(t);
        }
    } else if (channel == kChStatus) {
        armsil::status_t s;
        // Another run's status (or a forged one) taken here would stand in
        // for this firmware's: a wrong tick recorded, a false "goal held".
        if (!authentic(status_guard_, data, size)) return;
        if (!decode(data, size, &s) || !status_valid(s)) {
            count_dropped();
            return;
        }
        // The newest counters, whichever status carries them (a plan
        // rejection is acknowledged by a status of its own).
        counters_ = s;
        have_counters_ = true;
        if (phase_ == Phase::kFreeRun) {
            status_ = s;
            return;
        }
        // The first status stamped with the awaited tick is the one the firmware
        // published with that tick's step; later ones (plan acknowledgements)
        // carry the same tick and are ignored here.
        if ((phase_ == Phase::kStartup || phase_ == Phase::kAwaitReply) && answers_tick(s.tick) &&
            !have_status_) {
            status_ = s;
            have_status_ = true;
            if (have_act_) tick_complete(t);
        }
    } else if (channel == kChPlan) {
        armsil::plan_t p;
        if (!authentic(plan_guard_, data, size)) return;
        // Counts checked on the raw bytes before the decoder allocates.
        if (lcm_wire_check_plan(data, size, armsil::plan_t::getHash(), TRACKER_CAPACITY, nullptr) !=
                ARMFW_OK ||
            !decode(data, size, &p) || p.plan_id <= 0) {
            count_dropped();
            return;
        }
        if (plans_seen_.size() >= kMaxPlansSeen) plans_seen_.erase(plans_seen_.begin());
        plans_seen_[p.plan_id] = p;
    } else if (channel == kChPlanReply) {
        on_reply(t, data, size);
    }
}

void PlantNode::on_reply(Transport& t, const uint8_t* data, size_t size) {
    armsil::plan_reply_t r;
    if (!authentic(reply_guard_, data, size)) return;
    // The string length is checked on the raw bytes first: the generated
    // decoder throws std::length_error on a length of 0.
    if (lcm_wire_check_plan_reply(data, size, armsil::plan_reply_t::getHash()) != ARMFW_OK ||
        !decode(data, size, &r)) {
        count_dropped();
        return;
    }
    // A reply answers an obstacle revision this plant published, and is
    // stamped with a sim time it has reached: anything else is forged (taken,
    // an utime of INT64_MAX would open the heartbeat gate for good).  The
    // planner stamps it with the firmware's time, which is not the plant's
    // when the firmware runs on its own clock (free-running, no gate).
    if (r.request_id < 0 || r.request_id > revision_ || r.utime < 0 ||
        (r.utime > sim_utime() && !opt_.firmware_own_clock) ||
        r.status < armsil::plan_reply_t::STATUS_SOLVED ||
        r.status > armsil::plan_reply_t::STATUS_BAD_REQUEST) {
        count_dropped();
        return;
    }
    latest_heartbeat_utime_ = std::max(latest_heartbeat_utime_, r.utime);
    // The planner is alive: a gate dropped while it was silent comes back.
    planner_heard_at_ = t.now();
    if (gate_configured_ && !gate_enabled_) {
        gate_enabled_ = true;
        if (rec_.notes.size() < kMaxNotes) {
            rec_.notes.push_back("planner heard again at tick " + std::to_string(tick_) +
                                 ": heartbeat gate restored");
        }
    }
    // Only the revision awaited (or one still to come) can be taken: older
    // answers are history, so the map holds at most the revisions in flight.
    if (r.request_id >= awaited_revision_ && replies_.find(r.request_id) == replies_.end()) {
        replies_.erase(replies_.begin(), replies_.lower_bound(awaited_revision_));
        replies_[r.request_id] = r;
    }
    if (phase_ == Phase::kAwaitPlan && r.request_id == awaited_revision_) {
        advance(t);
    } else if (phase_ == Phase::kAwaitHeartbeat &&
               latest_heartbeat_utime_ >= (tick_ - opt_.heartbeat_period_ticks) * setup_.tick_us) {
        advance(t);
    }
}

void PlantNode::take_plan_reply(Transport& t, const armsil::plan_reply_t& r) {
    (void)t;
    plan_wait_ = false;
    if (r.request_id == 0) {
        // The tick loop proper starts once the initial plan is in: map
        // building and planning are reported separately (plan_time_ms).
        rec_.startup_wall_s = real_now() - loop_start_;
        loop_start_ = real_now();
    }
    if (r.status != armsil::plan_reply_t::STATUS_SOLVED) {
        const std::string what = awaited_revision_ == 0
                                     ? "initial plan"
                                     : "re-plan for obstacle revision " +
                                           std::to_string(awaited_revision_);
        finish(r.status == armsil::plan_reply_t::STATUS_NO_PATH ? "no_path" : "planner_failed",
               "planner: " + what + ": " + reply_status_name(r.status) +
                   (r.message.empty() ? "" : " (" + r.message + ")"));
        return;
    }
    const auto it = plans_seen_.find(r.plan_id);
    if (it == plans_seen_.end()) {
        finish("error", "planner answered with plan " + std::to_string(r.plan_id) +
                            " but that plan never appeared on " + kChPlan);
        return;
    }
    PlanLog pl;
    pl.plan_id = r.plan_id;
    pl.revision = r.request_id;
    pl.first_tick = tick_;
    pl.start = rec_.plans.empty() || rec_.ticks.empty()
                   ? setup_.start
                   : joints_from_q16(rec_.ticks.back().status.measured_q16);
    for (const auto& w : it->second.waypoints_q16) {
        const int32_t q[3] = {w[0], w[1], w[2]};
        pl.waypoints.push_back(joints_from_q16(q));
    }
    pl.map_time_ms = r.map_time_ms;
    pl.plan_time_ms = r.plan_time_ms;
    pl.expanded_nodes = r.expanded_nodes;
    pl.path_length_rad = r.path_length_rad;
    rec_.plans.push_back(std::move(pl));
    current_plan_id_ = r.plan_id;
    goal_since_ = -1;
}

void PlantNode::tick_complete(Transport& t) {
    if (sends_ == 1 && phase_ == Phase::kAwaitReply) {
        rec_.lockstep_wall_s += t.now() - sent_at_;
        ++rec_.lockstep_round_trips;
    }
    TickSample ts;
    ts.status = status_;
    for (int j = 0; j < 3; ++j) ts.volts_q16[j] = act_.voltage_q16[j];
    ts.q_true = plant_->q();
    rec_.ticks.push_back(ts);

    const double dt = setup_.tick_s();
    const double t_s = static_cast<double>(tick_) * dt;
    if (status_.mode == armsil::status_t::MODE_FAULT) {
        if (fault_since_ < 0) fault_since_ = tick_;
        if (static_cast<double>(tick_ - fault_since_) * dt >= opt_.fault_hold_s) {
            char b[200];
            std::snprintf(b, sizeof b,
                          "firmware in FAULT mode since t = %.3f s (fault_flags 0x%x, last_error %d)",
                          static_cast<double>(fault_since_) * dt,
                          static_cast<unsigned>(status_.fault_flags), status_.last_error);
            finish("fault", b);
            return;
        }
    } else {
        fault_since_ = -1;
    }
    if (!plan_wait_ && goal_held(status_) && next_event_ >= setup_.events.size() &&
        disturbances_over(setup_, t_s)) {
        if (goal_since_ < 0) goal_since_ = tick_;
        if (static_cast<double>(tick_ - goal_since_) * dt >= opt_.settle_s) {
            finish("reached_goal", "");
            return;
        }
    }
    if (t_s >= setup_.timeout_s) {
        finish("timeout", "goal not reached within the sim timeout of " +
                              fmt("%.3f", setup_.timeout_s) + " s");
        return;
    }

    if (!setup_.disturbances.empty()) plant_->set_disturbance(disturbance_at(setup_, static_cast<double>(tick_) * dt));
    plant_->step(joints_from_q16(act_.voltage_q16), dt);
    ++tick_;
    if (tick_ == 1) {
        // The initial plan is loaded between ticks 0 and 1 (the firmware
        // defers a plan until it has seen its first sensor message).
        awaited_revision_ = 0;
        plan_wait_ = true;
    }
    advance(t);
}

void PlantNode::advance(Transport& t) {
    for (;;) {
        if (phase_ == Phase::kDone) return;
        if (plan_wait_) {
            const auto it = replies_.find(awaited_revision_);
            if (it == replies_.end()) {
                if (phase_ != Phase::kAwaitPlan) {
                    phase_ = Phase::kAwaitPlan;
                    plan_deadline_ = t.now() + opt_.plan_timeout_s;
                    deadline_ = std::min(plan_deadline_, t.now() + opt_.plan_nudge_s);
                }
                return;
            }
            take_plan_reply(t, it->second);
            continue;
        }
        if (next_event_ < setup_.events.size()) {
            const SilEvent& ev = setup_.events[next_event_];
            const int64_t ev_tick = std::max<int64_t>(
                1, static_cast<int64_t>(std::ceil(ev.t_s / setup_.tick_s() - 1e-9)));
            if (ev_tick <= tick_) {
                ++revision_;
                if (ev.set_goal) {
                    // The goal moves: a plan request, numbered like the
                    // obstacle revisions (request_id = revision), from the
                    // arm's measured pose, through the planner's view now.
                    armsil::plan_request_t rq = plan_request_msg(std::nullopt, ev.goal, planner_view_, revision_,
                                                                 tick_ * setup_.tick_us);
                    std::vector<uint8_t> b = encode(rq);
                    request_signer_.sign(mac_, b);
                    t.publish(kChPlanRequest, b);
                } else {
                    append_obstacles(planner_view_, ev.add);
                    remove_obstacles(planner_view_, ev.remove);  // present: checked by sil_setup_from_scenario
                    std::vector<uint8_t> ob =
                        encode(obstacles_to_msg(planner_view_, revision_, tick_ * setup_.tick_us));
                    obstacles_signer_.sign(mac_, ob);
                    t.publish(kChObstacles, ob);
                }
                rec_.events.push_back(EventLog{revision_, tick_, ev.description});
                ++next_event_;
                if (opt_.lockstep) {
                    awaited_revision_ = revision_;
                    plan_wait_ = true;
                }
                continue;
            }
        }
        if (!opt_.lockstep) {
            if (phase_ != Phase::kFreeRun) {
                phase_ = Phase::kFreeRun;
                free_run_origin_tick_ = tick_;
                free_run_start_ = t.now();
                actuators_since_tick_ = 1;  // the one the last lockstep tick used
            }
            deadline_ = free_run_start_ + static_cast<double>(tick_ - free_run_origin_tick_) *
                                          setup_.tick_s() / opt_.speed;
            return;
        }
        const int k = opt_.heartbeat_period_ticks;
        if (gate_enabled_ && k > 0 && tick_ % k == 0 &&
            latest_heartbeat_utime_ < (tick_ - k) * setup_.tick_us) {
            if (phase_ != Phase::kAwaitHeartbeat) {
                phase_ = Phase::kAwaitHeartbeat;
                gate_since_ = real_now();
                gate_started_ = t.now();
                ++rec_.heartbeat_gate_waits;
                deadline_ = t.now() + opt_.plan_nudge_s;
            }
            return;
        }
        if (phase_ == Phase::kAwaitHeartbeat) rec_.heartbeat_gate_wall_s += real_now() - gate_since_;
        publish_sensor(t);
        phase_ = Phase::kAwaitReply;
        deadline_ = t.now() + opt_.reply_timeout_s;
        return;
    }
}

void PlantNode::free_run_tick(Transport& t) {
    // Real time: this tick's time was deadline_; a firmware keeping up has
    // sent an actuator_t since the tick before.
    const double lag = t.now() - deadline_;
    ++rec_.free_run_ticks;
    if (lag > setup_.tick_s() / opt_.speed) ++rec_.plant_late_ticks;
    if (lag > rec_.max_plant_lag_s) rec_.max_plant_lag_s = lag;
    if (actuators_since_tick_ == 0) ++rec_.late_actuator_ticks;
    actuators_since_tick_ = 0;
    TickSample ts;
    ts.status = status_;
    for (int j = 0; j < 3; ++j) ts.volts_q16[j] = act_.voltage_q16[j];
    ts.q_true = plant_->q();
    rec_.ticks.push_back(ts);
    const double dt = setup_.tick_s();
    if (status_.mode == armsil::status_t::MODE_FAULT) {
        if (fault_since_ < 0) fault_since_ = tick_;
        if (static_cast<double>(tick_ - fault_since_) * dt >= opt_.fault_hold_s) {
            finish("fault", "firmware in FAULT mode since t = " +
                                fmt("%.3f", static_cast<double>(fault_since_) * dt) + " s");
            return;
        }
    } else {
        fault_since_ = -1;
    }
    if (goal_held(status_) && next_event_ >= setup_.events.size() &&
        disturbances_over(setup_, static_cast<double>(tick_) * dt)) {
        finish("reached_goal", "");
        return;
    }
    if (static_cast<double>(tick_) * dt >= setup_.timeout_s) {
        finish("timeout", "goal not reached within the sim timeout of " +
                              fmt("%.3f", setup_.timeout_s) + " s");
        return;
    }
    if (!setup_.disturbances.empty()) plant_->set_disturbance(disturbance_at(setup_, static_cast<double>(tick_) * dt));
    plant_->step(joints_from_q16(act_.voltage_q16), dt);
    ++tick_;
    // Replies to re-plans are taken as they come; the arm does not wait.
    const auto it = replies_.find(revision_);
    if (revision_ > 0 && it != replies_.end() && it->second.plan_id != current_plan_id_) {
        awaited_revision_ = revision_;
        take_plan_reply(t, it->second);
        if (phase_ == Phase::kDone) return;
    }
    advance(t);
    if (phase_ == Phase::kFreeRun) {
        armsil::sensor_t s;
        s.utime = tick_ * setup_.tick_us;
        s.tick = tick_;
        const auto c = plant_->encoder_counts();
        for (int j = 0; j < 3; ++j) s.encoder_counts[j] = c[static_cast<size_t>(j)];
        std::vector<uint8_t> b = encode(s);
        sensor_signer_.sign(mac_, b);
        t.publish(kChSensor, b);
    }
}

void PlantNode::on_deadline(Transport& t) {
    const double tick_t = static_cast<double>(tick_) * setup_.tick_s();
    switch (phase_) {
        case Phase::kStartup:
            if (sends_ < opt_.startup_max_sends) {
                resend_sensor(t);
                ++sends_;
                deadline_ = t.now() + opt_.startup_resend_s;
            } else {
                finish("no_reply", "the firmware never answered tick 0: " + std::string(kChSensor) +
                                       " sent " + std::to_string(sends_) + " times over " +
                                       fmt("%.2f", t.now() - first_sent_at_) + " s");
            }
            return;
        case Phase::kAwaitReply:
            if (sends_ <= opt_.reply_max_resends) {
                resend_sensor(t);
                ++sends_;
                ++rec_.sensor_resends;
                if (rec_.notes.size() < kMaxNotes) {
                    rec_.notes.push_back("re-sent " + std::string(kChSensor) + " for tick " +
                                         std::to_string(tick_) + " (no " +
                                         (have_act_ ? "" : "ARM_ACTUATOR ") +
                                         (have_status_ ? "" : "ARM_STATUS ") + "yet)");
                }
                deadline_ = t.now() + opt_.reply_timeout_s;
            } else {
                std::string missing = have_act_ ? "" : "ARM_ACTUATOR";
                if (!have_status_) missing += missing.empty() ? "ARM_STATUS" : " and ARM_STATUS";
                finish("no_reply", "no reply from the firmware for tick " + std::to_string(tick_) +
                                       " (t = " + fmt("%.3f", tick_t) + " s): " + kChSensor +
                                       " sent " + std::to_string(sends_) + " times over " +
                                       fmt("%.2f", t.now() - first_sent_at_) + " s, no " +
                                       missing + " for that tick");
            }
            return;
        case Phase::kAwaitPlan:
            if (t.now() < plan_deadline_) {
                // The planner plans from, and answers after, status messages;
                // one that started late may have missed the only one there
                // was.  The last sensor message again makes the firmware
                // repeat its cached status (no step).
                resend_sensor(t);
                deadline_ = std::min(plan_deadline_, t.now() + opt_.plan_nudge_s);
                return;
            }
            finish("planner_failed",
                   (awaited_revision_ == 0
                        ? std::string("no plan from the planner")
                        : "no re-plan for obstacle revision " + std::to_string(awaited_revision_)) +
                       " within " + fmt("%.0f", opt_.plan_timeout_s) + " s (waiting at tick " +
                       std::to_string(tick_) + ")");
            return;
        case Phase::kAwaitHeartbeat:
            gate_deadline(t);
            return;
        case Phase::kFreeRun:
            free_run_tick(t);
            return;
        case Phase::kDone:
            return;
    }
}

void PlantNode::gate_deadline(Transport& t) {
    // Silence is counted from the later of the gate's start and the last
    // reply heard: a planner that talks is alive, however slowly it runs.
    const double now = t.now();
    const double silent_s = now - std::max(gate_started_, planner_heard_at_);
    const double waited_s = now - gate_started_;
    if (silent_s < opt_.heartbeat_wait_s && waited_s < opt_.heartbeat_wait_max_s) {
        // The planner heartbeats on a status; none is made while the plant
        // waits, and it may have lost the window's.  The last sensor_t
        // again makes the firmware repeat its cached status (no step).
        resend_sensor(t);
        deadline_ = std::min({now + opt_.plan_nudge_s,
                              std::max(gate_started_, planner_heard_at_) + opt_.heartbeat_wait_s,
                              gate_started_ + opt_.heartbeat_wait_max_s});
        return;
    }
    gate_enabled_ = false;
    if (rec_.notes.size() < kMaxNotes) {
        const std::string why =
            silent_s >= opt_.heartbeat_wait_s
                ? "planner silent for " + fmt("%.1f", silent_s) + " s wall"
                : "no heartbeat recent enough after " + fmt("%.1f", waited_s) + " s wall";
        rec_.notes.push_back("heartbeat gate dropped at tick " + std::to_string(tick_) + ": " + why +
                             " (newest stamped t = " +
                             fmt("%.3f", static_cast<double>(latest_heartbeat_utime_) * 1e-6) +
                             " s); the firmware's own timeout applies until the planner is heard again");
    }
    rec_.heartbeat_gate_wall_s += real_now() - gate_since_;
    phase_ = Phase::kAwaitReply;  // any phase but kAwaitHeartbeat
    advance(t);
}

bool PlantNode::goal_held(const armsil::status_t& st) const {
    return current_plan_id_ != 0 && st.plan_id == current_plan_id_ &&
           st.mode == armsil::status_t::MODE_HOLDING;
}

void PlantNode::finish(const std::string& status, const std::string& error) {
    if (phase_ == Phase::kDone) return;
    rec_.status = status;
    rec_.error = error;
    rec_.firmware_counters = counters_;
    rec_.have_firmware_counters = have_counters_;
    rec_.dropped_messages["arm_plant"] = dropped_messages();
    rec_.wall_time_s = real_now() - loop_start_;
    phase_ = Phase::kDone;
    deadline_ = kInf;
}

void PlantNode::abort(const std::string& status, const std::string& error) { finish(status, error); }

}  // namespace armsim::sil
