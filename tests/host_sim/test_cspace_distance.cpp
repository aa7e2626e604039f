// The C-space certifier's distance kernels (host_sim/src/cspace/
// distance_kernels.hpp) and its obstacle index against geometry.hpp, the
// distances of the independent collision checker.  The two are different
// algorithms on purpose (a shared bug would pass both the map and its
// check); this pins that they agree, on seeded random and degenerate cases.
//
// Tolerance (coordinates of order 1 m).  Every pair must agree within
// kTol = 1e-12 m, with two stated exceptions, both rounding effects of the
// kernels' formulation and both a few hundred thousand times below the
// 3 mm metric margin of the certificate, so any real disagreement (a wrong
// branch, a missed clamp: millimetres) still fails:
//  - near contact, within kTol2 = 1e-15 m^2 in the SQUARED distance: the
//    kernels take the root of a squared distance that is rounding noise
//    there (1e-16 m^2 -> 1e-8 m), where geometry.hpp returns 0;
//  - segment pairs that are nearly parallel or tiny: the kernel's closed-form
//    parameter (Ericson 5.1.9) divides by den = |ab|^2 |cd|^2 sin^2(angle).
//    Parallel to within ~1e-7 rad, den has lost most of its digits and the
//    pair it picks is off by up to sqrt(eps) (|ab| + |cd|), about 3e-8 m for
//    1 m segments (measured worst 2.3e-8 m).  Below den = 1e-18 (an absolute
//    threshold: any pair shorter than about 30 um) the kernel takes the
//    segments as parallel, and the pair it picks can be off by up to the
//    segments' length.  seg_seg_slack() below is that bound.
// In each case the kernel's value is the distance of a real pair of points,
// so it is never below the true distance: it errs on the optimistic side, by
// nanometres for the arm's links (pieces of 0.1 m and more).
#include <cmath>
#include <cstdio>
#include <limits>
#include <random>
#include <vector>

#include "../../host_sim/src/cspace/distance_kernels.hpp"
#include "../../host_sim/src/cspace/obstacle_index.hpp"
#include "armsim/geometry.hpp"
// CMocka last: its fail() macro would break <ios> member std::ios::fail().
#include "armsil_test.h"

using namespace armsim;
namespace k = armsim::cspace;

namespace {

constexpr double kTol = 1e-12;   // m
constexpr double kTol2 = 1e-15;  // m^2, near contact
constexpr int kCases = 20000;
const double kSqrtEps = std::sqrt(std::numeric_limits<double>::epsilon());

struct Rand {
    std::mt19937_64 rng;
    explicit Rand(unsigned seed) : rng(seed) {}
    double u(double lo, double hi) { return std::uniform_real_distribution<double>(lo, hi)(rng); }
    Vec3 point(double r = 1.0) { return Vec3(u(-r, r), u(-r, r), u(-r, r)); }
    int pick(int n) { return static_cast<int>(rng() % static_cast<unsigned>(n)); }
    // A segment that is sometimes a point, sometimes tiny, sometimes long.
    void segment(Vec3* a, Vec3* b) {
        *a = point();
        switch (pick(4)) {
            case 0: *b = *a; break;
            case 1: *b = *a + point(1e-6); break;
            default: *b = point(); break;
        }
    }
    // A box that is sometimes flat on one axis, or a point.
    Box box() {
        const Vec3 c = point(0.8), h(u(0, 0.4), u(0, 0.4), u(0, 0.4));
        Box b{c - h, c + h};
        const int flat = pick(5);
        if (flat < 3) b.hi[flat] = b.lo[flat];
        if (flat == 3 && pick(4) == 0) b.hi = b.lo;
        return b;
    }
};

// The extra tolerance of seg_seg_dist for a pair of segments (file comment).
double seg_seg_slack(const Vec3& a, const Vec3& b, const Vec3& c, const Vec3& d) {
    const double lab = (b - a).norm(), lcd = (d - c).norm();
    const double den_max = lab * lab * lcd * lcd;  // den at right angles
    if (den_max <= 1e-15) return lab + lcd;
    const double sin_angle = (b - a).cross(d - c).norm() / (lab * lcd);
    return sin_angle < 1e-3 ? kSqrtEps * (lab + lcd) : 0.0;  // else kTol alone
}

// Agreement of one kind of query over many cases; the worst difference is
// printed.  `slack` widens kTol for the near-parallel segment pairs.
struct Agreement {
    const char* what;
    double worst = 0;
    int bad = 0;
    void see(double got, double want, double slack = 0) {
        const double e = std::fabs(got - want);
        if (!(e <= worst)) worst = e;  // NaN sticks
        const bool ok = e <= kTol + slack || std::fabs(got * got - want * want) <= kTol2;
        if (!ok && ++bad <= 3) print_message("%s: cspace %.17g, geometry %.17g\n", what, got, want);
    }
    void check() const {
        print_message("%-40s max |cspace - geometry| = %.3g m\n", what, worst);
        assert_int_equal(bad, 0);
    }
};

}  // namespace

