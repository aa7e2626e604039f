/**
 * @file search.hpp
 * @brief Dijkstra and A* on the implicit n-D grid with lazy occupancy.
 *
 * The graph is the grid of grid.hpp: nodes are the free nodes, joined by the
 * steps of make_directions.  Nothing is tested in advance: a node's
 * occupancy is asked of the NdOccupancy the first time the search reaches it
 * (as the start, the goal, or a neighbour of a settled node), and the answer
 * is kept with the node's label, so no node is ever tested twice and nodes
 * the search never reaches are never tested.
 *
 *  - kDijkstra: Dijkstra 1959 (the thesis's planner) with a binary heap;
 *    stops when the goal is settled.
 *  - kAStar: Hart, Nilsson & Raphael 1968 with the weighted Euclidean
 *    distance (wrapping axes the short way), rounded down
 *    (heuristic_units), as heuristic.  It is consistent with the rounded-up
 *    step costs, so A* settles each node once and its cost equals Dijkstra's.
 * Ties on f go to the larger g, then to the smaller node index, so a search
 * is deterministic.  Costs, units and statuses are those of the 3-D planner
 * (graph_search.hpp): on the same occupancy and weights both find the same
 * optimal cost (tests/host_sim/test_nd_search.cpp).
 *
 * Node state lives in one flat array over the grid when the grid has at
 * most flat_store_max_nodes nodes (mapped anonymously: the kernel supplies
 * zero pages on first touch, so only the pages the search sees cost memory),
 * and in a hash map keyed by node index otherwise (a 9-D grid of 101 nodes
 * per axis has 10^18 nodes; a search touches a few million of them).
 */
#pragma once

#include <cstddef>
#include <cstdint>
#include <vector>

#include "armsim/graph_search.hpp"
#include "armsim/ndplan/grid.hpp"

namespace armsim {
namespace nd {

/** Occupancy of grid nodes, asked lazily by the search. */
class NdOccupancy {
public:
    virtual ~NdOccupancy() = default;
    /** True when node c (dim integer coordinates) is blocked. */
    virtual bool blocked(const int* c) = 0;
};

struct NdSearchOptions {
    PlannerKind planner = PlannerKind::kAStar;  ///< kDijkstra or kAStar
    Values weights = {1, 1, 1, 1, 1, 1, 1, 1, 1};  ///< per-axis step-cost weights (> 0)
    int max_axes = 0;                   ///< steps change at most this many axes; 0 = dim (full 3^n - 1)
    SearchLimits limits;                ///< time / settled-node limits (0 = none)
    uint64_t flat_store_max_nodes = uint64_t{1} << 25;  ///< larger grids keep node state in a hash map
};

struct NdSearchResult {
    PlanStatus status = PlanStatus::kNoPath;
    std::vector<Coords> nodes;    ///< start first, goal last (when solved)
    uint64_t cost_units = 0;      ///< path cost, integer units (step_cost_units)
    double cost = 0;              ///< cost_units / kCostUnitsPerRad (C-space units)
    uint64_t settled = 0;         ///< nodes taken off the open list as final
    uint64_t generated = 0;       ///< steps looked at out of settled nodes (on the grid)
    uint64_t reached = 0;         ///< distinct nodes given state (= occupancy tests)
    uint64_t blocked_nodes = 0;   ///< reached nodes the occupancy reported blocked
    size_t peak_open = 0;         ///< largest open list (heap entries, stale ones included)
    size_t state_bytes = 0;       ///< bytes of node state and open list
    size_t directions = 0;        ///< steps in the neighbourhood
    bool flat_store = false;      ///< node state in a flat array (else a hash map)
    double search_s = 0;          ///< wall time of the search, occupancy tests included
};

/**
 * Shortest path from node start to node goal (dim coordinates each, inside
 * the grid).  Status kSolved, kNoPath, kTimeout, or kStartInCollision /
 * kGoalInCollision when the start / goal node is blocked (start tested
 * first).  Throws std::invalid_argument for a planner other than Dijkstra or
 * A*, a bad weight or max_axes, or a start / goal off the grid.
 */
NdSearchResult nd_search(const NdGrid& grid, NdOccupancy& occ, const int* start, const int* goal,
                         const NdSearchOptions& opt);

}  // namespace nd
}  // namespace armsim
