/**
 * @file hull.hpp
 * @brief Convex hulls of point sets in 2..9 dimensions (Qhull, reentrant
 *        libqhull_r) as half-spaces, their growth by a box, and an LP test
 *        of the same set (GLPK) for dimensions where the hull is too big.
 *
 * Growth.  An obstacle piece is the hull O = conv(P) of its points.  Grown by
 * the box R = [-r_1, r_1] x ... x [-r_n, r_n] it is the Minkowski sum
 *     O + R = conv{ p + v : p in P, v a corner of R },
 * i.e. the hull of the point set with every point replaced by the 2^n
 * corners of a box around it.  A point x lies in O + R exactly when the box
 * x + R meets O.  With r = half the grid step plus a margin m this is the
 * certificate of the n-D grid: a node outside every O + R has its whole cell
 * (node +- step/2) farther than m, per axis, from every obstacle.
 *
 * Half-spaces of O + R without hulling 2^n |P| points: every facet normal u
 * of O + R is zero on some set Z of the axes whose r > 0 (the face of R in
 * direction u spans exactly those axes), and its restriction to the other
 * axes T is a facet normal of the projection of O onto T.  So the facet
 * normals of the projections of P onto every such T (Qhull in |T|
 * dimensions; |T| = 1 is the interval of P on that axis) are all the
 * normals O + R needs, and
 *     O + R = { x : u . x <= h_P(u) + sum_i |u_i| r_i  for each such u },
 * with h_P(u) = max_p u . p the support value of the points.  The offsets
 * are computed from the points, not taken from Qhull, so every half-space
 * contains O + R whatever Qhull's rounding: Qhull supplies directions only.
 * The tests compare this with Qhull run on the grown point set itself and
 * with the LP.
 *
 * LP.  x is in O + R exactly when some lambda >= 0 with sum lambda = 1 has
 * |sum_j lambda_j p_j - x_i| <= r_i on every axis: one feasibility problem
 * with |P| columns and n + 1 rows, no hull at all.
 */
#pragma once

#include <cstddef>
#include <cstdint>
#include <memory>
#include <vector>

namespace armsim {
namespace nd {

/** Half-spaces a_k . x <= b_k, a_k of unit length (dim entries each). */
struct HalfSpaces {
    int dim = 0;
    std::vector<double> a;  ///< size() * dim, row-major
    std::vector<double> b;
    size_t size() const { return b.size(); }
    /** All a_k . x <= b_k. */
    bool contains(const double* x) const;
    /** max_k (a_k . x - b_k): > 0 outside (then a lower bound of the
     *  Euclidean distance to the set), <= 0 inside. */
    double excess(const double* x) const;
};

/** Qhull work done (hull calls, facets they returned, wall time). */
struct QhullStats {
    size_t hulls = 0;
    size_t facets = 0;
    double seconds = 0;
};

/**
 * Throws std::invalid_argument saying why `k` points (k x dim, row-major)
 * cannot make a hull in dim dimensions: fewer than dim + 1 points, a
 * coordinate that is not finite, or points that span fewer than dim
 * dimensions (all in one plane or line: the smallest singular value of the
 * centred points is below 1e-9 of the largest).
 */
void check_hull_points(const double* pts, size_t k, int dim);

/**
 * The facets of conv(P) from Qhull (dim >= 2), offsets recomputed as the
 * support values of the points.  Throws std::invalid_argument for bad points
 * (check_hull_points) and std::runtime_error carrying Qhull's message when
 * Qhull fails.
 */
HalfSpaces hull_halfspaces(const double* pts, size_t k, int dim, QhullStats* stats = nullptr);

/**
 * Half-spaces of conv(P) + R, r (dim entries, >= 0) the box half-widths; see
 * the file comment.  With r = 0 this is hull_halfspaces.
 */
HalfSpaces grown_halfspaces(const double* pts, size_t k, int dim, const double* r, QhullStats* stats = nullptr);

/**
 * Membership in conv(P) + R by linear programming (GLPK dual simplex, the
 * basis kept from one query to the next).  Not thread-safe: one object per
 * thread.  A solve GLPK cannot finish counts as inside (blocked, the safe
 * answer) and is counted in failures().
 */
class LpHull {
public:
    /** Points as for check_hull_points (not checked here). */
    LpHull(const double* pts, size_t k, int dim);
    ~LpHull();
    LpHull(const LpHull&) = delete;
    LpHull& operator=(const LpHull&) = delete;

    /** x (dim) within r (dim, >= 0) per axis of conv(P). */
    bool contains(const double* x, const double* r);
    uint64_t solves() const { return solves_; }
    uint64_t failures() const { return failures_; }

private:
    struct Impl;
    std::unique_ptr<Impl> impl_;
    uint64_t solves_ = 0, failures_ = 0;
};

}  // namespace nd
}  // namespace armsim
