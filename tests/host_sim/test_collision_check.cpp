// The independent checker: clearances against hand-placed obstacles,
// self-collision, the exactness of its bounding-volume hierarchies, the
// motion bound, and path checks that must catch contacts between samples,
// must not cry wolf on a near miss, and must take alpha the short way.
//
// Expected clearances are derived here from the arm lengths (ArmModel) and
// plane geometry, never copied from the checker's output.
#include <cmath>
#include <random>
#include <stdexcept>
#include <vector>

#include "armsim/collision_check.hpp"
#include "armsim/geometry.hpp"
#include "armsim/kinematics.hpp"
#include "armsim/lidar.hpp"
// CMocka last: its fail() macro would break <ios> member std::ios::fail().
#include "armsil_test.h"

using namespace armsim;

namespace {

const ArmModel kArm{};
const double kL1 = kArm.length[0], kL2 = kArm.length[1], kL3 = kArm.length[2];
const double kR = kArm.link_radius;

JointVec deg(double a, double s, double e) { return JointVec(a, s, e) * kRadPerDeg; }

void assert_close(double got, double want, double tol) {
    if (!(std::fabs(got - want) <= tol)) {
        print_error("got %.15g, want %.15g (tol %.3g)\n", got, want, tol);
        fail();
    }
}

ArmCheckOptions no_self() {
    ArmCheckOptions o;
    o.self_collision = false;
    return o;
}

}  // namespace

static void test_straight_arm_clearance_matches_sphere_placed_at_known_gap(void** state) {
    (void)state;
    const double reach = kL1 + kL2 + kL3;
    for (double gap : {0.05, 0.001, 0.0, -0.004}) {
        // Beyond the tip on the arm's axis: clearance = gap, on link 3.
        ObstacleSet o;
        o.spheres.push_back({Vec3(reach + kR + gap + 0.1, 0, 0), 0.1});
        Clearance c = arm_clearance(kArm, o, deg(0, 0, 0), no_self());
        assert_close(c.obstacle_m, gap, 1e-12);
        assert_int_equal(c.link, 3);
        assert_true(std::isinf(c.self_m));
        // Same sphere after yawing the arm and the sphere by 90 deg.
        o.spheres[0].centre = Vec3(0, reach + kR + gap + 0.1, 0);
        c = arm_clearance(kArm, o, deg(90, 0, 0), no_self());
        assert_close(c.obstacle_m, gap, 1e-12);
    }
    // Above the middle of link 2: clearance = height - radius - link radius.
    ObstacleSet o;
    o.spheres.push_back({Vec3(kL1 + 0.5 * kL2, 0, 0.2), 0.15});
    Clearance c = arm_clearance(kArm, o, deg(0, 0, 0), no_self());
    assert_close(c.obstacle_m, 0.2 - 0.15 - kR, 1e-12);
    assert_int_equal(c.link, 2);
    // No obstacles: infinite clearance, no link.
    c = arm_clearance(kArm, ObstacleSet{}, deg(10, 20, 30), no_self());
    assert_true(std::isinf(c.obstacle_m) && c.link == 0);
}