static void test_segment_point_distance_agrees_with_geometry(void** state) {
    (void)state;
    Rand r(101);
    Agreement w{"segment-point"};
    for (int i = 0; i < kCases; ++i) {
        Vec3 a, b;
        r.segment(&a, &b);
        const Vec3 p = r.pick(8) == 0 ? a + 0.3 * (b - a) : r.point();  // on the segment, too
        w.see(std::sqrt(k::seg_point_d2(a, b, p)), segment_point_distance(a, b, p));
    }
    w.check();
}

static void test_segment_segment_distance_agrees_with_geometry_including_parallel_cases(void** state) {
    (void)state;
    Rand r(102);
    Agreement w{"segment-segment"};
    for (int i = 0; i < kCases; ++i) {
        Vec3 a, b, c, d;
        r.segment(&a, &b);
        switch (r.pick(4)) {
            case 0:  // parallel, offset (and sometimes overlapping)
                c = a + r.point(0.5);
                d = c + (b - a) * r.u(-1.5, 1.5);
                break;
            case 1:  // nearly parallel
                c = a + r.point(0.5);
                d = c + (b - a) + r.point(1e-7);
                break;
            case 2:  // collinear
                c = a + (b - a) * r.u(-1, 2);
                d = a + (b - a) * r.u(-1, 2);
                break;
            default:
                r.segment(&c, &d);
        }
        const double got = k::seg_seg_dist(a, b, c, d), want = segment_segment_distance(a, b, c, d);
        w.see(got, want, seg_seg_slack(a, b, c, d));
        assert_true(got >= want - kTol);  // a real pair of points: never below the truth
    }
    w.check();
}

static void test_segment_box_distance_agrees_with_geometry_and_names_its_closest_point(void** state) {
    (void)state;
    Rand r(103);
    Agreement w{"segment-box (squared)"}, at{"segment-box closest point"};
    for (int i = 0; i < kCases; ++i) {
        Vec3 a, b;
        r.segment(&a, &b);
        const Box bx = r.box();
        double t = -1;
        const double d2 = k::seg_aabb_d2(a, b, bx.lo, bx.hi, &t);
        w.see(d2, segment_box_distance_squared(a, b, bx));
        assert_true(t >= 0 && t <= 1);
        // The parameter it reports is where that distance is attained.
        at.see(point_box_distance(a + t * (b - a), bx), std::sqrt(d2));
    }
    w.check();
    at.check();
}

static void test_box_signed_distance_agrees_with_geometry_inside_and_out(void** state) {
    (void)state;
    Rand r(104);
    Agreement w{"point-box signed"};
    int inside = 0;
    for (int i = 0; i < kCases; ++i) {
        const Box bx = r.box();
        Vec3 p = r.point();
        if (r.pick(2))  // inside (or on a flat box)
            for (int j = 0; j < 3; ++j) p[j] = r.u(bx.lo[j], std::nextafter(bx.hi[j], INFINITY));
        const double s = k::box_sdf(p, bx.lo, bx.hi);
        inside += s < 0;
        // A degenerate segment (p, p): geometry's penetration-aware distance.
        w.see(s, segment_box_signed_distance(p, p, bx));
        if (s >= 0) w.see(s, point_box_distance(p, bx));
    }
    assert_true(inside > kCases / 20);  // the inside branch was exercised
    w.check();
}

