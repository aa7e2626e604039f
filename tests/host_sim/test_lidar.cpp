// Simulated LIDAR: returns lie on the surfaces, neighbours are about the
// requested spacing apart with no holes, the count scales with area, and
// the output is a pure function of (scene, options).
//
// Expected values come from lattice geometry, not from the code's output: a
// hexagonal lattice with neighbour distance s leaves no surface point
// farther than s / sqrt(3) = 0.577 s from a sample, a square grid of step h
// none farther than h / sqrt(2) = 0.707 h.  Fibonacci lattices are close to
// hexagonal, grids exactly square, so the tests allow ~15 % around those.
#include <algorithm>
#include <cmath>
#include <cstring>
#include <random>
#include <stdexcept>
#include <vector>

#include "armsim/geometry.hpp"
#include "armsim/lidar.hpp"
// CMocka last: its fail() macro would break <ios> member std::ios::fail().
#include "armsil_test.h"

using namespace armsim;

namespace {

constexpr double kS = 0.003;  // thesis spacing

// Nearest-neighbour distance of every point (brute force: small clouds).
std::vector<double> nn_distances(const std::vector<Vec3>& pts) {
    std::vector<double> nn(pts.size(), 1e300);
    for (size_t i = 0; i < pts.size(); ++i) {
        for (size_t j = i + 1; j < pts.size(); ++j) {
            const double d = (pts[i] - pts[j]).squaredNorm();
            nn[i] = std::min(nn[i], d);
            nn[j] = std::min(nn[j], d);
        }
    }
    for (double& d : nn) d = std::sqrt(d);
    std::sort(nn.begin(), nn.end());
    return nn;
}

double quantile(const std::vector<double>& sorted, double q) {
    return sorted[static_cast<size_t>(q * static_cast<double>(sorted.size() - 1))];
}

double dist_to_cloud(const Vec3& p, const std::vector<Vec3>& pts) {
    double best = 1e300;
    for (const Vec3& q : pts) best = std::min(best, (p - q).squaredNorm());
    return std::sqrt(best);
}

// A closed cube mesh of side `side` at the origin (12 triangles).
Mesh cube_mesh(double side) {
    const double s = side;
    const Vec3 v[8] = {{0, 0, 0}, {s, 0, 0}, {s, s, 0}, {0, s, 0}, {0, 0, s}, {s, 0, s}, {s, s, s}, {0, s, s}};
    const int quads[6][4] = {{0, 3, 2, 1}, {4, 5, 6, 7}, {0, 1, 5, 4}, {1, 2, 6, 5}, {2, 3, 7, 6}, {3, 0, 4, 7}};
    Mesh m;
    for (const auto& q : quads) {
        m.triangles.push_back({v[q[0]], v[q[1]], v[q[2]]});
        m.triangles.push_back({v[q[0]], v[q[2]], v[q[3]]});
    }
    return m;
}

}  // namespace

static void test_sphere_returns_lie_on_surface_spaced_hexagonally_without_holes(void** state) {
    (void)state;
    ObstacleSet o;
    o.spheres.push_back({Vec3(0.4, -0.2, 0.3), 0.05});
    const std::vector<Vec3> pts = lidar_sample(o, kS, 7);
    for (const Vec3& p : pts) assert_true(std::fabs((p - o.spheres[0].centre).norm() - 0.05) < 1e-9);
    const std::vector<double> nn = nn_distances(pts);
    const double med = quantile(nn, 0.5);
    assert_true(med > 0.85 * kS && med < 1.15 * kS);
    assert_true(quantile(nn, 0.01) > 0.6 * kS);  // no clumps
    // Coverage: random surface points are never far from a return.
    std::mt19937_64 g(11);
    std::normal_distribution<double> n01;
    double worst = 0.0;
    for (int i = 0; i < 2000; ++i) {
        const Vec3 dir = Vec3(n01(g), n01(g), n01(g)).normalized();
        worst = std::max(worst, dist_to_cloud(o.spheres[0].centre + 0.05 * dir, pts));
    }
    assert_true(worst < 0.8 * kS);
}