static void test_box_mesh_and_point_clearances_of_upright_arm(void** state) {
    (void)state;
    // Arm straight up: links 2 and 3 on the vertical line x = l1, y = 0.
    const JointVec up = deg(0, 90, 0);
    ObstacleSet box;
    box.boxes.push_back({Vec3(kL1 + 0.1, -1, 0.3), Vec3(kL1 + 0.3, 1, 0.4)});
    assert_close(arm_clearance(kArm, box, up, no_self()).obstacle_m, 0.1 - kR, 1e-12);
    // A box the arm pierces: negative, as deep as the deepest point of the
    // link axis (0.05 from the box's x faces) plus the link radius.
    box.boxes[0] = {Vec3(kL1 - 0.05, -0.5, 0.3), Vec3(kL1 + 0.05, 0.5, 0.4)};
    assert_close(arm_clearance(kArm, box, up, no_self()).obstacle_m, -0.05 - kR, 1e-12);

    ObstacleSet mesh;
    mesh.meshes.push_back({{{Vec3(kL1 + 0.07, -1, 0.2), Vec3(kL1 + 0.07, 1, 0.2), Vec3(kL1 + 0.07, 0, 0.9)}}});
    assert_close(arm_clearance(kArm, mesh, up, no_self()).obstacle_m, 0.07 - kR, 1e-12);

    ObstacleSet pts;
    pts.points = {Vec3(kL1 - 0.3, 0, 0.5), Vec3(kL1, 0.04, 0.6), Vec3(kL1, 0, kL2 + kL3 + 0.02)};
    const Clearance c = arm_clearance(kArm, pts, up, no_self());
    assert_close(c.obstacle_m, 0.02 - kR, 1e-12);  // the point above the tip
    assert_int_equal(c.link, 3);
}

static void test_hierarchies_equal_brute_force_on_lidar_clouds_and_meshes(void** state) {
    (void)state;
    // A LIDAR cloud of two spheres and a box, and a mesh: the checker's
    // pruned search must return exactly the minimum over every primitive.
    ObstacleSet shapes;
    shapes.spheres.push_back({Vec3(0.5, 0.2, 0.3), 0.15});
    shapes.spheres.push_back({Vec3(-0.3, -0.4, 0.1), 0.1});
    shapes.boxes.push_back({Vec3(0.2, -0.5, -0.3), Vec3(0.5, -0.3, -0.1)});
    ObstacleSet cloud;
    cloud.points = lidar_sample(shapes, 0.01, 1);
    ObstacleSet mesh;
    std::mt19937_64 g(77);
    std::uniform_real_distribution<double> u(-0.8, 0.8);
    Mesh m;
    for (int i = 0; i < 300; ++i) {
        const Vec3 c(u(g), u(g), u(g));
        m.triangles.push_back({c, c + 0.1 * Vec3(u(g), u(g), u(g)), c + 0.1 * Vec3(u(g), u(g), u(g))});
    }
    mesh.meshes.push_back(m);
    const ArmChecker cc(kArm, cloud, no_self()), cm(kArm, mesh, no_self()), cs(kArm, shapes, no_self());
    std::uniform_real_distribution<double> ua(-kPi, kPi), us(-0.6, 3.1), ue(-3.1, 2.4);
    for (int i = 0; i < 200; ++i) {
        const JointVec q(ua(g), us(g), ue(g));
        const ArmPoints p = forward_kinematics(kArm, q);
        const Vec3 ends[4] = {p.p0, p.p1, p.p2, p.pf};
        double bp = 1e300, bm = 1e300;
        for (int k = 0; k < 3; ++k) {
            for (const Vec3& x : cloud.points) bp = std::min(bp, segment_point_distance(ends[k], ends[k + 1], x));
            for (const Triangle& t : m.triangles) bm = std::min(bm, segment_triangle_distance(ends[k], ends[k + 1], t));
        }
        assert_true(cc.clearance(q).obstacle_m == bp - kR);
        assert_true(cm.clearance(q).obstacle_m == bm - kR);
        // The cloud sits on the shapes' surfaces, so it is never closer
        // than the shapes, and (away from contact) at most a few spacings farther.
        const double shape_c = cs.clearance(q).obstacle_m;
        assert_true(bp - kR >= shape_c - 1e-12);
        if (shape_c > 0.0) assert_true(bp - kR <= shape_c + 0.01);
    }
}

