/**
 * @file scenario.hpp
 * @brief Scenario files: one JSON file describes a planning problem and how
 *        the software-in-the-loop run should execute it.
 *
 * The format, field by field with an example each, is docs/scenarios.md.
 * Top level: name, description, seed, arm (overrides), obstacles, start,
 * goal, planner {...}, margin {...}, link_radius_m, self_collision {...},
 * sil {...}.  Every object rejects unknown keys.
 */
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "armsim/arm_model.hpp"
#include "armsim/obstacles.hpp"
#include "armsim/planner.hpp"

namespace armsim {

/** One scheduled change during a SIL run (parsed and validated here, used by the SIL runner). */
struct SilEvent {
    enum class Kind { kAddObstacles, kRemoveObstacle, kSetGoal, kTorquePulse };
    double t_s = 0;                 ///< simulated time of the event (s, >= 0)
    Kind kind = Kind::kAddObstacles;
    ObstacleSet add;                ///< kAddObstacles: "add_sphere" or "add_obstacle"
    int remove_index = -1;          ///< kRemoveObstacle: index into the scenario's "obstacles"
    ObstacleSet remove;             ///< kRemoveObstacle: that element's shapes (never a LIDAR scan)
    Endpoint goal;                  ///< kSetGoal: the new goal
    JointVec torque_nm = JointVec::Zero();  ///< kTorquePulse: external torque per joint (N m)
    double duration_s = 0;          ///< kTorquePulse: how long it pushes (s, > 0)
};

/** The "sil" block: how the SIL runner tracks the plan (thesis ch. 5.5, 7.3). */
struct SilSpec {
    double tolerance_deg = 2.0;        ///< switch waypoint when all joints are within this
    std::string shaping = "lowpass";   ///< "lowpass" (thesis F(s)), "linear" or "step"
    double lowpass_pole_rad_s = 0.9091;  ///< F(s) = p / (s + p), thesis ch. 7.3
    JointVec max_velocity_dps{90, 90, 90};   ///< reference rate limit (deg/s, per joint)
    JointVec max_accel_dps2{180, 180, 180};  ///< reference acceleration limit (deg/s^2)
    double timeout_s = 120;            ///< give up after this much simulated time
    std::vector<SilEvent> events;      ///< sorted by t_s
};

/** A loaded, fully validated scenario. */
struct Scenario {
    std::string file;          ///< path it was loaded from
    std::string name;
    std::string description;
    uint64_t seed = 1;
    ArmModel arm;              ///< the physical arm (defaults + "arm" overrides)
    ArmModel planning_arm;     ///< arm with the planner's joint_ranges_deg (C-space bounds)
    ObstacleSet obstacles;     ///< what the planner sees (LIDAR returns replace shapes)
    ObstacleSet obstacles_truth;  ///< the real shapes: check paths against these
    Endpoint start;
    Endpoint goal;
    PlannerConfig planner;     ///< spacing, algorithm, map method, margin, link radius, ...
    SilSpec sil;
};

/**
 * Load and validate a scenario file.  Relative OBJ paths resolve against the
 * file's directory.
 * @throws std::runtime_error "FILE: FIELD: reason" (e.g.
 *   "s.json: start.joints_deg[1]: must be within [-40, 180] deg, got 200",
 *   "s.json: planner.algoritm: unknown key") -- nothing is returned partially.
 */
Scenario load_scenario(const std::string& path);

/** Same as load_scenario for an already parsed document. */
Scenario scenario_from_json(const nlohmann::json& doc, const std::string& file, const std::string& base_dir);

/** The pipeline configuration of a scenario (its "planner", "margin", ... blocks). */
inline PlannerConfig planner_config(const Scenario& sc) { return sc.planner; }

}  // namespace armsim