static void test_box_returns_cover_faces_edges_and_corners_once(void** state) {
    (void)state;
    ObstacleSet o;
    o.boxes.push_back({Vec3(0.1, 0.2, -0.1), Vec3(0.16, 0.23, -0.055)});  // 60 x 30 x 45 mm
    const Box& b = o.boxes[0];
    const std::vector<Vec3> pts = lidar_sample(o, kS, 7);
    for (const Vec3& p : pts) {
        // On the box: inside-or-on, and on one of the six face planes.
        assert_true(point_box_distance(p, b) < 1e-9);
        const double face = std::min(((p - b.lo).cwiseAbs()).minCoeff(), ((b.hi - p).cwiseAbs()).minCoeff());
        assert_true(face < 1e-9);
    }
    // Grid step exactly 3 mm here (the sides are multiples): a square grid
    // of 21 x 11 x 16 nodes has 2(21*11 + 11*16 + 21*16) - 4(21+11+16) + 8 points.
    assert_int_equal(pts.size(), 2 * (21 * 11 + 11 * 16 + 21 * 16) - 4 * (21 + 11 + 16) + 8);
    const std::vector<double> nn = nn_distances(pts);
    assert_true(nn.front() > 0.99 * kS);  // no duplicate edge or corner points
    assert_true(nn.back() < kS * 1.0001);
    // The eight corners are returned.
    for (int c = 0; c < 8; ++c) {
        const Vec3 corner((c & 1) ? b.hi.x() : b.lo.x(), (c & 2) ? b.hi.y() : b.lo.y(), (c & 4) ? b.hi.z() : b.lo.z());
        assert_true(dist_to_cloud(corner, pts) < 1e-12);
    }
    // A flat box is a sampled rectangle.
    ObstacleSet f;
    f.boxes.push_back({Vec3(0, 0, 0), Vec3(0.03, 0.03, 0)});
    assert_int_equal(lidar_sample(f, kS, 7).size(), 11 * 11);
}

static void test_mesh_returns_lie_on_triangles_without_duplicate_edges(void** state) {
    (void)state;
    ObstacleSet o;
    o.meshes.push_back(cube_mesh(0.04));
    const std::vector<Vec3> pts = lidar_sample(o, kS, 7);
    for (const Vec3& p : pts) {
        double d = 1e300;
        for (const Triangle& t : o.meshes[0].triangles) d = std::min(d, point_triangle_distance(p, t));
        assert_true(d < 1e-9);
    }
    const std::vector<double> nn = nn_distances(pts);
    assert_true(nn.front() > 1e-6);  // shared edges and vertices emitted once
    assert_true(nn.back() <= kS * 1.0001);
    const double med = quantile(nn, 0.5);
    assert_true(med > 0.5 * kS && med <= kS);
    // Coverage on a face, including near the diagonal where triangles meet.
    std::mt19937_64 g(12);
    std::uniform_real_distribution<double> u(0.0, 0.04);
    double worst = 0.0;
    for (int i = 0; i < 2000; ++i) worst = std::max(worst, dist_to_cloud(Vec3(u(g), u(g), 0.04), pts));
    assert_true(worst < 0.8 * kS);
}

static void test_count_scales_with_area(void** state) {
    (void)state;
    ObstacleSet a, b;
    a.spheres.push_back({Vec3::Zero(), 0.1});
    b.spheres.push_back({Vec3::Zero(), 0.2});
    const double ra = static_cast<double>(lidar_sample(a, kS, 1).size());
    const double rb = static_cast<double>(lidar_sample(b, kS, 1).size());
    assert_true(std::fabs(rb / ra - 4.0) < 0.01);
    // Expected count of a hexagonal lattice: area / (sqrt(3)/2 s^2).
    assert_true(std::fabs(ra / (4 * kPi * 0.01 / (0.5 * std::sqrt(3.0) * kS * kS)) - 1.0) < 1e-3);
    ObstacleSet c, d;
    c.boxes.push_back({Vec3::Zero(), Vec3(0.3, 0.3, 0.3)});
    d.boxes.push_back({Vec3::Zero(), Vec3(0.6, 0.6, 0.6)});
    const double rc = static_cast<double>(lidar_sample(c, kS, 1).size());
    const double rd = static_cast<double>(lidar_sample(d, kS, 1).size());
    assert_true(std::fabs(rd / rc - 4.0) < 0.05);
    // Halving the spacing quadruples the count.
    const double rh = static_cast<double>(lidar_sample(a, kS / 2, 1).size());
    assert_true(std::fabs(rh / ra - 4.0) < 0.01);
}

