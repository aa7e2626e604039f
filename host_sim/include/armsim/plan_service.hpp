/**
 * @file plan_service.hpp
 * @brief The planner as a service: any LCM client that holds the service's
 *        key asks for a plan with plan_request_t and gets the path as a
 *        plan_t and the answer as a plan_reply_t (docs/planner.md, "The
 *        planner as a service"; arm_planner --serve).
 *
 * Protocol, per request on ARM_PLAN_REQUEST:
 *  - the request must carry a right tag under the service key and an
 *    auth_seq larger than the last one accepted (docs/security.md); any other
 *    is refused, counted (rejected_auth()) and not answered;
 *  - an authentic request that cannot be decoded is counted as dropped and
 *    not answered (it has no request_id to answer to); one that decodes but
 *    holds a bad value (docs/messages.md) is answered STATUS_BAD_REQUEST
 *    with the reason;
 *  - otherwise the planner plans from start_deg (START_MEASURED has no arm
 *    to measure here: STATUS_BAD_REQUEST) to the goal through the request's
 *    obstacles with the scenario's arm and planner settings, and publishes
 *    the plan_t on ARM_PLAN (solved only; plan_id from 1 up) and then the
 *    plan_reply_t on ARM_PLAN_REPLY, request_id = the request's, plan_id =
 *    the plan_t's or 0, status and message as in a run; both signed with the
 *    service key, each with a new sequence number.  utime echoes the request's.
 * The service never commands an arm: a firmware obeys only plans signed with
 * its own run's key.
 */
#pragma once

#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include "armsim/sil_auth.hpp"
#include "armsim/sil_node.hpp"
#include "armsim/sil_setup.hpp"

namespace armsim::sil {

class PlanServiceNode : public SilNode {
public:
    /**
     * @param setup the arm, shaping, tolerance and tube of the plans; @param key the service key;
     * @param ready called once the node listens (the transport has subscribed), e.g. to say so.
     */
    PlanServiceNode(const SilSetup& setup, PlanFn plan, const RunKey& key, std::function<void()> ready = {});

    std::vector<std::string> channels() const override;
    void start(Transport&) override {
        if (ready_) ready_();
    }
    void on_message(Transport& t, const std::string& channel, const uint8_t* data, size_t size) override;
    double next_deadline() const override;
    void on_deadline(Transport&) override {}
    /** A service serves until it is stopped. */
    bool finished() const override { return false; }

    /** Requests answered (any status). */
    long answered() const { return answered_; }
    /** Requests refused by authentication (wrong tag or number not newer). */
    uint64_t rejected_auth() const { return guard_.rejected(); }

private:
    void answer(Transport& t, int32_t request_id, int64_t utime, PlanOutcome out, const JointVec& start);

    const SilSetup& setup_;
    PlanFn plan_;
    MacKey key_;
    std::function<void()> ready_;
    ChannelGuard guard_;
    ChannelSigner plan_signer_, reply_signer_;
    int32_t next_plan_id_ = 1;
    long answered_ = 0;
};

}  // namespace armsim::sil
