#include "armsim/ndplan/search.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <new>
#include <stdexcept>
#include <string>

#include "armsim/zero_pages.hpp"

namespace armsim {
namespace nd {

namespace {

// A node's state.  All zero = never reached (that is what a fresh page and a
// fresh hash entry hold): gp is the label plus one, parent the step that
// gave the label plus one.
struct NodeRec {
    uint64_t gp;
    uint32_t parent;
    uint8_t flags;
};
constexpr uint8_t kKnown = 1;    // occupancy asked
constexpr uint8_t kBlocked = 2;  // ... and blocked
constexpr uint8_t kClosed = 4;   // settled

// Flat array over the whole grid, zero pages from the kernel on first touch.
class FlatStore {
public:
    explicit FlatStore(uint64_t n) : a_(n) {}

    NodeRec& at(uint64_t i) {
        NodeRec& r = a_[i];
        if (!r.flags && !r.gp) ++size_;  // first touch of a node: it is about to be tested
        return r;
    }
    uint64_t size() const { return size_; }
    size_t bytes() const { return a_.resident_bytes(); }

private:
    ZeroPages<NodeRec> a_;
    uint64_t size_ = 0;
};

// Node index -> state for grids too large to map: open addressing with
// linear probing, at most half full, keys mixed by the splitmix64 finaliser.
// std::unordered_map allocated a node per reached node and took 2.3x the
// CPU time of this table on the 9-D Table B-3 search (1.9 million nodes:
// 1.57 s against 0.67 s).
// A reference from at() stays valid until the next at() (which may grow
// the table); the search never holds one longer.
class HashStore {
public:
    explicit HashStore(uint64_t) : t_(size_t{1} << 16) {}
    NodeRec& at(uint64_t i) {
        if (2 * (size_ + 1) > t_.size()) grow();
        const uint64_t key = i + 1;  // 0 marks an empty slot
        for (size_t h = mix(key) & (t_.size() - 1);; h = (h + 1) & (t_.size() - 1)) {
            Slot& s = t_[h];
            if (s.key == key) return s.rec;
            if (s.key == 0) {
                s.key = key;
                ++size_;
                return s.rec;
            }
        }
    }
    uint64_t size() const { return size_; }
    size_t bytes() const { return t_.capacity() * sizeof(Slot); }

private:
    struct Slot {
        uint64_t key;
        NodeRec rec;
    };
    static uint64_t mix(uint64_t x) {
        x ^= x >> 30;
        x *= 0xbf58476d1ce4e5b9ull;
        x ^= x >> 27;
        x *= 0x94d049bb133111ebull;
        return x ^ (x >> 31);
    }
    void grow() {
        std::vector<Slot> old(t_.size() * 2);
        old.swap(t_);
        for (const Slot& s : old)
            if (s.key)
                for (size_t h = mix(s.key) & (t_.size() - 1);; h = (h + 1) & (t_.size() - 1))
                    if (t_[h].key == 0) {
                        t_[h] = s;
                        break;
                    }
    }
    std::vector<Slot> t_;
    uint64_t size_ = 0;
};

struct HeapEntry {
    uint64_t f, g, node;
};
// std::push_heap keeps the largest on top: "larger" here means worse.
struct Worse {
    bool operator()(const HeapEntry& a, const HeapEntry& b) const {
        if (a.f != b.f) return a.f > b.f;
        if (a.g != b.g) return a.g < b.g;  // deeper first on ties
        return a.node > b.node;
    }
};

// The search for dimension N: the coordinate loops have a compile-time
// length, which lets the compiler unroll them in the per-step code
// (neighbour coordinates, heuristic), run up to 19,682 times per settled
// node in 9-D.
template <int N, class Store>
class Search {
public:
    Search(const NdGrid& g, NdOccupancy& occ, const NdSearchOptions& opt)
        : g_(g), occ_(occ), opt_(opt), store_(g.total) {
        const int k = opt.max_axes == 0 ? N : opt.max_axes;
        dirs_ = make_directions(g, opt.weights.data(), k);
        astar_ = opt.planner == PlannerKind::kAStar;
        for (int a = 0; a < N; ++a) {
            const double s = opt.weights[a] * g.step[a];
            ws2_[a] = s * s;
        }
    }

