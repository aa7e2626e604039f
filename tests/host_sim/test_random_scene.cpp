// Seeded random scenes (host_sim/src/scenes/random_scene.cpp): the same
// (seed, index) is the same scene whatever was generated before; every scene
// is a valid scenario; counts and sizes stay in their ranges; start and goal
// are clear by the independent checker and far enough apart.
#include <cmath>
#include <cstring>
#include <string>

#include <nlohmann/json.hpp>

#include "armsim/collision_check.hpp"
#include "armsim/random_scene.hpp"
#include "armsim/scenario.hpp"
// CMocka last: its fail() macro would break std::ios::fail().
#include "armsil_test.h"

using namespace armsim;
using nlohmann::json;

static void test_a_scene_depends_on_seed_and_index_only(void **state) {
    (void)state;
    const std::string a = random_scene(7, 3).dump();
    // Generate others first, in another order: scene (7, 3) must not change.
    (void)random_scene(7, 0);
    (void)random_scene(8, 3);
    assert_string_equal(random_scene(7, 3).dump().c_str(), a.c_str());
    assert_true(random_scene(7, 4).dump() != a);
    assert_true(random_scene(8, 3).dump() != a);
}

static void test_every_scene_loads_and_keeps_its_ranges(void **state) {
    (void)state;
    RandomSceneOptions opt;
    opt.boxes_max = 2;
    opt.cloud_points = 50;
    const ArmModel arm;
    int sphere_counts_seen[7] = {0};
    for (uint64_t i = 0; i < 40; ++i) {
        const json doc = random_scene(11, i, opt);
        const Scenario sc = scenario_from_json(doc, doc["name"].get<std::string>() + ".json", ".");
        const int n = static_cast<int>(sc.obstacles.spheres.size());
        assert_in_range(n, opt.spheres_min, opt.spheres_max);
        ++sphere_counts_seen[n];
        assert_in_range(sc.obstacles.boxes.size(), 0, 2);
        assert_int_equal(sc.obstacles.points.size(), 50);
        for (const Sphere &s : sc.obstacles.spheres) {
            assert_true(s.radius >= opt.sphere_radius_min_m && s.radius <= opt.sphere_radius_max_m);
            assert_true(s.centre.norm() >= s.radius + 0.1);  // the base stays outside
        }
        // Start and goal clear by a fresh checker of the loaded scene, and apart.
        assert_false(sc.start.is_position);
        assert_false(sc.goal.is_position);
        const double c0 = arm_clearance(arm, sc.obstacles_truth, sc.start.q, ArmCheckOptions{}).min_m();
        const double c1 = arm_clearance(arm, sc.obstacles_truth, sc.goal.q, ArmCheckOptions{}).min_m();
        assert_true(c0 >= opt.endpoint_clearance_m - 1e-6 && c1 >= opt.endpoint_clearance_m - 1e-6);
        const JointVec d = (sc.goal.q - sc.start.q).cwiseAbs();
        double sep = std::max(d[1], d[2]);
        sep = std::max(sep, std::min(d[0], 2 * kPi - d[0]));
        assert_true(sep * kDegPerRad >= opt.min_separation_deg - 1e-6);
    }
    // Forty scenes draw more than one sphere count: the count is really random.
    int distinct = 0;
    for (int n : sphere_counts_seen) distinct += n > 0;
    assert_true(distinct >= 3);
}

static void test_bad_options_are_refused_with_the_field(void **state) {
    (void)state;
    RandomSceneOptions opt;
    opt.spheres_max = 0;
    try {
        (void)random_scene(1, 0, opt);
        fail();
    } catch (const std::invalid_argument &e) {
        assert_non_null(std::strstr(e.what(), "spheres_max"));
    }
    opt = RandomSceneOptions{};
    opt.sphere_radius_min_m = NAN;
    try {
        (void)random_scene(1, 0, opt);
        fail();
    } catch (const std::invalid_argument &e) {
        assert_non_null(std::strstr(e.what(), "sphere_radius_min_m"));
    }
}

int main(void) {
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_a_scene_depends_on_seed_and_index_only),
        cmocka_unit_test(test_every_scene_loads_and_keeps_its_ranges),
        cmocka_unit_test(test_bad_options_are_refused_with_the_field),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
