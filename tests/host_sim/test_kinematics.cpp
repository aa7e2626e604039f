// Kinematics: FK against hand-worked poses, FK/IK round trips, reach limits.
#include <cmath>
#include <random>
#include <stdexcept>

#include "armsim/kinematics.hpp"
// CMocka last: its fail() macro would break <ios> member std::ios::fail().
#include "armsil_test.h"

using namespace armsim;

namespace {

const ArmModel kArm{};

JointVec deg(double a, double s, double e) {
    return JointVec(a * kRadPerDeg, s * kRadPerDeg, e * kRadPerDeg);
}

void assert_near_vec(const Vec3& a, const Vec3& b, double tol) {
    if ((a - b).norm() > tol) {
        print_error("(%.15g %.15g %.15g) != (%.15g %.15g %.15g), |d| = %.3g > %.3g\n", a[0],
                    a[1], a[2], b[0], b[1], b[2], (a - b).norm(), tol);
        fail();
    }
}

double config_distance(const JointVec& a, const JointVec& b) {
    double d = 0.0;
    for (int i = 0; i < 3; ++i) d = std::fmax(d, std::fabs(wrap_angle(a[i] - b[i])));
    return d;
}

}  // namespace

static void test_fk_straight_out_along_x(void** state) {
    (void)state;
    const ArmPoints p = forward_kinematics(kArm, deg(0, 0, 0));
    const double l1 = kArm.length[0], l2 = kArm.length[1], l3 = kArm.length[2];
    assert_near_vec(p.p0, Vec3(0, 0, 0), 1e-15);
    assert_near_vec(p.p1, Vec3(l1, 0, 0), 1e-15);
    assert_near_vec(p.p2, Vec3(l1 + l2, 0, 0), 1e-15);
    assert_near_vec(p.pf, Vec3(l1 + l2 + l3, 0, 0), 1e-15);
    // docs/arm_model.md section 1: full reach 0.96 m.
    assert_true(std::fabs(p.pf.norm() - 0.96) < 1e-12);
}

static void test_fk_straight_up_and_elbow_relative(void** state) {
    (void)state;
    const double l1 = kArm.length[0], l2 = kArm.length[1], l3 = kArm.length[2];
    ArmPoints p = forward_kinematics(kArm, deg(0, 90, 0));
    assert_near_vec(p.p2, Vec3(l1, 0, l2), 1e-15);
    assert_near_vec(p.pf, Vec3(l1, 0, l2 + l3), 1e-15);
    // Yaw 90, link 2 horizontal, elbow +90 relative: link 3 points straight up.
    p = forward_kinematics(kArm, deg(90, 0, 90));
    assert_near_vec(p.p1, Vec3(0, l1, 0), 1e-15);
    assert_near_vec(p.p2, Vec3(0, l1 + l2, 0), 1e-15);
    assert_near_vec(p.pf, Vec3(0, l1 + l2, l3), 1e-15);
    // sigma 45, eta -45: link 3 horizontal (eta is relative to link 2).
    p = forward_kinematics(kArm, deg(0, 45, -45));
    const double h = l2 * std::sqrt(0.5);
    assert_near_vec(p.pf, Vec3(l1 + h + l3, 0, h), 1e-15);
    // Reaching backwards over the base: sigma 180.
    p = forward_kinematics(kArm, deg(0, 180, 0));
    assert_near_vec(p.pf, Vec3(l1 - l2 - l3, 0, 0), 1e-15);
}

static void test_fk_follows_base_offset(void** state) {
    (void)state;
    ArmModel arm;
    arm.base = Vec3(1.0, -2.0, 0.5);
    const JointVec q = deg(30, 20, -60);
    const ArmPoints a = forward_kinematics(arm, q);
    const ArmPoints b = forward_kinematics(kArm, q);
    assert_near_vec(a.pf - arm.base, b.pf, 1e-15);
}

