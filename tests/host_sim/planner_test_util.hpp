// Shared helpers of the planner tests: the independent checker set up from a
// scenario exactly as the requirement reads (link radius + margin).
#pragma once
#include <string>
#include <vector>

#include "armsim/collision_check.hpp"
#include "armsim/scenario.hpp"

namespace planner_test {

inline armsim::ArmModel checker_arm(const armsim::Scenario& sc) {
    armsim::ArmModel a = sc.planning_arm;
    a.link_radius = sc.planner.clearance.link_radius_m;
    return a;
}

inline armsim::ArmCheckOptions checker_options(const armsim::PlannerConfig& cfg) {
    armsim::ArmCheckOptions o;
    o.required_clearance_m = cfg.clearance.margin.metric_m();
    o.base_column_radius_m = cfg.clearance.self.column_radius_m;
    o.base_column_height_m = cfg.clearance.self.column_height_m;
    o.self_collision = cfg.clearance.self.enabled;
    return o;
}

inline std::string scenario_path(const std::string& name) { return "host_sim/scenarios/" + name + ".json"; }

inline const std::vector<std::string>& ch8_names() {
    static const std::vector<std::string> n{"ch8_1_one_sphere",     "ch8_2_two_spheres", "ch8_3_four_spheres",
                                            "ch8_4_four_spheres_b", "ch8_5_hole",        "ch8_6_narrow_passage"};
    return n;
}

}  // namespace planner_test
