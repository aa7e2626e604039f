// LazyCSpaceMap (cspace_map.hpp): the certified map's bits, decided on demand
// by the rules the full builder uses (map_rules.hpp).
#include <cstdint>
#include <memory>
#include <unordered_map>
#include <vector>

#include "armsim/cspace_map.hpp"
#include "map_rules.hpp"

namespace armsim {

using cspace::CellRules;
using cspace::IndexBlock;

namespace {
// Per-link grid entries: not yet asked, passed, failed.
enum : unsigned char { kUnknown = 0, kPass = 1, kFail = 2 };

// An undecided block of the link-3 tree: the spheres its children are tested against.
struct KeptBlock {
    bool tested = false;
    int result = 0;  // link3_test: 1 certified, 0 undecided, -1 all violating
    std::unique_ptr<ClearanceCertifier::SphereSubset> keep;  // when undecided
};
}  // namespace

struct LazyCSpaceMap::Impl {
    JointGrid g;
    ClearanceCertifier cert;
    MapOptions opt;
    CellRules rules;
    CSpaceMap known, freebits;
    size_t slab_bits = 0;
    std::vector<unsigned char> l1, col, self;
    std::unordered_map<uint64_t, KeptBlock> blocks;
    size_t decided = 0, nfree = 0, evals = 0, settled_blocks = 0, carried = 0;
    ObstacleSet obs;  // what cert certifies against (for a later carry_over)

    Impl(const ArmModel& arm, const ObstacleSet& obs_in, const MapOptions& o)
        : g(JointGrid::make(arm, o.spacing_deg)), cert(arm, obs_in, o.clearance), opt(o), rules(cert, g, opt),
          known(g, MapMethod::kCertified), freebits(g, MapMethod::kCertified),
          l1(static_cast<size_t>(g.n[0]), kUnknown), col(static_cast<size_t>(g.n[0]) * g.n[1], kUnknown),
          self(static_cast<size_t>(g.n[1]) * g.n[2], kUnknown) {
        slab_bits = known.bit_of(1, 0, 0) - known.bit_of(0, 0, 0);
        obs = obs_in;
    }

