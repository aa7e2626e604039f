// Obstacle loading: each JSON shape, OBJ files (quads, v/vt/vn forms,
// negative indices), the thesis n x 9 corner matrix, and a message naming
// file, field and reason for every kind of bad input.
#include <unistd.h>

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <functional>
#include <initializer_list>
#include <limits>
#include <stdexcept>
#include <string>

#include "armsim/geometry.hpp"
#include "armsim/obstacle_io.hpp"
// CMocka last: its fail() macro would break <ios> member std::ios::fail().
#include "armsil_test.h"

using namespace armsim;
using nlohmann::json;

namespace {

std::string g_dir;  // per-run temporary directory for OBJ files

std::string write_file(const std::string& name, const std::string& text) {
    const std::string path = g_dir + "/" + name;
    std::ofstream(path) << text;
    return path;
}

double mesh_area(const Mesh& m) {
    double a = 0.0;
    for (const Triangle& t : m.triangles) a += 0.5 * (t.b - t.a).cross(t.c - t.a).norm();
    return a;
}

// Runs f, which must throw std::runtime_error whose message holds every
// one of `parts` (file, field, reason).
void expect_error(const std::function<void()>& f, std::initializer_list<const char*> parts) {
    try {
        f();
    } catch (const std::runtime_error& e) {
        const std::string msg = e.what();
        for (const char* p : parts) {
            if (msg.find(p) == std::string::npos) {
                print_error("message \"%s\" lacks \"%s\"\n", msg.c_str(), p);
                fail();
            }
        }
        return;
    }
    print_error("no std::runtime_error thrown (expected one naming \"%s\")\n", *parts.begin());
    fail();
}

ObstacleSet parse(const json& j) { return obstacles_from_json(j, "scene.json", g_dir); }

void expect_json_error(const json& arr, std::initializer_list<const char*> parts) {
    expect_error([&] { parse(arr); }, parts);
}

// A unit cube [0,1]^3 as six quads, with every face-vertex form used.
const char* kCubeObj =
    "# unit cube\n"
    "o cube\n"
    "v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\n"
    "v 0 0 1\nv 1 0 1\nv 1 1 1\nv 0 1 1\n"
    "vt 0 0\nvt 1 0\nvt 1 1\nvn 0 0 1\n"
    "s off\n"
    "f 1 4 3 2\n"
    "f 5/1 6/2 7/3 8/1\n"
    "f 1//1 2//1 6//1 5//1\n"
    "f 2/1/1 3/2/1 7/3/1 6/1/1\n"
    "f 3 4 8 7\n"
    "f 4 1 5 \\\n  8\n";

}  // namespace

static void test_json_sphere_box_and_points_parse(void** state) {
    (void)state;
    const json arr = json::parse(R"([
        {"type": "sphere", "centre": [0.566, 0, 0], "radius": 0.3, "name": "ch8 scenario 1"},
        {"type": "box", "min": [-1, -1, -0.5], "max": [1, 1, -0.4]},
        {"type": "points", "points": [[0.1, 0.2, 0.3], [0.4, 0.5, 0.6]]}
    ])");
    const ObstacleSet o = parse(arr);
    assert_int_equal(o.spheres.size(), 1);
    assert_true(o.spheres[0].centre.isApprox(Vec3(0.566, 0, 0)));
    assert_true(o.spheres[0].radius == 0.3);
    assert_int_equal(o.boxes.size(), 1);
    assert_true(o.boxes[0].lo == Vec3(-1, -1, -0.5) && o.boxes[0].hi == Vec3(1, 1, -0.4));
    assert_int_equal(o.points.size(), 2);
    assert_true(o.points[1] == Vec3(0.4, 0.5, 0.6));
    assert_true(o.meshes.empty());
}

static void test_json_mesh_from_thesis_corner_rows(void** state) {
    (void)state;
    const json arr = json::parse(R"([{"type": "mesh", "corners": [
        [0, 0, 0,  1, 0, 0,  0, 1, 0],
        [1, 0, 0,  1, 1, 0,  0, 1, 0]]}])");
    const ObstacleSet o = parse(arr);
    assert_int_equal(o.meshes.size(), 1);
    assert_int_equal(o.meshes[0].triangles.size(), 2);
    const Triangle& t = o.meshes[0].triangles[1];
    assert_true(t.a == Vec3(1, 0, 0) && t.b == Vec3(1, 1, 0) && t.c == Vec3(0, 1, 0));
    assert_true(std::fabs(mesh_area(o.meshes[0]) - 1.0) < 1e-15);

    // The library form gives the same triangles.
    const Mesh m = mesh_from_corners({{0, 0, 0, 1, 0, 0, 0, 1, 0}, {1, 0, 0, 1, 1, 0, 0, 1, 0}});
    assert_int_equal(m.triangles.size(), 2);
    assert_true(m.triangles[0].c == Vec3(0, 1, 0));
}

