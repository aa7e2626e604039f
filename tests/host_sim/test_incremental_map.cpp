// Incremental re-certification (LazyCSpaceMap(before, now, changed)): after
// shapes are added or removed, the map that keeps every answer the changed
// shapes cannot affect answers every node exactly as a map built from
// scratch for the new set -- on every shipped scenario and on seeded random
// scenes, for an added sphere, box and point cloud and for a removed shape,
// from a fully and from a partly decided map.  It keeps something (the test
// would be empty otherwise) and forgets something.
#include <cstdio>
#include <random>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "armsim/cspace_map.hpp"
#include "armsim/planner.hpp"
#include "armsim/random_scene.hpp"
#include "armsim/scenario.hpp"
#include "planner_test_util.hpp"
// CMocka last: its fail() macro would break std::ios::fail().
#include "armsil_test.h"

using namespace armsim;

namespace {

struct Change {
    std::string what;
    ObstacleSet now, changed;
};

Vec3 random_point(std::mt19937_64& rng) {
    std::uniform_real_distribution<double> u(0.0, 1.0);
    const double r = 0.3 + 0.5 * u(rng), phi = (2 * u(rng) - 1) * kPi;
    return Vec3(r * std::cos(phi), r * std::sin(phi), 0.8 * u(rng));
}

// Added sphere, box and point cloud; removed first sphere, box or mesh.
std::vector<Change> changes_of(const ObstacleSet& obs, uint64_t seed) {
    std::mt19937_64 rng(seed);
    std::uniform_real_distribution<double> u(0.0, 1.0);
    std::vector<Change> v;
    Change c;
    c.what = "add sphere";
    c.changed.spheres.push_back(Sphere{random_point(rng), 0.05 + 0.15 * u(rng)});
    c.now = obs;
    c.now.spheres.push_back(c.changed.spheres[0]);
    v.push_back(c);
    c = Change{};
    c.what = "add box";
    const Vec3 p = random_point(rng), d(0.05 + 0.1 * u(rng), 0.05 + 0.1 * u(rng), 0.05 + 0.1 * u(rng));
    c.changed.boxes.push_back(Box{p - d, p + d});
    c.now = obs;
    c.now.boxes.push_back(c.changed.boxes[0]);
    v.push_back(c);
    c = Change{};
    c.what = "add points";
    const Vec3 q = random_point(rng);
    for (int i = 0; i < 40; ++i) c.changed.points.push_back(q + 0.05 * Vec3(u(rng), u(rng), u(rng)));
    c.now = obs;
    c.now.points.insert(c.now.points.end(), c.changed.points.begin(), c.changed.points.end());
    v.push_back(c);
    c = Change{};
    c.now = obs;
    if (!obs.spheres.empty()) {
        c.what = "remove sphere";
        const size_t k = static_cast<size_t>(seed % obs.spheres.size());
        c.changed.spheres.push_back(obs.spheres[k]);
        c.now.spheres.erase(c.now.spheres.begin() + static_cast<long>(k));
    } else if (!obs.boxes.empty()) {
        c.what = "remove box";
        c.changed.boxes.push_back(obs.boxes[0]);
        c.now.boxes.erase(c.now.boxes.begin());
    } else if (!obs.meshes.empty()) {
        c.what = "remove mesh";
        c.changed.meshes.push_back(obs.meshes[0]);
        c.now.meshes.erase(c.now.meshes.begin());
    }
    if (!c.what.empty()) v.push_back(c);
    return v;
}

MapOptions map_options(const Scenario& sc, double spacing_deg) {
    MapOptions mo;
    mo.spacing_deg = spacing_deg;
    mo.clearance = planner_config(sc).clearance;
    return mo;
}

struct Totals {
    size_t carried = 0, evals = 0, fresh_evals = 0, cases = 0;
};

// `before` decides every node (every_node) or a seeded ~half of them; the
// map carried over from it is asked every node, in another order.
void expect_incremental_equals_rebuild(const Scenario& sc, double spacing_deg, bool every_node, uint64_t seed,
                                       Totals* tot) {
    const MapOptions mo = map_options(sc, spacing_deg);
    for (const Change& ch : changes_of(sc.obstacles, seed)) {
        LazyCSpaceMap before(sc.planning_arm, sc.obstacles, mo);
        const JointGrid g = before.grid();
        std::mt19937_64 rng(seed * 7 + 1);
        for (size_t i = 0; i < g.size(); ++i)
            if (every_node || (rng() & 1)) (void)before.free(i);
        LazyCSpaceMap after(std::move(before), ch.now, ch.changed);
        LazyCSpaceMap fresh(sc.planning_arm, ch.now, mo);
        const CSpaceMap full = build_cspace_map(sc.planning_arm, ch.now, mo);
        size_t differ = 0;
        for (size_t i = g.size(); i-- > 0;) {
            const bool f = after.free(i);
            differ += f != full.free(i);
            differ += fresh.free(i) != f;
        }
        print_message("  %-22s %-13s %s: %7zu of %7zu cells carried over, link-3 tests %7zu (fresh %7zu), %zu differ\n",
                      sc.name.c_str(), ch.what.c_str(), every_node ? "all decided " : "half decided",
                      after.carried_nodes(), g.size(), after.link3_evaluations(), fresh.link3_evaluations(), differ);
        assert_int_equal(differ, 0);
        tot->carried += after.carried_nodes();
        tot->evals += after.link3_evaluations();
        tot->fresh_evals += fresh.link3_evaluations();
        ++tot->cases;
    }
}

void report(const Totals& t) {
    print_message("  %zu changes: %zu cells carried over; link-3 tests %zu, %.1f %% of a fresh map's\n", t.cases,
                  t.carried, t.evals, 100.0 * t.evals / t.fresh_evals);
    // It is incremental: answers were taken over, and less was certified again.
    assert_true(t.carried > 0);
    assert_true(t.evals < t.fresh_evals);
}

void test_incremental_map_equals_a_rebuild_on_every_shipped_scenario(void** state) {
    (void)state;
    Totals t;
    uint64_t seed = 1;
    for (const char* n : {"ch7_gap_047"})
        expect_incremental_equals_rebuild(load_scenario(planner_test::scenario_path(n)), 5.0, true, seed++, &t);
    for (const std::string& n : planner_test::ch8_names())
        expect_incremental_equals_rebuild(load_scenario(planner_test::scenario_path(n)), 5.0, true, seed++, &t);
    report(t);
}

void test_incremental_map_equals_a_rebuild_on_seeded_random_scenes(void** state) {
    (void)state;
    Totals t;
    for (uint64_t i = 0; i < 6; ++i) {
        const nlohmann::json doc = random_scene(12, i);
        const Scenario sc = scenario_from_json(doc, doc["name"].get<std::string>() + ".json", ".");
        expect_incremental_equals_rebuild(sc, 5.0, i % 2 == 0, 100 + i, &t);
    }
    report(t);
}

// Twice in a row (a map carried over from a carried-over map), at 2 deg on
// the mid-run re-plan scene: the sphere appears, then goes again.
void test_incremental_map_chains_and_holds_at_two_degrees(void** state) {
    (void)state;
    const Scenario sc = load_scenario("tests/sil/data/replan_sphere.json");
    const MapOptions mo = map_options(sc, 2.0);
    ObstacleSet sphere;
    sphere.spheres.push_back(Sphere{Vec3(0.67, 0.0, 0.58), 0.08});
    LazyCSpaceMap m0(sc.planning_arm, sc.obstacles, mo);
    const JointGrid g = m0.grid();
    for (size_t i = 0; i < g.size(); i += 3) (void)m0.free(i);
    LazyCSpaceMap m1(std::move(m0), sphere, sphere);
    const CSpaceMap f1 = build_cspace_map(sc.planning_arm, sphere, mo);
    size_t d1 = 0, d2 = 0;
    LazyCSpaceMap fresh1(sc.planning_arm, sphere, mo);
    for (size_t i = 0; i < g.size(); i += 2) {
        d1 += m1.free(i) != f1.free(i);
        (void)fresh1.free(i);
    }
    const size_t e1 = m1.link3_evaluations();
    LazyCSpaceMap m2(std::move(m1), sc.obstacles, sphere);
    const CSpaceMap f2 = build_cspace_map(sc.planning_arm, sc.obstacles, mo);
    for (size_t i = 0; i < g.size(); ++i) d2 += m2.free(i) != f2.free(i);
    print_message("  2 deg: sphere added: %zu link-3 tests (fresh %zu); removed again: %zu; %zu + %zu nodes differ\n",
                  e1, fresh1.link3_evaluations(), m2.link3_evaluations(), d1, d2);
    assert_int_equal(d1, 0);
    assert_int_equal(d2, 0);
    assert_true(e1 < fresh1.link3_evaluations());
}

}  // namespace

int main() {
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_incremental_map_equals_a_rebuild_on_every_shipped_scenario),
        cmocka_unit_test(test_incremental_map_equals_a_rebuild_on_seeded_random_scenes),
        cmocka_unit_test(test_incremental_map_chains_and_holds_at_two_degrees),
    };
    return cmocka_run_group_tests(tests, nullptr, nullptr);
}
