// A refused endpoint says which part is blocked and whether the pose itself
// or only its margin tube is: checked on poses made blocked and made
// tube-only-blocked by a sphere placed off the tip.
#include <cstring>
#include <string>

#include "armsim/kinematics.hpp"
#include "armsim/planner.hpp"
#include "armsim/scenario.hpp"
#include "planner_test_util.hpp"
// CMocka last: its fail() macro would break std::ios::fail().
#include "armsil_test.h"

using namespace armsim;

namespace {
// ch8_1 plus one sphere of radius r whose surface is `gap` m beyond the
// capsule of link 3 at q, on the line of link 3 past the tip.
PlanResult plan_with_sphere_off_tip(const JointVec& q, double gap, const Scenario& sc) {
    const PlannerConfig cfg = planner_config(sc);
    const ArmPoints p = forward_kinematics(sc.planning_arm, q);
    const Vec3 dir = (p.pf - p.p2).normalized();
    const double r = 0.05;
    ObstacleSet obs = sc.obstacles;
    obs.spheres.push_back(Sphere{p.pf + dir * (r + cfg.clearance.link_radius_m + gap), r});
    const Planner planner(sc.planning_arm, obs, cfg);
    return planner.plan(sc.start, Endpoint::joints(q));
}
}  // namespace

static void test_a_blocked_goal_pose_names_the_link_and_the_obstacle(void** state) {
    (void)state;
    const Scenario sc = load_scenario(planner_test::scenario_path("ch8_1_one_sphere"));
    const JointVec q(1.0, 0.6, 0.4);
    const PlanResult r = plan_with_sphere_off_tip(q, -0.01, sc);  // 10 mm into the capsule
    assert_int_equal(static_cast<int>(r.status), static_cast<int>(PlanStatus::kGoalInCollision));
    print_message("%s\n", r.detail.c_str());
    assert_non_null(std::strstr(r.detail.c_str(), "the pose itself is blocked: link 3"));
    const std::string idx = "sphere " + std::to_string(sc.obstacles.spheres.size());
    assert_non_null(std::strstr(r.detail.c_str(), idx.c_str()));
}

static void test_a_clear_goal_pose_with_a_blocked_tube_says_so(void** state) {
    (void)state;
    const Scenario sc = load_scenario(planner_test::scenario_path("ch8_1_one_sphere"));
    const JointVec q(1.0, 0.6, 0.4);
    // 2 mm beyond the required clearance: the pose is clear, its 2-deg tube
    // (the tip moves ~20 mm) is not.
    const double need = planner_config(sc).clearance.margin.metric_m();
    const PlanResult r = plan_with_sphere_off_tip(q, need + 0.002, sc);
    assert_int_equal(static_cast<int>(r.status), static_cast<int>(PlanStatus::kGoalInCollision));
    print_message("%s\n", r.detail.c_str());
    assert_non_null(std::strstr(r.detail.c_str(), "the pose itself is clear"));
    assert_non_null(std::strstr(r.detail.c_str(), "only its margin tube"));
    assert_non_null(std::strstr(r.detail.c_str(), "on link 3"));
}

int main(void) {
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_a_blocked_goal_pose_names_the_link_and_the_obstacle),
        cmocka_unit_test(test_a_clear_goal_pose_with_a_blocked_tube_says_so),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