static void test_obj_quads_forms_and_continuation_make_a_closed_cube(void** state) {
    (void)state;
    const Mesh m = load_obj(write_file("cube.obj", kCubeObj));
    assert_int_equal(m.triangles.size(), 12);  // six quads, fan-split in two
    assert_true(std::fabs(mesh_area(m) - 6.0) < 1e-14);
    // Every corner of every triangle is a cube vertex, and the surface is
    // closed: the centre is 0.5 from it, a point outside is its distance.
    for (const Triangle& t : m.triangles) {
        for (const Vec3* v : {&t.a, &t.b, &t.c}) {
            for (int k = 0; k < 3; ++k) assert_true((*v)[k] == 0.0 || (*v)[k] == 1.0);
        }
    }
    double dmin = 1e9;
    for (const Triangle& t : m.triangles) dmin = std::min(dmin, point_triangle_distance(Vec3(0.5, 0.5, 0.5), t));
    assert_true(std::fabs(dmin - 0.5) < 1e-15);
    dmin = 1e9;
    for (const Triangle& t : m.triangles) dmin = std::min(dmin, point_triangle_distance(Vec3(0.5, 0.5, 1.25), t));
    assert_true(std::fabs(dmin - 0.25) < 1e-15);
}

static void test_obj_negative_indices_count_back_from_latest_vertex(void** state) {
    (void)state;
    const Mesh m = load_obj(write_file("neg.obj",
                                       "v 0 0 0\nv 1 0 0\nv 0 1 0\nf -3 -2 -1\n"
                                       "v 5 5 5\nv 6 5 5\nv 5 6 5\nv 5 5 6\nf -4 -3/1 -2//2 -1\n"));
    assert_int_equal(m.triangles.size(), 3);
    assert_true(m.triangles[0].a == Vec3(0, 0, 0) && m.triangles[0].c == Vec3(0, 1, 0));
    // -4..-1 after seven vertices are 4..7: the quad (5,5,5) (6,5,5) (5,6,5) (5,5,6).
    assert_true(m.triangles[1].a == Vec3(5, 5, 5) && m.triangles[1].b == Vec3(6, 5, 5));
    assert_true(m.triangles[2].b == Vec3(5, 6, 5) && m.triangles[2].c == Vec3(5, 5, 6));
}

static void test_json_mesh_from_obj_is_relative_to_base_dir_scaled_and_offset(void** state) {
    (void)state;
    write_file("cube2.obj", kCubeObj);
    const json arr = json::parse(R"([{"type": "mesh", "obj": "cube2.obj", "scale": 0.1, "offset": [0.5, 0, 0]}])");
    const ObstacleSet o = parse(arr);
    assert_int_equal(o.meshes.size(), 1);
    assert_true(std::fabs(mesh_area(o.meshes[0]) - 0.06) < 1e-15);
    for (const Triangle& t : o.meshes[0].triangles) {
        assert_true(t.a.x() >= 0.5 && t.a.x() <= 0.6 + 1e-15 && t.a.z() <= 0.1 + 1e-15);
    }
}

static void test_json_lidar_replaces_shapes_for_planner_but_not_truth(void** state) {
    (void)state;
    const json arr = json::parse(R"([
        {"type": "sphere", "centre": [0.5, 0, 0], "radius": 0.05},
        {"type": "sphere", "centre": [0, 0.5, 0], "radius": 0.05},
        {"type": "points", "lidar": {"of": 0, "spacing_m": 0.01}}
    ])");
    const ObstacleScene s = obstacle_scene_from_json(arr, "scene.json", g_dir);
    // Planner: sphere 1 as a shape, sphere 0 only as LIDAR points on its surface.
    assert_int_equal(s.planner.spheres.size(), 1);
    assert_true(s.planner.spheres[0].centre == Vec3(0, 0.5, 0));
    assert_true(s.planner.points.size() > 100);
    for (const Vec3& p : s.planner.points) assert_true(std::fabs((p - Vec3(0.5, 0, 0)).norm() - 0.05) < 1e-12);
    // Truth: both spheres, no LIDAR returns.
    assert_int_equal(s.truth.spheres.size(), 2);
    assert_true(s.truth.points.empty());

    const json all = json::parse(R"([
        {"type": "sphere", "centre": [0.5, 0, 0], "radius": 0.05},
        {"type": "box", "min": [0, 0, 0], "max": [0.05, 0.05, 0.05]},
        {"type": "points", "lidar": {"of": "all", "keep_shapes": true}}
    ])");
    const ObstacleScene k = obstacle_scene_from_json(all, "scene.json", g_dir);
    assert_int_equal(k.planner.spheres.size(), 1);  // kept
    assert_int_equal(k.planner.boxes.size(), 1);
    assert_true(k.planner.points.size() > 1000);  // default 3 mm spacing
}

