#include <cmath>
#include <random>

#include "armsim/collision_check.hpp"
#include "armsim/cspace_map.hpp"
#include "armsim/kinematics.hpp"
#include "armsim/lidar.hpp"
#include "host_sim/planner_test_util.hpp"
// CMocka last: its fail() macro would break std::ios::fail().
#include "armsil_test.h"

using namespace armsim;

// docs/arm_model.md section 7: nodes at the breakpoints, sigma and eta inclusive
// of both ends, alpha wrapping without a node at +180.
static void test_node_counts_match_the_arm_model_table(void** state) {
    (void)state;
    const ArmModel arm;
    const struct {
        double deg;
        int a, s, e;
    } rows[] = {{10, 36, 23, 33}, {5, 72, 45, 65}, {2, 180, 111, 161}, {1, 360, 221, 321}};
    for (const auto& r : rows) {
        const JointGrid g = JointGrid::make(arm, r.deg);
        assert_int_equal(g.n[0], r.a);
        assert_int_equal(g.n[1], r.s);
        assert_int_equal(g.n[2], r.e);
        assert_true(g.wrap_alpha);
        assert_true(std::fabs(g.node(0, r.s - 1, r.e - 1)[1] - ARM_SIGMA_MAX_DEG * kRadPerDeg) < 1e-12);
        assert_true(std::fabs(g.node(0, r.s - 1, r.e - 1)[2] - ARM_ETA_MAX_DEG * kRadPerDeg) < 1e-12);
    }
    assert_int_equal(JointGrid::make(arm, 2).size(), 3216780);
    assert_int_equal(JointGrid::make(arm, 1).size(), 25538760);
}

static void test_spacing_that_does_not_divide_the_alpha_circle_is_rejected(void** state) {
    (void)state;
    const ArmModel arm;
    bool threw = false;
    try {
        (void)JointGrid::make(arm, 7);
    } catch (const std::invalid_argument&) {
        threw = true;
    }
    assert_true(threw);
}

static Scenario one_sphere() { return load_scenario(planner_test::scenario_path("ch8_1_one_sphere")); }

// The certificate: no configuration inside a free node's cell (grown by the
// joint-space margin) comes within link radius + margin of an obstacle, as
// seen by the independent checker (its own exact distances, no grid).
static void test_every_sampled_configuration_in_a_free_cell_is_clear_by_the_checker(void** state) {
    (void)state;
    for (const char* name : {"ch8_1_one_sphere", "ch8_5_hole"}) {
        const Scenario sc = load_scenario(planner_test::scenario_path(name));
        MapOptions mo;
        mo.spacing_deg = 5;
        mo.clearance = sc.planner.clearance;
        const CSpaceMap map = build_cspace_map(sc.planning_arm, sc.obstacles, mo);
        const ArmChecker chk(planner_test::checker_arm(sc), sc.obstacles_truth, planner_test::checker_options(sc.planner));
        const JointGrid& g = map.grid();
        const double half = 0.5 * g.spacing + sc.planner.clearance.margin.joint_rad();
        std::mt19937_64 rng(7);
        std::uniform_real_distribution<double> u(-1.0, 1.0);
        std::uniform_int_distribution<size_t> pick(0, g.size() - 1);
        int checked = 0;
        double worst = 1e9;
        while (checked < 400) {
            const size_t idx = pick(rng);
            if (!map.free(idx)) continue;
            const JointVec c = g.node(idx);
            for (int k = 0; k < 6; ++k) {
                // Corners of the cell are the likeliest to be closest.
                JointVec q = c + half * JointVec(u(rng) > 0 ? 1 : -1, u(rng) > 0 ? 1 : -1, u(rng) > 0 ? 1 : -1);
                if (k >= 3) q = c + half * JointVec(u(rng), u(rng), u(rng));
                const Clearance cl = chk.clearance(q);
                worst = std::min(worst, cl.obstacle_m - sc.planner.clearance.margin.metric_m());
                assert_true(cl.obstacle_m > sc.planner.clearance.margin.metric_m());
                assert_true(cl.self_m > 0);
            }
            ++checked;
        }
        assert_true(worst > 0);
    }
}

static void test_map_bits_do_not_depend_on_the_thread_count(void** state) {
    (void)state;
    const Scenario sc = load_scenario(planner_test::scenario_path("ch8_4_four_spheres_b"));
    MapOptions mo;
    mo.spacing_deg = 5;
    mo.clearance = sc.planner.clearance;
    mo.threads = 1;
    const CSpaceMap a = build_cspace_map(sc.planning_arm, sc.obstacles, mo);
    mo.threads = 2;
    const CSpaceMap b = build_cspace_map(sc.planning_arm, sc.obstacles, mo);
    mo.threads = 2;
    mo.block = 1;  // no coarse-to-fine at all: every node evaluated on its own
    const CSpaceMap c = build_cspace_map(sc.planning_arm, sc.obstacles, mo);
    size_t diff_ab = 0, lost = 0;
    for (size_t i = 0; i < a.grid().size(); ++i) {
        diff_ab += a.free(i) != b.free(i);
        // The coarse pass may certify more (a block certificate covers its
        // nodes), never less: anything free node by node is free in blocks.
        lost += c.free(i) && !b.free(i);
    }
    assert_int_equal(diff_ab, 0);
    assert_int_equal(lost, 0);
    assert_true(b.count_free() > 0);
}

