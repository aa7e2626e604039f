// n-D plans end to end: every edge of every planned path sampled against
// the hulls (half-spaces, and the LP as a second opinion), concave objects
// as clusters, the Table B-3 generator, and scenario errors that name the
// file and the field.
#include <algorithm>
#include <cmath>
#include <cstring>
#include <stdexcept>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "armsim/ndplan/hull.hpp"
#include "armsim/ndplan/plan.hpp"
#include "armsim/ndplan/scenario.hpp"
// CMocka last: its fail() macro would break std::ios::fail().
#include "armsil_test.h"

using namespace armsim;
using namespace armsim::nd;
using nlohmann::json;

namespace {

json corner_scenario(int dim, double hi, double step) {
    return {{"dimension", dim},
            {"lo", 0},
            {"hi", hi},
            {"step", step},
            {"start", std::vector<double>(dim, 0.0)},
            {"goal", std::vector<double>(dim, hi)}};
}

// Every path segment, sampled every `ds` (C-space units), stays out of every
// piece grown by the margin: no sample lies in conv(P) + [-m, m] by the
// piece's own Qhull half-spaces, nor (for samples inside the piece's grown
// box) by the LP.  Returns the smallest half-space excess seen, i.e. how
// close the path came.
double assert_path_clears_every_hull(const NdScenario& sc, const NdPlanResult& r, double ds) {
    const int n = sc.grid.dim;
    assert_int_equal(static_cast<int>(r.status), static_cast<int>(PlanStatus::kSolved));
    std::vector<HalfSpaces> hs;
    std::vector<std::unique_ptr<LpHull>> lp;
    std::vector<Values> lo, hi;
    for (const ConvexPiece& p : sc.pieces) {
        const size_t k = p.count(n);
        hs.push_back(grown_halfspaces(p.points.data(), k, n, sc.margin.data()));
        lp.emplace_back(new LpHull(p.points.data(), k, n));
        Values l{}, h{};
        for (int a = 0; a < n; ++a) {
            l[a] = HUGE_VAL;
            h[a] = -HUGE_VAL;
            for (size_t j = 0; j < k; ++j) {
                l[a] = std::min(l[a], p.points[j * n + a] - sc.margin[a]);
                h[a] = std::max(h[a], p.points[j * n + a] + sc.margin[a]);
            }
        }
        lo.push_back(l);
        hi.push_back(h);
    }
    double closest = HUGE_VAL;
    size_t samples = 0, lp_checks = 0;
    for (size_t e = 0; e + 1 < r.path.size(); ++e) {
        const Values& a = r.path[e];
        const Values& b = r.path[e + 1];
        double len = 0;
        for (int i = 0; i < n; ++i) len += (b[i] - a[i]) * (b[i] - a[i]);
        const int steps = std::max(1, static_cast<int>(std::ceil(std::sqrt(len) / ds)));
        for (int s = 0; s <= steps; ++s) {
            const double t = static_cast<double>(s) / steps;
            double x[kMaxDim];
            for (int i = 0; i < n; ++i) x[i] = a[i] + t * (b[i] - a[i]);
            ++samples;
            for (size_t p = 0; p < hs.size(); ++p) {
                const double ex = hs[p].excess(x);
                closest = std::min(closest, ex);
                assert_true(ex > 0);
                bool in_box = true;
                for (int i = 0; i < n && in_box; ++i) in_box = x[i] >= lo[p][i] && x[i] <= hi[p][i];
                if (in_box) {
                    ++lp_checks;
                    assert_false(lp[p]->contains(x, sc.margin.data()));
                }
            }
        }
    }
    print_message("%d-D: %zu path points, %zu samples, %zu LP checks, closest approach %.3f\n", n, r.path.size(),
                  samples, lp_checks, closest);
    return closest;
}

// A piece of `k` points spread `spread` around `centre` (deterministic).
json piece_around(const std::vector<double>& centre, int k, double spread, uint64_t seed) {
    uint64_t x = seed * 0x9e3779b97f4a7c15ull + 1;
    json pts = json::array();
    for (int j = 0; j < k; ++j) {
        json p = json::array();
        for (double c : centre) {
            x ^= x << 13;
            x ^= x >> 7;
            x ^= x << 17;
            p.push_back(c + (static_cast<double>(x >> 11) * 0x1p-53 - 0.5) * spread);
        }
        pts.push_back(p);
    }
    return {{"points", pts}};
}

std::string error_of(const json& doc) {
    try {
        nd_scenario_from_json(doc, "f.json");
    } catch (const std::runtime_error& e) {
        return e.what();
    }
    return "(no error)";
}

void assert_error(const json& doc, const char* want) {
    const std::string got = error_of(doc);
    if (got.find(want) != 0) print_message("want \"%s...\"\n got \"%s\"\n", want, got.c_str());
    assert_true(got.find(want) == 0);
}

}  // namespace

