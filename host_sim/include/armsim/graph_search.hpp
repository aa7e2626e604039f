/**
 * @file graph_search.hpp
 * @brief Shortest paths on the C-space grid: the grid itself is the graph.
 *
 * Nodes are the free nodes of a CSpaceMap; each is joined to its free
 * 26-neighbours (alpha wrapping when the grid wraps).  The cost of a step is
 * its weighted joint-space length sqrt(sum_j (w_j dq_j)^2), held as an
 * integer number of micro-radians rounded up, so every planner sums exactly
 * the same numbers and Dijkstra, A* and Bellman-Ford agree to the unit.
 *
 * Planners (thesis ch. 7.2):
 *  - kDijkstra: Dijkstra 1959, the thesis's choice.  The open set is a ring
 *    of buckets one least step cost wide (Dial 1969, Dinitz 1978): every
 *    label in the lowest bucket is already final, so each node is settled
 *    once with its exact distance; stops when the goal's bucket is reached
 *    (the goal's label is then final).  Same costs, statuses and paths as a
 *    binary-heap Dijkstra.
 *  - kAStar: Hart, Nilsson & Raphael 1968 with the weighted empty-grid
 *    (octile) distance, alpha the short way, as heuristic; it is a norm no
 *    larger than any step's real length, so consistent with the rounded-up
 *    step costs, and the cost equals Dijkstra's.  Open set: a radix heap on f.
 *  - kBfs: breadth-first search, fewest steps (not shortest length).
 *  - kBellmanFord: Bellman-Ford relaxation in its queue-based form (Moore /
 *    SPFA): edges out of a node whose label dropped are relaxed again until
 *    no label changes; exact shortest-path costs.
 */
#pragma once

#include <cmath>
#include <cstdint>
#include <string>
#include <vector>

#include "armsim/cspace_map.hpp"
#include "armsim/eigen_types.hpp"

namespace armsim {

/** Outcome of a planning call. */
enum class PlanStatus {
    kSolved,
    kNoPath,             ///< start and goal not connected in the free space
    kStartInCollision,   ///< start configuration cannot be certified clear
    kGoalInCollision,    ///< goal (every IK solution of it) cannot be certified clear
    kGoalOutOfReach,     ///< goal position has no IK solution inside the joint ranges
    kStartOutOfReach,    ///< start position has no IK solution inside the joint ranges
    kTimeout,            ///< time or expansion limit hit first
};

/** "solved", "no_path", "start_in_collision", ... (stable, used in files). */
const char* to_string(PlanStatus s);

enum class PlannerKind { kDijkstra, kAStar, kBfs, kBellmanFord };

/** "dijkstra", "astar", "bfs", "bellman_ford". */
const char* to_string(PlannerKind k);
/** Inverse of to_string; false for an unknown name. */
bool planner_from_string(const std::string& s, PlannerKind* out);

/** Limits of one search; zero means unlimited. */
struct SearchLimits {
    double timeout_s = 0;
    uint64_t max_expansions = 0;
};

/** One search's answer. */
struct SearchResult {
    PlanStatus status = PlanStatus::kNoPath;
    std::vector<size_t> nodes;  ///< grid node indices, start first, goal last
    uint64_t cost_units = 0;    ///< path cost in integer units (see kCostUnitsPerRad)
    double cost_rad = 0;        ///< cost_units / kCostUnitsPerRad
    uint64_t expanded = 0;      ///< nodes taken off the open list / queue
    size_t peak_open = 0;       ///< largest open list / queue
    size_t touched_bytes = 0;   ///< bytes of per-node search state allocated
};

/** Integer cost units per weighted radian (micro-radians). */
constexpr double kCostUnitsPerRad = 1e6;

/**
 * Integer cost of one grid step of weighted length `len` (rad): rounded up,
 * so a Euclidean heuristic rounded down (heuristic_units) stays consistent.
 * The one definition both the 3-D and the n-D planner use.
 */
inline uint64_t step_cost_units(double len) {
    return static_cast<uint64_t>(std::ceil(len * kCostUnitsPerRad * (1 + 1e-12)));
}

/** Integer lower bound of a weighted Euclidean distance `dist` (rad): rounded down. */
inline uint64_t heuristic_units(double dist) {
    return static_cast<uint64_t>(std::floor(dist * kCostUnitsPerRad * (1 - 1e-12)));
}

/**
 * Search the free nodes of `map` from node `start` to node `goal`.
 * @param weights per-joint weights (> 0) of the step cost.
 * Status: kSolved, kNoPath, kTimeout; kStartInCollision / kGoalInCollision
 * when the start / goal node itself is not free.
 */
SearchResult search_grid(const CSpaceMap& map, size_t start, size_t goal, PlannerKind kind,
                         const JointVec& weights, const SearchLimits& limits);

/**
 * The same search on a map certified on demand: only the nodes the search
 * looks at (the start, the goal, the neighbours of expanded nodes) are
 * certified.  Every answer of the lazy map equals the full map's bit, so the
 * status, the cost and the path are those of search_grid on
 * build_cspace_map's result (tests/host_sim/test_lazy_map).  With kAStar the
 * heuristic keeps the certified region near the optimal path.
 */
SearchResult search_grid(LazyCSpaceMap& map, size_t start, size_t goal, PlannerKind kind,
                         const JointVec& weights, const SearchLimits& limits);

}  // namespace armsim
