// Exact segment distances against brute-force references, plus the
// degenerate and parallel cases worked by hand.
//
// Reference method: every segment-to-convex-shape distance f(t) =
// dist(a + t (b - a), shape) is convex in t, so the reference samples t
// densely (1001 points), then refines the best bracket by golden-section
// search.  The reference is a true distance at some t, hence an upper bound
// on the exact minimum, and for a convex f it is within ~1e-12 m of it.
// Tolerance: |exact - reference| <= 1e-9 m.  The point-to-shape distances
// inside the references are written independently of the library
// (Ericson's Voronoi-region method for triangles, the clamp formula for
// boxes, dense sampling for segments).
#include <algorithm>
#include <cmath>
#include <functional>
#include <limits>
#include <random>

#include "armsim/geometry.hpp"
// CMocka last: its fail() macro would break <ios> member std::ios::fail().
#include "armsil_test.h"

using namespace armsim;

namespace {

constexpr double kTol = 1e-9;
constexpr int kCases = 2000;

double ref_min_convex(const std::function<double(double)>& f) {
    const int n = 1000;
    int best_k = 0;
    double best = std::numeric_limits<double>::infinity();
    for (int k = 0; k <= n; ++k) {
        const double v = f(static_cast<double>(k) / n);
        if (v < best) {
            best = v;
            best_k = k;
        }
    }
    double lo = std::max(0.0, (best_k - 1.0) / n), hi = std::min(1.0, (best_k + 1.0) / n);
    const double g = 0.5 * (std::sqrt(5.0) - 1.0);
    double x1 = hi - g * (hi - lo), x2 = lo + g * (hi - lo);
    double f1 = f(x1), f2 = f(x2);
    for (int it = 0; it < 80; ++it) {
        if (f1 < f2) {
            hi = x2;
            x2 = x1;
            f2 = f1;
            x1 = hi - g * (hi - lo);
            f1 = f(x1);
        } else {
            lo = x1;
            x1 = x2;
            f1 = f2;
            x2 = lo + g * (hi - lo);
            f2 = f(x2);
        }
    }
    return std::min({best, f1, f2});
}

Vec3 lerp(const Vec3& a, const Vec3& b, double t) { return a + t * (b - a); }

// Point to segment by sampling the segment (no projection formula).
double ref_point_segment(const Vec3& p, const Vec3& a, const Vec3& b) {
    return ref_min_convex([&](double t) { return (lerp(a, b, t) - p).norm(); });
}

// Point to segment by projection: the definition, used inside the other
// references where nested sampling would be too slow.
double proj_point_segment(const Vec3& p, const Vec3& a, const Vec3& b) {
    const Vec3 d = b - a;
    const double dd = d.squaredNorm();
    const double t = dd > 0 ? std::clamp((p - a).dot(d) / dd, 0.0, 1.0) : 0.0;
    return (a + t * d - p).norm();
}

double ref_point_box(const Vec3& p, const Box& b) {
    Vec3 q;
    for (int i = 0; i < 3; ++i) q[i] = std::clamp(p[i], b.lo[i], b.hi[i]);
    return (q - p).norm();
}

double ref_point_box_signed(const Vec3& p, const Box& b) {
    const Vec3 c = 0.5 * (b.lo + b.hi), e = 0.5 * (b.hi - b.lo);
    const Vec3 q = (p - c).cwiseAbs() - e;
    return q.cwiseMax(0.0).norm() + std::min(q.maxCoeff(), 0.0);
}

// Ericson, Real-Time Collision Detection, 5.1.5 (Voronoi regions).
Vec3 ericson_closest_on_triangle(const Vec3& p, const Vec3& a, const Vec3& b, const Vec3& c) {
    const Vec3 ab = b - a, ac = c - a, ap = p - a;
    const double d1 = ab.dot(ap), d2 = ac.dot(ap);
    if (d1 <= 0 && d2 <= 0) return a;
    const Vec3 bp = p - b;
    const double d3 = ab.dot(bp), d4 = ac.dot(bp);
    if (d3 >= 0 && d4 <= d3) return b;
    const double vc = d1 * d4 - d3 * d2;
    if (vc <= 0 && d1 >= 0 && d3 <= 0) return a + (d1 / (d1 - d3)) * ab;
    const Vec3 cp = p - c;
    const double d5 = ab.dot(cp), d6 = ac.dot(cp);
    if (d6 >= 0 && d5 <= d6) return c;
    const double vb = d5 * d2 - d1 * d6;
    if (vb <= 0 && d2 >= 0 && d6 <= 0) return a + (d2 / (d2 - d6)) * ac;
    const double va = d3 * d6 - d5 * d4;
    if (va <= 0 && (d4 - d3) >= 0 && (d5 - d6) >= 0) {
        return b + ((d4 - d3) / ((d4 - d3) + (d5 - d6))) * (c - b);
    }
    const double den = 1.0 / (va + vb + vc);
    return a + ab * (vb * den) + ac * (vc * den);
}

double ref_point_triangle(const Vec3& p, const Triangle& t) {
    return (ericson_closest_on_triangle(p, t.a, t.b, t.c) - p).norm();
}

struct Rng {
    std::mt19937_64 g;
    explicit Rng(std::uint64_t seed) : g(seed) {}
    double u(double lo, double hi) { return std::uniform_real_distribution<double>(lo, hi)(g); }
    Vec3 v(double lo = -1, double hi = 1) { return Vec3(u(lo, hi), u(lo, hi), u(lo, hi)); }
};

void check_close(double exact, double ref, double tol, int case_no, const char* what) {
    if (!(std::fabs(exact - ref) <= tol)) {
        print_error("%s case %d: exact %.17g vs reference %.17g (diff %.3g > %.3g)\n", what, case_no,
                    exact, ref, exact - ref, tol);
        fail();
    }
}

}  // namespace