static void test_every_edge_of_a_dense_2d_and_3d_plan_clears_every_hull_by_the_margin(void** state) {
    (void)state;
    for (int dim : {2, 3}) {
        json j = corner_scenario(dim, 40, 1);
        j["margin"] = 0.3;
        j["generator"] = {{"objects", dim == 2 ? 60 : 150}, {"points", 30}, {"spread", 3}, {"seed", 7}};
        for (const char* occ : {"halfspace", "lp"}) {
            j["occupancy"] = occ;
            for (const char* planner : {"astar", "dijkstra"}) {
                j["planner"] = planner;
                const NdScenario sc = nd_scenario_from_json(j, "dense.json");
                const NdPlanResult r = plan_nd(sc);
                const double closest = assert_path_clears_every_hull(sc, r, 0.05);
                // The obstacles matter: the path bends and passes close to one.
                assert_true(r.cost > 40 * std::sqrt(static_cast<double>(dim)) + 0.5);
                assert_true(closest < 1.0);
                assert_true(r.search.blocked_nodes > 0);
            }
        }
    }
}

// Pieces placed on the diagonal in 4, 6 and 9 dimensions, where the LP
// decides.  In 9-D one small piece on a small grid: A* looks at 19,682
// neighbours of every node it settles, and any detour makes it settle
// thousands (a 10^9-node grid with the same piece took 6 s here).
static void test_every_edge_clears_hulls_placed_on_the_diagonal_in_4_6_and_9_dimensions(void** state) {
    (void)state;
    for (int dim : {4, 6, 9}) {
        const double hi = dim == 9 ? 4 : dim == 6 ? 12 : 16;
        json j = corner_scenario(dim, hi, 1);
        j["margin"] = 0.2;
        json obs = json::array();
        for (int o = 0; o < (dim == 9 ? 1 : 3); ++o) {
            std::vector<double> c(dim, dim == 9 ? 2.0 : hi * (o + 1) / 4.0);
            c[o % dim] += dim == 9 ? 0.3 : 0.7;  // off the exact diagonal, so the detour has a side
            obs.push_back(piece_around(c, 2 * dim + 4, dim == 9 ? 1.0 : 2.5, 11 * dim + o));
        }
        j["obstacles"] = obs;
        const NdScenario sc = nd_scenario_from_json(j, "diag.json");
        const NdPlanResult r = plan_nd(sc);
        assert_int_equal(static_cast<int>(r.method), static_cast<int>(OccupancyMethod::kLp));
        print_message("%d-D: cost %.3f (diagonal %.3f), %llu settled, %llu reached, %llu LP solves\n", dim, r.cost,
                      hi * std::sqrt(static_cast<double>(dim)), static_cast<unsigned long long>(r.search.settled),
                      static_cast<unsigned long long>(r.search.reached),
                      static_cast<unsigned long long>(r.occupancy.lp_solves));
        assert_path_clears_every_hull(sc, r, 0.05);
        assert_true(r.search.blocked_nodes > 0);
        assert_true(r.cost > hi * std::sqrt(static_cast<double>(dim)) + 0.1);
    }
}

