// The lazy certified map (LazyCSpaceMap) answers every node exactly as the
// full map does, and the lazy search gives the full map's status and optimal
// grid cost: on every shipped scenario and on seeded random scenes.
#include <initializer_list>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "armsim/cspace_map.hpp"
#include "armsim/graph_search.hpp"
#include "armsim/kinematics.hpp"
#include "armsim/planner.hpp"
#include "armsim/random_scene.hpp"
#include "armsim/scenario.hpp"
#include "planner_test_util.hpp"
// CMocka last: its fail() macro would break std::ios::fail().
#include "armsil_test.h"

using namespace armsim;

namespace {

std::vector<Scenario> shipped_scenarios() {
    std::vector<Scenario> v;
    for (const char* n : {"ch7_gap_047", "ch7_gap_0475", "ch7_gap_048"})
        v.push_back(load_scenario(planner_test::scenario_path(n)));
    for (const std::string& n : planner_test::ch8_names()) v.push_back(load_scenario(planner_test::scenario_path(n)));
    return v;
}

Scenario random_scenario(uint64_t seed, uint64_t index) {
    const nlohmann::json doc = random_scene(seed, index);
    return scenario_from_json(doc, doc["name"].get<std::string>() + ".json", ".");
}

MapOptions map_options(const Scenario& sc, double spacing_deg) {
    MapOptions mo;
    mo.spacing_deg = spacing_deg;
    mo.clearance = planner_config(sc).clearance;
    return mo;
}

// Every node of the grid, asked in an order unlike the builder's (alpha last
// to first): the lazy bit equals the full map's.
void expect_same_bits(const Scenario& sc, double spacing_deg) {
    const MapOptions mo = map_options(sc, spacing_deg);
    const CSpaceMap full = build_cspace_map(sc.planning_arm, sc.obstacles, mo);
    LazyCSpaceMap lazy(sc.planning_arm, sc.obstacles, mo);
    const JointGrid& g = full.grid();
    size_t differ = 0, nfree = 0;
    for (int a = g.n[0] - 1; a >= 0; --a)
        for (int s = 0; s < g.n[1]; ++s)
            for (int e = g.n[2] - 1; e >= 0; --e) {
                const bool f = lazy.free(a, s, e);
                differ += f != full.free(a, s, e);
                nfree += f;
            }
    if (differ) print_message("%s at %g deg: %zu of %zu nodes differ\n", sc.name.c_str(), spacing_deg, differ, g.size());
    assert_int_equal(differ, 0);
    assert_int_equal(nfree, full.count_free());
    assert_int_equal(lazy.decided_nodes(), g.size());
    // Asked again: the kept answers, no new certificate.
    const size_t evals = lazy.link3_evaluations();
    assert_int_equal(lazy.free(0, 0, 0), full.free(0, 0, 0));
    assert_int_equal(lazy.link3_evaluations(), evals);
}

// Planned on the full map (Dijkstra, the reference) and on the lazy map (A*
// and Dijkstra): the same status and, when solved, the same grid cost.
void expect_same_plan(const Scenario& sc, double spacing_deg,
                      std::initializer_list<PlannerKind> lazy_kinds = {PlannerKind::kAStar, PlannerKind::kDijkstra}) {
    PlannerConfig full_cfg = planner_config(sc);
    full_cfg.spacing_deg = spacing_deg;
    full_cfg.lazy_map = false;
    full_cfg.planner = PlannerKind::kDijkstra;
    const Planner full(sc.planning_arm, sc.obstacles, full_cfg);
    const PlanResult ref = full.plan(sc.start, sc.goal);
    for (PlannerKind k : lazy_kinds) {
        PlannerConfig lazy_cfg = full_cfg;
        lazy_cfg.lazy_map = true;
        lazy_cfg.planner = k;
        const Planner lazy(sc.planning_arm, sc.obstacles, lazy_cfg);
        const PlanResult r = lazy.plan(sc.start, sc.goal);
        if (r.status != ref.status || r.grid_cost_rad != ref.grid_cost_rad)
            print_message("%s at %g deg, lazy %s: %s %.9f, full: %s %.9f\n", sc.name.c_str(), spacing_deg,
                          to_string(k), to_string(r.status), r.grid_cost_rad, to_string(ref.status),
                          ref.grid_cost_rad);
        assert_int_equal(static_cast<int>(r.status), static_cast<int>(ref.status));
        // Costs are sums of the same integer steps: equal to the unit.
        assert_true(r.grid_cost_rad == ref.grid_cost_rad);
        if (r.status == PlanStatus::kSolved) {
            assert_true(r.certified_nodes > 0);
            assert_true(r.certified_nodes < lazy.map_stats().nodes);
        }
    }
}

}  // namespace

static void test_lazy_bits_equal_the_full_map_on_shipped_scenarios(void** state) {
    (void)state;
    for (const Scenario& sc : shipped_scenarios()) expect_same_bits(sc, 5.0);
}

static void test_lazy_bits_equal_the_full_map_on_random_scenes(void** state) {
    (void)state;
    for (uint64_t i = 0; i < 6; ++i) expect_same_bits(random_scenario(12, i), 5.0);
}

static void test_lazy_plan_has_the_full_status_and_cost_on_shipped_scenarios(void** state) {
    (void)state;
    for (const Scenario& sc : shipped_scenarios()) expect_same_plan(sc, 2.0);
}

static void test_lazy_plan_has_the_full_status_and_cost_on_random_scenes(void** state) {
    (void)state;
    for (uint64_t i = 0; i < 20; ++i) expect_same_plan(random_scenario(12, i), 2.0);
}

static void test_lazy_astar_has_the_full_status_and_cost_at_1_deg(void** state) {
    (void)state;
    // The two cheapest full 1-deg maps of the shipped scenes (a few seconds).
    for (const char* n : {"ch8_1_one_sphere", "ch8_5_hole"})
        expect_same_plan(load_scenario(planner_test::scenario_path(n)), 1.0, {PlannerKind::kAStar});
}

static void test_a_blocked_start_is_found_without_certifying_the_grid(void** state) {
    (void)state;
    // ch8_1 with the start moved into the sphere's way: lazy answers from the
    // start alone, and agrees with the full map.
    Scenario sc = load_scenario(planner_test::scenario_path("ch8_1_one_sphere"));
    PlannerConfig cfg = planner_config(sc);
    cfg.lazy_map = true;
    ObstacleSet obs = sc.obstacles;
    obs.spheres.push_back(Sphere{forward_kinematics(sc.planning_arm, JointVec(0, 0.3, 0.3)).pf, 0.1});
    const Planner lazy(sc.planning_arm, obs, cfg);
    const PlanResult r = lazy.plan(Endpoint::joints(JointVec(0, 0.3, 0.3)), sc.goal);
    assert_int_equal(static_cast<int>(r.status), static_cast<int>(PlanStatus::kStartInCollision));
    assert_true(r.certified_nodes == 0);
}

int main(void) {
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_lazy_bits_equal_the_full_map_on_shipped_scenarios),
        cmocka_unit_test(test_lazy_bits_equal_the_full_map_on_random_scenes),
        cmocka_unit_test(test_lazy_plan_has_the_full_status_and_cost_on_shipped_scenarios),
        cmocka_unit_test(test_lazy_plan_has_the_full_status_and_cost_on_random_scenes),
        cmocka_unit_test(test_lazy_astar_has_the_full_status_and_cost_at_1_deg),
        cmocka_unit_test(test_a_blocked_start_is_found_without_certifying_the_grid),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
