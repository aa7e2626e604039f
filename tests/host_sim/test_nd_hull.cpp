// Qhull half-spaces against independent tests: shapes with known faces, the
// LP, and Qhull run on the grown point set itself; the prefilter; the
// half-space and LP occupancies block the same nodes; bad point sets.
#include <algorithm>
#include <cmath>
#include <cstring>
#include <random>
#include <stdexcept>
#include <string>
#include <vector>

#include "armsim/ndplan/hull.hpp"
#include "armsim/ndplan/occupancy.hpp"
// CMocka last: its fail() macro would break std::ios::fail().
#include "armsil_test.h"

using namespace armsim;
using namespace armsim::nd;

namespace {

std::vector<double> random_points(std::mt19937_64& rng, size_t k, int dim, double spread) {
    std::uniform_real_distribution<double> u(-spread / 2, spread / 2);
    std::vector<double> p(k * dim);
    for (double& x : p) x = u(rng);
    return p;
}

// The point set with every point replaced by the 2^dim corners of x +- r.
std::vector<double> corner_grown(const std::vector<double>& p, int dim, const double* r) {
    std::vector<double> out;
    const size_t k = p.size() / dim;
    for (size_t j = 0; j < k; ++j)
        for (unsigned m = 0; m < (1u << dim); ++m)
            for (int i = 0; i < dim; ++i) out.push_back(p[j * dim + i] + ((m >> i & 1) ? r[i] : -r[i]));
    return out;
}

// Query points around the points' box, some far outside.
std::vector<double> queries(std::mt19937_64& rng, size_t n, int dim, double half) {
    std::uniform_real_distribution<double> u(-half, half);
    std::vector<double> q(n * dim);
    for (double& x : q) x = u(rng);
    return q;
}

// Compare two membership tests on the queries; points within `band` of the
// boundary (by the half-space excess, a distance bound) are not counted.
template <class A, class B>
void assert_agree(const HalfSpaces& ref, const std::vector<double>& q, int dim, A in_a, B in_b, double band,
                  size_t min_inside, size_t min_outside) {
    size_t inside = 0, outside = 0;
    for (size_t j = 0; j * dim < q.size(); ++j) {
        const double* x = &q[j * dim];
        const double e = ref.excess(x);
        if (std::fabs(e) < band) continue;
        const bool a = in_a(x), b = in_b(x);
        if (a != b) print_message("disagree at query %zu: excess %g, %d vs %d\n", j, e, a, b);
        assert_int_equal(a, b);
        (a ? inside : outside)++;
    }
    print_message("%d-D: %zu inside, %zu outside agree\n", dim, inside, outside);
    assert_true(inside >= min_inside);
    assert_true(outside >= min_outside);
}

}  // namespace

static void test_a_simplex_has_n_plus_1_facets_and_a_cube_2n_in_every_dimension(void** state) {
    (void)state;
    for (int dim = 2; dim <= 9; ++dim) {
        // Simplex: the origin and the unit points; facets x_i >= 0 and sum x <= 1.
        std::vector<double> s((dim + 1) * dim, 0.0);
        for (int i = 0; i < dim; ++i) s[(i + 1) * dim + i] = 1;
        QhullStats st;
        const HalfSpaces hs = hull_halfspaces(s.data(), dim + 1, dim, &st);
        assert_int_equal(hs.size(), dim + 1);
        assert_int_equal(st.facets, dim + 1);
        std::vector<double> x(dim, 0.9 / dim);
        assert_true(hs.contains(x.data()));
        x[0] = 1.2 - 0.9 / dim * (dim - 1) + 0.1;  // sum = 1.2 + 0.1 > 1
        assert_false(hs.contains(x.data()));
        x[0] = -0.01;
        assert_false(hs.contains(x.data()));
        if (dim > 6) continue;  // 2^dim corners
        // Cube [0,1]^dim: Qhull merges the coplanar corner facets into 2 dim faces.
        std::vector<double> c;
        for (unsigned m = 0; m < (1u << dim); ++m)
            for (int i = 0; i < dim; ++i) c.push_back(m >> i & 1);
        const HalfSpaces cube = hull_halfspaces(c.data(), 1u << dim, dim);
        assert_int_equal(cube.size(), 2 * dim);
        // Grown by r per axis it is the box [-r, 1 + r]: a closed-form check.
        const double r[kMaxDim] = {0.1, 0.2, 0.3, 0.05, 0.15, 0.25};
        const HalfSpaces grown = grown_halfspaces(c.data(), 1u << dim, dim, r);
        std::mt19937_64 rng(dim);
        std::uniform_real_distribution<double> u(-0.5, 1.5);
        for (int k = 0; k < 2000; ++k) {
            double y[kMaxDim];
            bool in = true, near = false;
            for (int i = 0; i < dim; ++i) {
                y[i] = u(rng);
                in = in && y[i] >= -r[i] && y[i] <= 1 + r[i];
                near = near || std::fabs(y[i] + r[i]) < 1e-9 || std::fabs(y[i] - 1 - r[i]) < 1e-9;
            }
            if (!near) assert_int_equal(grown.contains(y), in);
        }
    }
}