    // Every answer of `b` (a map of the same arm and options for another
    // obstacle set) that the shapes the two sets differ by cannot change,
    // taken over.  An answer is a chain of tests (per-link grids, then the
    // link-3 blocks from the node's top block down to the one that decided
    // it, or its own cell with refinement); each test compares the smallest
    // distance over the shapes with a need that depends on its box alone, so
    // when the differing shapes pass every test of the chain by themselves
    // (`co`, a certifier of them alone), every test -- and so the answer --
    // is the same for both sets.  Everything else is forgotten and decided
    // again when asked.  Exact: the answers equal a fresh map's
    // (test_incremental_map).
    void carry_over(const Impl& b, const ObstacleSet& changed) {
        const ClearanceCertifier co(cert.arm(), changed, opt.clearance);
        const CellRules ro(co, g, opt);
        for (size_t a = 0; a < l1.size(); ++a)
            if (b.l1[a] != kUnknown && ro.link1_everywhere(static_cast<int>(a))) l1[a] = b.l1[a];
        for (size_t i = 0; i < col.size(); ++i)
            if (b.col[i] != kUnknown &&
                ro.link2_everywhere(static_cast<int>(i / g.n[1]), static_cast<int>(i % g.n[1])))
                col[i] = b.col[i];
        self = b.self;  // no obstacle in it
        // The spheres' indices in this set (kept sphere lists name them).
        std::vector<int> to(b.obs.spheres.size(), -1);
        std::vector<bool> used(obs.spheres.size(), false);
        for (size_t i = 0; i < to.size(); ++i)
            for (size_t j = 0; j < obs.spheres.size(); ++j)
                if (!used[j] && obs.spheres[j] == b.obs.spheres[i]) {
                    to[i] = static_cast<int>(j);
                    used[j] = true;
                    break;
                }
        std::unordered_map<uint64_t, bool> block_ok;  // of b's tested blocks, met on the walks
        auto same_block = [&](uint64_t k, const KeptBlock& kb, const IndexBlock& blk) {
            auto it = block_ok.find(k);
            if (it != block_ok.end()) return it->second;
            JointVec c, hw;
            cspace::block_box(rules, blk, &c, &hw);
            bool ok = co.link3_test(c, hw) == 1;
            if (ok && kb.result == 0 && kb.keep && kb.keep->n > 0) {
                KeptBlock& mine = blocks[k];
                mine.tested = true;
                mine.result = 0;
                mine.keep = std::make_unique<ClearanceCertifier::SphereSubset>(*kb.keep);
                for (int i = 0; i < kb.keep->n && ok; ++i) {
                    const int j = to[kb.keep->idx[i]];
                    ok = j >= 0;
                    mine.keep->idx[i] = static_cast<uint16_t>(std::max(j, 0));
                }
                if (!ok) blocks.erase(k);
            } else if (ok) {
                KeptBlock& mine = blocks[k];
                mine.tested = true;
                mine.result = kb.result;
                if (kb.keep) mine.keep = std::make_unique<ClearanceCertifier::SphereSubset>(*kb.keep);
                if (kb.result != 0) ++settled_blocks;
            }
            block_ok[k] = ok;
            return ok;
        };
        // Walk every node b decided.
        const size_t words = b.known.bytes() / sizeof(uint64_t);
        for (size_t w = 0; w < words; ++w) {
            for (uint64_t m = b.known.word(w); m != 0; m &= m - 1) {
                const size_t bit = w * 64 + static_cast<size_t>(__builtin_ctzll(m));
                const int a = static_cast<int>(bit / slab_bits);
                const size_t r = bit - static_cast<size_t>(a) * slab_bits;
                const int sg = static_cast<int>(r / static_cast<size_t>(g.n[2]));
                const int e = static_cast<int>(r - static_cast<size_t>(sg) * g.n[2]);
                // The per-link part, in decide()'s order; an entry forgotten
                // above forgets the node.
                const unsigned char v1 = l1[a];
                const unsigned char v2 = col[static_cast<size_t>(a) * g.n[1] + sg];
                const unsigned char v3 = self[static_cast<size_t>(sg) * g.n[2] + e];
                bool keep = false;
                if (v1 == kFail || (v1 == kPass && v2 == kFail) || (v1 == kPass && v2 == kPass && v3 == kFail)) {
                    keep = true;  // blocked by a per-link test that still holds
                } else if (v1 == kPass && v2 == kPass && v3 == kPass) {
                    const int c[3] = {a, sg, e};
                    IndexBlock blk = cspace::top_block(rules, c);
                    for (int level = 0;; ++level) {
                        if (blk.leaf()) {
                            JointVec cc, hw;
                            cspace::block_box(rules, blk, &cc, &hw);
                            keep = co.link3_everywhere(cc, hw, rules.depth);
                            break;
                        }
                        const uint64_t k = key(level, blk);
                        const auto it = b.blocks.find(k);
                        if (it == b.blocks.end() || !it->second.tested || !same_block(k, it->second, blk)) break;
                        if (it->second.result != 0) {
                            keep = true;
                            break;
                        }
                        blk = cspace::child_block(blk, cspace::child_holding(blk, c));
                    }
                }
                if (keep) {
                    record(a, sg, e, b.freebits.free_bit(bit));
                    ++carried;
                }
            }
        }
    }

    template <class F>
    static bool once(unsigned char& slot, const F& test) {
        if (slot == kUnknown) slot = test() ? kPass : kFail;
        return slot == kPass;
    }

    // A block is named by its depth below its top block and its lower corner.
    static uint64_t key(int level, const IndexBlock& b) {
        return (static_cast<uint64_t>(level) << 60) | (static_cast<uint64_t>(b.lo[0]) << 40) |
               (static_cast<uint64_t>(b.lo[1]) << 20) | static_cast<uint64_t>(b.lo[2]);
    }

    bool link3(const int* c) {
        IndexBlock b = cspace::top_block(rules, c);
        const ClearanceCertifier::SphereSubset* in = nullptr;
        JointVec centre, hw;
        for (int level = 0;; ++level) {
            cspace::block_box(rules, b, &centre, &hw);
            if (b.leaf()) {
                ++evals;
                return cert.link3_ok(centre, hw, rules.depth, in);
            }
            KeptBlock& k = blocks[key(level, b)];
            if (!k.tested) {
                ++evals;
                ClearanceCertifier::SphereSubset keep;
                k.result = cert.link3_test(centre, hw, in, &keep);
                k.tested = true;
                if (k.result == 0) k.keep = std::make_unique<ClearanceCertifier::SphereSubset>(keep);
                else {
                    ++settled_blocks;
                    settle(b, k.result > 0, c);
                }
            }
            if (k.result != 0) return k.result > 0;
            in = k.keep.get();
            b = cspace::child_block(b, cspace::child_holding(b, c));
        }
    }

