// LazyCSpaceMap (cspace_map.hpp): the certified map's bits, decided on demand
// by the rules the full builder uses (map_rules.hpp).
#include <algorithm>
#include <cstdint>
#include <cstring>
#include <memory>
#include <vector>

#include "armsim/cspace_map.hpp"
#include "map_rules.hpp"

namespace armsim {

using cspace::CellRules;
using cspace::IndexBlock;

namespace {
// Per-link grid entries: not yet asked, passed, failed.
enum : unsigned char { kUnknown = 0, kPass = 1, kFail = 2 };

// A block-table word: not yet tested, certified, every cell violating, or
// undecided: kUndecided + the index of its kept sphere list.
enum : uint32_t { kUntested = 0, kCertified = 1, kViolating = 2, kUndecided = 3 };

// One axis of the block tree: the top intervals [k B, (k + 1) B - 1] (cut at
// the grid's end), each bisected at (lo + hi) / 2 level after level as
// child_block does (a single node stays itself).  For every level, the
// interval holding each coordinate, numbered along the axis, and its ends.
struct AxisLevels {
    std::vector<std::vector<int>> id;      // [level][coordinate]
    std::vector<std::vector<int>> lo, hi;  // [level][interval]

    AxisLevels(int n, int block, int levels) : id(levels), lo(levels), hi(levels) {
        for (int L = 0; L < levels; ++L) {
            id[L].resize(static_cast<size_t>(n));
            for (int t = 0; t < n; t += block) split(L, 0, t, std::min(n, t + block) - 1);
        }
    }
    // Intervals of level L under [a, b] at level `at`, in order.
    void split(int L, int at, int a, int b) {
        if (at == L) {
            for (int c = a; c <= b; ++c) id[L][static_cast<size_t>(c)] = static_cast<int>(lo[L].size());
            lo[L].push_back(a);
            hi[L].push_back(b);
            return;
        }
        const int m = (a + b) / 2;
        split(L, at + 1, a, m);
        if (m + 1 <= b) split(L, at + 1, m + 1, b);
    }
    int count(int L) const { return static_cast<int>(lo[L].size()); }
};

// Levels until every interval of a block edge is a single node.
int tree_levels(int block) {
    int L = 1;
    for (int w = block; w > 1; w = (w + 1) / 2) ++L;
    return L;
}
}  // namespace

struct LazyCSpaceMap::Impl {
    LazyCSpaceMap& map;
    const JointGrid& g;
    ClearanceCertifier cert;
    MapOptions opt;
    CellRules rules;
    int levels;
    AxisLevels ax[3];
    // Block tables, one per non-leaf level (the last level is single nodes).
    std::vector<std::unique_ptr<ZeroPages<uint32_t>>> table;
    // Kept sphere lists of undecided blocks: offset into `pool` and count (-1 = all).
    std::vector<uint32_t> kept_off;
    std::vector<int> kept_n;
    std::vector<uint16_t> pool;
    std::vector<unsigned char> l1, col, self;
    size_t decided = 0, nfree = 0, evals = 0;

    Impl(LazyCSpaceMap& m, const ArmModel& arm, const ObstacleSet& obs, const MapOptions& o)
        : map(m), g(m.grid_), cert(arm, obs, o.clearance), opt(o), rules(cert, g, opt),
          levels(tree_levels(rules.block)),
          ax{AxisLevels(g.n[0], rules.block, levels), AxisLevels(g.n[1], rules.block, levels),
             AxisLevels(g.n[2], rules.block, levels)},
          l1(static_cast<size_t>(g.n[0]), kUnknown), col(static_cast<size_t>(g.n[0]) * g.n[1], kUnknown),
          self(static_cast<size_t>(g.n[1]) * g.n[2], kUnknown) {
        for (int L = 0; L + 1 < levels; ++L)
            table.push_back(std::make_unique<ZeroPages<uint32_t>>(static_cast<size_t>(ax[0].count(L)) *
                                                                  ax[1].count(L) * ax[2].count(L)));
    }

    template <class F>
    static bool once(unsigned char& slot, const F& test) {
        if (slot == kUnknown) slot = test() ? kPass : kFail;
        return slot == kPass;
    }

    IndexBlock block_at(int L, const int* c, size_t* slot) const {
        IndexBlock b;
        int id[3];
        for (int j = 0; j < 3; ++j) {
            id[j] = ax[j].id[L][static_cast<size_t>(c[j])];
            b.lo[j] = ax[j].lo[L][static_cast<size_t>(id[j])];
            b.hi[j] = ax[j].hi[L][static_cast<size_t>(id[j])];
        }
        *slot = (static_cast<size_t>(id[0]) * ax[1].count(L) + id[1]) * ax[2].count(L) + id[2];
        return b;
    }

