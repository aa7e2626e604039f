// Planning on the grid: the four planners, the statuses, the alpha wrap, and
// every planned path confirmed by the independent checker (not the map).
#include <cmath>
#include <random>
#include <string>

#include "armsim/collision_check.hpp"
#include "armsim/graph_search.hpp"
#include "armsim/kinematics.hpp"
#include "armsim/planner.hpp"
#include "armsim/scenario.hpp"
#include "host_sim/planner_test_util.hpp"
// CMocka last: its fail() macro would break std::ios::fail().
#include "armsil_test.h"

using namespace armsim;
using planner_test::scenario_path;

// The checker's view of a plan: the waypoint polyline keeps link radius +
// margin, and so does every configuration within the joint margin of it
// (offsets sampled at random: the tube the certificate promises).
static void assert_path_clear(const Scenario& sc, const PlannerConfig& cfg, const PlanResult& r) {
    assert_int_equal(static_cast<int>(r.status), static_cast<int>(PlanStatus::kSolved));
    assert_true(r.waypoints.size() >= 2);
    assert_true(joint_distance(r.waypoints.front(), r.start_q, cfg.weights) < 1e-9);
    assert_true(joint_distance(r.waypoints.back(), r.goal_q, cfg.weights) < 1e-9);
    const ArmChecker chk(planner_test::checker_arm(sc), sc.obstacles_truth, planner_test::checker_options(cfg));
    const PathCheck pc = chk.check_joint_path(r.waypoints, 0.25 * kRadPerDeg);
    assert_false(pc.collision);
    assert_true(pc.min_clearance_m >= cfg.clearance.margin.metric_m());
    const double tube = cfg.clearance.margin.joint_rad();
    if (tube <= 0) return;
    std::mt19937_64 rng(3);
    std::uniform_real_distribution<double> u(-1, 1), t01(0, 1);
    for (size_t k = 0; k + 1 < r.waypoints.size(); ++k)
        for (int i = 0; i < 40; ++i) {
            JointVec d = r.waypoints[k + 1] - r.waypoints[k];
            d[0] = wrap_angle(d[0]);
            const JointVec q = r.waypoints[k] + t01(rng) * d + tube * JointVec(u(rng), u(rng), u(rng));
            assert_true(chk.clearance(q).obstacle_m > cfg.clearance.margin.metric_m());
        }
}

static void test_every_ch8_scenario_plans_at_2_deg_and_the_checker_confirms_the_clearance(void** state) {
    (void)state;
    for (const std::string& n : planner_test::ch8_names()) {
        const Scenario sc = load_scenario(scenario_path(n));
        PlannerConfig cfg = planner_config(sc);
        assert_true(cfg.spacing_deg == 2.0);
        cfg.planner = PlannerKind::kAStar;  // same cost as Dijkstra (tested below), faster
        const Planner p(sc.planning_arm, sc.obstacles, cfg);
        const PlanResult r = p.plan(sc.start, sc.goal);
        print_message("%s: %s, %zu waypoints, %.3f rad\n", n.c_str(), to_string(r.status), r.waypoints.size(),
                      r.path_length_rad);
        assert_path_clear(sc, cfg, r);
        // Shortcuts only ever shorten the grid path (nodes plus the two joins).
        double grid_len = 0;
        for (size_t k = 1; k < r.grid_path.size(); ++k) grid_len += joint_distance(r.grid_path[k - 1], r.grid_path[k], cfg.weights);
        assert_true(r.path_length_rad <= grid_len + 1e-9);
    }
}