    // A block decided as a whole: every cell of it is decided now, as the
    // builder's fill() does (free = passes the per-link grids, when the
    // block is certified), except `asking`, which the caller records.
    void settle(const IndexBlock& b, bool certified, const int* asking) {
        for (int a = b.lo[0]; a <= b.hi[0]; ++a)
            for (int s = b.lo[1]; s <= b.hi[1]; ++s)
                for (int e = b.lo[2]; e <= b.hi[2]; ++e) {
                    const size_t bit = known.bit_of(a, s, e);
                    if (known.free_bit(bit) || (a == asking[0] && s == asking[1] && e == asking[2])) continue;
                    const bool f = certified && per_link(a, s, e);
                    record(a, s, e, f);
                }
    }

    void record(int a, int s, int e, bool f) {
        known.set_free(a, s, e, true);
        freebits.set_free(a, s, e, f);
        ++decided;
        nfree += f;
    }

    bool per_link(int a, int s, int e) {
        if (!once(l1[a], [&] { return rules.link1(a); })) return false;
        if (!once(col[static_cast<size_t>(a) * g.n[1] + s], [&] { return rules.link2(a, s); })) return false;
        return once(self[static_cast<size_t>(s) * g.n[2] + e], [&] { return rules.self(s, e); });
    }

    bool decide(int a, int s, int e) {
        const int c[3] = {a, s, e};
        return per_link(a, s, e) && link3(c);
    }

    bool free(int a, int s, int e) {
        const size_t b = known.bit_of(a, s, e);
        if (known.free_bit(b)) return freebits.free_bit(b);
        const bool f = decide(a, s, e);
        record(a, s, e, f);
        return f;
    }
};

LazyCSpaceMap::LazyCSpaceMap(const ArmModel& arm, const ObstacleSet& obs, const MapOptions& opt)
    : impl_(std::make_unique<Impl>(arm, obs, opt)) {}
LazyCSpaceMap::LazyCSpaceMap(const LazyCSpaceMap& before, const ObstacleSet& now, const ObstacleSet& changed)
    : impl_(std::make_unique<Impl>(before.impl_->cert.arm(), now, before.impl_->opt)) {
    impl_->carry_over(*before.impl_, changed);
}
LazyCSpaceMap::~LazyCSpaceMap() = default;
size_t LazyCSpaceMap::carried_nodes() const { return impl_->carried; }

const JointGrid& LazyCSpaceMap::grid() const { return impl_->g; }
bool LazyCSpaceMap::free(int ia, int is, int ie) { return impl_->free(ia, is, ie); }
size_t LazyCSpaceMap::bit_of(int ia, int is, int ie) const { return impl_->known.bit_of(ia, is, ie); }
bool LazyCSpaceMap::free_bit(size_t b) {
    Impl& m = *impl_;
    if (m.known.free_bit(b)) return m.freebits.free_bit(b);
    const size_t a = b / m.slab_bits, r = b - a * m.slab_bits;
    const size_t s = r / static_cast<size_t>(m.g.n[2]);
    return m.free(static_cast<int>(a), static_cast<int>(s), static_cast<int>(r - s * m.g.n[2]));
}
size_t LazyCSpaceMap::decided_nodes() const { return impl_->decided; }
size_t LazyCSpaceMap::free_nodes() const { return impl_->nfree; }
size_t LazyCSpaceMap::link3_evaluations() const { return impl_->evals; }
size_t LazyCSpaceMap::bytes() const {
    const Impl& m = *impl_;
    return m.known.bytes() + m.freebits.bytes() + m.l1.size() + m.col.size() + m.self.size() +
           m.blocks.size() * (sizeof(KeptBlock) + sizeof(uint64_t) + 16) +
           (m.blocks.size() - m.settled_blocks) * sizeof(ClearanceCertifier::SphereSubset);
}

}  // namespace armsim
