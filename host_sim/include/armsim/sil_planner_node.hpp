/**
 * @file sil_planner_node.hpp
 * @brief The planner node: plans, streams plan_t to the firmware, answers
 *        with plan_reply_t, re-plans on obstacle changes, and heartbeats.
 *
 * Protocol (docs/runs.md):
 *  - at start it plans from the scenario's start pose and publishes plan_t
 *    as soon as it has seen a first status_t (so the plant, which subscribes
 *    before it sends tick 0, sees the plan too); it re-sends the plan every
 *    ack_timeout_s until a status_t shows the
 *    firmware running that plan_id, then publishes plan_reply_t with
 *    request_id = 0 (the obstacle revision it answers);
 *  - on a plan_request_t (a set_goal event: the plant sends it with
 *    start_kind START_MEASURED and request_id = the next revision) the goal
 *    becomes the request's for this and every later plan, and it re-plans
 *    through the request's obstacles, as for an obstacles_t;
 *  - on an obstacles_t with a newer revision it re-plans from the measured
 *    pose of the newest status_t (the plant is waiting, so that is the pose
 *    of the tick before the change), and answers with request_id = revision;
 *    when no path exists it sends a one-waypoint plan that holds the arm
 *    where it is, and answers with the failure status;
 *  - the first status_t at or past every multiple of heartbeat_period_ticks
 *    is answered by a heartbeat: the last plan_reply_t again, with utime set
 *    to that status's sim time; and when heartbeat_repeat_s of wall time pass
 *    without one, the last reply is repeated (a lost reply or heartbeat costs
 *    that long, not the run).  The firmware faults when heartbeats stop for
 *    longer than its timeout (in ticks of sim time).
 * Authentication (docs/security.md): every plan_t and plan_reply_t is
 * signed with the run key, each send with a new sequence number; an
 * obstacles_t, plan_request_t or status_t without a right tag and a newer
 * number is refused, counted (rejected_auth()) and changes nothing (a status
 * of another run on the same port would otherwise stamp the heartbeats with a
 * time this run's firmware refuses).
 */
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "armsil/plan_reply_t.hpp"
#include "armsil/plan_t.hpp"
#include "armsil/status_t.hpp"
#include "armsim/sil_auth.hpp"
#include "armsim/sil_node.hpp"
#include "armsim/sil_setup.hpp"

namespace armsim::sil {

struct PlannerNodeOptions {
    int heartbeat_period_ticks = 250;
    double ack_timeout_s = 0.2;       ///< wall time before a plan is re-sent
    int ack_max_sends = 50;           ///< then the planner answers STATUS_BAD_REQUEST
    int queue_capacity = 256;         ///< firmware waypoint queue; longer plans are refused here
    /// Wall time after which the last reply is sent again when no status
    /// arrived meanwhile (covers a lost reply or heartbeat; 0 = never).
    double heartbeat_repeat_s = 0.1;
    RunKey key{};                     ///< the run key (docs/security.md)
};

/** What the planner sends for one planning outcome. */
struct PlanAnswer {
    armsil::plan_t plan;          ///< the path, or (no path) one waypoint holding `start`
    armsil::plan_reply_t reply;   ///< its status, reason and figures
};

/**
 * The plan_t and plan_reply_t for an outcome: the plan carries the setup's
 * shaping, tolerance, tube and limits; a solved outcome with no waypoints
 * or more than queue_capacity of them becomes STATUS_BAD_REQUEST; anything
 * not solved becomes a one-waypoint plan that holds `start`.  Unsigned.
 */
PlanAnswer plan_answer(const SilSetup& setup, PlanOutcome out, const JointVec& start, int32_t plan_id,
                       int32_t request_id, int64_t utime, int queue_capacity);

class PlannerNode : public SilNode {
public:
    PlannerNode(const SilSetup& setup, PlanFn plan, PlannerNodeOptions opt);

    std::vector<std::string> channels() const override;
    void start(Transport& t) override;
    void on_message(Transport& t, const std::string& channel, const uint8_t* data,
                    size_t size) override;
    double next_deadline() const override { return deadline_; }
    void on_deadline(Transport& t) override;
    /** The planner serves until it is stopped (never finishes by itself). */
    bool finished() const override { return false; }

    /** Plans computed so far (for tests). */
    int plans_made() const { return next_plan_id_ - 1; }
    /** Status messages received, heartbeats sent, replies repeated on the wall-clock timer. */
    long statuses() const { return statuses_; }
    long heartbeats() const { return heartbeats_; }
    long repeats() const { return repeats_; }
    /** Messages refused by authentication (wrong tag or replayed). */
    uint64_t rejected_auth() const
    {
        return obstacles_guard_.rejected() + request_guard_.rejected() + status_guard_.rejected();
    }

private:
    void plan_and_send(Transport& t, const ObstacleSet& obs, const JointVec& start, int32_t revision);
    void send_reply(Transport& t);
    void send_plan(Transport& t);
    void publish_plan(Transport& t);   // plan_bytes_, signed with a new number
    void publish_reply(Transport& t);  // reply_, encoded and signed
    const armsil::status_t& latest();  // the newest status, decoded on demand
    JointVec measured_pose();          // of the newest status (the start before any)

    const SilSetup& setup_;
    PlanFn plan_;
    PlannerNodeOptions opt_;
    MacKey mac_;                     // opt_.key, made ready once

    int32_t next_plan_id_ = 1;
    Endpoint goal_;                  // the scenario's, then each plan_request_t's
    int32_t revision_ = 0;           // newest obstacles_t revision or plan_request_t id taken
    bool have_status_ = false;
    armsil::status_t latest_{};      // utime/tick always current; the rest once decoded
    std::vector<uint8_t> latest_bytes_;
    bool latest_decoded_ = false;
    int64_t last_heartbeat_tick_ = -1;
    int64_t last_status_tick_ = -1;      // newest status tick accepted (window base)

    bool awaiting_ack_ = false;
    bool plan_held_ = false;         // planned before any status: sent on the first one
    std::vector<uint8_t> plan_bytes_;
    armsil::plan_t plan_msg_;
    int sends_ = 0;
    double deadline_;
    armsil::plan_reply_t reply_{};   // answer being acknowledged / last answer (heartbeat body)
    bool have_reply_ = false;
    long statuses_ = 0, heartbeats_ = 0, repeats_ = 0;
    ChannelSigner plan_signer_, reply_signer_;
    ChannelGuard obstacles_guard_, request_guard_, status_guard_;
};

}  // namespace armsim::sil