// A U-shaped object: as one hull it fills its notch; as clusters or pieces
// the notch is open and a goal inside it is reached.
static void test_a_concave_object_as_clusters_or_pieces_leaves_its_notch_open(void** state) {
    (void)state;
    json bars[3];
    json cloud = json::array();
    const double box[3][4] = {{2, 2, 18, 4}, {2, 4, 4, 16}, {16, 4, 18, 16}};  // bottom, left, right
    // Samples 0.25 apart: gaps between the clusters' hulls are narrower than
    // the growth (0.25 per side at step 0.5), so the bars stay closed.
    for (int b = 0; b < 3; ++b) {
        bars[b] = json::array();
        for (double x = box[b][0]; x <= box[b][2] + 1e-9; x += 0.25)
            for (double y = box[b][1]; y <= box[b][3] + 1e-9; y += 0.25) {
                const json p = {x, y};
                bars[b].push_back(p);
                cloud.push_back(p);
            }
    }
    json j = corner_scenario(2, 20, 0.5);
    j["goal"] = {10, 8};  // inside the notch
    j["obstacles"] = json::array({{{"points", cloud}}});
    assert_int_equal(static_cast<int>(plan_nd(nd_scenario_from_json(j, "u.json")).status),
                     static_cast<int>(PlanStatus::kGoalInCollision));
    for (const json& obstacle : {json{{"cloud", cloud}, {"clusters", 6}}, json{{"pieces", {bars[0], bars[1], bars[2]}}}}) {
        j["obstacles"] = json::array({obstacle});
        const NdScenario sc = nd_scenario_from_json(j, "u.json");
        assert_int_equal(sc.objects, 1);
        assert_true(sc.pieces.size() >= 3);
        const NdPlanResult r = plan_nd(sc);
        assert_path_clears_every_hull(sc, r, 0.02);
        // Into the notch from above: the path rises over the right or left bar top.
        double top = 0;
        for (const Values& p : r.path) top = std::max(top, p[1]);
        assert_true(top >= 16);
    }
}

static void test_table_b3_generator_is_deterministic_in_range_and_keeps_start_and_goal_clear(void** state) {
    (void)state;
    for (int dim = 2; dim <= 9; ++dim) {
        json j = corner_scenario(dim, 100, 1);
        j["generator"] = {{"seed", 3}};
        const NdScenario a = nd_scenario_from_json(j, "b3.json");
        const NdScenario b = nd_scenario_from_json(j, "b3.json");
        const uint64_t other = 4;
        const NdScenario c = nd_scenario_from_json(j, "b3.json", &other);
        assert_int_equal(a.pieces.size(), 100);
        assert_int_equal(a.objects, 100);
        assert_true(a.generator.seed == 3 && c.generator.seed == 4);
        for (size_t p = 0; p < 100; ++p) {
            assert_true(a.pieces[p].points == b.pieces[p].points);
            assert_int_equal(a.pieces[p].count(dim), 100);
            for (int ax = 0; ax < dim; ++ax) {
                double lo = HUGE_VAL, hi = -HUGE_VAL;
                for (size_t k = 0; k < 100; ++k) {
                    lo = std::min(lo, a.pieces[p].points[k * dim + ax]);
                    hi = std::max(hi, a.pieces[p].points[k * dim + ax]);
                }
                assert_true(lo >= 0 && hi <= 100 && hi - lo <= 3);
            }
        }
        assert_false(a.pieces[0].points == c.pieces[0].points);
    }
    // Start and goal clear, with 400 objects crowding a 2-D square.
    json j = corner_scenario(2, 30, 1);
    j["generator"] = {{"objects", 400}, {"seed", 1}};
    const NdPlanResult r = plan_nd(nd_scenario_from_json(j, "crowd.json"));
    assert_true(r.status != PlanStatus::kStartInCollision && r.status != PlanStatus::kGoalInCollision);
}

static void test_a_start_beyond_the_last_node_is_out_of_reach(void** state) {
    (void)state;
    json j = corner_scenario(2, 11, 4);  // nodes 0, 4, 8 on each axis
    j["start"] = {11, 0};
    assert_int_equal(static_cast<int>(plan_nd(nd_scenario_from_json(j, "f.json")).status),
                     static_cast<int>(PlanStatus::kStartOutOfReach));
    j["start"] = {10, 0};  // half a step past node 8: its cell still holds it
    j["goal"] = {0, 11};
    assert_int_equal(static_cast<int>(plan_nd(nd_scenario_from_json(j, "f.json")).status),
                     static_cast<int>(PlanStatus::kGoalOutOfReach));
}

