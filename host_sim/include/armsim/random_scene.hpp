/**
 * @file random_scene.hpp
 * @brief Seeded random scenes: obstacles, and a start and a goal drawn clear.
 *
 * One generator for every user of random scenes (the planner benchmark
 * against OMPL, the Monte-Carlo campaign, the random tube checks), so that
 * "scene 17 of seed 7" names the same scene everywhere.
 *
 * A scene is produced as a scenario *document* (the JSON of
 * docs/scenarios.md), not as a Scenario: callers pass it through
 * scenario_from_json(), so a generated scene is validated exactly like a
 * file and can be written out and re-run with `arm_sil`.
 *
 * Determinism: scene i of seed s depends on (s, i) only -- not on how many
 * scenes were made before it, on the thread or on the MPI rank -- and the
 * random numbers come from std::mt19937_64 turned into doubles by bit
 * arithmetic (std::uniform_real_distribution is not the same on every
 * standard library), so the same (s, i) gives the same bytes on every
 * machine.
 */
#pragma once

#include <cstdint>
#include <string>

#include <nlohmann/json.hpp>

namespace armsim {

/** What a random scene holds; the defaults are the planner benchmark's scenes. */
struct RandomSceneOptions {
    int spheres_min = 1;              ///< number of spheres, drawn in [min, max]
    int spheres_max = 6;
    double sphere_radius_min_m = 0.05;  ///< radius drawn in [min, max]
    double sphere_radius_max_m = 0.25;
    int boxes_min = 0;                ///< number of axis-aligned boxes, drawn in [min, max]
    int boxes_max = 0;
    double box_edge_min_m = 0.05;     ///< each edge drawn in [min, max]
    double box_edge_max_m = 0.30;
    int cloud_points = 0;             ///< points of one point-cloud obstacle (0: none)
    double cloud_radius_m = 0.08;     ///< the cloud fills a ball of this radius
    /// Obstacle centres are drawn in a shell around the base: horizontal
    /// distance in [reach_min_m, reach_max_m], height in [z_min_m, z_max_m].
    double reach_min_m = 0.25;
    double reach_max_m = 0.85;
    double z_min_m = -0.30;
    double z_max_m = 0.70;
    double spacing_deg = 2.0;         ///< the planner's grid
    double e_ss_deg = 2.0;            ///< tracking tolerance in the margin (and sil.tolerance_deg)
    /// Start and goal: the whole arm keeps at least this clearance (m) from
    /// every obstacle, and the two are at least min_separation_deg apart
    /// (largest joint difference, alpha the short way).
    double endpoint_clearance_m = 0.03;
    double min_separation_deg = 30.0;
    int endpoint_attempts = 2000;     ///< draws per endpoint before the scene is given up
    double timeout_s = 60.0;          ///< sil.timeout_s
};

/**
 * Validate options.
 * @throws std::invalid_argument naming the field, e.g.
 *   "spheres_max: must be >= spheres_min (1), got 0".
 */
void validate(const RandomSceneOptions& opt);

/**
 * Scene @p index of @p seed as a scenario document named "random_<seed>_<index>".
 * Obstacles never contain the base (the column at the origin); the start
 * and goal are joint-space endpoints inside the default joint ranges whose
 * configurations keep endpoint_clearance_m from every obstacle (checked with
 * the independent collision checker).
 * @throws std::runtime_error if no clear start/goal pair was found within
 *         endpoint_attempts draws (the message names seed and index).
 */
nlohmann::json random_scene(uint64_t seed, uint64_t index, const RandomSceneOptions& opt = {});

}  // namespace armsim
