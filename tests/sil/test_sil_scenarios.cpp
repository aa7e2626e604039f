// SIL, single-process mode: the shipped chapter-8 scenarios and the
// chapter-7 0.47 m gap at both waypoint tolerances, determinism, and
// re-planning around a sphere that appears mid-run.
#include <cmath>
#include <cstdio>
#include <string>
#include <vector>

#include "armsim/collision_check.hpp"
#include "armsim/sil_batch.hpp"
#include "armsim/sil_protocol.hpp"

#include "armsil_test.h"  // last: CMocka's fail() macro clashes with <ios>

using namespace armsim;
using namespace armsim::sil;

namespace {

struct Run {
    SilSetup setup;
    RunRecord rec;
    SilResult res;
};

Run run(const std::string& file, double tol_deg) {
    Run r;
    const Scenario sc = load_scenario(file);
    SilOverrides ov;
    ov.tolerance_deg = tol_deg;
    PreparedRun p = prepare_sil_run(sc, ov);
    r.setup = p.setup;
    r.res = run_sil_batch(r.setup, p.plan, SilOptions{}, &r.rec);
    return r;
}

// Returns "" when the run reached its goal cleanly, else why not.
std::string clean_arrival(const std::string& file, double tol_deg) {
    const Run r = run(file, tol_deg);
    std::printf("  %-45s tol %.1f: %s, %d/%d waypoints, clearance %.4f m, max tracking %.2f deg\n",
                file.c_str(), tol_deg, r.res.status.c_str(), r.res.waypoints_reached,
                r.res.waypoints_total, r.res.min_clearance_m, r.res.max_tracking_error_deg);
    if (!r.res.error.empty()) std::printf("    error: %s\n", r.res.error.c_str());
    // The tolerance really was applied: every plan carried it to the firmware.
    if (std::fabs(r.res.tolerance_deg - tol_deg) > 1e-9) return file + ": tolerance not applied";
    if (!r.res.reached_goal || r.res.status != "reached_goal") return file + ": " + r.res.status;
    if (r.res.waypoints_total < 2 || r.res.waypoints_reached != r.res.waypoints_total) {
        return file + ": waypoints " + std::to_string(r.res.waypoints_reached) + "/" +
               std::to_string(r.res.waypoints_total);
    }
    if (r.res.collision || !(r.res.min_clearance_m > 0.0)) {
        return file + ": collision, min clearance " + std::to_string(r.res.min_clearance_m) + " m";
    }
    return "";
}

void expect_all_clean(double tol_deg);

const char* const kScenarios[] = {
    "host_sim/scenarios/ch8_1_one_sphere.json",   "host_sim/scenarios/ch8_2_two_spheres.json",
    "host_sim/scenarios/ch8_3_four_spheres.json", "host_sim/scenarios/ch8_4_four_spheres_b.json",
    "host_sim/scenarios/ch8_5_hole.json",         "host_sim/scenarios/ch8_6_narrow_passage.json",
    "host_sim/scenarios/ch7_gap_047.json",
};

// Every scenario is run before the verdict, so one failure does not hide another.
void expect_all_clean(double tol_deg) {
    std::vector<std::string> failures;
    for (const char* f : kScenarios) {
        const std::string why = clean_arrival(f, tol_deg);
        if (!why.empty()) failures.push_back(why);
    }
    for (const auto& f : failures) std::printf("  FAILED: %s\n", f.c_str());
    assert_int_equal(failures.size(), 0);
}

void test_every_scenario_reaches_goal_clear_of_obstacles_at_2_deg(void** state) {
    (void)state;
    expect_all_clean(2.0);
}

void test_every_scenario_reaches_goal_clear_of_obstacles_at_half_deg(void** state) {
    (void)state;
    expect_all_clean(0.5);
}

void test_two_runs_of_one_scenario_give_identical_trajectory_bytes(void** state) {
    (void)state;
    const Run a = run("host_sim/scenarios/ch8_5_hole.json", 0.5);
    const Run b = run("host_sim/scenarios/ch8_5_hole.json", 0.5);
    const std::string ta = trajectory_csv(a.setup, a.rec), tb = trajectory_csv(b.setup, b.rec);
    assert_true(a.rec.ticks.size() > 1000);
    assert_true(ta == tb);
    assert_true(telemetry_csv(a.setup, a.rec) == telemetry_csv(b.setup, b.rec));
}

void test_sphere_added_mid_run_is_avoided_by_replanning_without_a_jump(void** state) {
    (void)state;
    const Run r = run("tests/sil/data/replan_sphere.json", 2.0);
    assert_string_equal(r.res.status.c_str(), "reached_goal");
    assert_int_equal(r.res.replans, 1);
    assert_int_equal(static_cast<int>(r.rec.plans.size()), 2);
    assert_int_equal(static_cast<int>(r.rec.events.size()), 1);
    assert_false(r.res.collision);
    assert_true(r.res.min_clearance_m > 0.0);

    // The test means something: the first plan runs straight through the sphere.
    const ObstacleSet sphere = r.setup.events.at(0).add;
    std::vector<JointVec> first = {r.rec.plans[0].start};
    for (const auto& w : r.rec.plans[0].waypoints) first.push_back(w);
    const PathCheck old_path = check_joint_path(r.setup.arm, sphere, first, 0.01, r.setup.check);
    assert_true(old_path.collision);

    // The second plan starts where the arm was when the sphere appeared, and
    // the reference is continuous across the switch (no jump).
    const PlanLog& p2 = r.rec.plans[1];
    const size_t k = static_cast<size_t>(p2.first_tick);
    assert_true(k > 0 && k < r.rec.ticks.size());
    const JointVec meas_before = joints_from_q16(r.rec.ticks[k - 1].status.measured_q16);
    assert_true((p2.start - meas_before).norm() < 1e-6);
    double worst = 0;
    for (size_t i = k - 5; i < k + 50 && i + 1 < r.rec.ticks.size(); ++i) {
        const JointVec a = joints_from_q16(r.rec.ticks[i].status.reference_q16);
        const JointVec b = joints_from_q16(r.rec.ticks[i + 1].status.reference_q16);
        JointVec d = b - a;
        d[0] = std::remainder(d[0], 2 * kPi);
        worst = std::max(worst, d.cwiseAbs().maxCoeff());
    }
    // 0.3 deg per 1 ms tick = 300 deg/s: far faster than the shaped reference
    // ever moves, far slower than a jump to another pose.
    assert_true(worst * kDegPerRad < 0.3);
}

}  // namespace

int main() {
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_every_scenario_reaches_goal_clear_of_obstacles_at_2_deg),
        cmocka_unit_test(test_every_scenario_reaches_goal_clear_of_obstacles_at_half_deg),
        cmocka_unit_test(test_two_runs_of_one_scenario_give_identical_trajectory_bytes),
        cmocka_unit_test(test_sphere_added_mid_run_is_avoided_by_replanning_without_a_jump),
    };
    return cmocka_run_group_tests(tests, nullptr, nullptr);
}
