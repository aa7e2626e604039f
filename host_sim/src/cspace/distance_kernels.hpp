/**
 * @file distance_kernels.hpp
 * @brief The C-space certifier's own segment distances to obstacle shapes
 *        (private to host_sim/src/cspace).
 *
 * Deliberately a second implementation, with other algorithms, of what
 * geometry.hpp computes for collision_check: the map's certificate and the
 * independent check of executed motion must not share a bug.
 * tests/host_sim/test_cspace_distance.cpp pins the two against each other on
 * seeded random and degenerate cases.
 *
 * Exact up to rounding, like geometry.hpp, except where a function says it is
 * conservative.  Inline: they sit in the certifier's innermost loops.
 */
#pragma once

#include <algorithm>
#include <cmath>
#include <limits>
#include <utility>

#include "armsim/eigen_types.hpp"

namespace armsim {
namespace cspace {

/** Squared distance from segment [a, b] to point p (a when a == b). */
inline double seg_point_d2(const Vec3& a, const Vec3& b, const Vec3& p) {
    const Vec3 d = b - a;
    const double dd = d.squaredNorm();
    double t = dd > 0 ? (p - a).dot(d) / dd : 0.0;
    t = std::clamp(t, 0.0, 1.0);
    return (a + t * d - p).squaredNorm();
}

/**
 * Distance between segments [p1, q1] and [p2, q2], always that of a real pair
 * of points (never below the true distance).  Not exact for nearly parallel
 * pairs: up to sqrt(eps) (|d1| + |d2|) too large (3e-8 m for 1 m segments),
 * and up to the segments' length once |d1|^2 |d2|^2 < 1e-18 (pairs shorter
 * than about 30 um are taken as parallel).  Measured in test_cspace_distance.
 */
// Closest distance between segments ab and cd (Ericson, Real-Time Collision
// Detection 5.1.9), clamped parameters.
inline double seg_seg_dist(const Vec3& p1, const Vec3& q1, const Vec3& p2, const Vec3& q2) {
    const Vec3 d1 = q1 - p1, d2 = q2 - p2, r = p1 - p2;
    const double a = d1.squaredNorm(), e = d2.squaredNorm(), f = d2.dot(r);
    double s, t;
    if (a <= 1e-18 && e <= 1e-18) return r.norm();
    if (a <= 1e-18) {
        s = 0;
        t = std::clamp(f / e, 0.0, 1.0);
    } else {
        const double c = d1.dot(r);
        if (e <= 1e-18) {
            t = 0;
            s = std::clamp(-c / a, 0.0, 1.0);
        } else {
            const double b = d1.dot(d2), den = a * e - b * b;
            s = den > 1e-18 ? std::clamp((b * f - c * e) / den, 0.0, 1.0) : 0.0;
            t = (b * s + f) / e;
            if (t < 0) {
                t = 0;
                s = std::clamp(-c / a, 0.0, 1.0);
            } else if (t > 1) {
                t = 1;
                s = std::clamp((b - c) / a, 0.0, 1.0);
            }
        }
    }
    return (p1 + s * d1 - (p2 + t * d2)).norm();
}

/** Squared distance from segment [a, b] to the solid box [lo, hi]; *t_at
 *  (if given) receives the segment parameter of the closest point. */
// Exact squared distance from segment ab to the box [lo, hi].  The squared
// distance is a convex piecewise quadratic in the segment parameter with
// breakpoints where a coordinate crosses a face plane; minimise each piece.
inline double seg_aabb_d2(const Vec3& a, const Vec3& b, const Vec3& lo, const Vec3& hi, double* t_at) {
    const Vec3 d = b - a;
    double ts[8];
    int nt = 0;
    ts[nt++] = 0.0;
    for (int i = 0; i < 3; ++i) {
        if (d[i] == 0) continue;
        const double t0 = (lo[i] - a[i]) / d[i], t1 = (hi[i] - a[i]) / d[i];
        if (t0 > 0 && t0 < 1) ts[nt++] = t0;
        if (t1 > 0 && t1 < 1) ts[nt++] = t1;
    }
    ts[nt++] = 1.0;
    for (int i = 1; i < nt; ++i)  // insertion sort of at most 8 values
        for (int j = i; j > 0 && ts[j - 1] > ts[j]; --j) std::swap(ts[j - 1], ts[j]);
    double best = std::numeric_limits<double>::infinity(), tbest = 0;
    for (int k = 0; k + 1 < nt; ++k) {
        const double t0 = ts[k], t1 = ts[k + 1], tm = 0.5 * (t0 + t1);
        double A = 0, B = 0, C = 0;
        for (int i = 0; i < 3; ++i) {
            const double p = a[i] + tm * d[i];
            double off;
            if (p < lo[i])
                off = a[i] - lo[i];
            else if (p > hi[i])
                off = a[i] - hi[i];
            else
                continue;
            A += d[i] * d[i];
            B += 2 * off * d[i];
            C += off * off;
        }
        double t = A > 0 ? std::clamp(-B / (2 * A), t0, t1) : (B > 0 ? t0 : t1);
        const double v = std::max(0.0, (A * t + B) * t + C);
        if (v < best) {
            best = v;
            tbest = t;
        }
    }
    if (t_at) *t_at = tbest;
    return best;
}

/** Signed distance from p to the box [lo, hi]: <= 0 inside (minus the depth
 *  below the nearest face), the Euclidean distance outside. */
inline double box_sdf(const Vec3& p, const Vec3& lo, const Vec3& hi) {
    double out2 = 0, in = -std::numeric_limits<double>::infinity();
    for (int i = 0; i < 3; ++i) {
        const double dl = lo[i] - p[i], dh = p[i] - hi[i];
        const double m = std::max(dl, dh);
        if (m > 0) out2 += m * m;
        in = std::max(in, m);
    }
    return out2 > 0 ? std::sqrt(out2) : in;  // in <= 0 inside
}

/** Squared distance from p to triangle abc (Ericson 5.1.5). */
inline double point_tri_d2(const Vec3& p, const Vec3& a, const Vec3& b, const Vec3& c) {
    const Vec3 ab = b - a, ac = c - a, ap = p - a;
    const double d1 = ab.dot(ap), d2 = ac.dot(ap);
    if (d1 <= 0 && d2 <= 0) return ap.squaredNorm();
    const Vec3 bp = p - b;
    const double d3 = ab.dot(bp), d4 = ac.dot(bp);
    if (d3 >= 0 && d4 <= d3) return bp.squaredNorm();
    const double vc = d1 * d4 - d3 * d2;
    if (vc <= 0 && d1 >= 0 && d3 <= 0) {
        const double v = d1 / (d1 - d3);
        return (a + v * ab - p).squaredNorm();
    }
    const Vec3 cp = p - c;
    const double d5 = ab.dot(cp), d6 = ac.dot(cp);
    if (d6 >= 0 && d5 <= d6) return cp.squaredNorm();
    const double vb = d5 * d2 - d1 * d6;
    if (vb <= 0 && d2 >= 0 && d6 <= 0) {
        const double w = d2 / (d2 - d6);
        return (a + w * ac - p).squaredNorm();
    }
    const double va = d3 * d6 - d5 * d4;
    if (va <= 0 && (d4 - d3) >= 0 && (d5 - d6) >= 0) {
        const double w = (d4 - d3) / ((d4 - d3) + (d5 - d6));
        return (b + w * (c - b) - p).squaredNorm();
    }
    const double den = 1.0 / (va + vb + vc);
    const double v = vb * den, w = vc * den;
    return (a + ab * v + ac * w - p).squaredNorm();
}

/** True when segment [p, q] crosses (or touches) the plane of triangle abc
 *  inside the triangle. */
inline bool seg_crosses_tri(const Vec3& p, const Vec3& q, const Vec3& a, const Vec3& b, const Vec3& c) {
    const Vec3 n = (b - a).cross(c - a);
    const double dp = n.dot(p - a), dq = n.dot(q - a);
    if ((dp > 0 && dq > 0) || (dp < 0 && dq < 0) || dp == dq) return false;
    const double t = dp / (dp - dq);
    const Vec3 x = p + t * (q - p);
    const Vec3 c0 = (b - a).cross(x - a), c1 = (c - b).cross(x - b), c2 = (a - c).cross(x - c);
    return c0.dot(n) >= 0 && c1.dot(n) >= 0 && c2.dot(n) >= 0;
}

/** Distance from segment [p, q] to triangle abc (a surface: 0 on crossing). */
inline double seg_tri_dist(const Vec3& p, const Vec3& q, const Vec3& a, const Vec3& b, const Vec3& c) {
    if (seg_crosses_tri(p, q, a, b, c)) return 0.0;
    double d = std::sqrt(std::min(point_tri_d2(p, a, b, c), point_tri_d2(q, a, b, c)));
    d = std::min(d, seg_seg_dist(p, q, a, b));
    d = std::min(d, seg_seg_dist(p, q, b, c));
    d = std::min(d, seg_seg_dist(p, q, c, a));
    return d;
}

/** Axis-aligned bounding box, empty until the first add(). */
struct Aabb {
    Vec3 lo{std::numeric_limits<double>::infinity(), std::numeric_limits<double>::infinity(),
            std::numeric_limits<double>::infinity()};
    Vec3 hi{-std::numeric_limits<double>::infinity(), -std::numeric_limits<double>::infinity(),
            -std::numeric_limits<double>::infinity()};
    void add(const Vec3& p) {
        lo = lo.cwiseMin(p);
        hi = hi.cwiseMax(p);
    }
};

}  // namespace cspace
}  // namespace armsim
