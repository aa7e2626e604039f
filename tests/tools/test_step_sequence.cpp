/* The random step-sequence test of thesis ch. 5.5 (tools/tune/step_sequence.cpp)
 * with the committed tuned schedule: the full 20 paths x 20 waypoints at
 * both of the thesis's tolerances, plus the waypoint generator. */
#include <nlohmann/json.hpp>

#include "armsil_test.h"

#include <cmath>
#include <cstdio>

#include "armtune/step_sequence.hpp"

#include "armfw/gain_table_tuned.h"

using armsim::kDegPerRad;

namespace {

/* Stated bounds with the tuned schedule (waypoints through the thesis's F(s)
 * reference filter): every waypoint within max_s, and on average within
 * mean_s.  At 0.5 deg the last fraction of a degree is a stick-slip creep
 * paced by Ki (the 0.6 N m static friction needs 1.67 V), hence the wider
 * worst case; docs/tuning.md has the measured distribution. */
void expect_all_reached(double tol_deg, double max_s, double mean_s) {
    const armsim::ArmModel arm;
    armsim::StepSeqOptions o;  // 20 paths x 20 waypoints, seed 1, F(s) shaping
    o.tolerance_deg = tol_deg;
    o.timeout_per_waypoint_s = max_s;
    const auto res = armsim::run_step_sequence(arm, &gain_table_tuned, o);
    assert_int_equal(res.size(), 20);
    double worst = 0, sum = 0, os = 0;
    int n = 0;
    for (std::size_t p = 0; p < res.size(); ++p) {
        if (res[p].reached != 20)
            fail_msg("tolerance %g deg: path %zu reached %d of 20 waypoints (waypoint %d not within %g s)", tol_deg, p,
                     res[p].reached, res[p].reached, max_s);
        for (const auto& w : res[p].waypoints) {
            worst = std::max(worst, w.time_s);
            sum += w.time_s;
            ++n;
        }
        os = std::max(os, res[p].max_overshoot_deg);
    }
    std::printf("    tolerance %g deg: 20/20 paths complete; time per waypoint mean %.2f s, max %.2f s; "
                "max overshoot %.2f deg\n", tol_deg, sum / n, worst, os);
    assert_true(sum / n <= mean_s);
}

void test_tuned_schedule_reaches_all_waypoints_of_all_paths_at_2_deg(void** st) {
    (void)st;
    expect_all_reached(2.0, 10.0, 6.0);
}

void test_tuned_schedule_reaches_all_waypoints_of_all_paths_at_half_a_degree(void** st) {
    (void)st;
    expect_all_reached(0.5, 30.0, 10.0);
}

/* Waypoints: inside the operating ranges, spread over them, and a function
 * of the seed alone. */
void test_random_waypoints_cover_the_operating_ranges_and_follow_the_seed(void** st) {
    (void)st;
    const armsim::ArmModel arm;
    armsim::StepSeqOptions o;
    const auto a = armsim::step_sequence_waypoints(arm, o);
    const auto b = armsim::step_sequence_waypoints(arm, o);
    o.seed = 2;
    const auto c = armsim::step_sequence_waypoints(arm, o);
    assert_int_equal(a.size(), 20);
    armsim::JointVec lo = armsim::JointVec::Constant(1e9), hi = armsim::JointVec::Constant(-1e9);
    for (std::size_t p = 0; p < a.size(); ++p) {
        assert_int_equal(a[p].size(), 20);
        for (std::size_t i = 0; i < a[p].size(); ++i) {
            assert_true(a[p][i] == b[p][i]);
            for (int j = 0; j < 3; ++j) {
                assert_true(a[p][i][j] >= arm.q_min[j] && a[p][i][j] <= arm.q_max[j]);
                lo[j] = std::min(lo[j], a[p][i][j]);
                hi[j] = std::max(hi[j], a[p][i][j]);
            }
        }
    }
    assert_true(c[0][0] != a[0][0]);
    // 400 uniform draws per joint come within 5 % of both ends of each range.
    for (int j = 0; j < 3; ++j) {
        const double r = arm.q_max[j] - arm.q_min[j];
        assert_true(lo[j] < arm.q_min[j] + 0.05 * r);
        assert_true(hi[j] > arm.q_max[j] - 0.05 * r);
    }
}

/* A waypoint that cannot be reached in time stops its path: a timeout shorter
 * than any move leaves every path at 0 of 20. */
void test_path_stops_at_the_waypoint_timeout(void** st) {
    (void)st;
    const armsim::ArmModel arm;
    armsim::StepSeqOptions o;
    o.paths = 3;
    o.timeout_per_waypoint_s = 0.05;
    const auto res = armsim::run_step_sequence(arm, &gain_table_tuned, o);
    for (const auto& r : res) {
        assert_int_equal(r.reached, 0);
        assert_false(r.waypoints[0].reached);
        assert_true(std::fabs(r.waypoints[0].time_s - 0.05) < 1e-9);
    }
}

}  // namespace

int main(void) {
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_random_waypoints_cover_the_operating_ranges_and_follow_the_seed),
        cmocka_unit_test(test_path_stops_at_the_waypoint_timeout),
        cmocka_unit_test(test_tuned_schedule_reaches_all_waypoints_of_all_paths_at_2_deg),
        cmocka_unit_test(test_tuned_schedule_reaches_all_waypoints_of_all_paths_at_half_a_degree),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
