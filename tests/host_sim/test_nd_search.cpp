// The n-D grid search: neighbourhood sizes, the cross-check against the
// 3-DoF grid search on the same occupancy, A* = Dijkstra in more dimensions,
// lazy occupancy, the wrapping axis and every status.
#include <algorithm>
#include <cmath>
#include <cstring>
#include <random>
#include <set>
#include <stdexcept>
#include <string>
#include <vector>

#include "armsim/cspace_map.hpp"
#include "armsim/graph_search.hpp"
#include "armsim/ndplan/grid.hpp"
#include "armsim/ndplan/search.hpp"
// CMocka last: its fail() macro would break std::ios::fail().
#include "armsil_test.h"

using namespace armsim;
using namespace armsim::nd;

namespace {

// Occupancy from a table of blocked node indices, recording every question.
class TableOccupancy : public NdOccupancy {
public:
    TableOccupancy(const NdGrid& g, std::vector<char> blocked) : g_(g), blocked_(std::move(blocked)) {}
    bool blocked(const int* c) override {
        const uint64_t i = g_.index(c);
        asked.push_back(i);
        return blocked_[i];
    }
    std::vector<uint64_t> asked;

private:
    const NdGrid& g_;
    std::vector<char> blocked_;
};

// Nothing blocked; remembers the questions.
class EmptyOccupancy : public NdOccupancy {
public:
    explicit EmptyOccupancy(int dim) : dim_(dim) {}
    bool blocked(const int* c) override {
        asked.push_back(Coords{});
        std::copy(c, c + dim_, asked.back().begin());
        return false;
    }
    std::vector<Coords> asked;

private:
    int dim_;
};

// The 3-D map as an occupancy.
class MapOccupancy : public NdOccupancy {
public:
    explicit MapOccupancy(const CSpaceMap& m) : m_(m) {}
    bool blocked(const int* c) override { return !m_.free(c[0], c[1], c[2]); }

private:
    const CSpaceMap& m_;
};

NdGrid cube_grid(int dim, int nodes, double step = 1.0, const bool* wrap = nullptr) {
    double lo[kMaxDim], hi[kMaxDim], st[kMaxDim];
    for (int a = 0; a < dim; ++a) {
        lo[a] = 0;
        st[a] = step;
        hi[a] = (wrap && wrap[a] ? nodes : nodes - 1) * step;
    }
    return NdGrid::make(dim, lo, hi, st, wrap);
}

// A solved path is a chain of free neighbouring nodes whose step costs add
// up to the reported cost.
void assert_valid_path(const NdGrid& g, const NdSearchResult& r, const std::vector<char>& blocked,
                       const NdSearchOptions& opt, const int* s, const int* t) {
    assert_int_equal(static_cast<int>(r.status), static_cast<int>(PlanStatus::kSolved));
    assert_true(std::equal(s, s + g.dim, r.nodes.front().begin()));
    assert_true(std::equal(t, t + g.dim, r.nodes.back().begin()));
    const std::vector<Direction> dirs = make_directions(g, opt.weights.data(), opt.max_axes ? opt.max_axes : g.dim);
    uint64_t cost = 0;
    for (size_t k = 0; k < r.nodes.size(); ++k) {
        assert_false(blocked[g.index(r.nodes[k].data())]);
        if (k == 0) continue;
        bool found = false;
        for (const Direction& d : dirs) {
            bool match = true;
            for (int a = 0; a < g.dim && match; ++a) {
                int x = r.nodes[k - 1][a] + d.d[a];
                if (g.wrap[a]) x = (x + g.count[a]) % g.count[a];
                match = x == r.nodes[k][a];
            }
            if (match) {
                cost += d.cost;
                found = true;
                break;
            }
        }
        assert_true(found);
    }
    assert_true(cost == r.cost_units);
}

}  // namespace

