/**
 * @file occupancy.hpp
 * @brief Grid occupancy from convex-hull obstacle pieces (hull.hpp), asked
 *        lazily by the n-D search.
 *
 * A node is blocked when it lies in O + R for some piece O, with
 * r_i = step_i / 2 + margin_i (hull.hpp): then every free node's cell is
 * farther than the margin, per axis, from every piece, and the straight step
 * to a free neighbour (which never leaves the two cells, each point of it
 * being within step/2 per axis of one end) is clear.  An object that is not
 * convex is given as several pieces, the union of their hulls.
 *
 * Each query runs a prefilter first: per axis and node coordinate, a bitset
 * of the pieces whose grown bounding box contains that coordinate; their AND
 * is the set of pieces whose grown box contains the node.  The grown box's
 * faces are among the half-spaces of O + R (the |T| = 1 normals), so the
 * prefilter drops only nodes the exact test would drop.  Survivors go to the
 * exact test:
 *  - kHalfspace: the half-spaces of O + R (grown_halfspaces), built with
 *    Qhull on a piece's first query (the "hull building" time), so pieces
 *    the search never comes near are never hulled;
 *  - kLp: first "is an input point within r of the node" (then it is in
 *    O + R), else the LP (LpHull), made on a piece's first query.
 * Both decide the same set (tests/host_sim/test_nd_hull.cpp).  kAuto takes
 * the half-spaces up to kAutoHalfspaceMaxDim and the LP above: the hull of
 * O + R needs 2^n - n - 1 Qhull calls, and in 9-D the hull of 100 random
 * points alone has about 2 x 10^5 facets and takes seconds (docs/ndof.md
 * has the measurements).  Should Qhull fail on a piece (a precision error;
 * flat point sets are refused up front), that piece falls back to the LP.
 *
 * On a wrapping axis a piece also blocks the nodes one period away: pieces
 * whose grown box reaches past either end of the axis are added again,
 * shifted by the period.
 */
#pragma once

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "armsim/ndplan/grid.hpp"
#include "armsim/ndplan/hull.hpp"
#include "armsim/ndplan/search.hpp"

namespace armsim {
namespace nd {

/** One convex piece: the hull of its points (count x dim, row-major). */
struct ConvexPiece {
    std::vector<double> points;
    int object = 0;  ///< the object (scenario obstacle) the piece belongs to
    size_t count(int dim) const { return points.size() / static_cast<size_t>(dim); }
};

enum class OccupancyMethod { kAuto, kHalfspace, kLp };
/** kAuto takes the half-spaces in dimensions up to this, the LP above. */
constexpr int kAutoHalfspaceMaxDim = 3;

/** "auto", "halfspace", "lp". */
const char* to_string(OccupancyMethod m);
/** Inverse of to_string; false for an unknown name. */
bool occupancy_from_string(const std::string& s, OccupancyMethod* out);

/** Counters of one HullOccupancy. */
struct OccupancyStats {
    size_t pieces = 0;        ///< convex pieces
    size_t entries = 0;       ///< pieces plus their wrap copies
    size_t halfspaces = 0;    ///< half-spaces held (kHalfspace)
    size_t hulled = 0;        ///< pieces whose half-spaces were built (kHalfspace)
    size_t qhull_fallbacks = 0;  ///< pieces Qhull failed on, tested by LP instead
    QhullStats qhull;         ///< Qhull calls inside the builds
    double build_s = 0;       ///< building half-spaces (wall), not part of exact_s
    double build_cpu_s = 0;   ///< the same, CPU time of the thread
    uint64_t queries = 0;     ///< nodes asked
    uint64_t candidates = 0;  ///< (node, piece) pairs that passed the prefilter
    uint64_t point_hits = 0;  ///< kLp: decided blocked by an input point within r
    uint64_t lp_solves = 0;
    uint64_t lp_failures = 0; ///< solves GLPK could not finish (counted blocked)
    uint64_t blocked = 0;     ///< nodes found blocked
    double setup_s = 0;       ///< the constructor: point checks, wrap copies, prefilter
    double exact_s = 0;       ///< time in the exact tests (the prefilter is not timed)
    size_t bytes = 0;         ///< half-spaces, prefilter and LP matrices
};

/** NdOccupancy of a set of convex pieces; see the file comment.  Not thread-safe. */
class HullOccupancy : public NdOccupancy {
public:
    /**
     * margin: dim values >= 0.  Throws std::invalid_argument naming the piece
     * ("piece 3: ...") for points that make no hull (check_hull_points), and
     * std::runtime_error when Qhull fails on one.
     */
    HullOccupancy(const NdGrid& grid, std::vector<ConvexPiece> pieces, const double* margin, OccupancyMethod method);
    ~HullOccupancy() override;

    bool blocked(const int* c) override;
    /**
     * The same decision for any C-space point x (not only nodes): x in O + R
     * for some piece (wrap copies included), with or without the prefilter.
     */
    bool blocked_point(const double* x, bool prefilter = true);

    OccupancyMethod method() const { return method_; }
    /** r = step / 2 + margin per axis. */
    const Values& growth() const { return r_; }
    const OccupancyStats& stats() const { return stats_; }
    /** Half-spaces of O + R for piece i, built now if not yet (any method). */
    const HalfSpaces& halfspaces(size_t i);

private:
    struct Entry {
        size_t piece;
        Values shift;
    };
    bool exact(size_t entry, const double* x);
    bool build(size_t piece);
    bool candidates(const double* x, const uint64_t* mask);

    NdGrid grid_;
    std::vector<ConvexPiece> pieces_;
    OccupancyMethod method_;
    Values r_{};
    std::vector<Entry> entries_;
    std::vector<Values> box_lo_, box_hi_;   // grown box per entry
    std::vector<HalfSpaces> hs_;
    std::vector<char> hs_state_;            // 0 not built, 1 built, 2 Qhull failed (use the LP)
    std::vector<std::unique_ptr<LpHull>> lp_;
    size_t words_ = 0;
    std::vector<uint64_t> table_;           // [axis][coordinate][word]
    std::vector<size_t> axis_base_;
    std::vector<uint64_t> scratch_;
    OccupancyStats stats_;
};

}  // namespace nd
}  // namespace armsim
