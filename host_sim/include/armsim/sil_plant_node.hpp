/**
 * @file sil_plant_node.hpp
 * @brief The plant node: the simulated arm, the time master of a SIL run.
 *
 * Lockstep (default): the plant publishes sensor_t for tick T and steps the
 * arm one control tick only when the firmware's actuator_t AND status_t for
 * tick T have arrived.  Around that loop it enforces the run's rules
 * (docs/runs.md, "Lockstep protocol"):
 *  - start-up: tick 0 is re-sent every startup_resend_s until the firmware
 *    answers, at most startup_max_sends times;
 *  - lost reply: sensor T is re-sent every reply_timeout_s, at most
 *    reply_max_resends times, then the run fails naming tick T.  The
 *    whole wait (10 s) is generous against a slow host's scheduling: a late
 *    reply only costs re-sends (the firmware answers a repeat from its
 *    cache), and only a reply that never comes fails the run;
 *  - plan handshake: after tick 0, and after every obstacle event it
 *    publishes, the plant waits for the planner's plan_reply_t for that
 *    obstacle revision (sent only once the firmware acknowledged the plan), so
 *    a plan always takes effect between the same two ticks; meanwhile it
 *    repeats its last sensor_t every plan_nudge_s (the firmware answers from
 *    its cache), so a planner that missed the status it needs gets another;
 *  - heartbeat gate: before every tick T that is a multiple of K =
 *    heartbeat_period_ticks, the plant waits until it has seen a planner
 *    heartbeat stamped with a sim time >= (T - K) ticks, so the firmware's
 *    sim-time heartbeat timeout can only fire when the planner is really gone.
 *    The planner heartbeats on the statuses it sees, and while the plant
 *    waits no new status is made: so the plant repeats its last sensor_t
 *    every plan_nudge_s (the firmware answers from its cache), and a planner
 *    that lost every status of the window (a socket overflowing on a loaded
 *    machine) gets one and answers.  The gate waits as long as the planner
 *    is heard (any authentic reply, its 100 ms repeats included): it is
 *    dropped only when the planner has said nothing for heartbeat_wait_s of
 *    wall time (a dead planner) or sent no heartbeat recent enough for
 *    heartbeat_wait_max_s; the firmware's own timeout then decides, and the
 *    gate comes back as soon as the planner is heard again.
 * Authentication (docs/security.md): every sensor_t and obstacles_t it
 * sends is signed with the run key; an actuator_t, status_t, plan_t or
 * plan_reply_t without a right tag and a newer sequence number is refused and counted
 * (record().rejected_auth["arm_plant"]) and changes nothing.
 * Free-running: the plant steps on its own clock at `speed` x real time with
 * the latest voltages received, and never waits; it counts the ticks at
 * which no new actuator_t had come since the one before (late frames) and
 * the ticks it stepped more than one tick period after their time (the host
 * itself was late).  With firmware_own_clock the firmware steps on a clock
 * of its own (a target on its SysTick) and numbers its ticks itself: its
 * messages are then not held to the plant's tick numbers.
 *
 * The run ends when the final plan's goal is held, at the sim timeout, after
 * the firmware has been in FAULT mode for fault_hold_s, when the planner
 * reports a failure, or when the firmware stops answering.
 */
#pragma once

#include <array>
#include <cstdint>
#include <map>
#include <memory>
#include <string>
#include <vector>

#include "armsil/actuator_t.hpp"
#include "armsil/plan_reply_t.hpp"
#include "armsil/plan_t.hpp"
#include "armsil/status_t.hpp"
#include "armsim/sil_auth.hpp"
#include "armsim/sil_node.hpp"
#include "armsim/sil_record.hpp"
#include "armsim/sil_setup.hpp"

namespace armsim::sil {

/** Protocol limits of the plant node (wall-clock values in seconds). */
struct PlantNodeOptions {
    bool lockstep = true;
    double speed = 1.0;                 ///< free-running pace, x real time
    bool firmware_own_clock = false;    ///< free-running: the firmware's ticks are its own (see above)
    int heartbeat_period_ticks = 250;   ///< K of the heartbeat gate (0 disables the gate)
    double startup_resend_s = 0.05;
    int startup_max_sends = 200;        ///< tick 0 sent at most this often (10 s)
    double reply_timeout_s = 0.25;
    /** Then the run fails: 10 s without an answer.  A PIL reply on the
     *  loaded 2-core machine took up to 2.8 s (the sanitizer build, QEMU
     *  waiting for a CPU); a board that is gone is reported sooner by the
     *  bridge itself (25 requests in a row without any answer). */
    int reply_max_resends = 40;
    double plan_timeout_s = 300.0;      ///< planner answer to an obstacle revision
    double plan_nudge_s = 0.1;          ///< while waiting for it, the last sensor_t is repeated this often
    double heartbeat_wait_s = 2.0;      ///< wall time of planner silence after which the gate is dropped
    double heartbeat_wait_max_s = 30.0; ///< wall time one gate waits for a planner that talks but never heartbeats
    double fault_hold_s = 2.5;          ///< sim time recorded in FAULT mode before the run ends
    double settle_s = 0.0;              ///< sim time recorded after the goal is held
    RunKey key{};                       ///< the run key (docs/security.md)
};

class PlantNode : public SilNode {
public:
    /** @param plant the simulated arm, positioned at setup.start. */
    PlantNode(const SilSetup& setup, std::unique_ptr<PlantModel> plant, PlantNodeOptions opt);