static void test_grid_refuses_dimension_1_and_10_and_bad_steps(void** state) {
    (void)state;
    const double lo[10] = {}, hi[10] = {10, 10, 10, 10, 10, 10, 10, 10, 10, 10}, st[10] = {1, 1, 1, 1, 1, 1, 1, 1, 1, 1};
    for (int dim : {1, 10, 0, -3}) {
        try {
            NdGrid::make(dim, lo, hi, st, nullptr);
            assert_true(false);
        } catch (const std::invalid_argument& e) {
            assert_non_null(std::strstr(e.what(), "dimension must be an integer in [2, 9]"));
        }
    }
    for (int dim = 2; dim <= 9; ++dim) assert_int_equal(NdGrid::make(dim, lo, hi, st, nullptr).count[dim - 1], 11);
    const double bad_step[2] = {1, 0}, nan_hi[2] = {10, NAN}, wrap_step[2] = {3, 1};
    const bool wrap[2] = {true, false};
    const auto refused = [](const double* l, const double* h, const double* st_, const bool* w, const char* why) {
        try {
            NdGrid::make(2, l, h, st_, w);
            assert_true(false);
        } catch (const std::invalid_argument& e) {
            assert_non_null(std::strstr(e.what(), why));
        }
    };
    refused(lo, hi, bad_step, nullptr, "axis 1: step");
    refused(lo, nan_hi, st, nullptr, "axis 1: range");
    refused(lo, hi, wrap_step, wrap, "axis 0: a wrapping range");  // 10 / 3 is not a whole number of steps
    // 101^9 is below 2^62; 1001^9 is not.
    const double big_hi[9] = {100, 100, 100, 100, 100, 100, 100, 100, 100};
    assert_true(NdGrid::make(9, lo, big_hi, st, nullptr).total == 1093685272684360901ull);
    const double tiny[9] = {0.1, 0.1, 0.1, 0.1, 0.1, 0.1, 0.1, 0.1, 0.1};
    try {
        NdGrid::make(9, lo, big_hi, tiny, nullptr);
        assert_true(false);
    } catch (const std::invalid_argument& e) {
        assert_non_null(std::strstr(e.what(), "2^62"));
    }
}

static void test_full_neighbourhood_has_3_to_the_n_minus_1_steps_and_max_axes_keeps_fewer(void** state) {
    (void)state;
    const double w[kMaxDim] = {1, 1, 1, 1, 1, 1, 1, 1, 1};
    uint64_t full = 2;  // 3^1 - 1
    for (int dim = 2; dim <= 9; ++dim) {
        full = full * 3 + 2;  // 3^dim - 1
        const NdGrid g = cube_grid(dim, 4);
        const std::vector<Direction> d = make_directions(g, w, dim);
        assert_true(d.size() == full);
        assert_true(direction_count(dim, dim) == full);
        assert_true(make_directions(g, w, 1).size() == static_cast<size_t>(2 * dim));
        assert_true(make_directions(g, w, 2).size() == static_cast<size_t>(2 * dim + 2 * dim * (dim - 1)));
        std::set<std::vector<int>> seen;
        for (const Direction& s : d) {
            std::vector<int> v(s.d.begin(), s.d.begin() + dim);
            int nz = 0;
            for (int x : v) nz += x != 0;
            assert_true(nz >= 1);
            assert_true(seen.insert(v).second);
            // Unit steps: cost ceil(sqrt(nz) * 1e6 (1 + 1e-12)).
            assert_true(s.cost == step_cost_units(std::sqrt(static_cast<double>(nz))));
        }
    }
    assert_true(direction_count(9, 9) == 19682);
}