    // The link-3 decision of node c: from its top block down to the first
    // block that decides it (map_rules.hpp), each child tested against the
    // spheres its parent kept.
    bool link3(const int* c) {
        ClearanceCertifier::SphereSubset in;
        const ClearanceCertifier::SphereSubset* inp = nullptr;
        JointVec centre, hw;
        for (int L = 0;; ++L) {
            size_t slot = 0;
            const IndexBlock b = block_at(L, c, &slot);
            cspace::block_box(rules, b, &centre, &hw);
            if (b.leaf()) {
                ++evals;
                return cert.link3_ok(centre, hw, rules.depth, inp);
            }
            uint32_t& w = (*table[static_cast<size_t>(L)])[slot];
            if (w == kUntested) {
                ++evals;
                ClearanceCertifier::SphereSubset keep;
                const int r = cert.link3_test(centre, hw, inp, &keep);
                if (r == 0) {
                    w = kUndecided + static_cast<uint32_t>(kept_n.size());
                    kept_off.push_back(static_cast<uint32_t>(pool.size()));
                    kept_n.push_back(keep.n);
                    if (keep.n > 0) pool.insert(pool.end(), keep.idx, keep.idx + keep.n);
                } else {
                    w = r > 0 ? kCertified : kViolating;
                    settle(b, r > 0, c);
                }
            }
            if (w < kUndecided) return w == kCertified;
            const size_t k = w - kUndecided;
            in.n = kept_n[k];
            if (in.n > 0) std::memcpy(in.idx, &pool[kept_off[k]], sizeof(uint16_t) * static_cast<size_t>(in.n));
            inp = &in;
        }
    }

    // A block decided as a whole: every cell of it is decided now, as the
    // builder's fill() does (free = passes the per-link grids, when the
    // block is certified), except `asking`, which the caller records.
    void settle(const IndexBlock& b, bool certified, const int* asking) {
        for (int a = b.lo[0]; a <= b.hi[0]; ++a)
            for (int s = b.lo[1]; s <= b.hi[1]; ++s)
                for (int e = b.lo[2]; e <= b.hi[2]; ++e) {
                    const size_t bit = map.bit_of(a, s, e);
                    if (state(bit) || (a == asking[0] && s == asking[1] && e == asking[2])) continue;
                    record(bit, certified && per_link(a, s, e));
                }
    }

    unsigned state(size_t bit) const {
        return static_cast<unsigned>(map.state_[bit >> 5] >> ((bit & 31) * 2)) & 3u;
    }
    void record(size_t bit, bool f) {
        map.state_[bit >> 5] |= uint64_t{f ? kFree : kBlocked} << ((bit & 31) * 2);
        ++decided;
        nfree += f;
    }

    bool per_link(int a, int s, int e) {
        if (!once(l1[static_cast<size_t>(a)], [&] { return rules.link1(a); })) return false;
        if (!once(col[static_cast<size_t>(a) * g.n[1] + s], [&] { return rules.link2(a, s); })) return false;
        return once(self[static_cast<size_t>(s) * g.n[2] + e], [&] { return rules.self(s, e); });
    }

    bool decide(size_t bit) {
        const size_t a = bit / map.slab_bits_, r = bit - a * map.slab_bits_;
        const size_t s = r / static_cast<size_t>(g.n[2]);
        const int c[3] = {static_cast<int>(a), static_cast<int>(s), static_cast<int>(r - s * g.n[2])};
        const bool f = per_link(c[0], c[1], c[2]) && link3(c);
        record(bit, f);
        return f;
    }
};

namespace {
size_t slab_bits(const JointGrid& g) {
    // CSpaceMap's layout: each alpha slab starts on a 64-bit word.
    const size_t slab = static_cast<size_t>(g.n[1]) * g.n[2];
    return (slab + 63) / 64 * 64;
}
}  // namespace

LazyCSpaceMap::LazyCSpaceMap(const ArmModel& arm, const ObstacleSet& obs, const MapOptions& opt)
    : grid_(JointGrid::make(arm, opt.spacing_deg)),
      slab_bits_(slab_bits(grid_)),
      state_((slab_bits_ * static_cast<size_t>(grid_.n[0]) + 31) / 32),
      impl_(std::make_unique<Impl>(*this, arm, obs, opt)) {}
LazyCSpaceMap::~LazyCSpaceMap() = default;

bool LazyCSpaceMap::decide(size_t b) { return impl_->decide(b); }
size_t LazyCSpaceMap::decided_nodes() const { return impl_->decided; }
size_t LazyCSpaceMap::free_nodes() const { return impl_->nfree; }
size_t LazyCSpaceMap::link3_evaluations() const { return impl_->evals; }
size_t LazyCSpaceMap::bytes() const {
    const Impl& m = *impl_;
    size_t b = state_.resident_bytes() + m.l1.size() + m.col.size() + m.self.size() +
               m.pool.capacity() * sizeof(uint16_t) + m.kept_off.capacity() * sizeof(uint32_t) +
               m.kept_n.capacity() * sizeof(int);
    for (const auto& t : m.table) b += t->resident_bytes();
    return b;
}

}  // namespace armsim