static void test_bad_scenarios_get_an_error_naming_the_file_and_the_field(void** state) {
    (void)state;
    const json ok = corner_scenario(3, 10, 1);
    json j = ok;
    j["dimension"] = 1;
    assert_error(j, "f.json: dimension: expected an integer in [2, 9], got 1");
    j["dimension"] = 10;
    assert_error(j, "f.json: dimension: expected an integer in [2, 9], got 10");
    j = ok;
    j["obstacles"] = json::array({{{"points", {{1, 1, 1}, {2, 1, 1}, {1, nullptr, 1}, {1, 1, 2}}}}});
    assert_error(j, "f.json: obstacles[0].points[2][1]: expected a finite number, got null");
    j["obstacles"] = json::array({{{"points", {{1, 1, 1}, {2, 1, 1}, {1, "NaN", 1}, {1, 1, 2}}}}});
    assert_error(j, "f.json: obstacles[0].points[2][1]: expected a finite number, got \"NaN\"");
    j["obstacles"] = json::array({{{"points", {{1, 1, 5}, {2, 1, 5}, {1, 2, 5}, {3, 3, 5}, {2, 7, 5}}}}});
    assert_error(j, "f.json: obstacles[0].points: degenerate: the 5 points span only 2 of the 3 dimensions");
    j["obstacles"] = json::array({{{"points", {{1, 1, 1}, {2, 1, 1}, {1, 2, 1}}}}});
    assert_error(j, "f.json: obstacles[0].points: a hull in 3-D needs at least 4 points, got 3");
    j["obstacles"] = json::array({{{"points", {{1, 1, 1}, {2, 1, 1}, {1, 2, 1}, {1, 1, 2}}}, {"clusters", 2}}});
    assert_error(j, "f.json: obstacles[0].clusters: only goes with cloud");
    j["obstacles"] = json::array({{{"cloud", {{1, 1, 1}, {2, 1, 1}, {1, 2, 1}, {1, 1, 2}}}, {"clusters", 5}}});
    assert_error(j, "f.json: obstacles[0].clusters: expected an integer in [1, 4]");
    j["obstacles"] = json::array({{{"cloud", {{1, 1, 1}, {2, 1, 1}, {1, 2, 1}, {1, 1, 2}}}, {"clusters", 2}}});
    assert_error(j, "f.json: obstacles[0].cloud: cluster ");
    j = ok;
    j["stepp"] = 1;
    assert_error(j, "f.json: stepp: unknown field");
    j = ok;
    j["start"] = {0, 11, 0};
    assert_error(j, "f.json: start[1]: expected a number within the axis range [0, 10], got 11");
    j = ok;
    j["goal"] = {0, 1};
    assert_error(j, "f.json: goal: expected an array of 3 finite numbers");
    j = ok;
    j["lo"] = {0, 0};
    assert_error(j, "f.json: lo: expected an array of 3 numbers (one per axis)");
    j = ok;
    j["step"] = {1, -1, 1};
    assert_error(j, "f.json: step[1]: expected a number > 0, got -1");
    j = ok;
    j["hi"] = {10, 0, 10};
    assert_error(j, "f.json: hi[1]: expected a number > lo (0), got 0");
    j = ok;
    j["planner"] = "bfs";
    assert_error(j, "f.json: planner: expected \"astar\" or \"dijkstra\", got \"bfs\"");
    j = ok;
    j["max_axes"] = 4;
    assert_error(j, "f.json: max_axes: expected an integer in [1, 3]");
    j = ok;
    j["generator"] = {{"points", 3}};
    assert_error(j, "f.json: generator.points: expected an integer in [4, 100000]");
    j = ok;
    j["generator"] = {{"spread", 30}};
    assert_error(j, "f.json: generator: spread 30");
    j = ok;
    j["wrap"] = {true, false, false};
    j["step"] = 3;
    assert_error(j, "f.json: step: axis 0: a wrapping range must be a whole number");
    j = ok;
    j.erase("start");
    assert_error(j, "f.json: start: expected an array of 3 numbers, missing");
}

int main(void) {
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_every_edge_of_a_dense_2d_and_3d_plan_clears_every_hull_by_the_margin),
        cmocka_unit_test(test_every_edge_clears_hulls_placed_on_the_diagonal_in_4_6_and_9_dimensions),
        cmocka_unit_test(test_a_concave_object_as_clusters_or_pieces_leaves_its_notch_open),
        cmocka_unit_test(test_table_b3_generator_is_deterministic_in_range_and_keeps_start_and_goal_clear),
        cmocka_unit_test(test_a_start_beyond_the_last_node_is_out_of_reach),
        cmocka_unit_test(test_bad_scenarios_get_an_error_naming_the_file_and_the_field),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