static void test_dijkstra_and_astar_agree_on_cost_on_every_scenario(void** state) {
    (void)state;
    std::vector<std::string> names = planner_test::ch8_names();
    names.push_back("ch7_gap_047");
    for (const std::string& n : names) {
        const Scenario sc = load_scenario(scenario_path(n));
        PlannerConfig cfg = planner_config(sc);
        if (n.rfind("ch8", 0) == 0) cfg.spacing_deg = 5;  // keep the test quick
        if (n == "ch8_5_hole" || n == "ch8_6_narrow_passage") cfg.spacing_deg = 2;  // too tight for 5 deg
        cfg.shortcut = false;
        const Planner p(sc.planning_arm, sc.obstacles, cfg);
        double cost[2];
        uint64_t expanded[2];
        int k = 0;
        for (PlannerKind kind : {PlannerKind::kDijkstra, PlannerKind::kAStar}) {
            PlannerConfig c2 = cfg;
            c2.planner = kind;
            // Same map, other search: plan through a Planner sharing nothing but inputs.
            const Planner q(sc.planning_arm, sc.obstacles, c2);
            const PlanResult r = q.plan(sc.start, sc.goal);
            assert_path_clear(sc, c2, r);
            cost[k] = r.grid_cost_rad;
            expanded[k] = r.expanded;
            ++k;
        }
        (void)p;
        print_message("%s: cost %.6f rad, Dijkstra %llu / A* %llu expansions\n", n.c_str(), cost[0],
                      static_cast<unsigned long long>(expanded[0]), static_cast<unsigned long long>(expanded[1]));
        assert_true(cost[0] == cost[1]);
        assert_true(expanded[1] <= expanded[0]);
    }
}

static void test_bfs_and_bellman_ford_find_valid_paths(void** state) {
    (void)state;
    const Scenario sc = load_scenario(scenario_path("ch8_2_two_spheres"));
    PlannerConfig cfg = planner_config(sc);
    cfg.spacing_deg = 5;
    const Planner pd(sc.planning_arm, sc.obstacles, cfg);
    const PlanResult rd = pd.plan(sc.start, sc.goal);
    assert_path_clear(sc, cfg, rd);
    for (PlannerKind kind : {PlannerKind::kBfs, PlannerKind::kBellmanFord}) {
        PlannerConfig c2 = cfg;
        c2.planner = kind;
        const Planner p(sc.planning_arm, sc.obstacles, c2);
        const PlanResult r = p.plan(sc.start, sc.goal);
        assert_path_clear(sc, c2, r);
        if (kind == PlannerKind::kBellmanFord) {
            assert_true(r.grid_cost_rad == rd.grid_cost_rad);  // exact shortest paths too
        } else {
            assert_true(r.grid_cost_rad >= rd.grid_cost_rad);  // fewest steps, not shortest
            assert_true(r.grid_path.size() <= rd.grid_path.size());
        }
    }
}

static void test_alpha_wrap_from_170_to_minus_170_goes_the_short_way(void** state) {
    (void)state;
    const ArmModel arm;
    PlannerConfig cfg;
    cfg.spacing_deg = 5;
    const Planner p(arm, ObstacleSet{}, cfg);
    const PlanResult r = p.plan(Endpoint::joints(JointVec(170, 30, 10) * kRadPerDeg),
                                Endpoint::joints(JointVec(-170, 30, 10) * kRadPerDeg));
    assert_int_equal(static_cast<int>(r.status), static_cast<int>(PlanStatus::kSolved));
    assert_true(std::fabs(r.path_length_rad - 20 * kRadPerDeg) < 1e-6);
    for (const JointVec& q : r.grid_path) assert_true(std::fabs(q[0]) >= 165 * kRadPerDeg - 1e-9);
}

static PlanResult plan_with(const ObstacleSet& obs, const Endpoint& s, const Endpoint& g, uint64_t max_exp = 0) {
    const ArmModel arm;
    PlannerConfig cfg;
    cfg.spacing_deg = 5;
    cfg.limits.max_expansions = max_exp;
    const Planner p(arm, obs, cfg);
    return p.plan(s, g);
}

