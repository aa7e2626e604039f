// build_cspace_map_method2 (cspace_map.hpp): the thesis's method 2, kept for
// comparison with the certified map.
#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <vector>

#include "armsim/cspace_map.hpp"
#include "armsim/kinematics.hpp"

namespace armsim {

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