static void test_folding_link3_back_collides_with_link1_and_base_column(void** state) {
    (void)state;
    ArmCheckOptions link1_only;
    link1_only.base_column_radius_m = 0.0;
    const ObstacleSet none;
    // Straight arm: link 3 starts l2 beyond the end of link 1.
    assert_close(arm_clearance(kArm, none, deg(0, 0, 0), link1_only).self_m, kL2 - 2 * kR, 1e-12);
    // Folded flat (eta = -180): link 3 lies along link 2 and over link 1.
    assert_true(arm_clearance(kArm, none, deg(0, 0, -180), link1_only).self_m < -kR);
    assert_close(arm_clearance(kArm, none, deg(37, 0, -180), link1_only).self_m, -2 * kR, 1e-12);
    // eta = -170: link 3 passes P1 at l2 sin(10 deg) (the foot of the
    // perpendicular from P1 lies on link 3, and link 1 is farther).
    assert_close(arm_clearance(kArm, none, deg(0, 0, -170), link1_only).self_m,
                 kL2 * std::sin(10 * kRadPerDeg) - 2 * kR, 1e-12);
    // With the default column: at eta = -170 link 3 runs back under the base
    // and crosses the column's axis below P0, so it is inside the column.
    ArmCheckOptions with_column;
    const Clearance c = arm_clearance(kArm, none, deg(0, 0, -170), with_column);
    assert_close(c.self_m, -with_column.base_column_radius_m - kR, 1e-12);
    // Self-collision is its own number: obstacle clearance stays infinite.
    assert_true(std::isinf(c.obstacle_m));
    // A path that folds the elbow back is a self-collision path.
    const PathCheck pc = check_joint_path(kArm, none, {deg(0, 30, 0), deg(0, 30, -180)}, 0.01, with_column);
    assert_true(pc.collision && pc.violated_at_sample && pc.min_clearance_m < 0);
}

static void test_motion_bound_comes_from_link_lengths_and_holds(void** state) {
    (void)state;
    const ArmChecker ck(kArm, ObstacleSet{}, ArmCheckOptions{});
    assert_close(ck.motion_bound(JointVec(1, 0, 0)), kL1 + kL2 + kL3, 1e-15);
    assert_close(ck.motion_bound(JointVec(0, -1, 0)), kL2 + kL3, 1e-15);
    assert_close(ck.motion_bound(JointVec(0, 0, 1)), kL3, 1e-15);
    // On random straight joint motions no point of any link moves farther
    // than the bound.
    std::mt19937_64 g(5);
    std::uniform_real_distribution<double> u(-3.0, 3.0), s(0.0, 1.0);
    for (int i = 0; i < 2000; ++i) {
        const JointVec q0(u(g), u(g), u(g)), dq = 0.3 * JointVec(u(g), u(g), u(g));
        const double t = s(g);
        for (int link = 1; link <= 3; ++link) {
            const double f = s(g);
            const double moved = (point_on_link(kArm, q0 + t * dq, link, f) - point_on_link(kArm, q0, link, f)).norm();
            assert_true(moved <= ck.motion_bound(t * dq) + 1e-12);
        }
    }
}

static void test_path_that_clips_sphere_between_clear_waypoints_is_caught(void** state) {
    (void)state;
    // Straight arm swept in alpha from -30 to +30 deg past a small sphere on
    // the x axis: both waypoints are well clear (the centre is 0.7 sin 30
    // from the arm's line), the middle of the sweep goes through it.
    ObstacleSet o;
    o.spheres.push_back({Vec3(0.7, 0, 0), 0.05});
    const std::vector<JointVec> path{deg(-30, 0, 0), deg(30, 0, 0)};
    const ArmCheckOptions opt = no_self();
    assert_true(arm_clearance(kArm, o, path[0], opt).obstacle_m > 0.2);
    assert_true(arm_clearance(kArm, o, path[1], opt).obstacle_m > 0.2);
    PathCheck pc = check_joint_path(kArm, o, path, 1 * kRadPerDeg, opt);
    assert_true(pc.collision && pc.violated_at_sample);
    assert_close(pc.min_clearance_m, -0.05 - kR, 1e-9);  // alpha = 0 is a sample
    assert_close(pc.q_at_min[0], 0.0, 1e-12);
    assert_int_equal(pc.index_at_min, 0);
    // Even with sampling switched off (only the two waypoints), the motion
    // bound exposes the interval and bisection finds the contact.
    ArmCheckOptions coarse = opt;
    coarse.max_sample_motion_m = 10.0;
    pc = check_joint_path(kArm, o, path, 10.0, coarse);
    assert_true(pc.collision && pc.violated_at_sample);
    assert_true(pc.samples > 2);
}

