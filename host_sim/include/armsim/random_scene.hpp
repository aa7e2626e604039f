/**
 * @file random_scene.hpp
 * @brief Seeded random sphere scenes, for campaigns that check the arm on
 *        scenes nobody tuned it for (issue 11: the certified tube).
 *
 * A scene is a complete scenario document (docs/scenarios.md), so it goes
 * through the same loader, planner and SIL runner as a shipped file, and
 * can be written out and run by any build (tools/apps/arm_scenes.cpp).
 * The same seed gives the same document on every machine: the numbers
 * come from splitmix64 and are rounded to 1 mm / 0.1 deg, not from a
 * library distribution.
 */
#pragma once

#include <cstdint>

#include <nlohmann/json.hpp>

namespace armsim {

/**
 * Scene number `seed`: 1-6 spheres (radius 0.05-0.20 m, centres 0.30-0.80 m
 * from the base axis, any azimuth, z -0.10..0.70 m), start and goal joint
 * angles drawn uniformly (alpha -180..180, sigma 0..150, eta -150..120 deg),
 * the default margin (e_ss 2 deg), 2 deg grid, SIL at 2 deg tolerance with
 * low-pass shaping.  Nothing checks that start and goal are free or
 * connected: the planner's status says so (start_in_collision, no_path, ...).
 */
nlohmann::json random_sphere_scene(uint64_t seed);

}  // namespace armsim
