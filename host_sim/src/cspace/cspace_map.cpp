#include "armsim/cspace_map.hpp"

#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <limits>
#include <stdexcept>
#include <string>

#include "armsim/kinematics.hpp"
#include "armsim/parallel_for.hpp"

namespace armsim {

// ---------------------------------------------------------------- grid ---

JointGrid JointGrid::make(const ArmModel& arm, double spacing_deg) {
    if (!(spacing_deg >= 0.1) || !std::isfinite(spacing_deg))
        throw std::invalid_argument("grid spacing must be a finite number >= 0.1 deg, got " +
                                    std::to_string(spacing_deg));
    JointGrid g;
    g.spacing = spacing_deg * kRadPerDeg;
    const double range_a = (arm.q_max[0] - arm.q_min[0]) * kDegPerRad;
    g.wrap_alpha = std::fabs(range_a - 360.0) < 1e-9;
    for (int j = 0; j < 3; ++j) {
        const double range_deg = (arm.q_max[j] - arm.q_min[j]) * kDegPerRad;
        if (!(range_deg >= 0))
            throw std::invalid_argument("joint " + std::to_string(j) + " range is empty");
        g.lo[j] = arm.q_min[j];
        const double k = range_deg / spacing_deg;
        if (j == 0 && g.wrap_alpha) {
            const double kr = std::round(k);
            if (std::fabs(k - kr) > 1e-6)
                throw std::invalid_argument("grid spacing " + std::to_string(spacing_deg) +
                                            " deg does not divide the 360 deg alpha circle");
            g.n[j] = static_cast<int>(kr);  // no node duplicated at +180
        } else {
            // Nodes at the breakpoints, both ends included when they fall on one.
            g.n[j] = static_cast<int>(std::floor(k + 1e-9)) + 1;
        }
    }
    return g;
}

JointVec JointGrid::node(int ia, int is, int ie) const {
    return JointVec(lo[0] + ia * spacing, lo[1] + is * spacing, lo[2] + ie * spacing);
}

JointVec JointGrid::node(size_t idx) const {
    int c[3];
    coords(idx, c);
    return node(c[0], c[1], c[2]);
}

bool JointGrid::nearest(const JointVec& q, int* c) const {
    for (int j = 0; j < 3; ++j) {
        double v = q[j] - lo[j];
        if (j == 0 && wrap_alpha) v = wrap_angle(v - kPi) + kPi;  // to [0, 2pi)
        long k = std::lround(v / spacing);
        if (j == 0 && wrap_alpha) {
            k %= n[0];
            if (k < 0) k += n[0];
        } else if (k < 0 || k >= n[j]) {
            if (v < -0.5 * spacing - 1e-12 || v > (n[j] - 1 + 0.5) * spacing + 1e-12) return false;
            k = std::clamp<long>(k, 0, n[j] - 1);
        }
        c[j] = static_cast<int>(k);
    }
    return true;
}

// ------------------------------------------------------------ distances ---
namespace {

double seg_point_d2(const Vec3& a, const Vec3& b, const Vec3& p) {
    const Vec3 d = b - a;
    const double dd = d.squaredNorm();
    double t = dd > 0 ? (p - a).dot(d) / dd : 0.0;
    t = std::clamp(t, 0.0, 1.0);
    return (a + t * d - p).squaredNorm();
}

// Closest distance between segments ab and cd (Ericson, Real-Time Collision
// Detection 5.1.9), clamped parameters.
double seg_seg_dist(const Vec3& p1, const Vec3& q1, const Vec3& p2, const Vec3& q2) {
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

// Exact squared distance from segment ab to the box [lo, hi].  The squared
// distance is a convex piecewise quadratic in the segment parameter with
// breakpoints where a coordinate crosses a face plane; minimise each piece.
double seg_aabb_d2(const Vec3& a, const Vec3& b, const Vec3& lo, const Vec3& hi, double* t_at) {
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

double box_sdf(const Vec3& p, const Vec3& lo, const Vec3& hi) {
    double out2 = 0, in = -std::numeric_limits<double>::infinity();
    for (int i = 0; i < 3; ++i) {
        const double dl = lo[i] - p[i], dh = p[i] - hi[i];
        const double m = std::max(dl, dh);
        if (m > 0) out2 += m * m;
        in = std::max(in, m);
    }
    return out2 > 0 ? std::sqrt(out2) : in;  // in <= 0 inside
}

// Squared distance from p to triangle abc (Ericson 5.1.5).
double point_tri_d2(const Vec3& p, const Vec3& a, const Vec3& b, const Vec3& c) {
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

bool seg_crosses_tri(const Vec3& p, const Vec3& q, const Vec3& a, const Vec3& b, const Vec3& c) {
    const Vec3 n = (b - a).cross(c - a);
    const double dp = n.dot(p - a), dq = n.dot(q - a);
    if ((dp > 0 && dq > 0) || (dp < 0 && dq < 0) || dp == dq) return false;
    const double t = dp / (dp - dq);
    const Vec3 x = p + t * (q - p);
    const Vec3 c0 = (b - a).cross(x - a), c1 = (c - b).cross(x - b), c2 = (a - c).cross(x - c);
    return c0.dot(n) >= 0 && c1.dot(n) >= 0 && c2.dot(n) >= 0;
}

double seg_tri_dist(const Vec3& p, const Vec3& q, const Vec3& a, const Vec3& b, const Vec3& c) {
    if (seg_crosses_tri(p, q, a, b, c)) return 0.0;
    double d = std::sqrt(std::min(point_tri_d2(p, a, b, c), point_tri_d2(q, a, b, c)));
    d = std::min(d, seg_seg_dist(p, q, a, b));
    d = std::min(d, seg_seg_dist(p, q, b, c));
    d = std::min(d, seg_seg_dist(p, q, c, a));
    return d;
}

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

}  // namespace

// Obstacles in the arm base frame with the acceleration structures.
struct ClearanceCertifier::Impl {
    struct TriSet {
        Aabb box;
        std::vector<Triangle> tris;
        std::vector<Aabb> tri_boxes;
    };
    struct Cell {
        Aabb box;
        uint32_t begin, end;  // range in points
    };
    struct Group {
        Aabb box;
        uint32_t begin, end;  // range in cells
    };
    std::vector<Sphere> spheres;
    std::vector<Box> boxes;
    std::vector<TriSet> meshes;
    std::vector<Vec3> points;   // sorted by cell
    std::vector<Cell> cells;    // sorted by group
    std::vector<Group> groups;

    void build_points(const std::vector<Vec3>& pts) {
        // Two levels: 2 cm cells inside 16 cm groups, each with the exact
        // bounding box of its points, so a query skips whole groups whose box
        // is farther than the best distance so far.
        constexpr double kCell = 0.02, kGroup = 0.16;
        struct Key {
            long g[3], c[3];
            uint32_t i;
        };
        std::vector<Key> keys;
        keys.reserve(pts.size());
        for (uint32_t i = 0; i < pts.size(); ++i) {
            Key k;
            for (int j = 0; j < 3; ++j) {
                k.g[j] = static_cast<long>(std::floor(pts[i][j] / kGroup));
                k.c[j] = static_cast<long>(std::floor(pts[i][j] / kCell));
            }
            k.i = i;
            keys.push_back(k);
        }
        std::sort(keys.begin(), keys.end(), [](const Key& x, const Key& y) {
            for (int j = 0; j < 3; ++j)
                if (x.g[j] != y.g[j]) return x.g[j] < y.g[j];
            for (int j = 0; j < 3; ++j)
                if (x.c[j] != y.c[j]) return x.c[j] < y.c[j];
            return x.i < y.i;
        });
        for (size_t k = 0; k < keys.size(); ++k) {
            const bool new_group = k == 0 || keys[k].g[0] != keys[k - 1].g[0] ||
                                   keys[k].g[1] != keys[k - 1].g[1] || keys[k].g[2] != keys[k - 1].g[2];
            const bool new_cell = new_group || keys[k].c[0] != keys[k - 1].c[0] ||
                                  keys[k].c[1] != keys[k - 1].c[1] || keys[k].c[2] != keys[k - 1].c[2];
            if (new_group) groups.push_back({Aabb{}, static_cast<uint32_t>(cells.size()),
                                             static_cast<uint32_t>(cells.size())});
            if (new_cell) {
                cells.push_back({Aabb{}, static_cast<uint32_t>(points.size()),
                                 static_cast<uint32_t>(points.size())});
                groups.back().end++;
            }
            const Vec3& p = pts[keys[k].i];
            points.push_back(p);
            cells.back().end++;
            cells.back().box.add(p);
            groups.back().box.add(p);
        }
    }

    // Signed distance from segment ab to the nearest obstacle surface.  Exact
    // when below cap; otherwise some value >= cap that is still <= the true
    // distance.  For a segment inside a box the value is <= 0 and at least
    // the true (most negative) signed distance along it.
    double distance(const Vec3& a, const Vec3& b, double cap) const {
        double best = cap;
        for (const Sphere& s : spheres) {
            const double d = std::sqrt(seg_point_d2(a, b, s.centre)) - s.radius;
            best = std::min(best, d);
        }
        return distance_others(a, b, best);
    }

    // Everything but the spheres (same contract as distance()).
    double distance_others(const Vec3& a, const Vec3& b, double cap) const {
        double best = cap;
        for (const Box& bx : boxes) {
            double t;
            const double d2 = seg_aabb_d2(a, b, bx.lo, bx.hi, &t);
            if (d2 > 0) {
                best = std::min(best, std::sqrt(d2));
            } else {
                const Vec3 dir = b - a;
                double in = box_sdf(a + t * dir, bx.lo, bx.hi);
                in = std::min(in, box_sdf(a + 0.5 * dir, bx.lo, bx.hi));
                in = std::min({in, box_sdf(a, bx.lo, bx.hi), box_sdf(b, bx.lo, bx.hi)});
                best = std::min(best, std::min(in, 0.0));
            }
        }
        for (const TriSet& m : meshes) {
            if (std::sqrt(seg_aabb_d2(a, b, m.box.lo, m.box.hi, nullptr)) >= best) continue;
            for (size_t i = 0; i < m.tris.size(); ++i) {
                if (std::sqrt(seg_aabb_d2(a, b, m.tri_boxes[i].lo, m.tri_boxes[i].hi, nullptr)) >= best)
                    continue;
                const Triangle& t = m.tris[i];
                best = std::min(best, seg_tri_dist(a, b, t.a, t.b, t.c));
            }
        }
        if (!points.empty()) {
            double best2 = best > 0 ? best * best : 0.0;
            if (best > 0) {
                for (const Group& g : groups) {
                    if (seg_aabb_d2(a, b, g.box.lo, g.box.hi, nullptr) >= best2) continue;
                    for (uint32_t c = g.begin; c < g.end; ++c) {
                        const Cell& cl = cells[c];
                        if (seg_aabb_d2(a, b, cl.box.lo, cl.box.hi, nullptr) >= best2) continue;
                        for (uint32_t i = cl.begin; i < cl.end; ++i)
                            best2 = std::min(best2, seg_point_d2(a, b, points[i]));
                    }
                }
                best = std::min(best, std::sqrt(best2));
            }
        }
        return best;
    }
};

// ----------------------------------------------------------- certifier ---

ClearanceCertifier::ClearanceCertifier(const ArmModel& arm, const ObstacleSet& obs,
                                       const ClearanceSpec& spec)
    : arm_(arm), spec_(spec) {
    if (!(spec.link_radius_m >= 0)) throw std::invalid_argument("link radius must be >= 0");
    spec_.link3_pieces = std::clamp(spec.link3_pieces, 1, 16);
    auto impl = std::make_shared<Impl>();
    for (const Sphere& s : obs.spheres) impl->spheres.push_back({s.centre - arm.base, s.radius});
    for (const Box& b : obs.boxes) impl->boxes.push_back({b.lo - arm.base, b.hi - arm.base});
    for (const Mesh& m : obs.meshes) {
        Impl::TriSet ts;
        for (const Triangle& t : m.triangles) {
            Triangle u{t.a - arm.base, t.b - arm.base, t.c - arm.base};
            Aabb bb;
            bb.add(u.a);
            bb.add(u.b);
            bb.add(u.c);
            ts.box.add(u.a);
            ts.box.add(u.b);
            ts.box.add(u.c);
            ts.tris.push_back(u);
            ts.tri_boxes.push_back(bb);
        }
        if (!ts.tris.empty()) impl->meshes.push_back(std::move(ts));
    }
    if (!obs.points.empty()) {
        std::vector<Vec3> p;
        p.reserve(obs.points.size());
        for (const Vec3& x : obs.points) p.push_back(x - arm.base);
        impl->build_points(p);
    }
    impl_ = impl;
    const double l3 = arm.length[2];
    for (int k = 0; k <= spec_.link3_pieces; ++k) pieces_.push_back(l3 * k / spec_.link3_pieces);
}

namespace {
// Arm points in the base frame from angle sines/cosines, all in one place so
// the map builder and the certifier agree.
// The map asks for the same angles over and over (node values, and the same
// sub-box offsets around them): a small per-thread cache keyed on the exact
// bits of the angle returns the very values std::sin/std::cos gave, so the
// results are unchanged, only cheaper.
struct TrigCache {
    struct Entry {
        uint64_t key = ~uint64_t{0};
        double s = 0, c = 0;
    };
    Entry e[1024];
    void get(double a, double* sn, double* cs) {
        uint64_t k;
        std::memcpy(&k, &a, sizeof k);
        Entry& x = e[(k ^ (k >> 29) ^ (k >> 41)) & 1023];
        if (x.key != k) {
            x.key = k;
            x.s = std::sin(a);
            x.c = std::cos(a);
        }
        *sn = x.s;
        *cs = x.c;
    }
};
thread_local TrigCache g_trig;

struct Frame {
    double ca, sa, cs, ss, cse, sse;
    explicit Frame(const JointVec& q) {
        g_trig.get(q[0], &sa, &ca);
        g_trig.get(q[1], &ss, &cs);
        g_trig.get(q[1] + q[2], &sse, &cse);
    }
    Vec3 at(double w, double z) const { return Vec3(w * ca, w * sa, z); }
};
}  // namespace

bool ClearanceCertifier::link1_ok(double alpha, double ha) const {
    const double l1 = arm_.length[0];
    const double need = spec_.link_radius_m + spec_.margin.metric_m() + l1 * ha;
    const Vec3 p0(0, 0, 0), p1(l1 * std::cos(alpha), l1 * std::sin(alpha), 0);
    return impl_->distance(p0, p1, need + 1e-9) > need;
}

bool ClearanceCertifier::link2_ok(double alpha, double sigma, double ha, double hs) const {
    const double l1 = arm_.length[0], l2 = arm_.length[1];
    const double ca = std::cos(alpha), sa = std::sin(alpha), cs = std::cos(sigma), ss = std::sin(sigma);
    const double w1 = l1, w2 = l1 + l2 * cs;
    // Bound at the two ends (it is convex along the link): sigma arc, then
    // alpha arc of the (possibly moved) point.
    const double b = std::max(std::fabs(w1) * ha, l2 * hs * (1 + ha) + std::fabs(w2) * ha);
    const double need = spec_.link_radius_m + spec_.margin.metric_m() + b;
    const Vec3 p1(w1 * ca, w1 * sa, 0), p2(w2 * ca, w2 * sa, l2 * ss);
    return impl_->distance(p1, p2, need + 1e-9) > need;
}

namespace {
// Largest distance from the shoulder axis of the point at t along link 3 over
// eta in [eta - he, eta + he].
double shoulder_radius(double l2, double t, double eta, double he) {
    const double e = std::fabs(wrap_angle(eta));
    const double cmax = std::cos(std::clamp(e - he, 0.0, kPi));
    return std::sqrt(std::max(0.0, l2 * l2 + t * t + 2 * l2 * t * cmax));
}
}  // namespace

bool ClearanceCertifier::self_ok(double sigma, double eta, double hs, double he) const {
    if (!spec_.self.enabled) return true;
    const double l1 = arm_.length[0], l2 = arm_.length[1];
    const double cs = std::cos(sigma), ss = std::sin(sigma), cse = std::cos(sigma + eta),
                 sse = std::sin(sigma + eta);
    // In the arm plane (w horizontal, z up); link 1 and the column do not move
    // relative to it when alpha changes, so only sigma and eta matter.
    const Vec3 l1a(0, 0, 0), l1b(l1, 0, 0);
    const Vec3 col_a(0, 0, -spec_.self.column_height_m), col_b(0, 0, 0);
    const double r = spec_.link_radius_m;
    for (size_t k = 0; k + 1 < pieces_.size(); ++k) {
        const double t0 = pieces_[k], t1 = pieces_[k + 1];
        const Vec3 a(l1 + l2 * cs + t0 * cse, 0, l2 * ss + t0 * sse);
        const Vec3 b(l1 + l2 * cs + t1 * cse, 0, l2 * ss + t1 * sse);
        const double bound = std::max(t0 * he + shoulder_radius(l2, t0, eta, he) * hs,
                                      t1 * he + shoulder_radius(l2, t1, eta, he) * hs);
        if (seg_seg_dist(a, b, l1a, l1b) <= 2 * r + bound) return false;
        // The column is taken as a capsule around its axis (contains the cylinder).
        if (seg_seg_dist(a, b, col_a, col_b) <= spec_.self.column_radius_m + r + bound) return false;
    }
    return true;
}

int ClearanceCertifier::link3_test(const JointVec& c, const JointVec& h, const SphereSubset* in,
                                   SphereSubset* keep) const {
    const double l1 = arm_.length[0], l2 = arm_.length[1];
    const Frame f(c);
    const double w2 = l1 + l2 * f.cs, z2 = l2 * f.ss;
    const double thr = spec_.link_radius_m + spec_.margin.metric_m();
    // Largest cos(eta) over the box: the shoulder radius of a link-3 point
    // grows as the elbow straightens.
    // cos(|eta| - He) = cos(eta) cos(He) + |sin(eta)| sin(He) from the sines
    // already at hand; 1 when the box contains eta = 0.  The 1e-12 covers the
    // rounding of the product form (a larger cmax only enlarges the bound).
    const double ce = f.cse * f.cs + f.sse * f.ss, se = f.sse * f.cs - f.cse * f.ss;
    double sh, ch;
    g_trig.get(h[2], &sh, &ch);
    const double cmax = ce >= ch ? 1.0 : std::min(1.0, ce * ch + std::fabs(se) * sh + 1e-12);
    const size_t np = pieces_.size();
    double bnd[17];
    Vec3 pt[17];
    for (size_t k = 0; k < np; ++k) {
        const double t = pieces_[k], w = w2 + t * f.cse;
        const double rs = std::sqrt(std::max(0.0, l2 * l2 + t * t + 2 * l2 * t * cmax));
        // Arc of eta, then sigma, then alpha at the moved point's radius
        // (file comment of cspace_map.hpp); convex in t, so the ends bound a piece.
        bnd[k] = (t * h[2] + rs * h[1]) * (1 + h[0]) + std::fabs(w) * h[0];
        pt[k] = f.at(w, z2 + t * f.sse);
    }
    const std::vector<Sphere>& sph = impl_->spheres;
    const bool all = in == nullptr || in->n < 0;
    const int ns = all ? static_cast<int>(sph.size()) : in->n;
    const bool track = keep != nullptr && ns <= SphereSubset::kMax;
    bool relevant[SphereSubset::kMax];
    if (track) std::fill(relevant, relevant + ns, false);
    bool all_ok = true;
    for (size_t k = 0; k + 1 < np; ++k) {
        const double b = std::max(bnd[k], bnd[k + 1]);
        const double need = thr + b;
        double d = impl_->distance_others(pt[k], pt[k + 1], need + 1e-9);
        for (int j = 0; j < ns; ++j) {
            const Sphere& s = sph[all ? j : in->idx[j]];
            const double ds = std::sqrt(seg_point_d2(pt[k], pt[k + 1], s.centre)) - s.radius;
            d = std::min(d, ds);
            // A sphere farther than need from every piece cannot violate
            // anywhere in this box, hence in none of its sub-boxes.
            if (track && ds <= need) relevant[j] = true;
        }
        if (d + b < thr) return -1;  // every configuration in the box violates
        if (d <= need) all_ok = false;
    }
    if (keep) {
        if (!track) {
            keep->n = in ? in->n : -1;
            if (in && in->n > 0) std::copy(in->idx, in->idx + in->n, keep->idx);
        } else {
            keep->n = 0;
            for (int j = 0; j < ns; ++j)
                if (relevant[j]) keep->idx[keep->n++] = static_cast<uint16_t>(all ? j : in->idx[j]);
        }
    }
    return all_ok ? 1 : 0;
}

bool ClearanceCertifier::link3_ok(const JointVec& c, const JointVec& h, int depth, const SphereSubset* in) const {
    SphereSubset keep;
    const int r = link3_test(c, h, in, depth > 0 ? &keep : nullptr);
    if (r != 0) return r > 0;
    if (depth <= 0) return false;
    const JointVec hh = 0.5 * h;
    for (int k = 0; k < 8; ++k) {
        const JointVec cc(c[0] + ((k & 1) ? hh[0] : -hh[0]), c[1] + ((k & 2) ? hh[1] : -hh[1]),
                          c[2] + ((k & 4) ? hh[2] : -hh[2]));
        if (!link3_ok(cc, hh, depth - 1, &keep)) return false;
    }
    return true;
}

namespace {
template <class F>
bool refine1(const F& ok, double c, double h, int depth) {
    if (ok(c, h)) return true;
    if (depth <= 0) return false;
    return refine1(ok, c - 0.5 * h, 0.5 * h, depth - 1) && refine1(ok, c + 0.5 * h, 0.5 * h, depth - 1);
}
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
}  // namespace

bool ClearanceCertifier::certify_box(const JointVec& centre, const JointVec& half, int depth) const {
    const double m = spec_.margin.joint_rad();
    const JointVec h = half + JointVec::Constant(m);
    auto l1 = [&](double a, double ha) { return link1_ok(a, ha); };
    auto l2 = [&](double a, double s, double ha, double hs) { return link2_ok(a, s, ha, hs); };
    auto sf = [&](double s, double e, double hs, double he) { return self_ok(s, e, hs, he); };
    return refine1(l1, centre[0], h[0], depth) && refine2(l2, centre[0], centre[1], h[0], h[1], depth) &&
           refine2(sf, centre[1], centre[2], h[1], h[2], depth) && link3_ok(centre, h, depth);
}

bool ClearanceCertifier::certify_point(const JointVec& q) const {
    return certify_box(q, JointVec::Zero(), spec_.refine_depth + 2);
}

bool ClearanceCertifier::certify_segment(const JointVec& a, const JointVec& b, double max_step_rad) const {
    JointVec d = b - a;
    d[0] = wrap_angle(d[0]);
    const double span = d.cwiseAbs().maxCoeff();
    const int n = std::max(1, static_cast<int>(std::ceil(span / std::max(max_step_rad, 1e-6))));
    // Box k covers parameters [k/n, (k+1)/n]: centre at (k + 1/2)/n and half
    // |d|/(2n) per joint, so the boxes cover the whole segment.
    const JointVec half = d.cwiseAbs() / (2.0 * n);
    for (int k = 0; k < n; ++k) {
        const JointVec c = a + d * ((k + 0.5) / n);
        if (!certify_box(c, half, spec_.refine_depth + 1)) return false;
    }
    return true;
}

double ClearanceCertifier::obstacle_clearance(const JointVec& q) const {
    const double l1 = arm_.length[0], l2 = arm_.length[1], l3 = arm_.length[2];
    const Frame f(q);
    const Vec3 p0(0, 0, 0), p1 = f.at(l1, 0), p2 = f.at(l1 + l2 * f.cs, l2 * f.ss),
               pf = f.at(l1 + l2 * f.cs + l3 * f.cse, l2 * f.ss + l3 * f.sse);
    const double inf = std::numeric_limits<double>::infinity();
    double d = std::min({impl_->distance(p0, p1, inf), impl_->distance(p1, p2, inf), impl_->distance(p2, pf, inf)});
    return d - spec_.link_radius_m;
}

// ---------------------------------------------------------------- map ---

CSpaceMap::CSpaceMap(const JointGrid& g, MapMethod m) : grid_(g), method_(m) {
    const size_t slab = static_cast<size_t>(g.n[1]) * g.n[2];
    slab_bits_ = (slab + 63) / 64 * 64;
    bits_.assign(slab_bits_ / 64 * g.n[0], 0);
}

size_t CSpaceMap::count_free() const {
    size_t n = 0;
    for (uint64_t w : bits_) n += static_cast<size_t>(__builtin_popcountll(w));
    return n;
}

namespace {

struct Builder {
    const ClearanceCertifier& cert;
    const JointGrid& g;
    CSpaceMap& map;
    std::vector<unsigned char> col_ok;   // link 1 && link 2, per (a, s)
    std::vector<unsigned char> self;     // per (s, e)
    double h = 0, tube = 0;
    int depth = 0;
    std::atomic<size_t> evals{0};

    Builder(const ClearanceCertifier& c, const JointGrid& grid, CSpaceMap& m) : cert(c), g(grid), map(m) {}

    double centre(int j, int i0, int i1) const { return g.lo[j] + 0.5 * (i0 + i1) * g.spacing; }

    void fill(int a0, int a1, int s0, int s1, int e0, int e1) {
        for (int a = a0; a <= a1; ++a)
            for (int s = s0; s <= s1; ++s) {
                if (!col_ok[static_cast<size_t>(a) * g.n[1] + s]) continue;
                const unsigned char* sr = &self[static_cast<size_t>(s) * g.n[2]];
                for (int e = e0; e <= e1; ++e)
                    if (sr[e]) map.set_free(a, s, e, true);
            }
    }

    bool any_candidate(int a0, int a1, int s0, int s1, int e0, int e1) const {
        for (int a = a0; a <= a1; ++a)
            for (int s = s0; s <= s1; ++s) {
                if (!col_ok[static_cast<size_t>(a) * g.n[1] + s]) continue;
                const unsigned char* sr = &self[static_cast<size_t>(s) * g.n[2]];
                for (int e = e0; e <= e1; ++e)
                    if (sr[e]) return true;
            }
        return false;
    }

    // Coarse-to-fine over an index block (inclusive ranges): one link-3 test
    // on the box covering all the block's cells decides the block, else split.
    void block(int a0, int a1, int s0, int s1, int e0, int e1,
               const ClearanceCertifier::SphereSubset* in = nullptr) {
        if (!any_candidate(a0, a1, s0, s1, e0, e1)) return;
        const JointVec c(centre(0, a0, a1), centre(1, s0, s1), centre(2, e0, e1));
        const JointVec hw(0.5 * (a1 - a0) * g.spacing + h + tube, 0.5 * (s1 - s0) * g.spacing + h + tube,
                          0.5 * (e1 - e0) * g.spacing + h + tube);
        const bool leaf = a0 == a1 && s0 == s1 && e0 == e1;
        evals.fetch_add(1, std::memory_order_relaxed);
        ClearanceCertifier::SphereSubset keep;
        const int r = leaf ? (cert.link3_ok(c, hw, depth, in) ? 1 : -1) : cert.link3_test(c, hw, in, &keep);
        if (r > 0) {
            fill(a0, a1, s0, s1, e0, e1);
            return;
        }
        if (r < 0) return;
        const int am = (a0 + a1) / 2, sm = (s0 + s1) / 2, em = (e0 + e1) / 2;
        for (int k = 0; k < 8; ++k) {
            const int aa0 = (k & 1) ? am + 1 : a0, aa1 = (k & 1) ? a1 : am;
            const int ss0 = (k & 2) ? sm + 1 : s0, ss1 = (k & 2) ? s1 : sm;
            const int ee0 = (k & 4) ? em + 1 : e0, ee1 = (k & 4) ? e1 : em;
            if (aa0 > aa1 || ss0 > ss1 || ee0 > ee1) continue;
            block(aa0, aa1, ss0, ss1, ee0, ee1, &keep);
        }
    }
};

}  // namespace

CSpaceMap build_cspace_map(const ArmModel& arm, const ObstacleSet& obs, const MapOptions& opt,
                           MapStats* stats) {
    const auto t0 = std::chrono::steady_clock::now();
    const JointGrid g = JointGrid::make(arm, opt.spacing_deg);
    const ClearanceCertifier cert(arm, obs, opt.clearance);
    CSpaceMap map(g, MapMethod::kCertified);
    Builder b(cert, g, map);
    b.h = 0.5 * g.spacing;
    b.tube = opt.clearance.margin.joint_rad();
    b.depth = std::max(0, opt.clearance.refine_depth);
    const double hn = b.h + b.tube;
    const int na = g.n[0], ns = g.n[1], ne = g.n[2];

    // Link 1 depends on alpha only, link 2 on (alpha, sigma), self-collision
    // on (sigma, eta): certify them on their own small grids first.
    std::vector<unsigned char> l1(na);
    for (int a = 0; a < na; ++a)
        l1[a] = refine1([&](double c, double hh) { return cert.link1_ok(c, hh); }, g.node(a, 0, 0)[0], hn,
                        b.depth);
    b.col_ok.assign(static_cast<size_t>(na) * ns, 0);
    parallel_for(na, opt.threads, [&](int a) {
        if (!l1[a]) return;
        const double alpha = g.node(a, 0, 0)[0];
        for (int s = 0; s < ns; ++s)
            b.col_ok[static_cast<size_t>(a) * ns + s] = refine2(
                [&](double c0, double c1, double h0, double h1) { return cert.link2_ok(c0, c1, h0, h1); },
                alpha, g.lo[1] + s * g.spacing, hn, hn, b.depth);
    });
    b.self.assign(static_cast<size_t>(ns) * ne, 0);
    parallel_for(ns, opt.threads, [&](int s) {
        for (int e = 0; e < ne; ++e)
            b.self[static_cast<size_t>(s) * ne + e] = refine2(
                [&](double c0, double c1, double h0, double h1) { return cert.self_ok(c0, c1, h0, h1); },
                g.lo[1] + s * g.spacing, g.lo[2] + e * g.spacing, hn, hn, b.depth);
    });

    const int B = std::max(1, opt.block);
    const int nba = (na + B - 1) / B;
    const bool show = opt.progress || (isatty(2) && g.size() > 5000000);
    std::atomic<int> done{0};
    parallel_for(nba, opt.threads, [&](int ab) {
        const int a0 = ab * B, a1 = std::min(na, a0 + B) - 1;
        for (int s0 = 0; s0 < ns; s0 += B)
            for (int e0 = 0; e0 < ne; e0 += B)
                b.block(a0, a1, s0, std::min(ns, s0 + B) - 1, e0, std::min(ne, e0 + B) - 1);
        const int d = done.fetch_add(1) + 1;
        if (show && (d * 10 / nba) != ((d - 1) * 10 / nba))
            std::fprintf(stderr, "cspace map: %d%% (%d/%d alpha blocks)\n", d * 100 / nba, d, nba);
    });

    if (stats) {
        stats->build_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
        stats->nodes = g.size();
        stats->free_nodes = map.count_free();
        stats->link3_evaluations = b.evals.load();
        stats->bytes = map.bytes();
    }
    return map;
}

// ------------------------------------------------------------ method 2 ---

CSpaceMap build_cspace_map_method2(const ArmModel& arm, const std::vector<Vec3>& points,
                                   const MapOptions& opt, MapStats* stats) {
    const auto t0 = std::chrono::steady_clock::now();
    const JointGrid g = JointGrid::make(arm, opt.spacing_deg);
    const double l1 = arm.length[0], l2 = arm.length[1], l3 = arm.length[2];
    std::vector<unsigned char> hit(g.size(), 0);
    auto mark = [&](double a, double s, double e) {
        int c[3];
        if (g.nearest(JointVec(a, s, e), c)) hit[g.index(c[0], c[1], c[2])] = 1;
    };
    auto mark_all_eta = [&](double a, double s) {
        int c[3];
        if (!g.nearest(JointVec(a, s, g.lo[2]), c)) return;
        for (int e = 0; e < g.n[2]; ++e) hit[g.index(c[0], c[1], e)] = 1;
    };
    // Thesis: "a vector of points along link 3"; 1 cm steps.
    const int nt = std::max(1, static_cast<int>(std::ceil(l3 / 0.01)));
    for (const Vec3& pw : points) {
        const Vec3 p = pw - arm.base;
        const double rho = std::hypot(p[0], p[1]);
        const double a1 = std::atan2(p[1], p[0]);
        // Link 1 (eqs. 6.35-6.36): only points in its plane (thesis: z = 0).
        if (std::fabs(p[2]) < 1e-9 && rho <= l1) {
            int c[3];
            if (g.nearest(JointVec(a1, g.lo[1], g.lo[2]), c))
                for (int s = 0; s < g.n[1]; ++s)
                    for (int e = 0; e < g.n[2]; ++e) hit[g.index(c[0], s, e)] = 1;
        }
        for (int br = 0; br < 2; ++br) {
            const double alpha = wrap_angle(a1 + br * kPi);
            const double w = (br == 0 ? rho : -rho) - l1, z = p[2];
            const double r2 = w * w + z * z;
            // Link 2 (eqs. 6.37-6.39).
            if (r2 <= l2 * l2) mark_all_eta(alpha, std::atan2(z, w));
            // Link 3 (eqs. 6.40-6.46): the point as the tip of arm (l2, t).
            for (int k = 1; k <= nt; ++k) {
                const double t = l3 * k / nt;
                const double c = (r2 - l2 * l2 - t * t) / (2 * l2 * t);
                if (c < -1 || c > 1) continue;
                const double se = std::sqrt(std::max(0.0, 1 - c * c));
                for (int el = 0; el < 2; ++el) {
                    const double s_eta = el ? -se : se;
                    const double eta = std::atan2(s_eta, c);
                    double sigma = std::atan2(z, w) - std::atan2(t * s_eta, l2 + t * c);
                    sigma = wrap_angle(sigma);
                    if (sigma < g.lo[1] - 0.5 * g.spacing) sigma += 2 * kPi;
                    mark(alpha, sigma, eta);
                }
            }
        }
    }
    // Growth by the margin (eq. 6.47): a ball in joint space.  The thesis
    // has only angle terms; the link radius and the metric terms are turned
    // into angle at full reach (l1 + l2 + l3).
    const double reach = l1 + l2 + l3;
    const ClearanceSpec& cs = opt.clearance;
    const double grow = cs.margin.joint_rad() + (cs.link_radius_m + cs.margin.metric_m()) / reach;
    const double gn = grow / g.spacing;
    const int k = static_cast<int>(std::floor(gn + 1e-9));
    std::vector<std::array<int, 3>> offs;
    for (int da = -k; da <= k; ++da)
        for (int ds = -k; ds <= k; ++ds)
            for (int de = -k; de <= k; ++de)
                if (da * da + ds * ds + de * de <= gn * gn + 1e-9) offs.push_back({da, ds, de});
    CSpaceMap map(g, MapMethod::kThesisMethod2);
    for (int a = 0; a < g.n[0]; ++a)
        for (int s = 0; s < g.n[1]; ++s)
            for (int e = 0; e < g.n[2]; ++e) map.set_free(a, s, e, true);
    for (int a = 0; a < g.n[0]; ++a)
        for (int s = 0; s < g.n[1]; ++s)
            for (int e = 0; e < g.n[2]; ++e) {
                if (!hit[g.index(a, s, e)]) continue;
                for (const auto& o : offs) {
                    int aa = a + o[0];
                    const int ss = s + o[1], ee = e + o[2];
                    if (g.wrap_alpha) aa = (aa % g.n[0] + g.n[0]) % g.n[0];
                    if (aa < 0 || aa >= g.n[0] || ss < 0 || ss >= g.n[1] || ee < 0 || ee >= g.n[2]) continue;
                    map.set_free(aa, ss, ee, false);
                }
            }
    if (stats) {
        stats->build_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
        stats->nodes = g.size();
        stats->free_nodes = map.count_free();
        stats->link3_evaluations = 0;
        stats->bytes = map.bytes() + hit.size();
    }
    return map;
}

}  // namespace armsim