// The cross-check: on seeded random 3-D occupancies, with and without the
// alpha wrap, random weights and spacing, the n-D Dijkstra and A* return the
// 3-DoF grid search's status and optimal cost to the unit.
static void test_3d_costs_equal_the_3dof_grid_search_on_seeded_random_occupancies(void** state) {
    (void)state;
    int solved = 0, no_path = 0, start_blocked = 0;
    for (uint64_t seed = 1; seed <= 60; ++seed) {
        std::mt19937_64 rng(seed);
        std::uniform_real_distribution<double> u01(0, 1);
        JointGrid jg;
        jg.spacing = 0.05 + 0.1 * u01(rng);
        jg.wrap_alpha = seed % 2 == 0;
        jg.n = {8 + static_cast<int>(seed % 7), 6 + static_cast<int>(seed % 5), 7 + static_cast<int>(seed % 4)};
        jg.lo = JointVec(-1.0, -0.5, 0.25);
        CSpaceMap map(jg, MapMethod::kCertified);
        // Up to 90% blocked: the dense ones disconnect start from goal.
        const double p_block = 0.15 + 0.75 * u01(rng);
        const JointVec w(0.5 + u01(rng), 0.5 + u01(rng), 0.5 + u01(rng));
        double lo[3], hi[3], st[3];
        const bool wrap[3] = {jg.wrap_alpha, false, false};
        for (int a = 0; a < 3; ++a) {
            lo[a] = jg.lo[a];
            st[a] = jg.spacing;
            hi[a] = jg.lo[a] + (a == 0 && jg.wrap_alpha ? jg.n[a] : jg.n[a] - 1) * jg.spacing;
        }
        const NdGrid g = NdGrid::make(3, lo, hi, st, wrap);
        assert_true(g.count[0] == jg.n[0] && g.count[1] == jg.n[1] && g.count[2] == jg.n[2]);
        std::vector<char> blocked(g.total);
        for (int i = 0; i < jg.n[0]; ++i)
            for (int j = 0; j < jg.n[1]; ++j)
                for (int k = 0; k < jg.n[2]; ++k) {
                    const bool b = u01(rng) < p_block;
                    map.set_free(i, j, k, !b);
                    const int c[3] = {i, j, k};
                    blocked[g.index(c)] = b;
                }
        const int s[3] = {static_cast<int>(rng() % jg.n[0]), static_cast<int>(rng() % jg.n[1]), 0};
        const int t[3] = {static_cast<int>(rng() % jg.n[0]), static_cast<int>(rng() % jg.n[1]), jg.n[2] - 1};
        // Start and goal free except on every tenth seed (the collision statuses).
        if (seed % 10 != 0) {
            map.set_free(s[0], s[1], s[2], true);
            map.set_free(t[0], t[1], t[2], true);
            blocked[g.index(s)] = blocked[g.index(t)] = 0;
        }
        const SearchResult ref = search_grid(map, jg.index(s[0], s[1], s[2]), jg.index(t[0], t[1], t[2]),
                                             PlannerKind::kDijkstra, w, {});
        for (PlannerKind k : {PlannerKind::kDijkstra, PlannerKind::kAStar}) {
            MapOccupancy occ(map);
            NdSearchOptions opt;
            opt.planner = k;
            opt.weights = {w[0], w[1], w[2]};
            const NdSearchResult r = nd_search(g, occ, s, t, opt);
            assert_int_equal(static_cast<int>(r.status), static_cast<int>(ref.status));
            if (ref.status == PlanStatus::kSolved) {
                assert_true(r.cost_units == ref.cost_units);
                assert_valid_path(g, r, blocked, opt, s, t);
            }
        }
        solved += ref.status == PlanStatus::kSolved;
        no_path += ref.status == PlanStatus::kNoPath;
        start_blocked += ref.status == PlanStatus::kStartInCollision || ref.status == PlanStatus::kGoalInCollision;
    }
    print_message("3-D cross-check: %d solved, %d no path, %d start/goal blocked\n", solved, no_path, start_blocked);
    // The seeds exercise every outcome, most of them solved.
    assert_true(solved >= 20);
    assert_true(no_path >= 1);
    assert_true(start_blocked >= 1);
}

