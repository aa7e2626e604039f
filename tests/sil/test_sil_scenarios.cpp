// SIL, single-process mode: every shipped scenario at its own tolerance and
// at both waypoint tolerances, always inside the certified tube (the
// independent check of the true angles), seeded random sphere scenes,
// a torque pulse that pushes the arm out (hold, flag, count, recover),
// determinism, and re-planning around a sphere that appears mid-run.
#include <algorithm>
#include <cmath>
#include <optional>
#include <cstdio>
#include <string>
#include <vector>

#include "armfw/status.h"
#include "armsim/collision_check.hpp"
#include "armsim/random_scene.hpp"
#include "armsim/sil_batch.hpp"
#include "armsim/sil_check.hpp"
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

Run run_scenario(const Scenario& sc, std::optional<double> tol_deg) {
    Run r;
    SilOverrides ov;
    ov.tolerance_deg = tol_deg;
    PreparedRun p = prepare_sil_run(sc, ov);
    r.setup = p.setup;
    r.res = run_sil_batch(r.setup, p.plan, SilOptions{}, &r.rec);
    return r;
}

Run run(const std::string& file, std::optional<double> tol_deg) { return run_scenario(load_scenario(file), tol_deg); }

// Returns "" when the run reached its goal cleanly and inside the tube,
// else why not.  A scene built to have no path must end in no_path.
std::string clean_arrival(const std::string& file, std::optional<double> tol_deg, bool expect_no_path = false) {
    const Run r = run(file, tol_deg);
    std::printf("  %-45s tol %.2f: %s, %d/%d waypoints, clearance %.4f m, max tracking %.2f deg, "
                "tube %.3f deg: deviation %.3f/%.3f/%.3f deg (%.2f of it), %lld tick(s) outside, %.2f s\n",
                file.c_str(), r.res.tolerance_deg, r.res.status.c_str(), r.res.waypoints_reached,
                r.res.waypoints_total, r.res.min_clearance_m, r.res.max_tracking_error_deg, r.res.tube_deg[0],
                r.res.max_path_deviation_deg[0], r.res.max_path_deviation_deg[1], r.res.max_path_deviation_deg[2],
                r.res.tube_max_ratio, static_cast<long long>(r.res.tube_breaches), r.res.time_to_goal_s);
    if (!r.res.error.empty()) std::printf("    error: %s\n", r.res.error.c_str());
    // The tolerance really was applied: every plan carried it to the firmware.
    if (tol_deg && std::fabs(r.res.tolerance_deg - *tol_deg) > 1e-9) return file + ": tolerance not applied";
    // The tube is the planner's certified joint margin, on every joint.
    const double margin_deg = r.setup.tube_rad[0] * kDegPerRad;
    if (!(margin_deg > 0) || r.res.tube_deg != JointVec::Constant(margin_deg)) return file + ": tube not the margin";
    if (r.res.tube_breaches != 0 || r.res.firmware_tube_breaches != 0 || !(r.res.tube_max_ratio <= 1.0)) {
        return file + ": left the tube at " + std::to_string(r.res.tube_breaches) + " tick(s)";
    }
    if (expect_no_path) return r.res.status == "no_path" ? "" : file + ": expected no_path, got " + r.res.status;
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

const char* const kScenarios[] = {
    "host_sim/scenarios/ch8_1_one_sphere.json",   "host_sim/scenarios/ch8_2_two_spheres.json",
    "host_sim/scenarios/ch8_3_four_spheres.json", "host_sim/scenarios/ch8_4_four_spheres_b.json",
    "host_sim/scenarios/ch8_5_hole.json",         "host_sim/scenarios/ch8_6_narrow_passage.json",
    "host_sim/scenarios/ch7_gap_047.json",
};

// Every scenario is run before the verdict, so one failure does not hide another.
void expect_all_clean(std::optional<double> tol_deg) {
    std::vector<std::string> failures;
    for (const char* f : kScenarios) {
        const std::string why = clean_arrival(f, tol_deg);
        if (!why.empty()) failures.push_back(why);
    }
    for (const auto& f : failures) std::printf("  FAILED: %s\n", f.c_str());
    assert_int_equal(failures.size(), 0);
}

void test_every_shipped_scenario_at_its_own_tolerance_stays_in_the_tube(void** state) {
    (void)state;
    std::vector<std::string> failures;
    for (const char* f : kScenarios) {
        const std::string why = clean_arrival(f, std::nullopt);
        if (!why.empty()) failures.push_back(why);
    }
    // The gap scenes built to have no path: the planner says so, nothing moves out.
    for (const char* f : {"host_sim/scenarios/ch7_gap_0475.json", "host_sim/scenarios/ch7_gap_048.json"}) {
        const std::string why = clean_arrival(f, std::nullopt, true);
        if (!why.empty()) failures.push_back(why);
    }
    for (const auto& f : failures) std::printf("  FAILED: %s\n", f.c_str());
    assert_int_equal(failures.size(), 0);
}

// Scenes nobody tuned anything for (random_scene.hpp, seeds 1, 2, ...): the
// first 20 the planner can solve all reach their goal inside the tube (the
// independent check; the firmware's own count, on the error against the
// reference, may also count an arm that ran ahead along the path).
void test_twenty_random_sphere_scenes_never_leave_the_tube(void** state) {
    (void)state;
    int solved = 0, tried = 0;
    double worst = 0.0;
    std::vector<std::string> failures;
    for (uint64_t seed = 1; solved < 20 && seed <= 60; ++seed, ++tried) {
        // Built in memory: no file (its name would be read back for the run directory).
        // armsim::random_scene (scene 0 of each seed); a seed whose endpoints
        // cannot be drawn clear throws and is skipped like an unsolvable one.
        nlohmann::json doc;
        try {
            doc = random_scene(seed, 0);
        } catch (const std::runtime_error&) {
            continue;
        }
        const Scenario sc = scenario_from_json(doc, "", ".");
        const Run r = run_scenario(sc, std::nullopt);
        if (r.rec.plans.empty() || r.res.status == "no_path" || r.res.status == "planner_failed") continue;
        ++solved;
        worst = std::max(worst, r.res.tube_max_ratio);
        std::printf("  random_%-3llu %zu sphere(s): %s in %.2f s, deviation %.3f/%.3f/%.3f deg (%.2f of the "
                    "tube), %lld tick(s) outside (firmware: %d)\n",
                    static_cast<unsigned long long>(seed), sc.obstacles.spheres.size(), r.res.status.c_str(),
                    r.res.time_to_goal_s, r.res.max_path_deviation_deg[0], r.res.max_path_deviation_deg[1],
                    r.res.max_path_deviation_deg[2], r.res.tube_max_ratio,
                    static_cast<long long>(r.res.tube_breaches), r.res.firmware_tube_breaches);
        if (r.res.status != "reached_goal" || r.res.collision || r.res.tube_breaches != 0) {
            failures.push_back("random_" + std::to_string(seed) + ": " + r.res.status + ", " +
                               std::to_string(r.res.tube_breaches) + " tick(s) outside the tube");
        }
    }
    std::printf("  %d of %d scenes solvable, worst deviation %.2f of the tube\n", solved, tried, worst);
    for (const auto& f : failures) std::printf("  FAILED: %s\n", f.c_str());
    assert_int_equal(solved, 20);
    assert_int_equal(failures.size(), 0);
}

// A torque pulse pushes sigma out of the tube: the firmware holds the
// reference (not a lsb of motion) while the arm is outside, flags every such
// tick (ARMFW_FAULT_TUBE, no fault mode) and counts it, and once the arm is
// back inside it goes on to the goal by itself.
void test_torque_pulse_is_held_flagged_counted_and_recovered_from(void** state) {
    (void)state;
    const Run r = run("tests/sil/data/torque_pulse.json", std::nullopt);
    std::printf("  torque pulse: %s, %lld tick(s) outside (firmware: %d), sigma off by %.2f deg at most\n",
                r.res.status.c_str(), static_cast<long long>(r.res.tube_breaches), r.res.firmware_tube_breaches,
                r.res.max_path_deviation_deg[1]);
    assert_string_equal(r.res.status.c_str(), "reached_goal");
    assert_false(r.res.collision);
    assert_true(r.res.tube_breaches > 50);  // the push really took the arm out
    assert_true(r.res.firmware_tube_breaches > 50);
    assert_true(r.res.max_path_deviation_deg[1] > r.res.tube_deg[1]);
    int flagged = 0, first = -1, last = -1;
    for (size_t i = 0; i < r.rec.ticks.size(); ++i) {
        const auto& st = r.rec.ticks[i].status;
        assert_int_not_equal(st.mode, armsil::status_t::MODE_FAULT);
        if (!(static_cast<uint32_t>(st.fault_flags) & ARMFW_FAULT_TUBE)) continue;
        ++flagged;
        if (first < 0) first = static_cast<int>(i);
        last = static_cast<int>(i);
        assert_int_equal(st.speed_scale_q16, 0);
        if (i > 0 && (static_cast<uint32_t>(r.rec.ticks[i - 1].status.fault_flags) & ARMFW_FAULT_TUBE)) {
            for (int j = 0; j < 3; ++j) {  // held where it is
                assert_int_equal(st.reference_q16[j], r.rec.ticks[i - 1].status.reference_q16[j]);
            }
        }
    }
    // every flagged tick is counted, and the flag is live: clear at the end
    assert_int_equal(flagged, r.res.firmware_tube_breaches);
    assert_int_equal(r.rec.ticks.back().status.tube_breaches, flagged);
    assert_true(first >= 1500 && last > first);
    assert_int_equal(r.rec.ticks.back().status.fault_flags, 0);
    assert_true(r.rec.ticks.size() > static_cast<size_t>(last) + 100);  // went on long after
}

void test_every_scenario_reaches_goal_clear_of_obstacles_inside_the_tube_at_2_deg(void** state) {
    (void)state;
    expect_all_clean(2.0);
}

void test_every_scenario_reaches_goal_clear_of_obstacles_inside_the_tube_at_half_deg(void** state) {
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
    assert_int_equal(r.res.tube_breaches, 0);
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

// remove_obstacle and set_goal (tests/sil/data/replan_events.json): each is
// a re-plan from the measured pose; the first re-plan uses the space the
// removed sphere left (its path would hit the sphere), the second ends at the
// new goal; the independent check, which follows the removal, finds no
// collision and no tube breach.
void test_removed_sphere_and_moved_goal_are_replanned_from_the_measured_pose(void** state) {
    (void)state;
    const Run r = run("tests/sil/data/replan_events.json", 2.0);
    std::printf("  replan_events: %s, %zu plans, clearance %.4f m, tube breaches %lld, %.2f s\n",
                r.res.status.c_str(), r.rec.plans.size(), r.res.min_clearance_m,
                static_cast<long long>(r.res.tube_breaches), r.res.time_to_goal_s);
    assert_string_equal(r.res.status.c_str(), "reached_goal");
    assert_int_equal(r.res.tube_breaches, 0);
    assert_int_equal(r.res.firmware_tube_breaches, 0);
    assert_false(r.res.collision);
    assert_true(r.res.min_clearance_m > 0.0);
    assert_int_equal(static_cast<int>(r.rec.events.size()), 2);
    assert_int_equal(static_cast<int>(r.rec.plans.size()), 3);
    for (size_t i = 1; i < 3; ++i) {
        const PlanLog& p = r.rec.plans[i];
        const size_t k = static_cast<size_t>(p.first_tick);
        assert_true(k > 0 && k < r.rec.ticks.size());
        assert_true((p.start - joints_from_q16(r.rec.ticks[k - 1].status.measured_q16)).norm() < 1e-6);
    }
    // The sphere is really gone for the planner: the plan made after the
    // removal goes where it was.
    const ObstacleSet sphere = r.setup.events.at(0).remove;
    assert_int_equal(static_cast<int>(sphere.spheres.size()), 1);
    std::vector<JointVec> second = {r.rec.plans[1].start};
    for (const auto& w : r.rec.plans[1].waypoints) second.push_back(w);
    assert_true(check_joint_path(r.setup.arm, sphere, second, 0.01, r.setup.check).collision);
    // ... and the first plan did not.
    std::vector<JointVec> first = {r.rec.plans[0].start};
    for (const auto& w : r.rec.plans[0].waypoints) first.push_back(w);
    assert_false(check_joint_path(r.setup.arm, sphere, first, 0.01, r.setup.check).collision);
    // The last plan ends at the new goal, and so does the arm.
    const JointVec goal = JointVec(20, 45, 25) * kRadPerDeg;
    assert_true((r.rec.plans[2].waypoints.back() - goal).cwiseAbs().maxCoeff() < 1e-4);
    assert_true((r.rec.ticks.back().q_true - goal).cwiseAbs().maxCoeff() < 2.0 * kRadPerDeg);
}

}  // namespace

int main() {
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_every_shipped_scenario_at_its_own_tolerance_stays_in_the_tube),
        cmocka_unit_test(test_every_scenario_reaches_goal_clear_of_obstacles_inside_the_tube_at_2_deg),
        cmocka_unit_test(test_every_scenario_reaches_goal_clear_of_obstacles_inside_the_tube_at_half_deg),
        cmocka_unit_test(test_twenty_random_sphere_scenes_never_leave_the_tube),
        cmocka_unit_test(test_torque_pulse_is_held_flagged_counted_and_recovered_from),
        cmocka_unit_test(test_two_runs_of_one_scenario_give_identical_trajectory_bytes),
        cmocka_unit_test(test_sphere_added_mid_run_is_avoided_by_replanning_without_a_jump),
        cmocka_unit_test(test_removed_sphere_and_moved_goal_are_replanned_from_the_measured_pose),
    };
    return cmocka_run_group_tests(tests, nullptr, nullptr);
}
