/**
 * @file sil_check.hpp
 * @brief The independent exact check of a run's executed motion.
 *
 * Uses the geometry module's checker (collision_check.hpp: capsule links of
 * the arm's link radius against the true obstacle shapes, with exact
 * distances), never the planner's C-space map.  The obstacle set changes at
 * every obstacle event of the run; each stretch of the trajectory is checked
 * against the obstacles that existed during it.
 */
#pragma once

#include <cstdint>
#include <vector>

#include "armsim/sil_record.hpp"
#include "armsim/sil_setup.hpp"

namespace armsim::sil {

/** Outcome of check_executed_motion. */
struct MotionCheck {
    bool collision = false;         ///< some link touched or entered an obstacle (or itself)
    double min_clearance_m = 0.0;   ///< smallest clearance over the run (negative: penetration)
    int64_t tick_at_min = 0;        ///< tick nearest the smallest clearance
};

/**
 * Check the plant's true joint angles of every tick (and the motion between
 * consecutive ticks) against setup.truth_obstacles plus the shapes of every
 * event that had happened by then.  An empty record gives collision = false
 * and min_clearance_m = +infinity.
 */
MotionCheck check_executed_motion(const SilSetup& setup, const RunRecord& rec);

/**
 * The nearest point of a joint-space polyline to p in the certificate's
 * norm: the point c minimising max_j |p_j - c_j| / tube_j (alpha measured
 * the short way), i.e. the smallest box of the tube's proportions around p
 * that touches the polyline.  Exact: on each segment that norm is convex
 * and piecewise linear in the segment parameter, so its minimum is at an
 * end, a joint's crossing or a crossing of two joints' lines, and all of
 * those are tried.
 */
struct TubePoint {
    double ratio = 0.0;              ///< max_j |p_j - c_j| / tube_j: inside the tube iff <= 1
    JointVec dev = JointVec::Zero(); ///< p - c per joint (rad, alpha wrapped)
};
/** @pre poly non-empty, tube > 0 per joint.  A single point is a polyline of length 0. */
TubePoint nearest_in_tube_norm(const JointVec& p, const std::vector<JointVec>& poly, const JointVec& tube);

/** Outcome of check_tube(). */
struct TubeCheck {
    JointVec max_dev_rad = JointVec::Zero(); ///< per joint, largest |dev_j| over the run
    double max_ratio = 0.0;          ///< largest ratio over the run (> 1: left the tube)
    int64_t breach_ticks = 0;        ///< ticks with ratio > 1
    std::vector<TubePoint> per_tick; ///< one per tick (ratio 0, dev 0 before the first plan)
};

/**
 * The independent tube check: at every tick the plant's TRUE joint angles
 * against the polyline of the plan in force (the pose it was planned from,
 * then its waypoints: what the planner certified), in the tube's norm, with
 * the tube setup.tube_rad.  Not the firmware's own breach counter: this
 * uses the plant's angles and the planner's polyline only.
 */
TubeCheck check_tube(const SilSetup& setup, const RunRecord& rec);

/** Obstacle clearance (m) of the true pose at every tick, for telemetry.csv. */
std::vector<double> clearance_per_tick(const SilSetup& setup, const RunRecord& rec);

/** The true obstacles at tick `tick` of the run (base set + events so far). */
ObstacleSet truth_at_tick(const SilSetup& setup, const RunRecord& rec, int64_t tick);

}  // namespace armsim::sil