static void test_each_failure_status_comes_from_a_scene_built_for_it(void** state) {
    (void)state;
    ObstacleSet ball;
    ball.spheres.push_back({Vec3(0.6, 0, 0.3), 0.15});
    const Endpoint free_q = Endpoint::joints(JointVec(-120, 30, 0) * kRadPerDeg);
    const Endpoint free_q2 = Endpoint::joints(JointVec(120, 30, 0) * kRadPerDeg);
    // The straight arm at alpha 0, sigma 20 passes through the ball.
    const Endpoint in_ball = Endpoint::joints(JointVec(0, 20, 0) * kRadPerDeg);
    assert_int_equal(static_cast<int>(plan_with(ball, in_ball, free_q).status),
                     static_cast<int>(PlanStatus::kStartInCollision));
    assert_int_equal(static_cast<int>(plan_with(ball, free_q, in_ball).status),
                     static_cast<int>(PlanStatus::kGoalInCollision));
    // A tip position inside the ball: every IK solution has the tip in it.
    assert_int_equal(static_cast<int>(plan_with(ball, free_q, Endpoint::position(Vec3(0.6, 0, 0.3))).status),
                     static_cast<int>(PlanStatus::kGoalInCollision));
    // 1.5 m away is beyond l2 + l3 from the shoulder.
    assert_int_equal(static_cast<int>(plan_with(ball, free_q, Endpoint::position(Vec3(1.5, 0, 0))).status),
                     static_cast<int>(PlanStatus::kGoalOutOfReach));
    assert_int_equal(static_cast<int>(plan_with(ball, Endpoint::position(Vec3(0, 0, 1.5)), free_q).status),
                     static_cast<int>(PlanStatus::kStartOutOfReach));
    assert_int_equal(static_cast<int>(plan_with(ball, free_q, free_q2, 10).status),
                     static_cast<int>(PlanStatus::kTimeout));
    // The 0.48 m gap scene: both ends free, the only route too narrow.
    const Scenario sc = load_scenario(scenario_path("ch7_gap_048"));
    const Planner p(sc.planning_arm, sc.obstacles, planner_config(sc));
    assert_int_equal(static_cast<int>(p.plan(sc.start, sc.goal).status), static_cast<int>(PlanStatus::kNoPath));
}

// Thesis ch. 7.2: 0.47 m spheres leave a gap the arm fits through with link
// radius + margin to spare, 0.48 m spheres do not (docs/arm_model.md section 8).
static void test_ch7_gap_047_has_a_path_and_048_has_none(void** state) {
    (void)state;
    const Scenario s47 = load_scenario(scenario_path("ch7_gap_047"));
    const Planner p47(s47.planning_arm, s47.obstacles, planner_config(s47));
    const PlanResult r47 = p47.plan(s47.start, s47.goal);
    assert_path_clear(s47, planner_config(s47), r47);
    // It really went through the slot: at alpha = 0 the clearance is tight.
    const ArmChecker chk(planner_test::checker_arm(s47), s47.obstacles_truth, planner_test::checker_options(s47.planner));
    const PathCheck pc = chk.check_joint_path(r47.waypoints, 0.1 * kRadPerDeg);
    assert_true(pc.min_clearance_m < 0.03 - 0.01);  // 30 mm half-gap minus link radius
    assert_true(std::fabs(pc.q_at_min[0]) < 5 * kRadPerDeg);
    const Scenario s48 = load_scenario(scenario_path("ch7_gap_048"));
    const Planner p48(s48.planning_arm, s48.obstacles, planner_config(s48));
    assert_int_equal(static_cast<int>(p48.plan(s48.start, s48.goal).status), static_cast<int>(PlanStatus::kNoPath));
}