static void test_near_miss_is_certified_and_required_clearance_is_enforced(void** state) {
    (void)state;
    // A sphere just above link 3 at alpha = 0: over the sweep the smallest
    // clearance is exactly `gap`, at alpha = 0.
    const double gap = 5e-4, rad = 0.05;
    ObstacleSet o;
    o.spheres.push_back({Vec3(0.7, 0, rad + kR + gap), rad});
    const std::vector<JointVec> path{deg(-30, 0, 0), deg(31, 0, 0)};  // alpha = 0 is not a sample
    ArmCheckOptions opt = no_self();
    opt.required_clearance_m = gap - 1e-4;
    PathCheck pc = check_joint_path(kArm, o, path, 1 * kRadPerDeg, opt);
    assert_false(pc.collision);
    assert_true(pc.margin_lower_bound_m >= 0.0);
    assert_true(pc.min_clearance_m >= gap - 1e-12 && pc.min_clearance_m < gap + 1e-4);
    // Demanding 0.1 mm more than the arm has is a collision.
    opt.required_clearance_m = gap + 1e-4;
    pc = check_joint_path(kArm, o, path, 1 * kRadPerDeg, opt);
    assert_true(pc.collision);
    // A 1 um near miss is closer than refine_motion_m / 2 can resolve: every
    // sample is clear, yet the motion is not proven clear, so it is reported
    // as a collision that is not a sampled violation.
    o.spheres[0].centre.z() = rad + kR + 1e-6;
    opt.required_clearance_m = 0.0;
    pc = check_joint_path(kArm, o, path, 1 * kRadPerDeg, opt);
    assert_true(pc.min_clearance_m > 0.0);
    assert_true(pc.collision && !pc.violated_at_sample);
    // Finer refinement proves it clear.
    opt.refine_motion_m = 1e-7;
    pc = check_joint_path(kArm, o, path, 1 * kRadPerDeg, opt);
    assert_false(pc.collision);
    opt.refine_motion_m = ArmCheckOptions{}.refine_motion_m;
    // ... and a contact deeper than refine_motion_m / 2 never passes.
    o.spheres[0].centre.z() = rad + kR - 1e-5;
    pc = check_joint_path(kArm, o, path, 1 * kRadPerDeg, opt);
    assert_true(pc.collision);
}

static void test_alpha_is_interpolated_the_short_way_across_180(void** state) {
    (void)state;
    const std::vector<JointVec> path{deg(170, 0, 0), deg(-170, 0, 0)};
    ObstacleSet front, back;
    front.spheres.push_back({Vec3(0.7, 0, 0), 0.05});   // on the long way (through alpha = 0)
    back.spheres.push_back({Vec3(-0.7, 0, 0), 0.05});   // on the short way (through 180)
    const ArmCheckOptions opt = no_self();
    PathCheck pc = check_joint_path(kArm, front, path, 1 * kRadPerDeg, opt);
    assert_false(pc.collision);
    // 20 deg at 1 deg steps, 0.96 m/rad: ~0.34 m of motion at 1 mm: ~336
    // samples, far fewer than the ~5700 of the 340 deg long way.
    assert_true(pc.samples < 600);
    pc = check_joint_path(kArm, back, path, 1 * kRadPerDeg, opt);
    assert_true(pc.collision);
    assert_close(std::fabs(pc.q_at_min[0]), kPi, 1e-9);
    assert_true(pc.q_at_min[0] >= -kPi && pc.q_at_min[0] < kPi);
    // An executed trajectory crossing the seam between two ticks.
    pc = check_trajectory(kArm, back, {deg(179.9, 0, 0), deg(-179.9, 0, 0)}, opt);
    assert_true(pc.collision);
    pc = check_trajectory(kArm, front, {deg(179.9, 0, 0), deg(-179.9, 0, 0)}, opt);
    assert_false(pc.collision);
}