static void test_point_on_link_interpolates_between_joints(void** state) {
    (void)state;
    const JointVec q = deg(-120, 70, -100);
    const ArmPoints p = forward_kinematics(kArm, q);
    assert_near_vec(point_on_link(kArm, q, 1, 0.0), p.p0, 1e-15);
    assert_near_vec(point_on_link(kArm, q, 1, 1.0), p.p1, 1e-15);
    assert_near_vec(point_on_link(kArm, q, 2, 1.0), p.p2, 1e-15);
    assert_near_vec(point_on_link(kArm, q, 3, 0.0), p.p2, 1e-15);
    assert_near_vec(point_on_link(kArm, q, 3, 1.0), p.pf, 1e-15);
    assert_near_vec(point_on_link(kArm, q, 3, 0.25), 0.75 * p.p2 + 0.25 * p.pf, 1e-15);
    // Link 2's midpoint is c2 from the shoulder (c2 = l2/2).
    assert_true(std::fabs((point_on_link(kArm, q, 2, 0.5) - p.p1).norm() - kArm.com[1]) <
                1e-15);
    bool threw = false;
    try {
        (void)point_on_link(kArm, q, 4, 0.5);
    } catch (const std::invalid_argument&) {
        threw = true;
    }
    assert_true(threw);
}

static void test_ik_round_trip_on_10000_random_configurations(void** state) {
    (void)state;
    std::mt19937_64 rng(20160901);
    std::uniform_real_distribution<double> ua(-kPi, kPi);
    std::uniform_real_distribution<double> us(kArm.q_min[1], kArm.q_max[1]);
    std::uniform_real_distribution<double> ue(kArm.q_min[2], kArm.q_max[2]);
    double worst_tip = 0.0, worst_match = 0.0;
    int total_solutions = 0;
    for (int k = 0; k < 10000; ++k) {
        const JointVec q(ua(rng), us(rng), ue(rng));
        const Vec3 tip = forward_kinematics(kArm, q).pf;
        const std::vector<JointVec> sols = inverse_kinematics(kArm, tip);
        assert_true(!sols.empty());
        double best = 1e9;
        for (const JointVec& s : sols) {
            worst_tip = std::fmax(worst_tip, (forward_kinematics(kArm, s).pf - tip).norm());
            best = std::fmin(best, config_distance(s, q));
            for (int i = 1; i < 3; ++i) {
                assert_true(s[i] >= kArm.q_min[i] && s[i] <= kArm.q_max[i]);
            }
            assert_true(s[0] >= -kPi && s[0] < kPi);
        }
        worst_match = std::fmax(worst_match, best);
        total_solutions += static_cast<int>(sols.size());
    }
    print_message("IK round trip: worst tip error %.3g m, worst joint mismatch %.3g rad, "
                  "%.2f solutions per point\n",
                  worst_tip, worst_match, total_solutions / 10000.0);
    assert_true(worst_tip < 1e-9);
    // The configuration we started from is always among the solutions.
    assert_true(worst_match < 1e-6);
}

static void test_ik_finds_both_elbows_and_the_backwards_reach(void** state) {
    (void)state;
    // Tip at (0.3, 0, 0.5).  Worked by hand: in the alpha = 0 plane the target
    // is (0.21, 0.5) from the shoulder, cos(eta) = -0.295, so eta = +-107 deg
    // with sigma = -4 deg and 138 deg, both in range.  In the alpha = -pi
    // plane it is (-0.39, 0.5): eta = +-89.6 deg with sigma = 70 deg (in
    // range) or 186 deg (beyond 180: rejected).  Three solutions.
    const Vec3 p(0.3, 0.0, 0.5);
    const std::vector<JointVec> sols = inverse_kinematics(kArm, p);
    int front = 0, back = 0;
    for (const JointVec& s : sols) {
        assert_near_vec(forward_kinematics(kArm, s).pf, p, 1e-12);
        if (s[0] == 0.0) {
            ++front;
            const bool low = std::fabs(s[1] * kDegPerRad + 4.0) < 1.0 &&
                             std::fabs(s[2] * kDegPerRad - 107.0) < 1.0;
            const bool high = std::fabs(s[1] * kDegPerRad - 138.0) < 1.0 &&
                              std::fabs(s[2] * kDegPerRad + 107.0) < 1.0;
            assert_true(low || high);
        } else {
            assert_true(s[0] == -kPi);
            ++back;
            assert_true(std::fabs(s[1] * kDegPerRad - 70.0) < 1.0);
            assert_true(std::fabs(s[2] * kDegPerRad - 89.6) < 0.5);
        }
    }
    assert_int_equal(front, 2);
    assert_int_equal(back, 1);
    assert_int_equal(sols.size(), 3);

    // A tip behind the base reached over the top (sigma 150 deg, alpha 0)
    // must be found as well as the forward-facing alpha = -pi solutions.
    const JointVec over = deg(0, 150, -30);
    const std::vector<JointVec> s2 = inverse_kinematics(kArm, forward_kinematics(kArm, over).pf);
    bool found = false;
    int facing_back = 0;
    for (const JointVec& s : s2) {
        found = found || config_distance(s, over) < 1e-9;
        if (s[0] == -kPi) ++facing_back;
    }
    assert_true(found);
    assert_true(facing_back >= 1);
}

