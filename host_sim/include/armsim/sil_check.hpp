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

/** Obstacle clearance (m) of the true pose at every tick, for telemetry.csv. */
std::vector<double> clearance_per_tick(const SilSetup& setup, const RunRecord& rec);

/** The true obstacles at tick `tick` of the run (base set + events so far). */
ObstacleSet truth_at_tick(const SilSetup& setup, const RunRecord& rec, int64_t tick);

}  // namespace armsim::sil