static void test_output_is_deterministic_and_noise_is_seeded_gaussian_along_rays(void** state) {
    (void)state;
    ObstacleSet o;
    o.spheres.push_back({Vec3(0.5, 0, 0), 0.06});
    o.boxes.push_back({Vec3(0, 0.4, 0), Vec3(0.03, 0.43, 0.03)});
    o.meshes.push_back(cube_mesh(0.02));
    o.points.push_back(Vec3(9, 9, 9));
    const std::vector<Vec3> p1 = lidar_sample(o, kS, 5), p2 = lidar_sample(o, kS, 5);
    assert_int_equal(p1.size(), p2.size());
    assert_true(std::memcmp(p1.data(), p2.data(), p1.size() * sizeof(Vec3)) == 0);
    assert_true(p1.back() == Vec3(9, 9, 9));  // explicit points pass through

    // Noise: sensor at the sphere centre, so the range error is the radial error.
    ObstacleSet s;
    s.spheres.push_back({Vec3(0.5, 0, 0), 0.06});
    LidarOptions opt;
    opt.range_noise_sd_m = kLidarThesisAccuracyM;
    opt.sensor = Vec3(0.5, 0, 0);
    opt.seed = 42;
    const std::vector<Vec3> n1 = lidar_sample(s, opt), n2 = lidar_sample(s, opt);
    assert_true(std::memcmp(n1.data(), n2.data(), n1.size() * sizeof(Vec3)) == 0);
    opt.seed = 43;
    const std::vector<Vec3> n3 = lidar_sample(s, opt);
    assert_true(std::memcmp(n1.data(), n3.data(), n1.size() * sizeof(Vec3)) != 0);
    double sum = 0.0, sum2 = 0.0, tangential = 0.0;
    const std::vector<Vec3> ideal = lidar_sample(s, kS, 42);
    for (size_t i = 0; i < n1.size(); ++i) {
        const double e = (n1[i] - s.spheres[0].centre).norm() - 0.06;
        sum += e;
        sum2 += e * e;
        const Vec3 radial = (ideal[i] - s.spheres[0].centre).normalized();
        const Vec3 dp = n1[i] - ideal[i];
        tangential = std::max(tangential, (dp - dp.dot(radial) * radial).norm());
    }
    const double n = static_cast<double>(n1.size());
    const double mean = sum / n, sd = std::sqrt(sum2 / n - mean * mean);
    // ~15,000 samples: the s.d. estimate is good to ~1 %, the mean to ~1e-7 m.
    assert_true(std::fabs(sd / kLidarThesisAccuracyM - 1.0) < 0.05);
    assert_true(std::fabs(mean) < 5e-7);
    assert_true(tangential < 1e-15);  // displaced along the ray only
}

static void test_bad_spacing_is_rejected(void** state) {
    (void)state;
    ObstacleSet o;
    o.spheres.push_back({Vec3::Zero(), 1.0});
    bool threw = false;
    try {
        lidar_sample(o, 0.0, 1);
    } catch (const std::invalid_argument&) {
        threw = true;
    }
    assert_true(threw);
    threw = false;
    try {
        lidar_sample(o, 1e-6, 1);  // a 1 m sphere at 1 um: 1.4e13 points
    } catch (const std::invalid_argument& e) {
        threw = std::strstr(e.what(), "spacing in metres") != nullptr;
    }
    assert_true(threw);
}

int main(void) {
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_sphere_returns_lie_on_surface_spaced_hexagonally_without_holes),
        cmocka_unit_test(test_box_returns_cover_faces_edges_and_corners_once),
        cmocka_unit_test(test_mesh_returns_lie_on_triangles_without_duplicate_edges),
        cmocka_unit_test(test_count_scales_with_area),
        cmocka_unit_test(test_output_is_deterministic_and_noise_is_seeded_gaussian_along_rays),
        cmocka_unit_test(test_bad_spacing_is_rejected),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