static void test_astar_and_dijkstra_agree_on_cost_in_4_to_6_dimensions(void** state) {
    (void)state;
    for (int dim = 4; dim <= 6; ++dim)
        for (uint64_t seed = 1; seed <= 6; ++seed) {
            std::mt19937_64 rng(seed * 31 + dim);
            std::uniform_real_distribution<double> u01(0, 1);
            const NdGrid g = cube_grid(dim, dim <= 4 ? 7 : 5);
            std::vector<char> blocked(g.total);
            for (auto& b : blocked) b = u01(rng) < 0.3;
            int s[kMaxDim] = {}, t[kMaxDim];
            for (int a = 0; a < dim; ++a) t[a] = g.count[a] - 1;
            blocked[g.index(s)] = blocked[g.index(t)] = 0;
            NdSearchOptions opt;
            for (int a = 0; a < dim; ++a) opt.weights[a] = 0.5 + u01(rng);
            opt.max_axes = seed % 3 == 0 ? 2 : 0;
            opt.planner = PlannerKind::kDijkstra;
            TableOccupancy o1(g, blocked), o2(g, blocked);
            const NdSearchResult d = nd_search(g, o1, s, t, opt);
            opt.planner = PlannerKind::kAStar;
            const NdSearchResult a = nd_search(g, o2, s, t, opt);
            assert_int_equal(static_cast<int>(a.status), static_cast<int>(d.status));
            if (d.status != PlanStatus::kSolved) continue;
            assert_true(a.cost_units == d.cost_units);
            assert_true(a.settled <= d.settled);
            assert_valid_path(g, a, blocked, opt, s, t);
            assert_valid_path(g, d, blocked, opt, s, t);
        }
}

static void test_occupancy_is_asked_once_per_reached_node_and_only_near_the_search(void** state) {
    (void)state;
    // Empty 6-D grid of 21^6 = 86 million nodes, A* along the diagonal.
    const NdGrid g = cube_grid(6, 21);
    EmptyOccupancy occ(6);
    int s[kMaxDim] = {}, t[kMaxDim];
    for (int a = 0; a < 6; ++a) t[a] = 20;
    const NdSearchResult r = nd_search(g, occ, s, t, NdSearchOptions());
    assert_int_equal(static_cast<int>(r.status), static_cast<int>(PlanStatus::kSolved));
    assert_int_equal(r.nodes.size(), 21);  // the straight diagonal
    assert_true(r.settled == 21);
    assert_true(occ.asked.size() == r.reached);
    std::set<uint64_t> distinct;
    for (const Coords& c : occ.asked) {
        assert_true(distinct.insert(g.index(c.data())).second);  // never asked twice
        // Every node asked is a neighbour of a diagonal node (the settled ones).
        const int lo = *std::min_element(c.begin(), c.begin() + 6), hi = *std::max_element(c.begin(), c.begin() + 6);
        assert_true(hi - lo <= 2);
    }
    assert_true(r.reached < 21 * 729);
}

static void test_flat_and_hashed_node_state_give_the_same_search(void** state) {
    (void)state;
    std::mt19937_64 rng(5);
    const NdGrid g = cube_grid(4, 9);
    std::vector<char> blocked(g.total);
    for (auto& b : blocked) b = rng() % 4 == 0;
    int s[kMaxDim] = {}, t[kMaxDim] = {8, 8, 8, 8};
    blocked[g.index(s)] = blocked[g.index(t)] = 0;
    for (PlannerKind k : {PlannerKind::kDijkstra, PlannerKind::kAStar}) {
        NdSearchOptions opt;
        opt.planner = k;
        TableOccupancy o1(g, blocked), o2(g, blocked);
        const NdSearchResult flat = nd_search(g, o1, s, t, opt);
        opt.flat_store_max_nodes = 0;
        const NdSearchResult hashed = nd_search(g, o2, s, t, opt);
        assert_true(flat.flat_store);
        assert_false(hashed.flat_store);
        assert_int_equal(static_cast<int>(flat.status), static_cast<int>(PlanStatus::kSolved));
        assert_true(flat.cost_units == hashed.cost_units);
        assert_true(flat.settled == hashed.settled);
        assert_true(flat.reached == hashed.reached);
        assert_true(flat.nodes == hashed.nodes);
        assert_true(o1.asked == o2.asked);
    }
}

