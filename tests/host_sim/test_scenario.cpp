// Scenario files: every shipped file loads; malformed ones are rejected with
// the file, the field and the reason; defaults are the documented ones.
#include <cmath>
#include <unistd.h>

#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <string>

#include <nlohmann/json.hpp>

#include "armsim/scenario.hpp"
#include "host_sim/planner_test_util.hpp"
// CMocka last: its fail() macro would break std::ios::fail().
#include "armsil_test.h"

using namespace armsim;
using nlohmann::json;

static json base_doc() {
    return json::parse(R"({
        "name": "t", "obstacles": [{"type": "sphere", "centre": [0.6, 0, 0.3], "radius": 0.1}],
        "start": {"joints_deg": [90, 30, 0]}, "goal": {"position_m": [0.3, -0.5, 0.2]}})");
}

// Expect scenario_from_json(doc) to throw a message holding every needle.
static void expect_rejected(const json& doc, std::initializer_list<const char*> needles) {
    try {
        (void)scenario_from_json(doc, "bad.json", ".");
    } catch (const std::runtime_error& e) {
        const std::string m = e.what();
        for (const char* n : needles) {
            if (m.find(n) == std::string::npos) {
                print_error("message \"%s\" lacks \"%s\"\n", m.c_str(), n);
                fail();
            }
        }
        return;
    }
    print_error("accepted: %s\n", doc.dump().c_str());
    fail();
}

static void test_every_shipped_scenario_loads(void** state) {
    (void)state;
    std::vector<std::string> names = planner_test::ch8_names();
    for (const char* n : {"ch7_gap_047", "ch7_gap_0475", "ch7_gap_048"}) names.push_back(n);
    for (const std::string& n : names) {
        const Scenario sc = load_scenario(planner_test::scenario_path(n));
        assert_string_equal(sc.name.c_str(), n.c_str());
        assert_false(sc.description.empty());
        assert_false(sc.obstacles.empty());
        assert_true(sc.sil.shaping == "lowpass");
        assert_true(sc.sil.tolerance_deg > 0 && sc.sil.tolerance_deg <= 2);
    }
}

static void test_defaults_are_the_documented_ones(void** state) {
    (void)state;
    const Scenario sc = scenario_from_json(base_doc(), "t.json", ".");
    const PlannerConfig& c = sc.planner;
    assert_true(c.spacing_deg == 2.0);
    assert_int_equal(static_cast<int>(c.planner), static_cast<int>(PlannerKind::kDijkstra));
    assert_int_equal(static_cast<int>(c.method), static_cast<int>(MapMethod::kCertified));
    assert_true(c.shortcut);
    assert_true(std::fabs(c.clearance.margin.e_ss_rad - 2 * kRadPerDeg) < 1e-15);       // thesis ch. 5
    assert_true(std::fabs(c.clearance.margin.e_s_rad - 2 * kPi / 16384) < 1e-15);       // one count
    assert_true(c.clearance.margin.e_l_m == 1.3e-5);                                     // thesis 6.1.1
    assert_true(c.clearance.margin.r_theta_m == 0.003);                                  // 3 mm spacing
    assert_true(c.clearance.link_radius_m == ARM_LINK_RADIUS_M);
    assert_true(sc.start.q[0] == 90 * kRadPerDeg);
    assert_true(sc.goal.is_position && sc.goal.p[1] == -0.5);
    assert_true(sc.sil.tolerance_deg == 2.0 && sc.sil.lowpass_pole_rad_s == 0.9091);
}