static void test_search_grid_reports_blocked_start_and_goal_nodes(void** state) {
    (void)state;
    const ArmModel arm;
    ObstacleSet obs;
    obs.spheres.push_back({Vec3(0.6, 0, 0.3), 0.2});
    MapOptions mo;
    mo.spacing_deg = 10;
    const CSpaceMap map = build_cspace_map(arm, obs, mo);
    int c[3];
    assert_true(map.grid().nearest(JointVec(0, 20 * kRadPerDeg, 0), c));
    const size_t blocked = map.grid().index(c[0], c[1], c[2]);
    assert_false(map.free(blocked));
    assert_true(map.grid().nearest(JointVec(kPi / 2, 20 * kRadPerDeg, 0), c));
    const size_t open = map.grid().index(c[0], c[1], c[2]);
    assert_true(map.free(open));
    const JointVec w(1, 1, 1);
    assert_int_equal(static_cast<int>(search_grid(map, blocked, open, PlannerKind::kDijkstra, w, {}).status),
                     static_cast<int>(PlanStatus::kStartInCollision));
    assert_int_equal(static_cast<int>(search_grid(map, open, blocked, PlannerKind::kAStar, w, {}).status),
                     static_cast<int>(PlanStatus::kGoalInCollision));
    const SearchResult r = search_grid(map, open, open, PlannerKind::kBfs, w, {});
    assert_int_equal(static_cast<int>(r.status), static_cast<int>(PlanStatus::kSolved));
    assert_int_equal(r.nodes.size(), 1);
}

// On a grid with every node free the A* heuristic is the exact empty-grid
// distance up to rounding: A* finds Dijkstra's cost (so it never
// overestimates) and expands no node outside the box spanned by start and
// goal (alpha the short way), the only nodes on shortest paths.  The
// Euclidean distance would leave the box: it is not tight on a 26-grid.
static void test_astar_on_an_empty_grid_costs_as_dijkstra_and_stays_in_the_start_goal_box(void** state) {
    (void)state;
    const JointGrid g = JointGrid::make(ArmModel(), 5.0);
    CSpaceMap map(g, MapMethod::kCertified);
    for (int a = 0; a < g.n[0]; ++a)
        for (int s = 0; s < g.n[1]; ++s)
            for (int e = 0; e < g.n[2]; ++e) map.set_free(a, s, e, true);
    std::mt19937 rng(7);
    for (const JointVec& w : {JointVec(1, 1, 1), JointVec(1.0, 0.7, 1.9), JointVec(2.5, 1.0, 0.4)})
        for (int trial = 0; trial < 20; ++trial) {
            int cs[3], cg[3];
            for (int j = 0; j < 3; ++j) {
                std::uniform_int_distribution<int> u(0, g.n[j] - 1);
                cs[j] = u(rng);
                cg[j] = u(rng);
            }
            const size_t start = g.index(cs[0], cs[1], cs[2]), goal = g.index(cg[0], cg[1], cg[2]);
            const SearchResult a = search_grid(map, start, goal, PlannerKind::kAStar, w, {});
            const SearchResult d = search_grid(map, start, goal, PlannerKind::kDijkstra, w, {});
            assert_int_equal(static_cast<int>(a.status), static_cast<int>(PlanStatus::kSolved));
            assert_true(a.cost_units == d.cost_units);
            uint64_t box = 1;
            for (int j = 0; j < 3; ++j) {
                int span = std::abs(cs[j] - cg[j]);
                if (j == 0 && g.wrap_alpha) span = std::min(span, g.n[0] - span);
                box *= static_cast<uint64_t>(span + 1);
            }
            if (a.expanded > box)
                print_message("w (%g %g %g), trial %d: %llu expansions, box %llu\n", w[0], w[1], w[2], trial,
                              static_cast<unsigned long long>(a.expanded), static_cast<unsigned long long>(box));
            assert_true(a.expanded <= box);
        }
}

int main(void) {
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_every_ch8_scenario_plans_at_2_deg_and_the_checker_confirms_the_clearance),
        cmocka_unit_test(test_dijkstra_and_astar_agree_on_cost_on_every_scenario),
        cmocka_unit_test(test_bfs_and_bellman_ford_find_valid_paths),
        cmocka_unit_test(test_alpha_wrap_from_170_to_minus_170_goes_the_short_way),
        cmocka_unit_test(test_each_failure_status_comes_from_a_scene_built_for_it),
        cmocka_unit_test(test_ch7_gap_047_has_a_path_and_048_has_none),
        cmocka_unit_test(test_search_grid_reports_blocked_start_and_goal_nodes),
        cmocka_unit_test(test_astar_on_an_empty_grid_costs_as_dijkstra_and_stays_in_the_start_goal_box),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