// Qhull's half-spaces of the plain hull against the LP (r = 0), 2..7 D.
static void test_qhull_halfspaces_agree_with_the_lp_point_in_hull_test(void** state) {
    (void)state;
    for (int dim = 2; dim <= 7; ++dim) {
        std::mt19937_64 rng(100 + dim);
        const size_t k = dim <= 5 ? 60 : 25;
        const std::vector<double> p = random_points(rng, k, dim, 3.0);
        const HalfSpaces hs = hull_halfspaces(p.data(), k, dim);
        LpHull lp(p.data(), k, dim);
        const double zero[kMaxDim] = {};
        // Random points in a hull in high dimensions are rare: half the
        // queries are convex combinations of all input points with random
        // weights (inside), half uniform in a box twice the points' size
        // (mostly outside).
        std::vector<double> q = queries(rng, 400, dim, 3.0);
        std::uniform_real_distribution<double> t01(0, 1);
        for (int j = 0; j < 400; ++j) {
            std::vector<double> w(k);
            double sum = 0;
            for (double& x : w) sum += x = std::pow(t01(rng), 8.0);  // uneven weights: not all at the centroid
            for (int i = 0; i < dim; ++i) {
                double x = 0;
                for (size_t m = 0; m < k; ++m) x += w[m] / sum * p[m * dim + i];
                q.push_back(x);
            }
        }
        assert_agree(hs, q, dim, [&](const double* x) { return hs.contains(x); },
                     [&](const double* x) { return lp.contains(x, zero); }, 1e-6, 200, 200);
        assert_true(lp.failures() == 0);
        // Every input point satisfies every half-space (offsets are support values).
        for (size_t j = 0; j < k; ++j) assert_true(hs.excess(&p[j * dim]) <= 1e-12);
    }
}