// A sphere straddling alpha = +-180 deg must block nodes on both sides of
// the seam, symmetrically (the scene is symmetric about the x-z plane).
static void test_an_obstacle_across_plus_minus_180_blocks_both_sides(void** state) {
    (void)state;
    const ArmModel arm;
    ObstacleSet obs;
    obs.spheres.push_back({Vec3(-0.6, 0.0, 0.2), 0.15});
    MapOptions mo;
    mo.spacing_deg = 5;
    const CSpaceMap map = build_cspace_map(arm, obs, mo);
    const JointGrid& g = map.grid();
    size_t blocked_m175 = 0, blocked_p175 = 0, blocked_180 = 0, blocked_0 = 0, asym = 0;
    for (int s = 0; s < g.n[1]; ++s)
        for (int e = 0; e < g.n[2]; ++e) {
            blocked_180 += !map.free(0, s, e);         // alpha = -180
            blocked_m175 += !map.free(1, s, e);        // alpha = -175
            blocked_p175 += !map.free(g.n[0] - 1, s, e);  // alpha = +175
            blocked_0 += !map.free(g.n[0] / 2, s, e);  // alpha = 0, facing away
            asym += map.free(1, s, e) != map.free(g.n[0] - 1, s, e);
        }
    assert_true(blocked_180 > 100);
    assert_true(blocked_m175 > 100);
    assert_true(blocked_p175 > 100);
    // Mirror images may differ only where a bound lands within rounding.
    assert_true(asym * 100 <= blocked_p175);
    // Facing away, only reaching back over the base can touch it: fewer nodes.
    assert_true(blocked_0 < blocked_180);
}

// Thesis method 2 versus the certified map on scenario 1.  Method 2 blocks
// only the nodes nearest to configurations where a sampled point of a link's
// centre line meets a LIDAR sample, then grows them by the margin; it never
// looks at the rest of a cell, at the link's thickness except through that
// angle growth, or at the sweep between nodes.  So it admits nodes whose
// cells the certified map blocks, and inside such a cell the independent
// checker finds the arm actually penetrating the sphere.
static void test_method2_admits_cells_that_contain_collisions_the_certified_map_blocks(void** state) {
    (void)state;
    const Scenario sc = one_sphere();
    MapOptions mo;
    mo.spacing_deg = 5;
    mo.clearance = sc.planner.clearance;
    const CSpaceMap cert = build_cspace_map(sc.planning_arm, sc.obstacles, mo);
    const std::vector<Vec3> pts = lidar_sample(sc.obstacles, 0.01, 1);
    const CSpaceMap m2 = build_cspace_map_method2(sc.planning_arm, pts, mo);
    ArmCheckOptions none = planner_test::checker_options(sc.planner);
    none.required_clearance_m = 0;
    const ArmChecker chk(planner_test::checker_arm(sc), sc.obstacles_truth, none);
    const JointGrid& g = cert.grid();
    size_t admitted = 0, colliding_cells = 0, cert_free_m2_blocked = 0;
    for (size_t i = 0; i < g.size(); ++i) {
        cert_free_m2_blocked += cert.free(i) && !m2.free(i);
        if (!m2.free(i) || cert.free(i)) continue;
        ++admitted;
        if (colliding_cells >= 20) continue;
        const JointVec c = g.node(i);
        bool hit = false;
        for (int k = 0; k < 27 && !hit; ++k) {
            const JointVec q = c + 0.5 * g.spacing * JointVec(k % 3 - 1, (k / 3) % 3 - 1, k / 9 - 1);
            hit = chk.clearance(q).obstacle_m < 0;  // the link capsule is inside the sphere
        }
        colliding_cells += hit;
    }
    assert_true(admitted > 0);
    assert_true(colliding_cells > 0);
    // On this scene everything method 2 blocks the certificate blocks too.
    assert_int_equal(cert_free_m2_blocked, 0);
    assert_true(m2.count_free() > cert.count_free());
}

int main(void) {
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_node_counts_match_the_arm_model_table),
        cmocka_unit_test(test_spacing_that_does_not_divide_the_alpha_circle_is_rejected),
        cmocka_unit_test(test_every_sampled_configuration_in_a_free_cell_is_clear_by_the_checker),
        cmocka_unit_test(test_map_bits_do_not_depend_on_the_thread_count),
        cmocka_unit_test(test_an_obstacle_across_plus_minus_180_blocks_both_sides),
        cmocka_unit_test(test_method2_admits_cells_that_contain_collisions_the_certified_map_blocks),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
