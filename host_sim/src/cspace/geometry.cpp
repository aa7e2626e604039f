// Exact segment distances.  Every function follows one pattern: enumerate a
// finite set of point pairs (segment point, shape point) that provably contains
// a closest pair, and return the smallest distance among them.  Each candidate
// is a genuine distance between a point of the segment and a point of the
// shape, so floating-point error in locating a candidate can only make the
// answer slightly too large, never produce a distance that does not exist.
#include "armsim/geometry.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>

namespace armsim {

namespace {

// A triangle whose normal is this small relative to its edge lengths
// (sin of its largest angle below ~1e-10) is treated as its three edges: the
// plane is then too ill-defined for a projection to mean anything.
constexpr double kDegenerateTriangleRel = 1e-20;

}  // namespace

Vec3 closest_point_on_segment(const Vec3& a, const Vec3& b, const Vec3& p) {
    const Vec3 d = b - a;
    const double dd = d.squaredNorm();
    if (!(dd > 0.0)) return a;
    // t may be +-inf for a subnormal-length segment; clamping still gives an
    // endpoint, which is then the right answer to within that length.
    const double t = std::clamp((p - a).dot(d) / dd, 0.0, 1.0);
    return a + t * d;
}

double segment_point_distance(const Vec3& a, const Vec3& b, const Vec3& p) {
    return (p - closest_point_on_segment(a, b, p)).norm();
}

double segment_sphere_distance(const Vec3& a, const Vec3& b, const Sphere& s) {
    return segment_point_distance(a, b, s.centre) - s.radius;
}

namespace {

double point_box_distance_sq(const Vec3& p, const Box& bx) {
    return (bx.lo - p).cwiseMax(p - bx.hi).cwiseMax(0.0).squaredNorm();
}

}  // namespace

double point_box_distance(const Vec3& p, const Box& bx) { return std::sqrt(point_box_distance_sq(p, bx)); }

double segment_box_distance_squared(const Vec3& a, const Vec3& b, const Box& bx) {
    // dist^2(a + t d, box) is a sum over axes of squared one-sided excesses:
    // a convex piecewise quadratic in t whose pieces change only where a
    // coordinate crosses lo_i or hi_i.  On each piece the quadratic has a
    // closed-form minimiser, so the breakpoints, the endpoints and one
    // minimiser per piece contain the global minimum.  Candidates are
    // evaluated from their coordinates, not from the quadratic's
    // coefficients, so there is no cancellation.
    const Vec3 d = b - a;
    std::array<double, 8> ts{};
    int n = 0;
    ts[n++] = 0.0;
    ts[n++] = 1.0;
    for (int i = 0; i < 3; ++i) {
        if (d[i] == 0.0) continue;
        for (double bound : {bx.lo[i], bx.hi[i]}) {
            const double t = (bound - a[i]) / d[i];
            if (t > 0.0 && t < 1.0) ts[n++] = t;
        }
    }
    // Insertion sort: at most 8 values (std::sort trips a false -Warray-bounds here).
    for (int i = 1; i < n; ++i) {
        const double v = ts[i];
        int j = i - 1;
        for (; j >= 0 && ts[j] > v; --j) ts[j + 1] = ts[j];
        ts[j + 1] = v;
    }

    double best = std::min(point_box_distance_sq(a, bx), point_box_distance_sq(b, bx));
    for (int k = 1; k + 1 < n; ++k) best = std::min(best, point_box_distance_sq(a + ts[k] * d, bx));
    for (int k = 0; k + 1 < n && best > 0.0; ++k) {
        const double t0 = ts[k], t1 = ts[k + 1];
        if (!(t1 > t0)) continue;
        const Vec3 xm = a + (0.5 * (t0 + t1)) * d;
        // A piece with every coordinate inside the slabs is inside the box;
        // its midpoint gives an exact 0 that the rounded breakpoints may not.
        double qa = 0.0, qb = 0.0;  // dist^2 = qa t^2 + qb t + const on this piece
        for (int i = 0; i < 3; ++i) {
            double ref;
            if (xm[i] < bx.lo[i]) {
                ref = bx.lo[i];
            } else if (xm[i] > bx.hi[i]) {
                ref = bx.hi[i];
            } else {
                continue;
            }
            qa += d[i] * d[i];
            qb += 2.0 * d[i] * (a[i] - ref);
        }
        if (qa > 0.0) {
            const double t = std::clamp(-qb / (2.0 * qa), t0, t1);
            best = std::min(best, point_box_distance_sq(a + t * d, bx));
        } else {
            best = std::min(best, point_box_distance_sq(xm, bx));
        }
    }
    return best;
}

double segment_box_distance(const Vec3& a, const Vec3& b, const Box& bx) {
    return std::sqrt(segment_box_distance_squared(a, b, bx));
}

double segment_box_signed_distance(const Vec3& a, const Vec3& b, const Box& bx) {
    const double outside = segment_box_distance(a, b, bx);
    if (outside > 0.0) return outside;
    // Inside the box the signed distance is h(x) = max_i(|x_i - c_i| - e_i),
    // so along the segment h(t) is a convex piecewise-linear function.  Its
    // minimum over [0, 1] lies at an endpoint, at a kink of one |.| term
    // (x_i = c_i) or where two linear pieces of different axes cross.
    const Vec3 c = 0.5 * (bx.lo + bx.hi);
    const Vec3 e = 0.5 * (bx.hi - bx.lo);
    const Vec3 d = b - a;
    const Vec3 r = a - c;
    auto h = [&](double t) {
        const Vec3 x = r + t * d;
        return (x.cwiseAbs() - e).maxCoeff();
    };
    double best = std::min(h(0.0), h(1.0));
    auto consider = [&](double t) {
        if (t > 0.0 && t < 1.0) best = std::min(best, h(t));
    };
    for (int i = 0; i < 3; ++i) {
        if (d[i] != 0.0) consider(-r[i] / d[i]);
    }
    for (int i = 0; i < 3; ++i) {
        for (int j = i + 1; j < 3; ++j) {
            for (double si : {-1.0, 1.0}) {
                for (double sj : {-1.0, 1.0}) {
                    // si (r_i + t d_i) - e_i = sj (r_j + t d_j) - e_j
                    const double k = si * d[i] - sj * d[j];
                    if (k == 0.0) continue;
                    consider((sj * r[j] - e[j] - si * r[i] + e[i]) / k);
                }
            }
        }
    }
    return std::min(best, 0.0);
}

double point_triangle_distance(const Vec3& p, const Triangle& t) {
    const double edges = std::min({segment_point_distance(t.a, t.b, p),
                                   segment_point_distance(t.b, t.c, p),
                                   segment_point_distance(t.c, t.a, p)});
    const Vec3 ab = t.b - t.a, bc = t.c - t.b, ca = t.a - t.c;
    const Vec3 n = ab.cross(-ca);
    const double nn = n.squaredNorm();
    const double scale = std::max({ab.squaredNorm(), bc.squaredNorm(), ca.squaredNorm()});
    if (!(nn > kDegenerateTriangleRel * scale * scale)) return edges;
    // The projection of p onto the plane is the closest point when it falls
    // inside the triangle (all three edge tests agree with the normal);
    // otherwise the closest point is on the boundary, already in `edges`.
    const bool inside = ab.cross(p - t.a).dot(n) >= 0.0 && bc.cross(p - t.b).dot(n) >= 0.0 &&
                        ca.cross(p - t.c).dot(n) >= 0.0;
    if (!inside) return edges;
    return std::min(edges, std::abs((p - t.a).dot(n)) / std::sqrt(nn));
}

double segment_triangle_distance(const Vec3& a, const Vec3& b, const Triangle& t) {
    // Closest pair (p, q): if q is on an edge, a segment-segment candidate
    // finds it; if q is interior and p is an endpoint, a point-triangle
    // candidate does; if both are interior the segment is parallel to the
    // plane and can slide to one of the previous cases; and a transversal
    // crossing is the single point where the segment meets the plane.
    double best = std::min({segment_segment_distance(a, b, t.a, t.b),
                            segment_segment_distance(a, b, t.b, t.c),
                            segment_segment_distance(a, b, t.c, t.a),
                            point_triangle_distance(a, t), point_triangle_distance(b, t)});
    if (best == 0.0) return 0.0;
    const Vec3 n = (t.b - t.a).cross(t.c - t.a);
    const double da = (a - t.a).dot(n);
    const double db = (b - t.a).dot(n);
    if ((da < 0.0 && db > 0.0) || (da > 0.0 && db < 0.0)) {
        const Vec3 x = a + (da / (da - db)) * (b - a);
        best = std::min(best, point_triangle_distance(x, t));
    }
    return best;
}

double segment_segment_distance(const Vec3& a, const Vec3& b, const Vec3& c, const Vec3& d) {
    // The squared distance is a convex quadratic over (s, t) in [0,1]^2.  Its
    // minimum is either the unconstrained stationary point (non-parallel
    // segments) or on the square's boundary, where one parameter is 0 or 1:
    // an endpoint-to-segment distance.  Parallel and degenerate segments
    // have their minimum on the boundary too, so they need no special case.
    double best = std::min({segment_point_distance(c, d, a), segment_point_distance(c, d, b),
                            segment_point_distance(a, b, c), segment_point_distance(a, b, d)});
    const Vec3 d1 = b - a, d2 = d - c, r = a - c;
    const double A = d1.squaredNorm(), E = d2.squaredNorm(), B = d1.dot(d2);
    const double C = d1.dot(r), F = d2.dot(r);
    const double denom = A * E - B * B;
    if (denom > 0.0) {
        // Clamped, the pair is still a pair of points on the two segments,
        // so a poorly conditioned (nearly parallel) solve stays an upper bound.
        const double s = std::clamp((B * F - C * E) / denom, 0.0, 1.0);
        const double t = std::clamp((A * F - B * C) / denom, 0.0, 1.0);
        best = std::min(best, (r + s * d1 - t * d2).norm());
    }
    return best;
}

}  // namespace armsim
