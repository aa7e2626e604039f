/**
 * @file sil_record.hpp
 * @brief What a SIL run recorded, how it is judged, and the run directory.
 *
 * The plant node (three-process mode) and run_sil_batch (single-process mode)
 * fill the same RunRecord from the same decoded messages, and both write the
 * run directory through write_run_dir(), so their files agree byte for byte.
 * The run directory layout and every column are documented in docs/runs.md
 * ("The run directory"): that section is the contract.
 */
#pragma once

#include <cstdint>
#include <map>
#include <string>
#include <vector>

#include "armsil/status_t.hpp"
#include "armsim/eigen_types.hpp"
#include "armsim/sil_setup.hpp"

namespace armsim::sil {

/** One control tick as the plant saw it. */
struct TickSample {
    armsil::status_t status;   ///< the firmware's status for this tick
    int32_t volts_q16[3];      ///< the actuator_t voltages applied over the tick (Q16.16 V)
    JointVec q_true;           ///< plant joint angles at the sensor sample (rad)
};

/** A plan the firmware accepted. */
struct PlanLog {
    int32_t plan_id = 0;
    int32_t revision = 0;             ///< obstacle revision it answers (0 = initial)
    int64_t first_tick = 0;           ///< first tick run with this plan
    JointVec start = JointVec::Zero();  ///< measured pose the planner planned from (rad)
    std::vector<JointVec> waypoints;  ///< rad, as sent (decoded from the Q16.16 wire values)
    double map_time_ms = 0.0;
    double plan_time_ms = 0.0;
    int32_t expanded_nodes = 0;
    double path_length_rad = 0.0;
};

/** An obstacle event as it happened. */
struct EventLog {
    int32_t revision = 0;
    int64_t tick = 0;                 ///< first tick at which the shapes exist
    std::string description;
};

/** Everything recorded during one run. */
struct RunRecord {
    std::vector<TickSample> ticks;
    std::vector<PlanLog> plans;
    std::vector<EventLog> events;
    /** "running" while running; then one of reached_goal, timeout, fault,
     *  no_path, no_reply, planner_failed, aborted, error. */
    std::string status = "running";
    std::string error;                ///< why it failed ("" on success)
    std::vector<std::string> notes;   ///< protocol incidents (heartbeat gaps, re-sends)
    int32_t sensor_resends = 0;       ///< ARM_SENSOR messages sent again (lost replies)
    double wall_time_s = 0.0;         ///< wall time of the tick loop (from the initial plan on)
    double startup_wall_s = 0.0;      ///< wall time from tick 0 to the initial plan
    double lockstep_wall_s = 0.0;     ///< wall time spent waiting for firmware replies
    int64_t lockstep_round_trips = 0; ///< sensor -> actuator+status round trips timed
    int64_t heartbeat_gate_waits = 0; ///< ticks at which the plant had to wait for the planner
    /// Free-running only: the real-time figures (PlantNode).
    int64_t free_run_ticks = 0;       ///< ticks stepped on the plant's own clock
    int64_t late_actuator_ticks = 0;  ///< of which: no new actuator_t since the tick before
    int64_t plant_late_ticks = 0;     ///< of which: stepped more than one tick period late
    double max_plant_lag_s = 0.0;     ///< the latest a tick was stepped after its time
    double heartbeat_gate_wall_s = 0.0;  ///< wall time spent in those waits
    /// Messages refused by authentication (docs/security.md), per node name
    /// ("arm_plant", "arm_planner", "arm_firmware"): wrong tag or replayed.
    std::map<std::string, uint64_t> rejected_auth;
    /** The newest valid status_t seen (any, not only the one per tick): its
     *  counters are the firmware's final word, e.g. a rejected plan's. */
    armsil::status_t firmware_counters{};
    bool have_firmware_counters = false;
    /** Messages each node dropped (node name -> count: undecodable, out of
     *  range, outside the expected window, or a handler threw). */
    std::map<std::string, uint64_t> dropped_messages;
};

/** The judged outcome (result.json); field meanings in docs/runs.md. */
struct SilResult {
    std::string status;
    bool reached_goal = false;
    bool collision = false;
    double min_clearance_m = 0.0;
    double min_clearance_t_s = 0.0;
    double max_tracking_error_deg = 0.0;
    /// Per joint, the true pose's largest deviation from the planned polyline
    /// in the certificate's norm (check_tube(), sil_check.hpp).
    JointVec max_path_deviation_deg = JointVec::Zero();
    double max_path_deviation_euclid_deg = 0.0;  ///< measured pose, Euclidean distance to the polyline
    JointVec tube_deg = JointVec::Zero();        ///< the tube the plans carried (setup.tube_rad)
    double tube_max_ratio = 0.0;      ///< largest deviation / tube over the run (> 1: outside)
    int64_t tube_breaches = 0;        ///< ticks the true pose was outside the tube (independent check)
    int32_t firmware_tube_breaches = 0;  ///< the firmware's own count (status_t.tube_breaches)
    double time_scaled_s = 0.0;       ///< sim time the firmware ran the reference below full speed
    double time_to_goal_s = -1.0;     ///< sim time at which the final goal was first held (-1: never)
    int waypoints_reached = 0;
    int waypoints_total = 0;
    double plan_time_ms = 0.0;
    double map_time_ms = 0.0;
    double replan_time_ms = 0.0;      ///< sum of map + plan time of every re-plan
    int replans = 0;
    double sim_time_s = 0.0;
    double wall_time_s = 0.0;
    double real_time_factor = 0.0;
    double round_trip_us = 0.0;       ///< mean lockstep round trip (three-process only)
    double heartbeat_gate_wall_s = 0.0;  ///< wall time the plant waited for planner heartbeats
    double startup_wall_s = 0.0;      ///< wall time from tick 0 to the initial plan (map + plan)
    uint64_t seed = 0;
    std::string scenario;
    double tolerance_deg = 0.0;
    double plant_substep_s = 0.0;
    std::string plant_integrator;     ///< integrator_name() of the plant's integrator
    std::string shaping;
    std::string mode;                 ///< "three-process" or "single-process"
    std::string command;
    std::string error;
    int32_t rejected_plans = 0;
    int32_t rejected_messages = 0;
    std::map<std::string, uint64_t> rejected_auth;  ///< RunRecord::rejected_auth
    int32_t missed_ticks = 0;
    int64_t free_run_ticks = 0;       ///< RunRecord's free-running figures (0: lockstep)
    int64_t late_actuator_ticks = 0;
    int64_t plant_late_ticks = 0;
    double max_plant_lag_s = 0.0;
    int32_t last_error = 0;
    int32_t fault_flags = 0;
    int64_t ticks = 0;
    std::map<std::string, uint64_t> dropped_messages;  ///< per node, see RunRecord
    std::vector<std::string> notes;
};

/**
 * Judge a run: tracking error, path deviation, waypoint counts, the
 * independent exact check (collision_check.hpp) of the executed motion
 * against the true obstacles that existed at each tick, and the independent
 * tube check (check_tube(): true angles against the certified polyline).
 */
SilResult evaluate_run(const SilSetup& setup, const RunRecord& rec);

/** trajectory.csv (header and one row per tick; columns in docs/runs.md). */
std::string trajectory_csv(const SilSetup& setup, const RunRecord& rec);
/** telemetry.csv (clearance and tube deviation from the independent checkers at each tick). */
std::string telemetry_csv(const SilSetup& setup, const RunRecord& rec);
/** waypoints.csv (plan_id column first when the run was re-planned). */
std::string waypoints_csv(const RunRecord& rec);
/** result.json text (pretty-printed, trailing newline). */
std::string result_json(const SilResult& r);

/**
 * Write scenario.json, result.json, trajectory.csv, telemetry.csv and
 * waypoints.csv into `dir` (created if missing); each file is written to a
 * temporary name and renamed, so a reader never sees a half-written file.
 * The LCM log is written by the transport, not here.
 * @throws std::runtime_error naming the file that could not be written.
 */
void write_run_dir(const std::string& dir, const SilSetup& setup, const RunRecord& rec,
                   const SilResult& result);

/** Write one file atomically (temp + rename). @throws std::runtime_error. */
void write_file_atomic(const std::string& path, const std::string& text);

/** mkdir -p. @throws std::runtime_error naming the directory. */
void make_dirs(const std::string& dir);

/** Human-readable status_t mode name. */
const char* mode_name(int8_t mode);

}  // namespace armsim::sil