static void test_json_bad_values_name_file_field_and_reason(void** state) {
    (void)state;
    const double nan = std::numeric_limits<double>::quiet_NaN();
    const double inf = std::numeric_limits<double>::infinity();
    const json ok_sphere = {{"type", "sphere"}, {"centre", {0, 0, 0}}, {"radius", 0.1}};

    json a = json::array({ok_sphere, {{"type", "cylinder"}}});
    expect_json_error(a, {"scene.json", "obstacles[1].type", "unknown obstacle type \"cylinder\""});

    a = json::array({{{"type", "sphere"}, {"centre", {0, 0, 0}}, {"radius", -0.3}}});
    expect_json_error(a, {"scene.json", "obstacles[0].radius", "must be > 0", "-0.3"});
    a[0]["radius"] = 0.0;
    expect_json_error(a, {"scene.json", "obstacles[0].radius", "must be > 0, got 0"});
    a[0]["radius"] = nan;
    expect_json_error(a, {"scene.json", "obstacles[0].radius", "must be finite"});

    a = json::array({ok_sphere, {{"type", "sphere"}, {"centre", {0, nan, 0}}, {"radius", 0.1}}});
    expect_json_error(a, {"scene.json", "obstacles[1].centre[1]", "must be finite", "nan"});
    a[1]["centre"][1] = inf;
    expect_json_error(a, {"scene.json", "obstacles[1].centre[1]", "must be finite", "inf"});
    a[1]["centre"] = {0, 0};
    expect_json_error(a, {"scene.json", "obstacles[1].centre", "array of 3 numbers"});
    a[1]["centre"] = {0, "x", 0};
    expect_json_error(a, {"scene.json", "obstacles[1].centre[1]", "must be a number"});

    a = json::array({{{"type", "sphere"}, {"center", {0, 0, 0}}, {"radius", 0.1}}});
    expect_json_error(a, {"scene.json", "obstacles[0].center", "unknown field"});
    a = json::array({{{"type", "sphere"}, {"centre", {0, 0, 0}}}});
    expect_json_error(a, {"scene.json", "obstacles[0].radius", "missing"});

    a = json::array({{{"type", "box"}, {"min", {0, 0, 1}}, {"max", {1, 1, 0.5}}}});
    expect_json_error(a, {"scene.json", "obstacles[0].min[2]", "must be <= max[2]", "1 > max 0.5"});

    a = json::array({{{"type", "mesh"}, {"corners", json::array()}}});
    expect_json_error(a, {"scene.json", "obstacles[0].corners", "non-empty"});
    a = json::array({{{"type", "mesh"}, {"corners", {{0, 0, 0, 1, 0, 0, 0, 1, 0}, {0, 0, 0, 1, 0, 0, 0, 1}}}}});
    expect_json_error(a, {"scene.json", "obstacles[0].corners[1]", "9 numbers"});
    a = json::array({{{"type", "mesh"}, {"corners", {{0, 0, 0, 1, 0, inf, 0, 1, 0}}}}});
    expect_json_error(a, {"scene.json", "obstacles[0].corners[0][5]", "must be finite"});
    a = json::array({{{"type", "mesh"}}});
    expect_json_error(a, {"scene.json", "obstacles[0]", "exactly one of \"obj\" or \"corners\""});

    a = json::array({{{"type", "points"}, {"points", json::array()}}});
    expect_json_error(a, {"scene.json", "obstacles[0].points", "non-empty"});
    a = json::array({ok_sphere, {{"type", "points"}, {"lidar", {{"of", 5}}}}});
    expect_json_error(a, {"scene.json", "obstacles[1].lidar.of", "index 5 out of range"});
    a = json::array({ok_sphere, {{"type", "points"}, {"lidar", {{"of", 1}}}}});
    expect_json_error(a, {"scene.json", "obstacles[1].lidar.of", "point cloud"});
    a = json::array({ok_sphere, {{"type", "points"}, {"lidar", {{"of", 0}, {"spacing_m", -1}}}}});
    expect_json_error(a, {"scene.json", "obstacles[1].lidar.spacing_m", "must be > 0"});

    expect_json_error(json::object(), {"scene.json", "obstacles", "must be an array"});
    expect_json_error(json::array({42}), {"scene.json", "obstacles[0]", "must be an object"});
}