    std::vector<std::string> channels() const override;
    void start(Transport& t) override;
    void on_message(Transport& t, const std::string& channel, const uint8_t* data,
                    size_t size) override;
    double next_deadline() const override { return deadline_; }
    void on_deadline(Transport& t) override;
    bool finished() const override { return phase_ == Phase::kDone; }

    /** The run so far (complete once finished()). */
    const RunRecord& record() const { return rec_; }
    RunRecord& record() { return rec_; }
    /** Sim time (us) of the tick being worked on. */
    int64_t sim_utime() const { return tick_ * setup_.tick_us; }
    /** Stop now with this status/error (e.g. Ctrl-C, a peer process died). */
    void abort(const std::string& status, const std::string& error);

private:
    enum class Phase { kStartup, kAwaitReply, kAwaitPlan, kAwaitHeartbeat, kFreeRun, kDone };

    void publish_sensor(Transport& t);
    void resend_sensor(Transport& t);    // the same reading, signed with a new number
    bool authentic(ChannelGuard& g, const uint8_t* data, size_t size);
    void tick_complete(Transport& t);
    void advance(Transport& t);          // events, gates, next sensor
    void finish(const std::string& status, const std::string& error);
    void on_reply(Transport& t, const uint8_t* data, size_t size);
    void free_run_tick(Transport& t);
    void gate_deadline(Transport& t);    // nudge the planner, or drop the gate
    void take_plan_reply(Transport& t, const armsil::plan_reply_t& r);
    bool goal_held(const armsil::status_t& st) const;
    bool answers_tick(int64_t tick) const;  // a message stamped @p tick answers the sensor_t sent
    bool actuator_valid(const armsil::actuator_t& a) const;  // tick, time, mode, voltage
    bool status_valid(const armsil::status_t& s) const;      // tick, time, mode, counts

    const SilSetup& setup_;
    std::unique_ptr<PlantModel> plant_;
    PlantNodeOptions opt_;
    MacKey mac_;                         // opt_.key, made ready once
    RunRecord rec_;

    Phase phase_ = Phase::kStartup;
    double deadline_;
    int64_t tick_ = 0;
    int sends_ = 0;                      // sends of the current sensor message
    double sent_at_ = 0.0;
    double first_sent_at_ = 0.0;
    std::vector<uint8_t> sensor_bytes_;
    ChannelSigner sensor_signer_, obstacles_signer_, request_signer_;
    ChannelGuard actuator_guard_, status_guard_, plan_guard_, reply_guard_;
    bool have_act_ = false, have_status_ = false;
    armsil::actuator_t act_{};
    armsil::status_t status_{};
    armsil::status_t counters_{};        // newest valid status (its counters go into the record)
    bool have_counters_ = false;

    // Plans seen on ARM_PLAN, by id, until the planner's reply says which one was accepted.
    std::map<int32_t, armsil::plan_t> plans_seen_;
    // First answer per revision (request_id), only revisions >= the awaited one
    // and <= the latest published: bounded by the events in flight.
    std::map<int32_t, armsil::plan_reply_t> replies_;
    int32_t awaited_revision_ = 0;
    bool plan_wait_ = false;             // a plan answer is due before the next tick
    Transport* tp_ = nullptr;
    int32_t revision_ = 0;               // latest revision published (obstacle change or new goal)
    int32_t current_plan_id_ = 0;        // plan the firmware should be running
    int64_t latest_heartbeat_utime_ = -1;
    bool gate_configured_ = true;        // lockstep with K > 0
    bool gate_enabled_ = true;           // configured, and not dropped for a silent planner
    double planner_heard_at_ = -1e300;   // Transport::now() of the newest authentic, valid reply
    double gate_started_ = 0.0;          // Transport::now() when the present gate wait began
    size_t next_event_ = 0;
    ObstacleSet planner_view_;
    int64_t fault_since_ = -1;
    int64_t goal_since_ = -1;
    double loop_start_ = 0.0;
    int64_t free_run_origin_tick_ = 0;
    double free_run_start_ = 0.0;
    int64_t actuators_since_tick_ = 0;   // free-running: actuator_t received since the last tick
    double gate_since_ = 0.0;
    double plan_deadline_ = 0.0;
};

}  // namespace armsim::sil
