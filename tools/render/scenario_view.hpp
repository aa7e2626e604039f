/**
 * @file scenario_view.hpp
 * @brief What the renderer needs from a scenario file: the arm, the
 *        obstacles (ground truth and the planner's view), the start and goal,
 *        and the base column.  Parsing and validation are the libraries'
 *        (obstacle_io.hpp); this only selects.
 */
#pragma once

#include <filesystem>
#include <fstream>
#include <optional>
#include <sstream>
#include <stdexcept>
#include <string>

#include <nlohmann/json.hpp>

#include "armsim/arm_model.hpp"
#include "armsim/kinematics.hpp"
#include "armsim/obstacle_io.hpp"
#include "armsim/obstacles.hpp"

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

namespace detail {
inline std::optional<armsim::JointVec> joints_of(const nlohmann::json& j) {
    if (!j.is_object()) return std::nullopt;
    for (const char* key : {"joints_deg", "q_deg"}) {
        auto it = j.find(key);
        if (it != j.end() && it->is_array() && it->size() == 3)
            return armsim::JointVec((*it)[0].get<double>(), (*it)[1].get<double>(), (*it)[2].get<double>()) *
                   armsim::kRadPerDeg;
    }
    return std::nullopt;
}
inline std::optional<armsim::Vec3> tip_of(const nlohmann::json& j) {
    if (!j.is_object()) return std::nullopt;
    for (const char* key : {"tip_m", "position_m", "tip"}) {
        auto it = j.find(key);
        if (it != j.end() && it->is_array() && it->size() == 3)
            return armsim::Vec3((*it)[0].get<double>(), (*it)[1].get<double>(), (*it)[2].get<double>());
    }
    return std::nullopt;
}
}  // namespace detail

/**
 * Load the scenario at `path`.
 * @throws std::runtime_error naming the file and the field on bad input.
 */
inline ScenarioView load_scenario_view(const std::string& path) {
    ScenarioView v;
    v.file = path;
    const nlohmann::json j = read_json_file(path);
    if (!j.is_object()) throw std::runtime_error(path + ": expected a JSON object at the top level");
    v.name = j.value("name", std::filesystem::path(path).stem().string());
    const auto obs = j.find("obstacles");
    if (obs == j.end()) throw std::runtime_error(path + ": obstacles: missing (required)");
    const std::string base_dir = std::filesystem::path(path).parent_path().string();
    const armsim::ObstacleScene sc = armsim::obstacle_scene_from_json(*obs, path, base_dir.empty() ? "." : base_dir);
    v.truth = sc.truth;
    v.planner = sc.planner;
    if (auto s = j.find("start"); s != j.end()) {
        v.start_q = detail::joints_of(*s);
        v.start_tip = detail::tip_of(*s);
    }
    if (auto g = j.find("goal"); g != j.end()) {
        v.goal_q = detail::joints_of(*g);
        v.goal_tip = detail::tip_of(*g);
    }
    if (v.start_q && !v.start_tip) v.start_tip = armsim::forward_kinematics(v.arm, *v.start_q).pf;
    if (v.goal_q && !v.goal_tip) v.goal_tip = armsim::forward_kinematics(v.arm, *v.goal_q).pf;
    return v;
}

}  // namespace render
