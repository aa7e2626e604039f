#include "armsim/plan_service.hpp"

#include <algorithm>
#include <limits>
#include <stdexcept>

#include "armsil/plan_reply_t.hpp"
#include "armsil/plan_request_t.hpp"
#include "armsim/sil_planner_node.hpp"
#include "armsim/sil_protocol.hpp"

namespace armsim::sil {

PlanServiceNode::PlanServiceNode(const SilSetup& setup, PlanFn plan, const RunKey& key, std::function<void()> ready)
    : setup_(setup), plan_(std::move(plan)), key_(key), ready_(std::move(ready)) {
    if (!plan_) throw std::invalid_argument("PlanServiceNode: no planning function");
}

std::vector<std::string> PlanServiceNode::channels() const { return {kChPlanRequest}; }

double PlanServiceNode::next_deadline() const { return std::numeric_limits<double>::infinity(); }

void PlanServiceNode::on_message(Transport& t, const std::string& channel, const uint8_t* data, size_t size) {
    if (channel != kChPlanRequest) return;
    if (!guard_.accept(key_, data, size)) return;
    armsil::plan_request_t m{};
    const std::string why = decode_plan_request(data, size, &m);
    const JointVec start = JointVec(m.start_deg[0], m.start_deg[1], m.start_deg[2]) * kRadPerDeg;
    PlanOutcome bad;
    bad.status = armsil::plan_reply_t::STATUS_BAD_REQUEST;
    if (!why.empty()) {
        // Decoded (a request_id to answer) but a value is wrong: say which.
        if (m.request_id <= 0) {
            count_dropped();
            return;
        }
        bad.message = "bad request: " + why;
        answer(t, m.request_id, m.utime, bad, JointVec::Zero());
        return;
    }
    if (m.start_kind == armsil::plan_request_t::START_MEASURED) {
        bad.message = "bad request: start_kind START_MEASURED needs an arm to measure; the service plans from "
                      "start_deg (START_JOINTS)";
        answer(t, m.request_id, m.utime, bad, JointVec::Zero());
        return;
    }
    answer(t, m.request_id, m.utime, plan_(obstacles_from_msg(m.obstacles), start, goal_of_request(m)), start);
}

void PlanServiceNode::answer(Transport& t, int32_t request_id, int64_t utime, PlanOutcome out,
                             const JointVec& start) {
    const bool solved = out.status == armsil::plan_reply_t::STATUS_SOLVED;
    // No firmware queue here: the plan is as long as the path.
    const int capacity = static_cast<int>(std::max<size_t>(1, out.waypoints.size()));
    PlanAnswer a = plan_answer(setup_, std::move(out), start, solved ? next_plan_id_ : 0, request_id, utime, capacity);
    if (solved) {
        ++next_plan_id_;
        std::vector<uint8_t> b = encode(a.plan);
        plan_signer_.sign(key_, b);
        t.publish(kChPlan, b);
    }
    std::vector<uint8_t> r = encode(a.reply);
    reply_signer_.sign(key_, r);
    t.publish(kChPlanReply, r);
    ++answered_;
}

}  // namespace armsim::sil