// The projection construction of conv(P) + R against Qhull run on the
// grown point set (2^dim copies of every point) and against the LP.
static void test_grown_halfspaces_equal_qhull_of_the_grown_point_set_and_the_lp(void** state) {
    (void)state;
    for (int dim = 2; dim <= 4; ++dim) {
        std::mt19937_64 rng(200 + dim);
        const size_t k = 30;
        const std::vector<double> p = random_points(rng, k, dim, 3.0);
        double r[kMaxDim];
        for (int i = 0; i < dim; ++i) r[i] = 0.2 + 0.3 * i;
        const HalfSpaces proj = grown_halfspaces(p.data(), k, dim, r);
        const std::vector<double> g = corner_grown(p, dim, r);
        const HalfSpaces direct = hull_halfspaces(g.data(), g.size() / dim, dim);
        LpHull lp(p.data(), k, dim);
        const std::vector<double> q = queries(rng, 3000, dim, 3.0);
        assert_agree(direct, q, dim, [&](const double* x) { return proj.contains(x); },
                     [&](const double* x) { return direct.contains(x); }, 1e-7, 300, 300);
        assert_agree(direct, q, dim, [&](const double* x) { return lp.contains(x, r); },
                     [&](const double* x) { return direct.contains(x); }, 1e-6, 300, 300);
        // Every facet normal of the direct hull is among the projection's.
        for (size_t f = 0; f < direct.size(); ++f) {
            bool found = false;
            for (size_t h = 0; h < proj.size() && !found; ++h) {
                double d = 0;
                for (int i = 0; i < dim; ++i) d += std::fabs(direct.a[f * dim + i] - proj.a[h * dim + i]);
                found = d < 1e-6 && std::fabs(direct.b[f] - proj.b[h]) < 1e-6;
            }
            assert_true(found);
        }
    }
    // 5-D and 9-D (where the grown point set is too big to hull): LP only.
    for (int dim : {5, 9}) {
        std::mt19937_64 rng(300 + dim);
        const size_t k = dim == 5 ? 30 : 12;
        const std::vector<double> p = random_points(rng, k, dim, 3.0);
        double r[kMaxDim];
        for (int i = 0; i < dim; ++i) r[i] = 0.25 + 0.05 * i;
        QhullStats st;
        const HalfSpaces proj = grown_halfspaces(p.data(), k, dim, r, &st);
        print_message("%d-D, %zu points grown: %zu half-spaces from %zu Qhull calls\n", dim, k, proj.size(), st.hulls);
        assert_int_equal(st.hulls, (1u << dim) - dim - 1);  // every axis subset of 2 or more
        LpHull lp(p.data(), k, dim);
        // Uniform queries, and input points moved by up to 0.9 r per axis
        // (inside O + R by its definition).
        std::vector<double> q = queries(rng, 1500, dim, 2.4);
        std::uniform_real_distribution<double> v(-0.9, 0.9);
        for (int j = 0; j < 500; ++j) {
            const size_t m = rng() % k;
            for (int i = 0; i < dim; ++i) q.push_back(p[m * dim + i] + v(rng) * r[i]);
        }
        assert_agree(proj, q, dim, [&](const double* x) { return lp.contains(x, r); },
                     [&](const double* x) { return proj.contains(x); }, 1e-6, 100, 100);
    }
}

static void test_degenerate_short_and_nan_point_sets_are_refused_with_the_reason(void** state) {
    (void)state;
    const auto refused = [](const std::vector<double>& p, int dim, const char* why) {
        try {
            hull_halfspaces(p.data(), p.size() / dim, dim);
            assert_true(false);
        } catch (const std::invalid_argument& e) {
            if (!std::strstr(e.what(), why)) print_message("message: %s\n", e.what());
            assert_non_null(std::strstr(e.what(), why));
        }
    };
    // 3-D points all in the plane z = 1.
    std::mt19937_64 rng(1);
    std::vector<double> plane = random_points(rng, 20, 3, 2.0);
    for (size_t j = 0; j < 20; ++j) plane[j * 3 + 2] = 1.0;
    refused(plane, 3, "degenerate: the 20 points span only 2 of the 3 dimensions");
    // 9-D points in an 8-D flat (x8 = x0 + x1).
    std::vector<double> flat = random_points(rng, 30, 9, 2.0);
    for (size_t j = 0; j < 30; ++j) flat[j * 9 + 8] = flat[j * 9] + flat[j * 9 + 1];
    refused(flat, 9, "span only 8 of the 9");
    refused(std::vector<double>(4 * 4, 0.5), 4, "at least 5 points");
    std::vector<double> nan = random_points(rng, 10, 3, 2.0);
    nan[7] = NAN;
    refused(nan, 3, "point 2 coordinate 1 is not finite");
    nan[7] = INFINITY;
    refused(nan, 3, "not finite");
    // The occupancy names the piece.
    const double lo[3] = {0, 0, 0}, hi[3] = {5, 5, 5}, step[3] = {1, 1, 1}, margin[3] = {};
    const NdGrid g = NdGrid::make(3, lo, hi, step, nullptr);
    try {
        HullOccupancy occ(g, {{random_points(rng, 10, 3, 1.0), 0}, {plane, 1}}, margin, OccupancyMethod::kLp);
        assert_true(false);
    } catch (const std::invalid_argument& e) {
        assert_non_null(std::strstr(e.what(), "piece 1: degenerate"));
    }
}