static void test_point_and_segment_triangle_distances_agree_with_geometry(void** state) {
    (void)state;
    Rand r(105);
    Agreement wp{"point-triangle"}, ws{"segment-triangle"};
    int crossing = 0;
    for (int i = 0; i < kCases; ++i) {
        Triangle t{r.point(), r.point(), r.point()};
        if (r.pick(6) == 0) t.c = t.a + (t.b - t.a) * r.u(0.1, 0.9) + r.point(1e-3);  // a sliver
        const Vec3 p = r.point();
        wp.see(std::sqrt(k::point_tri_d2(p, t.a, t.b, t.c)), point_triangle_distance(p, t));
        Vec3 a, b;
        r.segment(&a, &b);
        const double d = k::seg_tri_dist(a, b, t.a, t.b, t.c);
        crossing += d == 0.0;
        ws.see(d, segment_triangle_distance(a, b, t));
    }
    assert_true(crossing > 100);  // segments through the triangle were drawn
    wp.check();
    ws.check();
}

static void test_obstacle_index_distance_is_the_nearest_obstacle_or_a_safe_value_below_it(void** state) {
    (void)state;
    // The index (bounding boxes, two-level point grid, caps) against a brute
    // force over every obstacle with geometry.hpp.  Its contract: exact below
    // the cap, else >= cap yet <= the true distance; inside a box <= 0 and no
    // deeper than the true penetration.
    Rand r(106);
    Agreement w{"obstacle index, outside every obstacle"};
    int penetrating = 0, capped = 0;
    for (int scene = 0; scene < 40; ++scene) {
        ObstacleSet obs;
        const Vec3 base = r.point(0.2);
        for (int i = 0; i < 3; ++i) obs.spheres.push_back({r.point(0.8), r.u(0.01, 0.2)});
        for (int i = 0; i < 2; ++i) obs.boxes.push_back(r.box());
        Mesh m;
        for (int i = 0; i < 6; ++i) m.triangles.push_back({r.point(), r.point(), r.point()});
        obs.meshes.push_back(m);
        const Vec3 centre = r.point(0.6);
        for (int i = 0; i < 3000; ++i) obs.points.push_back(centre + r.point(0.3));
        const ObstacleIndex index(obs, base);
        for (int q = 0; q < 200; ++q) {
            Vec3 a, b;
            r.segment(&a, &b);
            // Brute force in the world frame; the index works in the base frame.
            double d = INFINITY, box_signed = INFINITY;
            for (const Sphere& s : obs.spheres) d = std::fmin(d, segment_sphere_distance(a, b, s));
            for (const Box& bx : obs.boxes) box_signed = std::fmin(box_signed, segment_box_signed_distance(a, b, bx));
            for (const Triangle& t : m.triangles) d = std::fmin(d, segment_triangle_distance(a, b, t));
            for (const Vec3& p : obs.points) d = std::fmin(d, segment_point_distance(a, b, p));
            const double truth = std::fmin(d, box_signed);
            const double cap = r.pick(3) == 0 ? r.u(0, 0.3) : INFINITY;
            const double got = index.distance(a - base, b - base, cap);
            if (truth < 0 && box_signed <= d) {
                ++penetrating;
                assert_true(got <= 0.0 && got >= truth - kTol);
            } else if (truth < cap) {
                w.see(got, truth);
            } else {
                ++capped;
                assert_true(got >= cap && got <= truth + kTol);
            }
        }
    }
    assert_true(penetrating > 50 && capped > 50);
    w.check();
}

int main(void) {
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_segment_point_distance_agrees_with_geometry),
        cmocka_unit_test(test_segment_segment_distance_agrees_with_geometry_including_parallel_cases),
        cmocka_unit_test(test_segment_box_distance_agrees_with_geometry_and_names_its_closest_point),
        cmocka_unit_test(test_box_signed_distance_agrees_with_geometry_inside_and_out),
        cmocka_unit_test(test_point_and_segment_triangle_distances_agree_with_geometry),
        cmocka_unit_test(test_obstacle_index_distance_is_the_nearest_obstacle_or_a_safe_value_below_it),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