static void test_segment_point_matches_dense_sampling(void** state) {
    (void)state;
    Rng r(101);
    for (int i = 0; i < kCases; ++i) {
        const Vec3 a = r.v(), b = r.v(), p = r.v();
        check_close(segment_point_distance(a, b, p), ref_point_segment(p, a, b), kTol, i, "segment-point");
    }
}

static void test_segment_sphere_is_signed_surface_distance(void** state) {
    (void)state;
    Rng r(102);
    int inside = 0;
    for (int i = 0; i < kCases; ++i) {
        const Vec3 a = r.v(), b = r.v();
        const Sphere s{r.v(), r.u(0.05, 0.8)};
        const double ref = ref_point_segment(s.centre, a, b) - s.radius;
        const double got = segment_sphere_distance(a, b, s);
        check_close(got, ref, kTol, i, "segment-sphere");
        inside += got < 0;
    }
    assert_true(inside > kCases / 10);  // the random cases do exercise penetration
    // Through the centre: the most negative value, -radius.
    const Sphere s{Vec3(1, 2, 3), 0.4};
    assert_true(std::fabs(segment_sphere_distance(Vec3(0, 2, 3), Vec3(2, 2, 3), s) + 0.4) < 1e-15);
    // Tangent: 0.
    assert_true(std::fabs(segment_sphere_distance(Vec3(0, 2.4, 3), Vec3(2, 2.4, 3), s)) < 1e-15);
}

static void test_segment_box_matches_dense_sampling(void** state) {
    (void)state;
    Rng r(103);
    int touching = 0;
    for (int i = 0; i < kCases; ++i) {
        const Vec3 a = r.v(), b = r.v();
        // Boxes placed around a point near the segment, so that misses,
        // grazes and piercings all occur.
        const Vec3 size(r.u(0.01, 0.9), r.u(0.01, 0.9), r.u(0.01, 0.9));
        const Vec3 lo = lerp(a, b, r.u(0, 1)) + 0.3 * r.v() - size.cwiseProduct(r.v(0, 1));
        Box bx{lo, lo + size};
        if (i % 10 == 0) bx.hi.z() = bx.lo.z();  // flat boxes too
        const double ref = ref_min_convex([&](double t) { return ref_point_box(lerp(a, b, t), bx); });
        const double got = segment_box_distance(a, b, bx);
        check_close(got, ref, kTol, i, "segment-box");
        touching += got == 0.0;
        const double sref =
            ref_min_convex([&](double t) { return ref_point_box_signed(lerp(a, b, t), bx); });
        check_close(segment_box_signed_distance(a, b, bx), sref, kTol, i, "segment-box signed");
    }
    assert_true(touching > kCases / 20);
}