// Table B-3-like pieces on small grids: the prefilter never changes a
// decision, and the half-space and LP occupancies block the same nodes.
static void test_halfspace_and_lp_occupancies_block_the_same_nodes_and_the_prefilter_changes_nothing(void** state) {
    (void)state;
    for (int dim = 2; dim <= 4; ++dim) {
        std::mt19937_64 rng(400 + dim);
        std::uniform_real_distribution<double> u(0, 1);
        const int nodes = dim == 2 ? 40 : dim == 3 ? 16 : 9;
        double lo[kMaxDim], hi[kMaxDim], step[kMaxDim], margin[kMaxDim];
        for (int a = 0; a < dim; ++a) {
            lo[a] = 0;
            step[a] = 1;
            hi[a] = nodes - 1;
            margin[a] = 0.1 * a;
        }
        const NdGrid g = NdGrid::make(dim, lo, hi, step, nullptr);
        std::vector<ConvexPiece> pieces;
        for (int o = 0; o < 12; ++o) {
            std::vector<double> p = random_points(rng, 25, dim, 3.0);
            double centre[kMaxDim];
            for (int a = 0; a < dim; ++a) centre[a] = 1.5 + u(rng) * (nodes - 4);
            for (size_t j = 0; j < 25; ++j)
                for (int a = 0; a < dim; ++a) p[j * dim + a] += centre[a];
            pieces.push_back({p, o});
        }
        HullOccupancy hs(g, pieces, margin, OccupancyMethod::kHalfspace);
        HullOccupancy lp(g, pieces, margin, OccupancyMethod::kLp);
        assert_int_equal(static_cast<int>(hs.method()), static_cast<int>(OccupancyMethod::kHalfspace));
        assert_true(hs.stats().halfspaces == 0);  // nothing hulled before the first query
        size_t blocked = 0, compared = 0;
        Coords c{};
        for (uint64_t i = 0; i < g.total; ++i) {
            g.coords(i, c.data());
            const Values x = g.values(c.data());
            // Distance of the node from the nearest grown boundary.
            double band = HUGE_VAL;
            for (size_t p = 0; p < pieces.size(); ++p) band = std::min(band, std::fabs(hs.halfspaces(p).excess(x.data())));
            if (band < 1e-6) continue;
            const bool b = hs.blocked(c.data());
            assert_int_equal(b, lp.blocked(c.data()));
            assert_int_equal(b, hs.blocked_point(x.data(), false));
            assert_int_equal(b, lp.blocked_point(x.data(), false));
            blocked += b;
            ++compared;
        }
        print_message("%d-D: %zu of %zu nodes blocked; %llu LP solves, %llu decided by a point\n", dim, blocked,
                      compared, static_cast<unsigned long long>(lp.stats().lp_solves),
                      static_cast<unsigned long long>(lp.stats().point_hits));
        assert_true(compared >= g.total * 9 / 10);
        assert_true(blocked >= 20);
        assert_true(compared - blocked >= g.total / 2);
        assert_true(lp.stats().lp_solves > 0);
        assert_true(lp.stats().lp_failures == 0);
        assert_true(hs.stats().hulled == pieces.size() && hs.stats().halfspaces > 0);
        assert_true(lp.stats().qhull.hulls == 0 || lp.stats().hulled == pieces.size());
        // Off-grid points too, with and without the prefilter.
        for (int k = 0; k < 3000; ++k) {
            double x[kMaxDim];
            for (int a = 0; a < dim; ++a) x[a] = u(rng) * (nodes - 1);
            assert_int_equal(hs.blocked_point(x, true), hs.blocked_point(x, false));
            assert_int_equal(lp.blocked_point(x, true), lp.blocked_point(x, false));
        }
    }
}

