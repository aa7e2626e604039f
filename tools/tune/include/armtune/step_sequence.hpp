/**
 * @file step_sequence.hpp
 * @brief The random step-sequence test of thesis ch. 5.5, run in-process:
 *        the firmware's servo (tracker, gain schedule, PID, gravity
 *        feed-forward) driving the simulated plant.
 *
 * A path is @c waypoints random joint-space waypoints, each coordinate drawn
 * uniformly inside the operating ranges (alpha [-180, 180), sigma [-40, 180],
 * eta [-180, 140] deg; seeded std::mt19937_64).  The arm starts at rest at
 * @c start and the whole path is loaded as one firmware plan: the tracker
 * moves to the next waypoint only when all three joint errors are inside the
 * tolerance (thesis: 2 deg, then 0.5 deg).  Shaping: the default is the
 * thesis's reference filter F(s) = 0.9091 / (s + 0.9091)
 * (TRACKER_SHAPING_LOWPASS, docs/arm_model.md section 6), through which the
 * thesis passes waypoint demands; raw steps (ch. 5.5 describes each waypoint
 * as a new demand) and the straight-line profile can be chosen instead.  A
 * path stops early when a waypoint is not reached within
 * @c timeout_per_waypoint_s.
 *
 * Overshoot of a waypoint: over the time it is the current waypoint, the
 * largest excursion of any joint beyond the waypoint in the direction it was
 * approached from (deg; alpha's error wrapped), 0 if none.
 */
#pragma once

#include <array>
#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include "armsim/arm_model.hpp"
#include "armsim/eigen_types.hpp"
#include "armtune/gain_table_io.hpp"

namespace armsim {

/** Options of a step-sequence run. */
struct StepSeqOptions {
    int paths = 20;                      ///< thesis: 20
    int waypoints = 20;                  ///< per path, thesis: 20
    double tolerance_deg = 2.0;          ///< switch tolerance (thesis 2, then 0.5)
    int shaping = TRACKER_SHAPING_LOWPASS; ///< enum tracker_shaping
    double max_velocity_rad_s = 1.0;     ///< per joint, TRACKER_SHAPING_LINEAR only
    double max_accel_rad_s2 = 2.0;       ///< per joint, TRACKER_SHAPING_LINEAR only
    double timeout_per_waypoint_s = 30.0;///< give up on a path after this long at one waypoint
    std::uint64_t seed = 1;              ///< waypoint generator seed
    JointVec start = JointVec::Zero();   ///< rest pose each path starts from (rad)
    int threads = 2;                     ///< paths run in parallel (results do not depend on it)
    double trace_period_s = 0.0;         ///< > 0: record a trace sample this often (s)
    double integrator_limit_v = -1.0;    ///< PID integrator clamp (V); < 0: servo_default_cfg()'s
};

/** One waypoint of a path as it was reached (or not). */
struct WaypointOutcome {
    JointVec target = JointVec::Zero();  ///< rad
    bool reached = false;
    double time_s = 0.0;                 ///< from becoming current to being reached (or to the timeout)
    double overshoot_deg = 0.0;          ///< see the file comment
};

/** A trace sample (for plots and the gains-over-time CSV). */
struct StepSeqSample {
    double t = 0.0;                      ///< s since the path started
    int waypoint = 0;                    ///< index of the current waypoint
    JointVec q = JointVec::Zero();       ///< measured by the firmware (rad)
    JointVec ref = JointVec::Zero();     ///< reference (rad)
    JointVec volts = JointVec::Zero();   ///< V
    GainSetQ16 gains{};                  ///< gains in use
};

/** The outcome of one path. */
struct PathOutcome {
    std::vector<WaypointOutcome> waypoints;
    int reached = 0;                     ///< waypoints reached in order
    double total_time_s = 0.0;
    double max_overshoot_deg = 0.0;
    std::vector<StepSeqSample> trace;    ///< empty unless trace_period_s > 0
};

/** The random waypoints of every path (rad), deterministic in the seed. */
std::vector<std::vector<JointVec>> step_sequence_waypoints(const ArmModel& arm, const StepSeqOptions& o);

/**
 * Run every path with the firmware servo using gain table @p table
 * (servo_default_cfg() otherwise: 1 kHz, gravity feed-forward on).
 * @throws std::runtime_error if the firmware refuses the table or a plan.
 */
std::vector<PathOutcome> run_step_sequence(const ArmModel& arm, const gain_table_t* table, const StepSeqOptions& o);

}  // namespace armsim
