#include "armsim/sil_planner_node.hpp"

#include <limits>
#include <stdexcept>

#include "armfw/app/fw_node.h"
#include "armfw/hal/lcm_wire.h"
#include "armsil/obstacles_t.hpp"
#include "armsil/plan_request_t.hpp"
#include "armsim/sil_protocol.hpp"

namespace armsim::sil {

namespace {
constexpr double kInf = std::numeric_limits<double>::infinity();
// Obstacle revisions the planner may have missed in a row (lost messages).
constexpr int32_t kMaxRevisionStep = 16;
}  // namespace

PlannerNode::PlannerNode(const SilSetup& setup, PlanFn plan, PlannerNodeOptions opt)
    : setup_(setup), plan_(std::move(plan)), opt_(opt), mac_(opt_.key), goal_(setup.goal), deadline_(kInf) {
    if (!plan_) throw std::invalid_argument("PlannerNode: no planning function");
}

std::vector<std::string> PlannerNode::channels() const { return {kChStatus, kChObstacles, kChPlanRequest}; }

void PlannerNode::start(Transport& t) { plan_and_send(t, setup_.planner_obstacles, setup_.start, 0); }

PlanAnswer plan_answer(const SilSetup& setup, PlanOutcome out, const JointVec& start, int32_t plan_id,
                       int32_t request_id, int64_t utime, int queue_capacity) {
    if (out.status == armsil::plan_reply_t::STATUS_SOLVED) {
        if (out.waypoints.empty()) {
            out.status = armsil::plan_reply_t::STATUS_BAD_REQUEST;
            out.message = "planner returned no waypoints";
        } else if (static_cast<int>(out.waypoints.size()) > queue_capacity) {
            out.status = armsil::plan_reply_t::STATUS_BAD_REQUEST;
            out.message = "plan has " + std::to_string(out.waypoints.size()) +
                          " waypoints, the firmware queue holds " + std::to_string(queue_capacity);
        }
    }
    // Without a path the arm must not go on along the old plan (the obstacle
    // may be on it): a one-waypoint plan holds it where it is.
    if (out.status != armsil::plan_reply_t::STATUS_SOLVED) out.waypoints = {start};

    PlanAnswer a;
    armsil::plan_t& p = a.plan;
    p.utime = utime;
    p.plan_id = plan_id;
    p.shaping = static_cast<int8_t>(setup.shaping);
    p.tolerance_q16 = to_q16(setup.tolerance_rad);
    for (int j = 0; j < 3; ++j) p.tube_q16[j] = to_q16_floor(setup.tube_rad[j]);
    joints_to_q16(setup.max_velocity, p.max_velocity_q16);
    joints_to_q16(setup.max_accel, p.max_accel_q16);
    p.count = static_cast<int16_t>(out.waypoints.size());
    for (const auto& w : out.waypoints) {
        int32_t q[3];
        joints_to_q16(w, q);
        p.waypoints_q16.push_back({q[0], q[1], q[2]});
    }
    armsil::plan_reply_t& r = a.reply;
    r.utime = utime;
    r.request_id = request_id;
    r.plan_id = plan_id;
    r.status = out.status;
    r.message = out.message;
    r.map_time_ms = out.map_time_ms;
    r.plan_time_ms = out.plan_time_ms;
    r.expanded_nodes = out.expanded_nodes;
    r.path_length_rad = out.path_length_rad;
    r.waypoint_count = p.count;
    return a;
}

void PlannerNode::plan_and_send(Transport& t, const ObstacleSet& obs, const JointVec& start,
                                int32_t revision) {
    PlanAnswer a = plan_answer(setup_, plan_(obs, start, goal_), start, next_plan_id_++, revision,
                               have_status_ ? latest_.utime : 0, opt_.queue_capacity);
    plan_msg_ = std::move(a.plan);
    plan_bytes_ = encode(plan_msg_);
    reply_ = std::move(a.reply);

    if (!have_status_) {
        // No status yet: the plant may not be listening (it subscribes before
        // it sends tick 0, and the firmware's status follows tick 0), and it
        // must see the plan_t to record its waypoints.  Send on the first status.
        plan_held_ = true;
        deadline_ = kInf;
        return;
    }
    send_plan(t);
}

void PlannerNode::publish_plan(Transport& t) {
    plan_signer_.sign(mac_, plan_bytes_);
    t.publish(kChPlan, plan_bytes_);
}

void PlannerNode::publish_reply(Transport& t) {
    std::vector<uint8_t> b = encode(reply_);
    reply_signer_.sign(mac_, b);
    t.publish(kChPlanReply, b);
}

void PlannerNode::send_plan(Transport& t) {
    plan_held_ = false;
    publish_plan(t);
    awaiting_ack_ = true;
    sends_ = 1;
    deadline_ = t.now() + opt_.ack_timeout_s;
}

JointVec PlannerNode::measured_pose() {
    return have_status_ ? joints_from_q16(latest().measured_q16) : setup_.start;
}

const armsil::status_t& PlannerNode::latest() {
    if (!latest_decoded_ && !latest_bytes_.empty()) {
        decode(latest_bytes_.data(), latest_bytes_.size(), &latest_);
        latest_decoded_ = true;
    }
    return latest_;
}

void PlannerNode::send_reply(Transport& t) {
    reply_.utime = have_status_ ? latest_.utime : 0;
    publish_reply(t);
    have_reply_ = true;
    if (have_status_) last_heartbeat_tick_ = latest_.tick;
    deadline_ = t.now() + opt_.heartbeat_repeat_s;
}

void PlannerNode::on_message(Transport& t, const std::string& channel, const uint8_t* data,
                             size_t size) {
    if (channel == kChStatus) {
        // A status from another run on the same port (or a forged one), taken,
        // would stamp the heartbeats and replies with its sim time, which this
        // run's firmware and plant refuse (the run faults or stalls), ack a
        // plan this firmware never loaded, and move the re-plan pose.
        if (!status_guard_.accept(mac_, data, size)) return;
        // Only utime and tick now, without a full decode (the wire layer
        // knows where they are): the planner stays cheap on the every-tick
        // status stream, and decodes the rest when it needs it.
        int64_t utime = 0, tick = 0;
        if (lcm_wire_status_clock(data, size, armsil::status_t::getHash(), &utime, &tick) != ARMFW_OK) {
            count_dropped();
            return;
        }
        // The firmware stamps a status with the tick it stepped and that
        // tick's sim time, and steps at most FW_NODE_TICK_WINDOW_TICKS ahead:
        // a status outside that is forged, and taken it would stamp the
        // heartbeats with a time the firmware refuses (the run would fault).
        const int64_t base = last_status_tick_ >= 0 ? last_status_tick_ : 0;
        if (tick < 0 || tick - base > FW_NODE_TICK_WINDOW_TICKS ||
            utime != tick * static_cast<int64_t>(setup_.tick_us)) {
            count_dropped();
            return;
        }
        if (tick > last_status_tick_) last_status_tick_ = tick;
        latest_bytes_.assign(data, data + size);
        latest_decoded_ = false;
        latest_.utime = utime;
        latest_.tick = tick;
        have_status_ = true;
        ++statuses_;
        if (plan_held_) send_plan(t);
        if (awaiting_ack_) {
            const armsil::status_t& s = latest();
            if (s.plan_id == plan_msg_.plan_id) {
                awaiting_ack_ = false;
                deadline_ = kInf;
                send_reply(t);
            }
            return;
        }
        // A heartbeat for every multiple of K the ticks pass (not only on the
        // status of that exact tick, which a loaded machine may drop).
        const int k = opt_.heartbeat_period_ticks;
        if (have_reply_ && k > 0 && tick >= 0 &&
            (last_heartbeat_tick_ < 0 || tick / k > last_heartbeat_tick_ / k)) {
            reply_.utime = utime;
            publish_reply(t);
            last_heartbeat_tick_ = tick;
            ++heartbeats_;
            deadline_ = t.now() + opt_.heartbeat_repeat_s;
        }
    } else if (channel == kChObstacles) {
        armsil::obstacles_t m;
        if (!obstacles_guard_.accept(mac_, data, size)) return;
        // Revisions go up by one per change: a jump of more than
        // kMaxRevisionStep is forged, and taken it would make every real
        // update after it look old.
        if (!decode_obstacles(data, size, &m).empty() || static_cast<int64_t>(m.revision) > static_cast<int64_t>(revision_) + kMaxRevisionStep) {
            count_dropped();
            return;
        }
        if (m.revision <= revision_) return;  // one already planned for (a repeat)
        revision_ = m.revision;
        plan_and_send(t, obstacles_from_msg(m), measured_pose(), m.revision);
    } else if (channel == kChPlanRequest) {
        // A new goal (a set_goal event of the run); its request_id is a
        // revision like an obstacle change's, by the same rules.
        if (!request_guard_.accept(mac_, data, size)) return;
        armsil::plan_request_t m{};
        if (!decode_plan_request(data, size, &m).empty() ||
            static_cast<int64_t>(m.request_id) > static_cast<int64_t>(revision_) + kMaxRevisionStep) {
            count_dropped();
            return;
        }
        if (m.request_id <= revision_) return;  // a repeat
        revision_ = m.request_id;
        goal_ = goal_of_request(m);
        JointVec start = measured_pose();
        if (m.start_kind == armsil::plan_request_t::START_JOINTS) {
            start = JointVec(m.start_deg[0], m.start_deg[1], m.start_deg[2]) * kRadPerDeg;
        }
        plan_and_send(t, obstacles_from_msg(m.obstacles), start, m.request_id);
    }
}

void PlannerNode::on_deadline(Transport& t) {
    if (!awaiting_ack_) {
        // Nothing new from the firmware for a while (the plant may be waiting
        // for exactly this message, or it was lost): say it again.
        if (have_reply_ && opt_.heartbeat_repeat_s > 0) {
            publish_reply(t);
            ++repeats_;
            deadline_ = t.now() + opt_.heartbeat_repeat_s;
        } else {
            deadline_ = kInf;
        }
        return;
    }
    if (sends_ < opt_.ack_max_sends) {
        publish_plan(t);
        ++sends_;
        deadline_ = t.now() + opt_.ack_timeout_s;
        return;
    }
    awaiting_ack_ = false;
    deadline_ = kInf;
    reply_.status = armsil::plan_reply_t::STATUS_BAD_REQUEST;
    reply_.message = "the firmware did not acknowledge plan " + std::to_string(plan_msg_.plan_id) +
                     " after " + std::to_string(sends_) + " sends" +
                     (have_status_ ? " (its last_error is " + std::to_string(latest().last_error) + ")"
                                   : " (no status from the firmware at all)");
    send_reply(t);
}

}  // namespace armsim::sil