// A cell is blocked exactly when the box node +- (step/2 + margin) meets the hull.
static void test_a_node_is_blocked_when_its_cell_grown_by_the_margin_touches_the_hull(void** state) {
    (void)state;
    const double lo[2] = {0, 0}, hi[2] = {10, 10}, step[2] = {1, 1}, margin[2] = {0.25, 0};
    const NdGrid g = NdGrid::make(2, lo, hi, step, nullptr);
    // Triangle (4, 4), (6, 4), (4, 6).
    const std::vector<double> tri = {4, 4, 6, 4, 4, 6};
    for (OccupancyMethod m : {OccupancyMethod::kHalfspace, OccupancyMethod::kLp}) {
        HullOccupancy occ(g, {{tri, 0}}, margin, m);
        assert_true(occ.growth()[0] == 0.75 && occ.growth()[1] == 0.5);
        // O + R = {x >= 3.25, y >= 3.5, x + y <= 11.25, x <= 6.75, y <= 6.5}:
        // the triangle's edges and the box's, offset by the box's support.
        int blocked = 0;
        for (int i = 0; i <= 10; ++i)
            for (int j = 0; j <= 10; ++j) {
                const int c[2] = {i, j};
                const bool want = i >= 3.25 && j >= 3.5 && i + j <= 11.25 && i <= 6.75 && j <= 6.5;
                assert_int_equal(occ.blocked(c), want);
                blocked += want;
            }
        assert_int_equal(blocked, 8);  // (6, 6) has x + y = 12 and stays free
    }
}

static void test_wrap_copies_block_nodes_across_the_seam(void** state) {
    (void)state;
    const double lo[2] = {0, 0}, hi[2] = {10, 10}, step[2] = {1, 1}, margin[2] = {0, 0};
    const bool wrap[2] = {true, false};
    const NdGrid g = NdGrid::make(2, lo, hi, step, wrap);  // axis 0: nodes 0..9, 9 neighbours 0
    // A square from x = 9.4 to 10.4, grown to [8.9, 10.9]: node 9 (x = 9) and,
    // one period over, node 0 (x = 10 = 0).
    const std::vector<double> sq = {9.4, 4.6, 10.4, 4.6, 9.4, 5.4, 10.4, 5.4};
    for (OccupancyMethod m : {OccupancyMethod::kHalfspace, OccupancyMethod::kLp}) {
        HullOccupancy occ(g, {{sq, 0}}, margin, m);
        assert_int_equal(occ.stats().entries, 2);
        const int at0[2] = {0, 5}, at9[2] = {9, 5}, at1[2] = {1, 5}, at8[2] = {8, 5};
        assert_true(occ.blocked(at0));
        assert_true(occ.blocked(at9));
        assert_false(occ.blocked(at1));
        assert_false(occ.blocked(at8));
    }
}

int main(void) {
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_a_simplex_has_n_plus_1_facets_and_a_cube_2n_in_every_dimension),
        cmocka_unit_test(test_qhull_halfspaces_agree_with_the_lp_point_in_hull_test),
        cmocka_unit_test(test_grown_halfspaces_equal_qhull_of_the_grown_point_set_and_the_lp),
        cmocka_unit_test(test_degenerate_short_and_nan_point_sets_are_refused_with_the_reason),
        cmocka_unit_test(test_halfspace_and_lp_occupancies_block_the_same_nodes_and_the_prefilter_changes_nothing),
        cmocka_unit_test(test_a_node_is_blocked_when_its_cell_grown_by_the_margin_touches_the_hull),
        cmocka_unit_test(test_wrap_copies_block_nodes_across_the_seam),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