static void test_trajectory_catches_thin_obstacle_between_ticks(void** state) {
    (void)state;
    // A single LIDAR point on the x axis; the trajectory's two samples at
    // alpha = +-2 deg leave it 0.7 sin 2 deg = 24 mm from the arm's line
    // (clear of the 10 mm link), but the arm passes through it in between.
    ObstacleSet o;
    o.points.push_back(Vec3(0.7, 0, 0));
    const ArmCheckOptions opt = no_self();
    const std::vector<JointVec> traj{deg(-2, 0, 0), deg(2, 0, 0)};
    assert_true(arm_clearance(kArm, o, traj[0], opt).obstacle_m > 0.7 * std::sin(2 * kRadPerDeg) - kR - 1e-12);
    const PathCheck pc = check_trajectory(kArm, o, traj, opt);
    assert_true(pc.collision && pc.violated_at_sample);
    assert_true(pc.min_clearance_m < 0.0);
    // A clear, densely sampled trajectory is certified with one sample per tick.
    std::vector<JointVec> ticks;
    for (int k = 0; k <= 1000; ++k) ticks.push_back(deg(90 + 0.01 * k, 0, 0));
    const PathCheck ok = check_trajectory(kArm, o, ticks, opt);
    assert_false(ok.collision);
    assert_int_equal(ok.samples, ticks.size());
    assert_close(ok.min_clearance_m, 0.7 - kR, 1e-9);  // the point is 0.7 from the base axis
}

static void test_bad_input_is_rejected(void** state) {
    (void)state;
    const ObstacleSet none;
    bool threw = false;
    try {
        check_joint_path(kArm, none, {}, 0.01, ArmCheckOptions{});
    } catch (const std::invalid_argument&) {
        threw = true;
    }
    assert_true(threw);
    threw = false;
    try {
        check_joint_path(kArm, none, {deg(0, 0, 0)}, 0.0, ArmCheckOptions{});
    } catch (const std::invalid_argument&) {
        threw = true;
    }
    assert_true(threw);
    threw = false;
    try {
        ArmCheckOptions bad;
        bad.base_column_radius_m = -0.1;
        ArmChecker ck(kArm, none, bad);
    } catch (const std::invalid_argument&) {
        threw = true;
    }
    assert_true(threw);
    threw = false;
    try {
        arm_clearance(kArm, none, JointVec(0, NAN, 0), ArmCheckOptions{});
    } catch (const std::invalid_argument&) {
        threw = true;
    }
    assert_true(threw);
}

int main(void) {
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_straight_arm_clearance_matches_sphere_placed_at_known_gap),
        cmocka_unit_test(test_box_mesh_and_point_clearances_of_upright_arm),
        cmocka_unit_test(test_hierarchies_equal_brute_force_on_lidar_clouds_and_meshes),
        cmocka_unit_test(test_folding_link3_back_collides_with_link1_and_base_column),
        cmocka_unit_test(test_motion_bound_comes_from_link_lengths_and_holds),
        cmocka_unit_test(test_path_that_clips_sphere_between_clear_waypoints_is_caught),
        cmocka_unit_test(test_near_miss_is_certified_and_required_clearance_is_enforced),
        cmocka_unit_test(test_alpha_is_interpolated_the_short_way_across_180),
        cmocka_unit_test(test_trajectory_catches_thin_obstacle_between_ticks),
        cmocka_unit_test(test_bad_input_is_rejected),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
