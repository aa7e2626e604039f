// build_cspace_map (cspace_map.hpp): the certified map, coarse to fine.
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cstdio>
#include <vector>

#include "armsim/cspace_map.hpp"
#include "armsim/parallel_for.hpp"
#include "box_refine.hpp"

namespace armsim {

using cspace::refine1;
using cspace::refine2;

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

}  // namespace armsim