    NdSearchResult run(const int* start, const int* goal) {
        NdSearchResult r;
        r.directions = dirs_.size();
        r.flat_store = std::is_same<Store, FlatStore>::value;
        const auto t0 = std::chrono::steady_clock::now();
        for (int a = 0; a < N; ++a) goal_[a] = goal[a];
        const uint64_t s = g_.index(start), t = g_.index(goal);
        if (reach(s, start, &r).flags & kBlocked) {
            r.status = PlanStatus::kStartInCollision;
        } else if (reach(t, goal, &r).flags & kBlocked) {
            r.status = PlanStatus::kGoalInCollision;
        } else {
            r.status = search(s, start, t, t0, &r);
            if (r.status == PlanStatus::kSolved) reconstruct(s, t, &r);
        }
        r.reached = store_.size();
        r.state_bytes = store_.bytes() + heap_.capacity() * sizeof(HeapEntry);
        r.search_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
        return r;
    }

private:
    // State of node v at coordinates c, its occupancy asked once and remembered.
    NodeRec& reach(uint64_t v, const int* c, NdSearchResult* r) {
        NodeRec& rec = store_.at(v);
        if (!(rec.flags & kKnown)) {
            rec.flags = kKnown;
            if (occ_.blocked(c)) {
                rec.flags |= kBlocked;
                ++r->blocked_nodes;
            }
        }
        return rec;
    }

    uint64_t heuristic(const int* c) const {
        if (!astar_) return 0;
        double acc = 0;
        for (int a = 0; a < N; ++a) {
            int d = std::abs(c[a] - goal_[a]);
            if (g_.wrap[a]) d = std::min(d, g_.count[a] - d);
            acc += ws2_[a] * d * d;
        }
        return heuristic_units(std::sqrt(acc));
    }

    // Neighbour of c along step k into nc; false when it leaves a
    // non-wrapping axis.
    bool step(const int* c, const Direction& k, int* nc) const {
        for (int a = 0; a < N; ++a) {
            int x = c[a] + k.d[a];
            if (x < 0 || x >= g_.count[a]) {
                if (!g_.wrap[a]) return false;
                x = x < 0 ? x + g_.count[a] : x - g_.count[a];
            }
            nc[a] = x;
        }
        return true;
    }

    PlanStatus search(uint64_t s, const int* sc, uint64_t t, std::chrono::steady_clock::time_point t0,
                      NdSearchResult* r) {
        store_.at(s).gp = 1;
        heap_.push_back({heuristic(sc), 0, s});
        const SearchLimits& lim = opt_.limits;
        uint64_t next_clock = 0;
        int c[N], nc[N];
        while (!heap_.empty()) {
            r->peak_open = std::max(r->peak_open, heap_.size());
            std::pop_heap(heap_.begin(), heap_.end(), Worse());
            const HeapEntry e = heap_.back();
            heap_.pop_back();
            NodeRec& ru = store_.at(e.node);
            if ((ru.flags & kClosed) || ru.gp != e.g + 1) continue;  // stale entry
            if (lim.max_expansions && r->settled >= lim.max_expansions) return PlanStatus::kTimeout;
            if (lim.timeout_s > 0 && r->generated >= next_clock) {
                next_clock = r->generated + 65536;
                if (std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count() > lim.timeout_s)
                    return PlanStatus::kTimeout;
            }
            ru.flags |= kClosed;
            ++r->settled;
            if (e.node == t) return PlanStatus::kSolved;
            const uint64_t gu = e.g;
            g_.coords(e.node, c);
            bool interior = true;
            for (int a = 0; a < N; ++a) interior = interior && c[a] > 0 && c[a] < g_.count[a] - 1;
            for (size_t k = 0; k < dirs_.size(); ++k) {
                const Direction& dk = dirs_[k];
                uint64_t v;
                if (interior) {
                    for (int a = 0; a < N; ++a) nc[a] = c[a] + dk.d[a];
                    v = e.node + static_cast<uint64_t>(dk.delta);
                } else {
                    if (!step(c, dk, nc)) continue;
                    v = g_.index(nc);
                }
                ++r->generated;
                NodeRec& rv = reach(v, nc, r);
                if (rv.flags & (kBlocked | kClosed)) continue;
                const uint64_t ng = gu + dk.cost;
                if (rv.gp && ng + 1 >= rv.gp) continue;
                rv.gp = ng + 1;
                rv.parent = static_cast<uint32_t>(k + 1);
                heap_.push_back({ng + heuristic(nc), ng, v});
                std::push_heap(heap_.begin(), heap_.end(), Worse());
            }
        }
        return PlanStatus::kNoPath;
    }