static void test_json_obj_that_does_not_parse_names_both_files_and_line(void** state) {
    (void)state;
    write_file("bad.obj", "v 0 0 0\nv 1 0 0\nv 0 zero 1\nf 1 2 3\n");
    json a = json::array({{{"type", "mesh"}, {"obj", "bad.obj"}}});
    expect_json_error(a, {"scene.json", "obstacles[0].obj", "bad.obj:3", "'zero' is not a number"});
    a[0]["obj"] = "missing.obj";
    expect_json_error(a, {"scene.json", "obstacles[0].obj", "missing.obj", "cannot open"});
    write_file("empty.obj", "# nothing here\nv 0 0 0\n");
    a[0]["obj"] = "empty.obj";
    expect_json_error(a, {"scene.json", "obstacles[0].obj", "empty.obj", "no faces"});
}

static void test_obj_errors_give_file_and_line(void** state) {
    (void)state;
    std::string p = write_file("e1.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\n\nf 1 2 0\n");
    expect_error([&] { load_obj(p); }, {"e1.obj:5", "index 0"});
    p = write_file("e2.obj", "v 0 0 0\nv 1 0 0\nf 1 2 3\nv 0 1 0\nf 1 2 9\n");
    expect_error([&] { load_obj(p); }, {"e2.obj:5", "index 9 out of range", "3 vertices"});
    p = write_file("e3.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2\n");
    expect_error([&] { load_obj(p); }, {"e3.obj:4", "at least 3 vertices"});
    p = write_file("e4.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nf -1 -2 -4\n");
    expect_error([&] { load_obj(p); }, {"e4.obj:4", "-4", "before the first vertex"});
    p = write_file("e5.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\ncurv 0 1 1 2\nf 1 2 3\n");
    expect_error([&] { load_obj(p); }, {"e5.obj:4", "unsupported statement 'curv'"});
    p = write_file("e6.obj", "v 0 0 0\nv 1 0 0\nv 0 1 nan\nf 1 2 3\n");
    expect_error([&] { load_obj(p); }, {"e6.obj:3", "not finite"});
    p = write_file("e7.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2.5 3\n");
    expect_error([&] { load_obj(p); }, {"e7.obj:4", "'2.5'"});
    p = write_file("e8.obj", "v 0 0\n");
    expect_error([&] { load_obj(p); }, {"e8.obj:1", "3 coordinates"});
}

static void test_mesh_from_corners_rejects_empty_and_non_finite(void** state) {
    (void)state;
    expect_error([] { mesh_from_corners({}); }, {"corners", "empty"});
    const double nan = std::numeric_limits<double>::quiet_NaN();
    expect_error([&] { mesh_from_corners({{0, 0, 0, 1, 0, 0, 0, 1, 0}, {0, 0, 0, 1, 0, 0, 0, nan, 0}}); },
                 {"corners row 1", "non-finite", "column 7"});
}

static int setup(void** state) {
    (void)state;
    char tmpl[] = "/tmp/armsil_obstacle_io_XXXXXX";
    if (!mkdtemp(tmpl)) return -1;
    g_dir = tmpl;
    return 0;
}

static int teardown(void** state) {
    (void)state;
    const std::string cmd = "rm -rf '" + g_dir + "'";
    return std::system(cmd.c_str()) == 0 ? 0 : -1;
}

int main(void) {
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_json_sphere_box_and_points_parse),
        cmocka_unit_test(test_json_mesh_from_thesis_corner_rows),
        cmocka_unit_test(test_obj_quads_forms_and_continuation_make_a_closed_cube),
        cmocka_unit_test(test_obj_negative_indices_count_back_from_latest_vertex),
        cmocka_unit_test(test_json_mesh_from_obj_is_relative_to_base_dir_scaled_and_offset),
        cmocka_unit_test(test_json_lidar_replaces_shapes_for_planner_but_not_truth),
        cmocka_unit_test(test_json_bad_values_name_file_field_and_reason),
        cmocka_unit_test(test_json_obj_that_does_not_parse_names_both_files_and_line),
        cmocka_unit_test(test_obj_errors_give_file_and_line),
        cmocka_unit_test(test_mesh_from_corners_rejects_empty_and_non_finite),
    };
    return cmocka_run_group_tests(tests, setup, teardown);
}