static void test_ik_stretched_arm_has_one_solution(void** state) {
    (void)state;
    const Vec3 p = forward_kinematics(kArm, deg(40, 0, 0)).pf;
    const std::vector<JointVec> sols = inverse_kinematics(kArm, p);
    assert_int_equal(sols.size(), 1);
    assert_true(config_distance(sols[0], deg(40, 0, 0)) < 1e-6);
}

static void test_ik_point_on_base_axis_returns_both_half_planes(void** state) {
    (void)state;
    const Vec3 p(0.0, 0.0, 0.6);
    const std::vector<JointVec> sols = inverse_kinematics(kArm, p);
    assert_true(!sols.empty());
    for (const JointVec& s : sols) assert_near_vec(forward_kinematics(kArm, s).pf, p, 1e-12);
    bool has0 = false, hasPi = false;
    for (const JointVec& s : sols) {
        has0 = has0 || s[0] == 0.0;
        hasPi = hasPi || s[0] == -kPi;
    }
    assert_true(has0 && hasPi);
}

static void test_ik_unreachable_points_return_none(void** state) {
    (void)state;
    // Beyond full reach in every direction.
    assert_true(inverse_kinematics(kArm, Vec3(1.2, 0.0, 0.0)).empty());
    assert_true(inverse_kinematics(kArm, Vec3(0.0, 0.0, 1.0)).empty());
    assert_true(inverse_kinematics(kArm, Vec3(-0.8, -0.6, 0.1)).empty());
    // Just past the stretched arm along +X (0.96 m + 1 um).
    const double reach = kArm.length.sum();
    assert_true(inverse_kinematics(kArm, Vec3(reach + 1e-6, 0, 0)).empty());
    // Inside the dead zone round the shoulder (closer than l3 - l2 from it,
    // in both half-planes).
    assert_true(inverse_kinematics(kArm, Vec3(kArm.length[0], 0.0, 0.0)).empty());
    // Geometrically reachable only with sigma = -90 deg, below the -40 deg limit.
    const Vec3 below = forward_kinematics(kArm, deg(0, -90, 0)).pf;
    assert_true(inverse_kinematics(kArm, below).empty());
}

static void test_wrap_angle_maps_to_half_open_interval(void** state) {
    (void)state;
    assert_true(wrap_angle(kPi) == -kPi);
    assert_true(wrap_angle(-kPi) == -kPi);
    assert_true(std::fabs(wrap_angle(3 * kPi / 2) + kPi / 2) < 1e-15);
    assert_true(std::fabs(wrap_angle(-7.0) - (-7.0 + 2 * kPi)) < 1e-15);
    assert_true(std::fabs(wrap_angle(100.0) - (100.0 - 32 * kPi)) < 1e-12);
    std::mt19937_64 rng(7);
    std::uniform_real_distribution<double> u(-1e3, 1e3);
    for (int k = 0; k < 100000; ++k) {
        const double a = u(rng), w = wrap_angle(a);
        assert_true(w >= -kPi && w < kPi);
        assert_true(std::fabs(std::remainder(a - w, 2 * kPi)) < 1e-9);
    }
}

int main(void) {
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_fk_straight_out_along_x),
        cmocka_unit_test(test_fk_straight_up_and_elbow_relative),
        cmocka_unit_test(test_fk_follows_base_offset),
        cmocka_unit_test(test_point_on_link_interpolates_between_joints),
        cmocka_unit_test(test_ik_round_trip_on_10000_random_configurations),
        cmocka_unit_test(test_ik_finds_both_elbows_and_the_backwards_reach),
        cmocka_unit_test(test_ik_stretched_arm_has_one_solution),
        cmocka_unit_test(test_ik_point_on_base_axis_returns_both_half_planes),
        cmocka_unit_test(test_ik_unreachable_points_return_none),
        cmocka_unit_test(test_wrap_angle_maps_to_half_open_interval),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
