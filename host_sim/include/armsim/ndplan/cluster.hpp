/**
 * @file cluster.hpp
 * @brief A concave object as a union of convex pieces: its point cloud split
 *        into clusters, each hulled on its own (the thesis leaves concave
 *        objects in n-D as future work).
 */
#pragma once

#include <cstddef>
#include <vector>

namespace armsim {
namespace nd {

/**
 * Lloyd's k-means of k points (k x dim, row-major) into at most `clusters`
 * groups, deterministic: the first centre is point 0, each next one the
 * point farthest from the centres so far (lowest index on ties); then
 * assignment to the nearest centre (lowest index on ties) and centre update
 * until no point changes cluster (at most 100 rounds).  Returns the non-empty
 * clusters' points in centre order.  Throws std::invalid_argument for
 * clusters < 1 or more clusters than points.
 */
std::vector<std::vector<double>> split_into_clusters(const double* pts, size_t k, int dim, int clusters);

}  // namespace nd
}  // namespace armsim
