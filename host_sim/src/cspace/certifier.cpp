// ClearanceCertifier (cspace_map.hpp): per-link clearance certificates of
// joint-space boxes, the Lipschitz bound of the file comment there.
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <limits>
#include <stdexcept>

#include "armsim/cspace_map.hpp"
#include "armsim/kinematics.hpp"
#include "box_refine.hpp"
#include "obstacle_index.hpp"

namespace armsim {

using cspace::refine1;
using cspace::refine2;
using cspace::seg_point_d2;
using cspace::seg_seg_dist;

ClearanceCertifier::ClearanceCertifier(const ArmModel& arm, const ObstacleSet& obs,
                                       const ClearanceSpec& spec)
    : arm_(arm), spec_(spec) {
    if (!(spec.link_radius_m >= 0)) throw std::invalid_argument("link radius must be >= 0");
    spec_.link3_pieces = std::clamp(spec.link3_pieces, 1, 16);
    obstacles_ = std::make_shared<const ObstacleIndex>(obs, arm.base);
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
    return obstacles_->distance(p0, p1, need + 1e-9) > need;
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
    return obstacles_->distance(p1, p2, need + 1e-9) > need;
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
    const std::vector<Sphere>& sph = obstacles_->spheres();
    const bool all = in == nullptr || in->n < 0;
    const int ns = all ? static_cast<int>(sph.size()) : in->n;
    const bool track = keep != nullptr && ns <= SphereSubset::kMax;
    bool relevant[SphereSubset::kMax];
    if (track) std::fill(relevant, relevant + ns, false);
    bool all_ok = true;
    for (size_t k = 0; k + 1 < np; ++k) {
        const double b = std::max(bnd[k], bnd[k + 1]);
        const double need = thr + b;
        double d = obstacles_->distance_others(pt[k], pt[k + 1], need + 1e-9);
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

bool ClearanceCertifier::link3_everywhere(const JointVec& c, const JointVec& h, int depth) const {
    if (link3_test(c, h) != 1) return false;
    if (depth <= 0) return true;
    // The sub-boxes of link3_ok.
    const JointVec hh = 0.5 * h;
    for (int k = 0; k < 8; ++k) {
        const JointVec cc(c[0] + ((k & 1) ? hh[0] : -hh[0]), c[1] + ((k & 2) ? hh[1] : -hh[1]),
                          c[2] + ((k & 4) ? hh[2] : -hh[2]));
        if (!link3_everywhere(cc, hh, depth - 1)) return false;
    }
    return true;
}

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
    double d = std::min({obstacles_->distance(p0, p1, inf), obstacles_->distance(p1, p2, inf), obstacles_->distance(p2, pf, inf)});
    return d - spec_.link_radius_m;
}

}  // namespace armsim
