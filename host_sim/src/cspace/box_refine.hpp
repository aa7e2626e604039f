/**
 * @file box_refine.hpp
 * @brief Split-and-retry of a box certificate over one or two joints
 *        (private to host_sim/src/cspace: the certifier and the map builder).
 */
#pragma once

namespace armsim {
namespace cspace {

/**
 * ok(c, h) for the interval c +- h; when it fails, both halves, recursively,
 * up to `depth` splits.  True only when every piece is certified.
 */
template <class F>
bool refine1(const F& ok, double c, double h, int depth) {
    if (ok(c, h)) return true;
    if (depth <= 0) return false;
    return refine1(ok, c - 0.5 * h, 0.5 * h, depth - 1) && refine1(ok, c + 0.5 * h, 0.5 * h, depth - 1);
}
/** refine1() over the box (c0 +- h0) x (c1 +- h1), split into 4. */
template <class F>
bool refine2(const F& ok, double c0, double c1, double h0, double h1, int depth) {
    if (ok(c0, c1, h0, h1)) return true;
    if (depth <= 0) return false;
    for (int k = 0; k < 4; ++k)
        if (!refine2(ok, c0 + ((k & 1) ? 0.5 : -0.5) * h0, c1 + ((k & 2) ? 0.5 : -0.5) * h1, 0.5 * h0,
                     0.5 * h1, depth - 1))
            return false;
    return true;
}

/**
 * True when ok(c, h) holds on every box refine1() could test (the interval
 * and all its halves down to `depth` splits): then an obstacle set that
 * differs by shapes passing these tests gets the same refine1() answer.
 */
template <class F>
bool every1(const F& ok, double c, double h, int depth) {
    if (!ok(c, h)) return false;
    if (depth <= 0) return true;
    return every1(ok, c - 0.5 * h, 0.5 * h, depth - 1) && every1(ok, c + 0.5 * h, 0.5 * h, depth - 1);
}
/** every1() over the boxes refine2() could test. */
template <class F>
bool every2(const F& ok, double c0, double c1, double h0, double h1, int depth) {
    if (!ok(c0, c1, h0, h1)) return false;
    if (depth <= 0) return true;
    for (int k = 0; k < 4; ++k)
        if (!every2(ok, c0 + ((k & 1) ? 0.5 : -0.5) * h0, c1 + ((k & 2) ? 0.5 : -0.5) * h1, 0.5 * h0,
                    0.5 * h1, depth - 1))
            return false;
    return true;
}

}  // namespace cspace
}  // namespace armsim
