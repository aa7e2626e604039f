/**
 * @file lidar.hpp
 * @brief Simulated ideal LIDAR: points on obstacle surfaces at a set spacing.
 *
 * Stands in for the sensor of thesis section 6.1.1: an ideal scanner that
 * sees the whole surface of every obstacle (no occlusion, no dynamics) and
 * returns points about 3 mm apart, the thesis's figure for 0.09-0.36 deg
 * angular resolution at the arm's 0.96 m reach.  Optional Gaussian range
 * noise models the sensor's accuracy (thesis: 1.3e-5 m at full reach).
 *
 * Sampling, per shape (all deterministic; the seed drives only the noise):
 *  - sphere: a Fibonacci (golden-angle) lattice of
 *    N = round(area / (sqrt(3)/2 spacing^2)) points, so that the lattice is
 *    locally close to hexagonal with neighbours about `spacing` apart;
 *  - box: a square grid on each face with step <= spacing that includes the
 *    edges and corners, each edge and corner point emitted once;
 *  - mesh: every distinct vertex once, every distinct edge sampled at step
 *    <= spacing once, and each triangle's interior on a barycentric grid
 *    whose step along the longest edge is <= spacing;
 *  - point cloud (ObstacleSet::points): copied unchanged (already returns).
 * Output order: spheres, boxes, meshes, points, each in input order.
 */
#pragma once

#include <cstdint>
#include <vector>

#include "armsim/eigen_types.hpp"
#include "armsim/obstacles.hpp"

namespace armsim {

/** Default point spacing (m), thesis section 6.1.1. */
constexpr double kLidarDefaultSpacingM = 0.003;
/** The thesis's range accuracy at full reach (m), for callers that want noise. */
constexpr double kLidarThesisAccuracyM = 1.3e-5;

/** How to sample. */
struct LidarOptions {
    double spacing_m = kLidarDefaultSpacingM;  ///< target distance between neighbours (> 0)
    /// Standard deviation (m) of Gaussian noise added along the ray from
    /// `sensor` to each point; 0 = ideal.  Point-cloud input is not noised.
    double range_noise_sd_m = 0.0;
    Vec3 sensor{0.0, 0.0, 0.0};  ///< sensor position for the noise direction (m)
    std::uint64_t seed = 1;      ///< seeds std::mt19937_64 for the noise
};

/**
 * Sample every surface of `obs` (see the file comment).
 * @throws std::invalid_argument if spacing is not finite and > 0, the noise
 *         s.d. is negative or not finite, or a shape would need more than
 *         50 million points (a guard against a unit mistake such as mm).
 */
std::vector<Vec3> lidar_sample(const ObstacleSet& obs, const LidarOptions& opt);

/** Ideal LIDAR (no noise) at `spacing_m`; same as the options form with that
 *  spacing and seed.  The seed is accepted for symmetry and unused without noise. */
std::vector<Vec3> lidar_sample(const ObstacleSet& obs, double spacing_m = kLidarDefaultSpacingM,
                               std::uint64_t seed = 1);

}  // namespace armsim