static void test_segment_box_degenerate_and_inside_cases(void** state) {
    (void)state;
    const Box cube{Vec3(-1, -1, -1), Vec3(1, 1, 1)};
    // Segment wholly inside: unsigned 0; signed = -(depth of its deepest
    // point): the segment from (-0.5,0,0) to (0.5,0,0) is 1 from every face at x = 0.
    assert_true(segment_box_distance(Vec3(-0.5, 0, 0), Vec3(0.5, 0, 0), cube) == 0.0);
    assert_true(std::fabs(segment_box_signed_distance(Vec3(-0.5, 0, 0), Vec3(0.5, 0, 0), cube) + 1.0) < 1e-15);
    // Inside near the top face (z = 0.9): deepest point 0.1 below it.
    assert_true(std::fabs(segment_box_signed_distance(Vec3(-0.5, 0, 0.9), Vec3(0.5, 0, 0.9), cube) + 0.1) <
                1e-15);
    // A point-segment (a == b) outside a corner: distance to the corner.
    const Vec3 p(2, 2, 2);
    assert_true(std::fabs(segment_box_distance(p, p, cube) - std::sqrt(3.0)) < 1e-15);
    // Parallel to a face, above it: the height.
    assert_true(std::fabs(segment_box_distance(Vec3(-3, 0, 1.25), Vec3(3, 0, 1.25), cube) - 0.25) < 1e-15);
    // Passing diagonally past an edge: distance to the edge x = y = 1.
    const double dist_edge = segment_box_distance(Vec3(3, 0, 0), Vec3(0, 3, 0), cube);
    assert_true(std::fabs(dist_edge - (3.0 / std::sqrt(2.0) - std::sqrt(2.0))) < 1e-14);
    // Piercing the box: 0, and signed shows the depth reached (centre line: -1).
    assert_true(segment_box_distance(Vec3(-3, 0, 0), Vec3(3, 0, 0), cube) == 0.0);
    assert_true(std::fabs(segment_box_signed_distance(Vec3(-3, 0, 0), Vec3(3, 0, 0), cube) + 1.0) < 1e-15);
    // A flat box (a rectangle) has no inside: signed distance never negative.
    const Box flat{Vec3(-1, -1, 0), Vec3(1, 1, 0)};
    assert_true(segment_box_signed_distance(Vec3(0, 0, -1), Vec3(0, 0, 1), flat) == 0.0);
    assert_true(std::fabs(segment_box_distance(Vec3(0, 0, 0.3), Vec3(0.5, 0.5, 0.3), flat) - 0.3) < 1e-15);
    // A point box.
    const Box pt{Vec3(1, 1, 1), Vec3(1, 1, 1)};
    assert_true(std::fabs(segment_box_distance(Vec3(0, 0, 0), Vec3(2, 0, 0), pt) - std::sqrt(2.0)) < 1e-15);
}

static void test_segment_triangle_matches_dense_sampling(void** state) {
    (void)state;
    Rng r(104);
    int crossing = 0;
    for (int i = 0; i < kCases; ++i) {
        const Vec3 a = r.v(), b = r.v();
        const Vec3 m = lerp(a, b, r.u(0, 1)) + 0.3 * r.v();
        const Triangle t{m + 0.6 * r.v(), m + 0.6 * r.v(), m + 0.6 * r.v()};
        const double ref = ref_min_convex([&](double s) { return ref_point_triangle(lerp(a, b, s), t); });
        const double got = segment_triangle_distance(a, b, t);
        check_close(got, ref, kTol, i, "segment-triangle");
        crossing += got == 0.0;
        check_close(point_triangle_distance(a, t), ref_point_triangle(a, t), 1e-12, i, "point-triangle");
    }
    assert_true(crossing > kCases / 50);
}

static void test_segment_triangle_degenerate_and_planar_cases(void** state) {
    (void)state;
    const Triangle t{Vec3(0, 0, 0), Vec3(1, 0, 0), Vec3(0, 1, 0)};
    // Piercing the interior transversally.
    assert_true(segment_triangle_distance(Vec3(0.2, 0.2, -1), Vec3(0.2, 0.2, 1), t) == 0.0);
    // Ending just above the interior: the height.
    assert_true(std::fabs(segment_triangle_distance(Vec3(0.2, 0.2, 1), Vec3(0.2, 0.2, 0.05), t) - 0.05) < 1e-15);
    // Parallel to the plane above the interior.
    assert_true(std::fabs(segment_triangle_distance(Vec3(0.1, 0.1, 0.3), Vec3(0.3, 0.2, 0.3), t) - 0.3) < 1e-15);
    // In the plane, outside beyond the hypotenuse: distance to the line x + y = 1.
    assert_true(std::fabs(segment_triangle_distance(Vec3(1, 0.5, 0), Vec3(0.5, 1, 0), t) -
                          0.5 / std::sqrt(2.0)) < 1e-15);
    // In the plane, crossing an edge: 0.
    assert_true(segment_triangle_distance(Vec3(0.2, -1, 0), Vec3(0.2, 1, 0), t) == 0.0);
    // A point-segment above the interior.
    const Vec3 p(0.25, 0.25, -0.7);
    assert_true(std::fabs(segment_triangle_distance(p, p, t) - 0.7) < 1e-15);
    // Degenerate triangle (collinear corners) = its longest edge.
    const Triangle line{Vec3(0, 0, 0), Vec3(2, 0, 0), Vec3(1, 0, 0)};
    assert_true(std::fabs(segment_triangle_distance(Vec3(1.5, -1, 0.5), Vec3(1.5, 1, 0.5), line) - 0.5) < 1e-15);
    assert_true(std::fabs(point_triangle_distance(Vec3(3, 0, 0), line) - 1.0) < 1e-15);
    // All three corners coincident: a point.
    const Triangle dot{Vec3(1, 1, 1), Vec3(1, 1, 1), Vec3(1, 1, 1)};
    assert_true(std::fabs(segment_triangle_distance(Vec3(0, 0, 1), Vec3(2, 0, 1), dot) - 1.0) < 1e-15);
}

