/**
 * @file scenario.hpp
 * @brief n-D planning scenarios (JSON) and the generator of thesis Table B-3.
 *
 * A scenario file (docs/ndof.md has the full format):
 *
 *     { "dimension": 4, "lo": 0, "hi": 100, "step": 1,
 *       "start": [0, 0, 0, 0], "goal": [100, 100, 100, 100],
 *       "planner": "astar", "occupancy": "auto", "margin": 0,
 *       "obstacles": [ {"points": [[...], ...]},
 *                      {"pieces": [[[...], ...], [[...], ...]]},
 *                      {"cloud": [[...], ...], "clusters": 4} ],
 *       "generator": {"objects": 100, "points": 100, "spread": 3, "seed": 1} }
 *
 * "lo", "hi", "step", "margin", "weights" are a number (every axis) or an
 * array of `dimension` numbers, "wrap" a boolean or an array of them.  An
 * obstacle is one convex piece (the hull of "points"), a union of convex
 * pieces ("pieces"), or a point cloud split into "clusters" pieces
 * (cluster.hpp).  Every error names the file and the field:
 * "FILE: obstacles[2].points[7][1]: expected a finite number, got null".
 *
 * Table B-3 (thesis Appendix B): `objects` objects of `points` points each;
 * an object's centre is uniform in [lo + spread/2, hi - spread/2] per axis
 * and its points uniform within spread/2 of the centre per axis.  An object
 * whose points' bounding box, grown by r (step/2 + margin), holds the start
 * or the goal is drawn again, so that neither is blocked.  The random
 * numbers are mt19937_64(seed) outputs, top 53 bits scaled to [0, 1): the
 * same seed gives the same objects on every platform.
 */
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "armsim/ndplan/grid.hpp"
#include "armsim/ndplan/occupancy.hpp"
#include "armsim/ndplan/search.hpp"

namespace armsim {
namespace nd {

/** Parameters of the Table B-3 generator (defaults: the thesis's values). */
struct TableB3Spec {
    int objects = 100;
    int points = 100;
    double spread = 3;
    uint64_t seed = 1;
};

/**
 * Table B-3 objects over the grid's box [lo, hi] (one piece each, object
 * numbers first_object, first_object + 1, ...); see the file comment.
 * Throws std::invalid_argument when the spread exceeds an axis range or an
 * object cannot be placed clear of start and goal in 10,000 draws.
 */
std::vector<ConvexPiece> table_b3_obstacles(const NdGrid& grid, const Values& hi, const TableB3Spec& spec,
                                            const Values& growth, const Values& start, const Values& goal,
                                            int first_object = 0);

struct NdScenario {
    std::string name;
    NdGrid grid;
    Values hi{};                  ///< upper end of each axis range
    Values margin{};              ///< per axis, >= 0
    NdSearchOptions search;       ///< planner, weights, max_axes, limits
    OccupancyMethod occupancy = OccupancyMethod::kAuto;
    Values start{}, goal{};
    std::vector<ConvexPiece> pieces;
    int objects = 0;              ///< obstacles (explicit and generated)
    bool generated = false;       ///< has a "generator"
    TableB3Spec generator;
};

/** r = step / 2 + margin per axis (the growth of every piece). */
Values scenario_growth(const NdScenario& sc);

/**
 * Parse and validate a scenario; `file` names it in errors, which are
 * std::runtime_error("FILE: FIELD: reason").  seed_override (when not null)
 * replaces the generator's seed.
 */
NdScenario nd_scenario_from_json(const nlohmann::json& doc, const std::string& file,
                                 const uint64_t* seed_override = nullptr);

/** Read, parse and validate a scenario file (same errors, plus unreadable file / invalid JSON). */
NdScenario load_nd_scenario(const std::string& path, const uint64_t* seed_override = nullptr);

}  // namespace nd
}  // namespace armsim
