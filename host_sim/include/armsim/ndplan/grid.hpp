/**
 * @file grid.hpp
 * @brief The implicit n-dimensional C-space grid (n = 2..9) and its steps.
 *
 * The grid is never stored: a node is a vector of integer coordinates
 * c[0..n-1], its value on axis i is lo[i] + c[i] * step[i], and its index is
 * the mixed-radix number sum c[i] * stride[i] (axis 0 most significant, the
 * order of the 3-D JointGrid).  Node counts follow the 3-D grid: a wrapping
 * axis has (hi - lo) / step nodes and no node at hi (node count-1
 * neighbours node 0); any other axis has floor((hi - lo) / step) + 1 nodes,
 * both ends included when hi falls on a node.
 *
 * Steps join a node to node + d for d in {-1, 0, 1}^n, d != 0, with at most
 * max_axes non-zero components: max_axes = n is the full 3^n - 1
 * neighbourhood (26 in 3-D, 19,682 in 9-D), max_axes = 1 the 2n axis steps.
 * A step's cost is its weighted length sqrt(sum_i (w_i step_i d_i)^2) as an
 * integer number of micro-units rounded up (step_cost_units of
 * graph_search.hpp, the 3-D planner's own numbers), so every search sums
 * exactly the same integers.
 */
#pragma once

#include <array>
#include <cstdint>
#include <vector>

namespace armsim {
namespace nd {

constexpr int kMinDim = 2;
constexpr int kMaxDim = 9;

/** Integer node coordinates (only the first dim entries are used). */
using Coords = std::array<int, kMaxDim>;
/** A C-space point (only the first dim entries are used). */
using Values = std::array<double, kMaxDim>;

/** Regular grid over a box; see the file comment. */
struct NdGrid {
    int dim = 0;
    Values lo{};                        ///< value of node 0 on each axis
    Values step{};                      ///< node spacing on each axis (> 0)
    std::array<int, kMaxDim> count{};   ///< nodes on each axis
    std::array<bool, kMaxDim> wrap{};   ///< axis i wraps (node count-1 neighbours node 0)
    std::array<uint64_t, kMaxDim> stride{};
    uint64_t total = 0;                 ///< number of nodes, product of count

    /**
     * Grid over [lo, hi] per axis.  Throws std::invalid_argument, naming the
     * axis and the numbers, for dim outside 2..9, a non-finite or empty
     * range, a step <= 0 or larger than the range, a wrapping range that is
     * not a whole number of steps (or fewer than 3 of them), or more than
     * 2^62 nodes.
     */
    static NdGrid make(int dim, const double* lo, const double* hi, const double* step, const bool* wrap);

    uint64_t index(const int* c) const {
        uint64_t i = 0;
        for (int a = 0; a < dim; ++a) i += static_cast<uint64_t>(c[a]) * stride[a];
        return i;
    }
    void coords(uint64_t idx, int* c) const {
        for (int a = 0; a < dim; ++a) {
            c[a] = static_cast<int>(idx / stride[a]);
            idx -= static_cast<uint64_t>(c[a]) * stride[a];
        }
    }
    double value(int axis, int c) const { return lo[axis] + c * step[axis]; }
    /** Node values of coordinates c. */
    Values values(const int* c) const;
    /**
     * Coordinates of the node nearest to x (a wrapping axis compared the
     * short way).  @return false when x is more than half a step outside the
     * grid on a non-wrapping axis.
     */
    bool nearest(const double* x, int* c) const;
};

/** One step of the neighbourhood. */
struct Direction {
    std::array<int8_t, kMaxDim> d{};  ///< -1, 0 or +1 per axis
    uint64_t cost = 0;                ///< integer cost units (step_cost_units)
    int64_t delta = 0;                ///< index change when no axis wraps or leaves the grid
};

/**
 * The steps of the grid with at most max_axes non-zero components
 * (1 <= max_axes <= dim), in the order of nested loops over d[0], d[1], ...
 * each from -1 to +1.  weights: dim per-axis weights (> 0).
 * Throws std::invalid_argument for max_axes or a weight out of range.
 */
std::vector<Direction> make_directions(const NdGrid& g, const double* weights, int max_axes);

/** sum_{j=1..max_axes} C(dim, j) 2^j: the number of steps make_directions returns. */
uint64_t direction_count(int dim, int max_axes);

}  // namespace nd
}  // namespace armsim
