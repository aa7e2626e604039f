/**
 * @file map_rules.hpp
 * @brief The certified map's decision for one node, in pieces shared by the
 *        full builder (map_builder.cpp) and the lazy map (lazy_map.cpp), so
 *        that both set exactly the same bits (private to host_sim/src/cspace).
 *
 * A node is free when link 1 (its alpha), links 1+2 (its alpha, sigma) and
 * the self-collision test (its sigma, eta) pass on their cell grown by the
 * margin, and when the link-3 test of the coarse-to-fine block tree decides
 * it free: blocks of `block` nodes per axis, aligned at multiples of it, are
 * tested as one box; certified -> every cell free, all-violating -> every
 * cell blocked, undecided -> split into 8 at the midpoints, a single cell
 * being decided by link3_ok with refinement.  Each child is tested only
 * against the spheres its parent kept.
 */
#pragma once

#include <algorithm>

#include "armsim/cspace_map.hpp"
#include "box_refine.hpp"

namespace armsim {
namespace cspace {

/** The fixed numbers of one map's certificate. */
struct CellRules {
    const ClearanceCertifier& cert;
    const JointGrid& g;
    double h = 0;     ///< half a cell (rad)
    double tube = 0;  ///< joint-space margin (rad)
    int depth = 0;    ///< refinement depth
    int block = 16;   ///< top block edge (nodes)

    CellRules(const ClearanceCertifier& c, const JointGrid& grid, const MapOptions& opt)
        : cert(c), g(grid), h(0.5 * grid.spacing), tube(opt.clearance.margin.joint_rad()),
          depth(std::max(0, opt.clearance.refine_depth)), block(std::max(1, opt.block)) {}

    double grown() const { return h + tube; }
    bool link1(int a) const {
        return refine1([&](double c, double hh) { return cert.link1_ok(c, hh); }, g.node(a, 0, 0)[0], grown(),
                       depth);
    }
    bool link2(int a, int s) const {
        return refine2([&](double c0, double c1, double h0, double h1) { return cert.link2_ok(c0, c1, h0, h1); },
                       g.node(a, 0, 0)[0], g.lo[1] + s * g.spacing, grown(), grown(), depth);
    }
    bool self(int s, int e) const {
        return refine2([&](double c0, double c1, double h0, double h1) { return cert.self_ok(c0, c1, h0, h1); },
                       g.lo[1] + s * g.spacing, g.lo[2] + e * g.spacing, grown(), grown(), depth);
    }
    /// The same boxes, every one of them passing (every1/every2): with `cert`
    /// certifying only the shapes two obstacle sets differ by, true means
    /// link1(a) / link2(a, s) has the same answer for both sets.
    bool link1_everywhere(int a) const {
        return every1([&](double c, double hh) { return cert.link1_ok(c, hh); }, g.node(a, 0, 0)[0], grown(),
                      depth);
    }
    bool link2_everywhere(int a, int s) const {
        return every2([&](double c0, double c1, double h0, double h1) { return cert.link2_ok(c0, c1, h0, h1); },
                      g.node(a, 0, 0)[0], g.lo[1] + s * g.spacing, grown(), grown(), depth);
    }
};

/** An index block, inclusive ranges per axis. */
struct IndexBlock {
    int lo[3], hi[3];
    bool leaf() const { return lo[0] == hi[0] && lo[1] == hi[1] && lo[2] == hi[2]; }
    bool empty() const { return lo[0] > hi[0] || lo[1] > hi[1] || lo[2] > hi[2]; }
};

/** The top block holding node c. */
inline IndexBlock top_block(const CellRules& R, const int* c) {
    IndexBlock b;
    for (int j = 0; j < 3; ++j) {
        b.lo[j] = c[j] / R.block * R.block;
        b.hi[j] = std::min(R.g.n[j], b.lo[j] + R.block) - 1;
    }
    return b;
}

/** The box (centre, half-widths grown by half a cell and the margin) a block is tested as. */
inline void block_box(const CellRules& R, const IndexBlock& b, JointVec* c, JointVec* hw) {
    for (int j = 0; j < 3; ++j) {
        (*c)[j] = R.g.lo[j] + 0.5 * (b.lo[j] + b.hi[j]) * R.g.spacing;
        (*hw)[j] = 0.5 * (b.hi[j] - b.lo[j]) * R.g.spacing + R.h + R.tube;
    }
}

/** Child k (0..7) of a block: bit j set = the upper half on axis j; may be empty. */
inline IndexBlock child_block(const IndexBlock& b, int k) {
    IndexBlock r;
    for (int j = 0; j < 3; ++j) {
        const int m = (b.lo[j] + b.hi[j]) / 2;
        const bool up = (k >> j) & 1;
        r.lo[j] = up ? m + 1 : b.lo[j];
        r.hi[j] = up ? b.hi[j] : m;
    }
    return r;
}

/** The child of b that holds node c. */
inline int child_holding(const IndexBlock& b, const int* c) {
    int k = 0;
    for (int j = 0; j < 3; ++j)
        if (c[j] > (b.lo[j] + b.hi[j]) / 2) k |= 1 << j;
    return k;
}

}  // namespace cspace
}  // namespace armsim
