// build_cspace_map (cspace_map.hpp): the certified map, coarse to fine.
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cstdio>
#include <vector>

#include "armsim/cspace_map.hpp"
#include "armsim/parallel_for.hpp"
#include "map_rules.hpp"

namespace armsim {

namespace {

using cspace::CellRules;
using cspace::IndexBlock;

struct Builder {
    const CellRules& rules;
    const ClearanceCertifier& cert;
    const JointGrid& g;
    CSpaceMap& map;
    std::vector<unsigned char> col_ok;   // link 1 && link 2, per (a, s)
    std::vector<unsigned char> self;     // per (s, e)
    std::atomic<size_t> evals{0};

    Builder(const CellRules& r, CSpaceMap& m) : rules(r), cert(r.cert), g(r.g), map(m) {}

    void fill(const IndexBlock& b) {
        for (int a = b.lo[0]; a <= b.hi[0]; ++a)
            for (int s = b.lo[1]; s <= b.hi[1]; ++s) {
                if (!col_ok[static_cast<size_t>(a) * g.n[1] + s]) continue;
                const unsigned char* sr = &self[static_cast<size_t>(s) * g.n[2]];
                for (int e = b.lo[2]; e <= b.hi[2]; ++e)
                    if (sr[e]) map.set_free(a, s, e, true);
            }
    }

    bool any_candidate(const IndexBlock& b) const {
        for (int a = b.lo[0]; a <= b.hi[0]; ++a)
            for (int s = b.lo[1]; s <= b.hi[1]; ++s) {
                if (!col_ok[static_cast<size_t>(a) * g.n[1] + s]) continue;
                const unsigned char* sr = &self[static_cast<size_t>(s) * g.n[2]];
                for (int e = b.lo[2]; e <= b.hi[2]; ++e)
                    if (sr[e]) return true;
            }
        return false;
    }

    // Coarse-to-fine over an index block (map_rules.hpp): one link-3 test
    // on the box covering all the block's cells decides the block, else split.
    void block(const IndexBlock& b, const ClearanceCertifier::SphereSubset* in = nullptr) {
        if (!any_candidate(b)) return;
        JointVec c, hw;
        cspace::block_box(rules, b, &c, &hw);
        evals.fetch_add(1, std::memory_order_relaxed);
        ClearanceCertifier::SphereSubset keep;
        const int r = b.leaf() ? (cert.link3_ok(c, hw, rules.depth, in) ? 1 : -1) : cert.link3_test(c, hw, in, &keep);
        if (r > 0) {
            fill(b);
            return;
        }
        if (r < 0) return;
        for (int k = 0; k < 8; ++k) {
            const IndexBlock ch = cspace::child_block(b, k);
            if (!ch.empty()) block(ch, &keep);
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
    const CellRules rules(cert, g, opt);
    Builder b(rules, map);
    const int na = g.n[0], ns = g.n[1], ne = g.n[2];

    // Link 1 depends on alpha only, link 2 on (alpha, sigma), self-collision
    // on (sigma, eta): certify them on their own small grids first.
    std::vector<unsigned char> l1(na);
    for (int a = 0; a < na; ++a) l1[a] = rules.link1(a);
    b.col_ok.assign(static_cast<size_t>(na) * ns, 0);
    parallel_for(na, opt.threads, [&](int a) {
        if (!l1[a]) return;
        for (int s = 0; s < ns; ++s) b.col_ok[static_cast<size_t>(a) * ns + s] = rules.link2(a, s);
    });
    b.self.assign(static_cast<size_t>(ns) * ne, 0);
    parallel_for(ns, opt.threads, [&](int s) {
        for (int e = 0; e < ne; ++e) b.self[static_cast<size_t>(s) * ne + e] = rules.self(s, e);
    });

    const int B = rules.block;
    const int nba = (na + B - 1) / B;
    const bool show = opt.progress || (isatty(2) && g.size() > 5000000);
    std::atomic<int> done{0};
    parallel_for(nba, opt.threads, [&](int ab) {
        for (int s0 = 0; s0 < ns; s0 += B)
            for (int e0 = 0; e0 < ne; e0 += B) {
                const int c[3] = {ab * B, s0, e0};
                b.block(cspace::top_block(rules, c));
            }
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
