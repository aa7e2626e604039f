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
    size_t decided = 0, nfree = 0, evals = 0, settled_blocks = 0, carried = 0, carried_blocks = 0;
    ObstacleSet obs;  // what cert certifies against (for a later map's carry_from)

    Impl(const ArmModel& arm, const ObstacleSet& obs_in, const MapOptions& o)
        : g(JointGrid::make(arm, o.spacing_deg)), cert(arm, obs_in, o.clearance), opt(o), rules(cert, g, opt),
          known(g, MapMethod::kCertified), freebits(g, MapMethod::kCertified),
          l1(static_cast<size_t>(g.n[0]), kUnknown), col(static_cast<size_t>(g.n[0]) * g.n[1], kUnknown),
          self(static_cast<size_t>(g.n[1]) * g.n[2], kUnknown) {
        slab_bits = known.bit_of(1, 0, 0) - known.bit_of(0, 0, 0);
        obs = obs_in;
    }

    // Incremental re-certification: answers of `prev` (the same arm and
    // options, another obstacle set) are taken over when asked, if the
    // shapes the two sets differ by cannot change them.  Every test of the
    // certificate compares the smallest distance over the shapes with a need
    // that depends on its box alone, so a test whose box the changed shapes
    // pass by themselves (`co`, a certifier of them alone) has the same
    // outcome -- and, for a link-3 block, the same kept spheres -- for both
    // sets: a per-link entry, a link-3 block or a node's own cell (with its
    // sub-cells) then keeps its answer; anything else is tested again.
    struct Carry {
        std::unique_ptr<Impl> prev;
        std::unique_ptr<ClearanceCertifier> co;
        std::unique_ptr<CellRules> ro;
        std::vector<int> sphere_to;  // prev's sphere index -> this set's (-1: removed)
    };
    std::unique_ptr<Carry> carry;

    void carry_from(std::unique_ptr<Impl> before, const ObstacleSet& changed) {
        before->carry.reset();  // one step back only
        carry = std::make_unique<Carry>();
        carry->co = std::make_unique<ClearanceCertifier>(cert.arm(), changed, opt.clearance);
        carry->ro = std::make_unique<CellRules>(*carry->co, g, opt);
        carry->sphere_to.assign(before->obs.spheres.size(), -1);
        std::vector<bool> used(obs.spheres.size(), false);
        for (size_t i = 0; i < carry->sphere_to.size(); ++i)
            for (size_t j = 0; j < obs.spheres.size(); ++j)
                if (!used[j] && obs.spheres[j] == before->obs.spheres[i]) {
                    carry->sphere_to[i] = static_cast<int>(j);
                    used[j] = true;
                    break;
                }
        carry->prev = std::move(before);
    }

    // A per-link entry: prev's when the changed shapes pass all its boxes.
    template <class Still, class F>
    static bool entry(unsigned char& slot, const unsigned char* old, const Still& still, const F& test) {
        if (slot == kUnknown) slot = old && *old != kUnknown && still() ? *old : static_cast<unsigned char>(test() ? kPass : kFail);
        return slot == kPass;
    }

    // prev's test of this block, when the changed shapes pass its box.
    bool carry_block(uint64_t k, const IndexBlock& b, KeptBlock* mine) {
        if (!carry) return false;
        const auto it = carry->prev->blocks.find(k);
        if (it == carry->prev->blocks.end() || !it->second.tested) return false;
        JointVec c, hw;
        cspace::block_box(rules, b, &c, &hw);
        if (carry->co->link3_test(c, hw) != 1) return false;
        const KeptBlock& old = it->second;
        if (old.keep) {
            auto keep = std::make_unique<ClearanceCertifier::SphereSubset>(*old.keep);
            for (int i = 0; i < keep->n; ++i) {
                const int j = carry->sphere_to[keep->idx[i]];
                if (j < 0) return false;  // cannot be (a removed sphere passing is not kept); be safe
                keep->idx[i] = static_cast<uint16_t>(j);
            }
            mine->keep = std::move(keep);
        }
        mine->result = old.result;
        mine->tested = true;
        return true;
    }

    // prev's answer for a node whose per-link tests all passed there and
    // whose blocks above were undecided: its own cell's link-3 test, kept
    // when the changed shapes pass the cell and every sub-cell.
    bool carry_leaf(int a, int s, int e, const JointVec& c, const JointVec& hw, bool* f) {
        if (!carry) return false;
        const Impl& p = *carry->prev;
        const size_t bit = p.known.bit_of(a, s, e);
        if (!p.known.free_bit(bit)) return false;
        if (p.l1[a] != kPass || p.col[static_cast<size_t>(a) * g.n[1] + s] != kPass ||
            p.self[static_cast<size_t>(s) * g.n[2] + e] != kPass)
            return false;
        // Decided by a block of prev's chain, not by the cell: no leaf answer to take.
        if (!p.leaf_decided(a, s, e)) return false;
        if (!carry->co->link3_everywhere(c, hw, rules.depth)) return false;
        *f = p.freebits.free_bit(bit);
        ++carried;
        return true;
    }

    // True when node (a, s, e), decided here, got its link-3 answer from its
    // own cell (every block of its chain was tested and undecided).
    bool leaf_decided(int a, int s, int e) const {
        const int c[3] = {a, s, e};
        IndexBlock b = cspace::top_block(rules, c);
        for (int level = 0; !b.leaf(); ++level) {
            const auto it = blocks.find(key(level, b));
            if (it == blocks.end() || !it->second.tested || it->second.result != 0) return false;
            b = cspace::child_block(b, cspace::child_holding(b, c));
        }
        return true;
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
                bool f = false;
                if (carry_leaf(c[0], c[1], c[2], centre, hw, &f)) return f;
                ++evals;
                return cert.link3_ok(centre, hw, rules.depth, in);
            }
            const uint64_t kk = key(level, b);
            KeptBlock& k = blocks[kk];
            if (!k.tested && carry_block(kk, b, &k)) ++carried_blocks;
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
        const Impl* p = carry ? carry->prev.get() : nullptr;
        const CellRules* ro = carry ? carry->ro.get() : nullptr;
        const size_t ic = static_cast<size_t>(a) * g.n[1] + s, is = static_cast<size_t>(s) * g.n[2] + e;
        if (!entry(l1[a], p ? &p->l1[a] : nullptr, [&] { return ro->link1_everywhere(a); },
                   [&] { return rules.link1(a); }))
            return false;
        if (!entry(col[ic], p ? &p->col[ic] : nullptr, [&] { return ro->link2_everywhere(a, s); },
                   [&] { return rules.link2(a, s); }))
            return false;
        // No obstacle in the self-collision test: prev's entry always holds.
        return entry(self[is], p ? &p->self[is] : nullptr, [] { return true; }, [&] { return rules.self(s, e); });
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
LazyCSpaceMap::LazyCSpaceMap(LazyCSpaceMap&& before, const ObstacleSet& now, const ObstacleSet& changed)
    : impl_(std::make_unique<Impl>(before.impl_->cert.arm(), now, before.impl_->opt)) {
    impl_->carry_from(std::move(before.impl_), changed);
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