    // Back from the goal along the recorded parent steps.
    void reconstruct(uint64_t s, uint64_t t, NdSearchResult* r) {
        std::vector<Coords> rev;
        Coords c{};
        g_.coords(t, c.data());
        rev.push_back(c);
        uint64_t cur = t, cost = 0;
        while (cur != s) {
            const NodeRec& rec = store_.at(cur);
            const Direction& dk = dirs_[rec.parent - 1];
            cost += dk.cost;
            Coords p{};
            for (int a = 0; a < N; ++a) {
                int x = c[a] - dk.d[a];
                if (x < 0) x += g_.count[a];
                if (x >= g_.count[a]) x -= g_.count[a];
                p[a] = x;
            }
            c = p;
            cur = g_.index(c.data());
            rev.push_back(c);
        }
        r->nodes.assign(rev.rbegin(), rev.rend());
        r->cost_units = cost;
        r->cost = static_cast<double>(cost) / kCostUnitsPerRad;
    }

    const NdGrid& g_;
    NdOccupancy& occ_;
    const NdSearchOptions& opt_;
    Store store_;
    std::vector<Direction> dirs_;
    std::vector<HeapEntry> heap_;
    bool astar_ = true;
    double ws2_[N] = {};
    int goal_[N] = {};
};

template <int N>
NdSearchResult run_dim(const NdGrid& g, NdOccupancy& occ, const int* s, const int* t, const NdSearchOptions& opt) {
    if (g.total <= opt.flat_store_max_nodes) return Search<N, FlatStore>(g, occ, opt).run(s, t);
    return Search<N, HashStore>(g, occ, opt).run(s, t);
}

}  // namespace

NdSearchResult nd_search(const NdGrid& g, NdOccupancy& occ, const int* start, const int* goal,
                         const NdSearchOptions& opt) {
    if (opt.planner != PlannerKind::kDijkstra && opt.planner != PlannerKind::kAStar)
        throw std::invalid_argument(std::string("the n-D planner runs dijkstra or astar, not ") +
                                    to_string(opt.planner));
    for (int a = 0; a < g.dim; ++a)
        if (start[a] < 0 || start[a] >= g.count[a] || goal[a] < 0 || goal[a] >= g.count[a])
            throw std::invalid_argument("start or goal node off the grid on axis " + std::to_string(a));
    switch (g.dim) {
        case 2: return run_dim<2>(g, occ, start, goal, opt);
        case 3: return run_dim<3>(g, occ, start, goal, opt);
        case 4: return run_dim<4>(g, occ, start, goal, opt);
        case 5: return run_dim<5>(g, occ, start, goal, opt);
        case 6: return run_dim<6>(g, occ, start, goal, opt);
        case 7: return run_dim<7>(g, occ, start, goal, opt);
        case 8: return run_dim<8>(g, occ, start, goal, opt);
        case 9: return run_dim<9>(g, occ, start, goal, opt);
    }
    throw std::invalid_argument("dimension must be in [2, 9], got " + std::to_string(g.dim));
}

}  // namespace nd
}  // namespace armsim