static void test_segment_segment_matches_dense_sampling(void** state) {
    (void)state;
    Rng r(105);
    for (int i = 0; i < kCases; ++i) {
        const Vec3 a = r.v(), b = r.v();
        Vec3 c = r.v(), d = r.v();
        if (i % 4 == 1) d = c + r.u(-1.5, 1.5) * (b - a);                  // exactly parallel direction
        if (i % 4 == 2) d = c + (b - a) + 1e-7 * r.v();                      // nearly parallel
        const double ref = ref_min_convex([&](double s) { return proj_point_segment(lerp(a, b, s), c, d); });
        check_close(segment_segment_distance(a, b, c, d), ref, kTol, i, "segment-segment");
    }
}

static void test_segment_segment_parallel_and_degenerate_cases(void** state) {
    (void)state;
    const Vec3 o(0, 0, 0), x(1, 0, 0);
    // Collinear overlapping, collinear with a gap, parallel offset overlapping,
    // parallel offset with a gap.
    assert_true(segment_segment_distance(o, x, Vec3(0.5, 0, 0), Vec3(2, 0, 0)) == 0.0);
    assert_true(std::fabs(segment_segment_distance(o, x, Vec3(1.5, 0, 0), Vec3(3, 0, 0)) - 0.5) < 1e-15);
    assert_true(std::fabs(segment_segment_distance(o, x, Vec3(0.2, 0.3, 0), Vec3(0.8, 0.3, 0)) - 0.3) < 1e-15);
    assert_true(std::fabs(segment_segment_distance(o, x, Vec3(1.4, 0.3, 0), Vec3(2, 0.3, 0)) - 0.5) < 1e-15);
    // Anti-parallel.
    assert_true(std::fabs(segment_segment_distance(o, x, Vec3(0.8, 0, 0.2), Vec3(0.2, 0, 0.2)) - 0.2) < 1e-15);
    // Both degenerate; one degenerate.
    assert_true(std::fabs(segment_segment_distance(o, o, x, x) - 1.0) < 1e-15);
    assert_true(std::fabs(segment_segment_distance(Vec3(0.5, 2, 0), Vec3(0.5, 2, 0), o, x) - 2.0) < 1e-15);
    // Long segments crossing at a tiny angle with height h: the interior
    // stationary point, not an endpoint, gives the distance.
    const double h = 0.01, th = 1e-6;
    assert_true(std::fabs(segment_segment_distance(Vec3(-1, 0, 0), Vec3(1, 0, 0),
                                                   Vec3(-std::cos(th), -std::sin(th), h),
                                                   Vec3(std::cos(th), std::sin(th), h)) -
                          h) < 1e-12);
    // Crossing (skew, perpendicular).
    assert_true(std::fabs(segment_segment_distance(Vec3(-1, 0, 0), Vec3(1, 0, 0), Vec3(0, -1, 0.7),
                                                   Vec3(0, 1, 0.7)) -
                          0.7) < 1e-15);
}

int main(void) {
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_segment_point_matches_dense_sampling),
        cmocka_unit_test(test_segment_sphere_is_signed_surface_distance),
        cmocka_unit_test(test_segment_box_matches_dense_sampling),
        cmocka_unit_test(test_segment_box_degenerate_and_inside_cases),
        cmocka_unit_test(test_segment_triangle_matches_dense_sampling),
        cmocka_unit_test(test_segment_triangle_degenerate_and_planar_cases),
        cmocka_unit_test(test_segment_segment_matches_dense_sampling),
        cmocka_unit_test(test_segment_segment_parallel_and_degenerate_cases),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