static void test_malformed_scenarios_name_file_field_and_reason(void** state) {
    (void)state;
    json d = base_doc();
    d["colour"] = "red";
    expect_rejected(d, {"bad.json", "colour", "unknown key"});
    d = base_doc();
    d["planner"] = {{"algoritm", "dijkstra"}};
    expect_rejected(d, {"bad.json", "planner.algoritm", "unknown key"});
    d = base_doc();
    d["planner"] = {{"algorithm", "rrt"}};
    expect_rejected(d, {"planner.algorithm", "rrt"});
    d = base_doc();
    d["obstacles"][0]["radius"] = -0.3;
    expect_rejected(d, {"bad.json", "obstacles[0].radius", "-0.3"});
    d = base_doc();
    d["obstacles"][0]["type"] = "cone";
    expect_rejected(d, {"bad.json", "obstacles[0]", "cone"});
    d = base_doc();
    d["obstacles"][0] = {{"type", "mesh"}, {"corners", json::array()}};
    expect_rejected(d, {"bad.json", "obstacles[0]"});
    d = base_doc();
    d["start"]["joints_deg"][1] = 200;
    expect_rejected(d, {"bad.json", "start.joints_deg[1]", "200", "[-40, 180]"});
    d = base_doc();
    d["start"]["joints_deg"][2] = "NaN";
    expect_rejected(d, {"start.joints_deg[2]", "number"});
    d = base_doc();
    d["goal"] = {{"joints_deg", {0, 0, 0}}, {"position_m", {0.5, 0, 0}}};
    expect_rejected(d, {"goal", "exactly one"});
    d = base_doc();
    d.erase("goal");
    expect_rejected(d, {"goal", "missing"});
    d = base_doc();
    d["margin"] = {{"e_ss_deg", -1}};
    expect_rejected(d, {"margin.e_ss_deg", ">= 0", "-1"});
    d = base_doc();
    d["planner"] = {{"spacing_deg", 7}};
    expect_rejected(d, {"planner.spacing_deg", "360"});
    d = base_doc();
    d["sil"] = {{"shaping", "cubic"}};
    expect_rejected(d, {"sil.shaping", "cubic"});
    d = base_doc();
    d["sil"] = {{"events", {{{"t_s", 1.0}, {"add_sphere", {{"centre", {0, 0, 1}}, {"radius", 0}}}}}}};
    expect_rejected(d, {"sil.events[0].add_sphere", "radius"});
    d = base_doc();
    d["sil"] = {{"events", {{{"t_s", 1.0}}}}};
    expect_rejected(d, {"sil.events[0]", "exactly one action"});
    d = base_doc();
    d["planner"] = {{"joint_ranges_deg", {{"sigma", {50, 10}}}}};
    expect_rejected(d, {"planner.joint_ranges_deg.sigma", "min < max"});
}

static void test_an_obj_that_does_not_parse_is_rejected_with_its_line(void** state) {
    (void)state;
    // In a directory of its own: the test must not depend on a build dir
    // (make test-sanitize runs it from build/sanitize/, with no build/).
    char dir[] = "/tmp/armsil_scenario_XXXXXX";
    assert_non_null(mkdtemp(dir));
    const std::string obj = std::string(dir) + "/bad_scenario_mesh.obj";
    {
        std::ofstream f(obj);
        f << "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 x\n";
        assert_true(f.good());
    }
    json d = base_doc();
    d["obstacles"][0] = {{"type", "mesh"}, {"obj", "bad_scenario_mesh.obj"}};
    try {
        (void)scenario_from_json(d, "bad.json", dir);
        fail();
    } catch (const std::runtime_error& e) {
        const std::string m = e.what();
        assert_true(m.find("bad_scenario_mesh.obj") != std::string::npos);
        assert_true(m.find(":4") != std::string::npos);  // the face line
    }
    std::remove(obj.c_str());
    rmdir(dir);
}

static void test_sil_events_are_parsed_and_sorted_by_time(void** state) {
    (void)state;
    json d = base_doc();
    d["sil"] = json::parse(R"({"tolerance_deg": 0.5, "shaping": "linear", "max_joint_velocity_dps": [30, 40, 50],
        "events": [{"t_s": 5, "set_goal": {"joints_deg": [0, 45, 0]}},
                   {"t_s": 3, "add_sphere": {"centre": [0.5, 0.1, 0.4], "radius": 0.05}},
                   {"t_s": 4, "remove_obstacle": 0}]})");
    const Scenario sc = scenario_from_json(d, "t.json", ".");
    assert_int_equal(sc.sil.events.size(), 3);
    assert_true(sc.sil.events[0].t_s == 3 && sc.sil.events[0].kind == SilEvent::Kind::kAddObstacles);
    assert_int_equal(sc.sil.events[0].add.spheres.size(), 1);
    assert_true(sc.sil.events[1].kind == SilEvent::Kind::kRemoveObstacle && sc.sil.events[1].remove_index == 0);
    assert_true(sc.sil.events[2].kind == SilEvent::Kind::kSetGoal);
    assert_true(sc.sil.max_velocity_dps[2] == 50);
    assert_true(sc.sil.shaping == "linear");
}

int main(void) {
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_every_shipped_scenario_loads),
        cmocka_unit_test(test_defaults_are_the_documented_ones),
        cmocka_unit_test(test_malformed_scenarios_name_file_field_and_reason),
        cmocka_unit_test(test_an_obj_that_does_not_parse_is_rejected_with_its_line),
        cmocka_unit_test(test_sil_events_are_parsed_and_sorted_by_time),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
