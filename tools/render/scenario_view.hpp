/**
 * @file scenario_view.hpp
 * @brief What the renderer needs from a scenario file: the arm, the
 *        obstacles (ground truth and the planner's view), the start and goal,
 *        and the base column.  Parsing and validation are the planner's
 *        (scenario.hpp); this only selects.
 */
#pragma once

#include <filesystem>
#include <fstream>
#include <optional>
#include <sstream>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

#include <nlohmann/json.hpp>

#include "armsim/arm_model.hpp"
#include "armsim/kinematics.hpp"
#include "armsim/obstacles.hpp"
#include "armsim/scenario.hpp"

namespace render {

/** The parts of a scenario a picture shows. Angles in radians. */
struct ScenarioView {
    std::string file;
    std::string name;
    armsim::ArmModel arm;
    armsim::ObstacleSet truth;     ///< the real shapes (what collisions are judged against)
    armsim::ObstacleSet planner;   ///< what the planner was given (may be LIDAR points)
    std::optional<armsim::JointVec> start_q, goal_q;
    std::optional<armsim::Vec3> start_tip, goal_tip;
    double column_radius_m = 0.03;
    double column_height_m = 0.0;
    /// Shapes the SIL run adds at a simulated time ("sil.events" add_sphere /
    /// add_obstacle), in time order.  (remove_obstacle events are not drawn.)
    std::vector<std::pair<double, armsim::ObstacleSet>> added;

    /** The real shapes present at simulated time t. */
    armsim::ObstacleSet truth_at(double t) const {
        armsim::ObstacleSet o = truth;
        for (const auto& [ts, set] : added) {
            if (ts > t) break;
            o.spheres.insert(o.spheres.end(), set.spheres.begin(), set.spheres.end());
            o.boxes.insert(o.boxes.end(), set.boxes.begin(), set.boxes.end());
            o.meshes.insert(o.meshes.end(), set.meshes.begin(), set.meshes.end());
            o.points.insert(o.points.end(), set.points.begin(), set.points.end());
        }
        return o;
    }
};

/** Read a whole JSON file. @throws naming the file and the parse error. */
inline nlohmann::json read_json_file(const std::string& path) {
    std::ifstream in(path);
    if (!in) throw std::runtime_error(path + ": cannot open");
    std::stringstream ss;
    ss << in.rdbuf();
    try {
        return nlohmann::json::parse(ss.str());
    } catch (const nlohmann::json::parse_error& e) {
        throw std::runtime_error(path + ": not valid JSON: " + e.what());
    }
}

/**
 * Load the scenario at `path` through armsim::load_scenario (the planner's
 * loader, so the picture shows exactly what was run: overrides of the arm,
 * the link radius used for clearance, the base column, IK-resolved goals).
 * @throws std::runtime_error "FILE: FIELD: reason" on bad input.
 */
inline ScenarioView load_scenario_view(const std::string& path) {
    const armsim::Scenario sc = armsim::load_scenario(path);
    ScenarioView v;
    v.file = path;
    v.name = sc.name;
    v.arm = sc.arm;
    // Draw the capsules at the radius the clearance was judged with.
    v.arm.link_radius = sc.planner.clearance.link_radius_m;
    v.truth = sc.obstacles_truth;
    v.planner = sc.obstacles;
    auto endpoint = [&](const armsim::Endpoint& e, std::optional<armsim::JointVec>* q,
                        std::optional<armsim::Vec3>* tip) {
        if (e.is_position) {
            *tip = e.p;
        } else {
            *q = e.q;
            *tip = armsim::forward_kinematics(v.arm, e.q).pf;
        }
    };
    endpoint(sc.start, &v.start_q, &v.start_tip);
    endpoint(sc.goal, &v.goal_q, &v.goal_tip);
    for (const auto& e : sc.sil.events)
        if (e.kind == armsim::SilEvent::Kind::kAddObstacles) v.added.emplace_back(e.t_s, e.add);
    v.column_radius_m = sc.planner.clearance.self.column_radius_m;
    v.column_height_m = 0.0;  // drawn down to the ground: the mast it stands on
    return v;
}

}  // namespace render
