/**
 * @file plan.hpp
 * @brief One n-D plan from a scenario: build the occupancy (hulls), map
 *        start and goal to their nodes, search, and time each part.
 */
#pragma once

#include <vector>

#include "armsim/ndplan/occupancy.hpp"
#include "armsim/ndplan/scenario.hpp"
#include "armsim/ndplan/search.hpp"

namespace armsim {
namespace nd {

struct NdPlanResult {
    PlanStatus status = PlanStatus::kNoPath;
    /** Solved: the start, every grid node, the goal (start / goal left out
     *  where they are their node).  The start lies in its node's cell and so
     *  does its join to the node; the same holds at the goal. */
    std::vector<Values> path;
    uint64_t cost_units = 0;   ///< grid path cost (node to node), integer units
    double cost = 0;           ///< cost_units / kCostUnitsPerRad
    NdSearchResult search;
    OccupancyStats occupancy;
    OccupancyMethod method = OccupancyMethod::kAuto;  ///< the exact test used (never kAuto)
    // Wall times (s).
    double hull_s = 0;         ///< the occupancy's setup (checks, prefilter) and its Qhull builds
    double occupancy_s = 0;    ///< exact occupancy tests during the search
    double search_s = 0;       ///< the search without its exact occupancy tests
    double total_s = 0;
    // CPU times of the calling thread (s): on a shared machine the wall
    // times above grow with the load, these much less.
    double hull_cpu_s = 0;     ///< the occupancy's setup and Qhull builds
    double search_cpu_s = 0;   ///< the search with its exact occupancy tests
};

/**
 * Plan the scenario.  Status kStartOutOfReach / kGoalOutOfReach when the
 * start / goal is more than half a step beyond the last node of an axis,
 * otherwise the search's status.  Throws what HullOccupancy throws.
 */
NdPlanResult plan_nd(const NdScenario& sc);

}  // namespace nd
}  // namespace armsim