static void test_wrapping_axis_takes_the_short_way_across_the_seam(void** state) {
    (void)state;
    const bool wrap[2] = {true, false};
    const NdGrid g = cube_grid(2, 20, 1.0, wrap);
    assert_int_equal(g.count[0], 20);
    EmptyOccupancy occ(2);
    const int s[2] = {1, 5}, t[2] = {18, 5};
    const NdSearchResult r = nd_search(g, occ, s, t, NdSearchOptions());
    assert_int_equal(static_cast<int>(r.status), static_cast<int>(PlanStatus::kSolved));
    assert_int_equal(r.nodes.size(), 4);  // 1 -> 0 -> 19 -> 18
    assert_true(r.cost_units == 3 * step_cost_units(1.0));
    assert_int_equal(r.nodes[2][0], 19);
    // The nearest node wraps too: 19.6 is nearest to node 0.
    int c[2];
    const double x[2] = {19.6, 3.2};
    assert_true(g.nearest(x, c));
    assert_int_equal(c[0], 0);
    assert_int_equal(c[1], 3);
    const double off[2] = {3, 19.6};  // more than half a step past the last node 19
    assert_false(g.nearest(off, c));
}

static void test_each_status_comes_from_a_case_built_for_it(void** state) {
    (void)state;
    const NdGrid g = cube_grid(3, 6);
    std::vector<char> blocked(g.total, 0);
    const int s[3] = {0, 0, 0}, t[3] = {5, 5, 5}, mid[3] = {3, 3, 3};
    auto status = [&](const std::vector<char>& b, const int* from, const int* to, NdSearchOptions opt) {
        TableOccupancy occ(g, b);
        return nd_search(g, occ, from, to, opt).status;
    };
    NdSearchOptions opt;
    std::vector<char> b = blocked;
    b[g.index(s)] = 1;
    assert_int_equal(static_cast<int>(status(b, s, t, opt)), static_cast<int>(PlanStatus::kStartInCollision));
    b = blocked;
    b[g.index(t)] = 1;
    assert_int_equal(static_cast<int>(status(b, s, t, opt)), static_cast<int>(PlanStatus::kGoalInCollision));
    // Wall the middle node in: every neighbour blocked.
    b = blocked;
    for (int i = 2; i <= 4; ++i)
        for (int j = 2; j <= 4; ++j)
            for (int k = 2; k <= 4; ++k) {
                const int c[3] = {i, j, k};
                if (i != 3 || j != 3 || k != 3) b[g.index(c)] = 1;
            }
    opt.planner = PlannerKind::kDijkstra;
    assert_int_equal(static_cast<int>(status(b, s, mid, opt)), static_cast<int>(PlanStatus::kNoPath));
    opt.planner = PlannerKind::kAStar;
    assert_int_equal(static_cast<int>(status(b, s, mid, opt)), static_cast<int>(PlanStatus::kNoPath));
    opt.limits.max_expansions = 3;
    assert_int_equal(static_cast<int>(status(blocked, s, t, opt)), static_cast<int>(PlanStatus::kTimeout));
    opt.limits.max_expansions = 0;
    TableOccupancy occ(g, blocked);
    const NdSearchResult same = nd_search(g, occ, s, s, opt);
    assert_int_equal(static_cast<int>(same.status), static_cast<int>(PlanStatus::kSolved));
    assert_int_equal(same.nodes.size(), 1);
    assert_true(same.cost_units == 0);
    opt.planner = PlannerKind::kBfs;
    try {
        nd_search(g, occ, s, t, opt);
        assert_true(false);
    } catch (const std::invalid_argument& e) {
        assert_non_null(std::strstr(e.what(), "dijkstra or astar"));
    }
}

int main(void) {
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_grid_refuses_dimension_1_and_10_and_bad_steps),
        cmocka_unit_test(test_full_neighbourhood_has_3_to_the_n_minus_1_steps_and_max_axes_keeps_fewer),
        cmocka_unit_test(test_3d_costs_equal_the_3dof_grid_search_on_seeded_random_occupancies),
        cmocka_unit_test(test_astar_and_dijkstra_agree_on_cost_in_4_to_6_dimensions),
        cmocka_unit_test(test_occupancy_is_asked_once_per_reached_node_and_only_near_the_search),
        cmocka_unit_test(test_flat_and_hashed_node_state_give_the_same_search),
        cmocka_unit_test(test_wrapping_axis_takes_the_short_way_across_the_seam),
        cmocka_unit_test(test_each_status_comes_from_a_case_built_for_it),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
