#include "armsim/graph_search.hpp"

#include <chrono>
#include <cmath>
#include <algorithm>
#include <deque>
#include <limits>
#include <memory>

namespace armsim {

const char* to_string(PlanStatus s) {
    switch (s) {
        case PlanStatus::kSolved: return "solved";
        case PlanStatus::kNoPath: return "no_path";
        case PlanStatus::kStartInCollision: return "start_in_collision";
        case PlanStatus::kGoalInCollision: return "goal_in_collision";
        case PlanStatus::kGoalOutOfReach: return "goal_out_of_reach";
        case PlanStatus::kStartOutOfReach: return "start_out_of_reach";
        case PlanStatus::kTimeout: return "timeout";
    }
    return "unknown";
}

const char* to_string(PlannerKind k) {
    switch (k) {
        case PlannerKind::kDijkstra: return "dijkstra";
        case PlannerKind::kAStar: return "astar";
        case PlannerKind::kBfs: return "bfs";
        case PlannerKind::kBellmanFord: return "bellman_ford";
    }
    return "unknown";
}

bool planner_from_string(const std::string& s, PlannerKind* out) {
    for (PlannerKind k : {PlannerKind::kDijkstra, PlannerKind::kAStar, PlannerKind::kBfs,
                          PlannerKind::kBellmanFord})
        if (s == to_string(k)) {
            *out = k;
            return true;
        }
    return false;
}

namespace {

// A node's search word: label (31 bits, kInf = never reached) and one flag
// bit (closed for Dijkstra/A*, queued for Bellman-Ford).  Four bytes a node
// keep 1-deg searches in cache better than label + index did.
constexpr uint32_t kInf = 0x7FFFFFFFu;
constexpr uint32_t kFlag = 0x80000000u;

// Per-node search state in 4096-node pages allocated on first touch: a
// search near the start of a 25-million-node grid pays only for what it sees.
class NodeStore {
public:
    explicit NodeStore(size_t n) : pages_((n >> kShift) + 1) {}
    uint32_t& raw(size_t i) { return page(i)[i & kMask]; }
    uint32_t g_or_inf(size_t i) const {
        const uint32_t* p = pages_[i >> kShift].get();
        return p ? (p[i & kMask] & kInf) : kInf;
    }
    size_t bytes() const { return allocated_ * sizeof(uint32_t) * (kMask + 1) + pages_.size() * sizeof(void*); }

private:
    static constexpr int kShift = 12;
    static constexpr size_t kMask = (size_t{1} << kShift) - 1;
    uint32_t* page(size_t i) {
        std::unique_ptr<uint32_t[]>& p = pages_[i >> kShift];
        if (!p) {
            p.reset(new uint32_t[kMask + 1]);
            std::fill(p.get(), p.get() + kMask + 1, kInf);
            ++allocated_;
        }
        return p.get();
    }
    std::vector<std::unique_ptr<uint32_t[]>> pages_;
    size_t allocated_ = 0;
};

struct Dirs {
    int d[27][3];
    uint32_t cost[27];
    int count = 0;
};

Dirs make_dirs(double spacing, const JointVec& w) {
    Dirs D;
    for (int da = -1; da <= 1; ++da)
        for (int ds = -1; ds <= 1; ++ds)
            for (int de = -1; de <= 1; ++de) {
                if (!da && !ds && !de) continue;
                int* d = D.d[D.count];
                d[0] = da;
                d[1] = ds;
                d[2] = de;
                const double len = spacing * std::sqrt(w[0] * w[0] * da * da + w[1] * w[1] * ds * ds +
                                                       w[2] * w[2] * de * de);
                // Rounded up so the Euclidean heuristic stays consistent.
                D.cost[D.count] = static_cast<uint32_t>(std::ceil(len * kCostUnitsPerRad * (1 + 1e-12)));
                ++D.count;
            }
    return D;
}

class Searcher {
public:
    Searcher(const CSpaceMap& map, const JointVec& w)
        : map_(map), g_(map.grid()), w_(w), dirs_(make_dirs(map.grid().spacing, w)), st_(map.grid().size()) {
        for (int k = 0; k < dirs_.count; ++k) {
            const int* d = dirs_.d[k];
            idx_delta_[k] = (static_cast<long>(d[0]) * g_.n[1] + d[1]) * g_.n[2] + d[2];
            bit_delta_[k] = static_cast<long>(map_.bit_of(1 + d[0], 1 + d[1], 1 + d[2])) -
                            static_cast<long>(map_.bit_of(1, 1, 1));
        }
    }

    // Node u at c is interior when every 26-neighbour exists without wrap:
    // then the neighbour's index and occupancy bit are u + a constant.
    bool interior(const int* c) const {
        return c[0] > 0 && c[0] < g_.n[0] - 1 && c[1] > 0 && c[1] < g_.n[1] - 1 && c[2] > 0 &&
               c[2] < g_.n[2] - 1;
    }

    // Neighbour of node c in direction k; false when off the grid or blocked.
    bool neighbour(const int* c, int k, size_t* out, int* nc) const {
        const int* d = dirs_.d[k];
        int a = c[0] + d[0];
        const int s = c[1] + d[1], e = c[2] + d[2];
        if (g_.wrap_alpha) {
            if (a < 0) a += g_.n[0];
            if (a >= g_.n[0]) a -= g_.n[0];
        } else if (a < 0 || a >= g_.n[0]) {
            return false;
        }
        if (s < 0 || s >= g_.n[1] || e < 0 || e >= g_.n[2]) return false;
        if (!map_.free(a, s, e)) return false;
        nc[0] = a;
        nc[1] = s;
        nc[2] = e;
        *out = g_.index(a, s, e);
        return true;
    }

    uint32_t heuristic(const int* c) const {
        double acc = 0;
        for (int j = 0; j < 3; ++j) {
            int d = std::abs(c[j] - goal_c_[j]);
            if (j == 0 && g_.wrap_alpha) d = std::min(d, g_.n[0] - d);
            const double x = w_[j] * d * g_.spacing;
            acc += x * x;
        }
        return static_cast<uint32_t>(std::floor(std::sqrt(acc) * kCostUnitsPerRad * (1 - 1e-12)));
    }

    SearchResult run(size_t start, size_t goal, PlannerKind kind, const SearchLimits& lim) {
        SearchResult r;
        t0_ = std::chrono::steady_clock::now();
        if (!map_.free(start)) {
            r.status = PlanStatus::kStartInCollision;
            return r;
        }
        if (!map_.free(goal)) {
            r.status = PlanStatus::kGoalInCollision;
            return r;
        }
        g_.coords(goal, goal_c_);
        bool ok = false, timed_out = false;
        switch (kind) {
            case PlannerKind::kDijkstra: ok = best_first(start, goal, false, lim, &r, &timed_out); break;
            case PlannerKind::kAStar: ok = best_first(start, goal, true, lim, &r, &timed_out); break;
            case PlannerKind::kBfs: ok = bfs(start, goal, lim, &r, &timed_out); break;
            case PlannerKind::kBellmanFord: ok = bellman_ford(start, goal, lim, &r, &timed_out); break;
        }
        r.touched_bytes = st_.bytes() + heap_.capacity() * sizeof(HeapEntry);
        if (timed_out) {
            r.status = PlanStatus::kTimeout;
            return r;
        }
        if (!ok) {
            r.status = PlanStatus::kNoPath;
            return r;
        }
        reconstruct(start, goal, kind == PlannerKind::kBfs, &r);
        r.status = PlanStatus::kSolved;
        return r;
    }

private:
    struct HeapEntry {
        uint64_t key;
        uint32_t node;
    };

    bool over(const SearchLimits& lim, uint64_t expanded) const {
        if (lim.max_expansions && expanded >= lim.max_expansions) return true;
        if (lim.timeout_s > 0 && (expanded & 1023) == 0)
            return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0_).count() > lim.timeout_s;
        return false;
    }

    static uint64_t key_of(uint32_t f, uint32_t g) {
        // Ties on f go to the larger g (deeper node): fewer expansions for A*.
        return (static_cast<uint64_t>(f) << 32) | (kInf - g);
    }

    // Lazy-deletion binary heap: an improved label pushes a new entry and the
    // stale one is skipped when it surfaces.  This avoids the random writes of
    // a position index on every sift, which dominated the run time.
    // Hand-written sifts: the std algorithms took the comparator through a
    // function pointer and spent a fifth of the search in the call.  Keys are
    // unique enough in practice; equal keys pop in heap order, which is
    // deterministic because the search is sequential.
    void push(uint32_t node, uint64_t key) {
        size_t i = heap_.size();
        heap_.push_back({key, node});
        HeapEntry* h = heap_.data();
        while (i > 0) {
            const size_t p = (i - 1) >> 1;
            if (h[p].key <= key) break;
            h[i] = h[p];
            i = p;
        }
        h[i] = {key, node};
    }
    HeapEntry pop() {
        HeapEntry* h = heap_.data();
        const HeapEntry top = h[0];
        const HeapEntry last = h[heap_.size() - 1];
        heap_.pop_back();
        const size_t n = heap_.size();
        if (n > 0) {
            size_t i = 0;
            for (;;) {
                size_t c = 2 * i + 1;
                if (c >= n) break;
                if (c + 1 < n && h[c + 1].key < h[c].key) ++c;
                if (h[c].key >= last.key) break;
                h[i] = h[c];
                i = c;
            }
            h[i] = last;
        }
        return top;
    }

    bool best_first(size_t start, size_t goal, bool astar, const SearchLimits& lim, SearchResult* r,
                    bool* timed_out) {
        int c[3], nc[3];
        g_.coords(start, c);
        st_.raw(start) = 0;
        push(static_cast<uint32_t>(start), key_of(astar ? heuristic(c) : 0, 0));
        while (!heap_.empty()) {
            if (over(lim, r->expanded)) {
                *timed_out = true;
                return false;
            }
            r->peak_open = std::max(r->peak_open, heap_.size());
            const HeapEntry top = pop();
            const size_t u = top.node;
            uint32_t& ru = st_.raw(u);
            if ((ru & kFlag) || (kInf - static_cast<uint32_t>(top.key)) != ru) continue;  // stale entry
            ru |= kFlag;  // closed
            ++r->expanded;
            if (u == goal) return true;
            const uint32_t gu = ru & kInf;
            g_.coords(u, c);
            const bool in = interior(c);
            for (int k = 0; k < dirs_.count; ++k) {
                size_t v;
                if (in) {
                    if (!map_.free_bit(map_.bit_of(c[0], c[1], c[2]) + bit_delta_[k])) continue;
                    v = u + idx_delta_[k];
                    if (astar) {
                        nc[0] = c[0] + dirs_.d[k][0];
                        nc[1] = c[1] + dirs_.d[k][1];
                        nc[2] = c[2] + dirs_.d[k][2];
                    }
                } else if (!neighbour(c, k, &v, nc)) {
                    continue;
                }
                const uint32_t ng = gu + dirs_.cost[k];
                uint32_t& rv = st_.raw(v);
                if (ng >= (rv & kInf)) continue;
                rv = ng;  // open (again, only ever with an inconsistent heuristic)
                push(static_cast<uint32_t>(v), key_of(ng + (astar ? heuristic(nc) : 0), ng));
            }
        }
        return false;
    }

    bool bfs(size_t start, size_t goal, const SearchLimits& lim, SearchResult* r, bool* timed_out) {
        std::deque<uint32_t> q;
        int c[3], nc[3];
        st_.raw(start) = 0;
        q.push_back(static_cast<uint32_t>(start));
        while (!q.empty()) {
            if (over(lim, r->expanded)) {
                *timed_out = true;
                return false;
            }
            r->peak_open = std::max(r->peak_open, q.size());
            const size_t u = q.front();
            q.pop_front();
            ++r->expanded;
            if (u == goal) return true;
            const uint32_t du = st_.raw(u);
            g_.coords(u, c);
            for (int k = 0; k < dirs_.count; ++k) {
                size_t v;
                if (!neighbour(c, k, &v, nc)) continue;
                uint32_t& dv = st_.raw(v);
                if (dv != kInf) continue;
                dv = du + 1;
                q.push_back(static_cast<uint32_t>(v));
            }
        }
        return false;
    }

    bool bellman_ford(size_t start, size_t goal, const SearchLimits& lim, SearchResult* r, bool* timed_out) {
        std::deque<uint32_t> q;
        int c[3], nc[3];
        st_.raw(start) = 0 | kFlag;  // label 0, queued
        q.push_back(static_cast<uint32_t>(start));
        while (!q.empty()) {
            if (over(lim, r->expanded)) {
                *timed_out = true;
                return false;
            }
            r->peak_open = std::max(r->peak_open, q.size());
            const size_t u = q.front();
            q.pop_front();
            uint32_t& ru = st_.raw(u);
            ru &= kInf;  // no longer queued
            ++r->expanded;
            const uint32_t gu = ru;
            // A label no smaller than the goal's cannot improve it (costs > 0).
            if (gu >= st_.g_or_inf(goal)) continue;
            g_.coords(u, c);
            for (int k = 0; k < dirs_.count; ++k) {
                size_t v;
                if (!neighbour(c, k, &v, nc)) continue;
                const uint32_t ng = gu + dirs_.cost[k];
                uint32_t& rv = st_.raw(v);
                if (ng >= (rv & kInf)) continue;
                const bool queued = rv & kFlag;
                rv = ng | kFlag;
                if (!queued) q.push_back(static_cast<uint32_t>(v));
            }
        }
        return st_.g_or_inf(goal) != kInf;
    }

    // Walk back from the goal through neighbours whose label plus the step
    // equals the current label; with integer costs the test is exact.
    void reconstruct(size_t start, size_t goal, bool hops, SearchResult* r) {
        std::vector<size_t> rev{goal};
        size_t cur = goal;
        int c[3], nc[3];
        uint64_t cost = 0;
        while (cur != start) {
            const uint32_t gc = st_.g_or_inf(cur);
            g_.coords(cur, c);
            bool moved = false;
            for (int k = 0; k < dirs_.count && !moved; ++k) {
                size_t v;
                if (!neighbour(c, k, &v, nc)) continue;
                const uint32_t gv = st_.g_or_inf(v);
                if (gv == kInf) continue;
                const uint32_t step = hops ? 1u : dirs_.cost[k];
                if (gv + step == gc) {
                    cost += dirs_.cost[k];
                    cur = v;
                    rev.push_back(v);
                    moved = true;
                }
            }
            if (!moved) break;  // cannot happen: labels come from these very steps
        }
        r->nodes.assign(rev.rbegin(), rev.rend());
        r->cost_units = cost;
        r->cost_rad = static_cast<double>(cost) / kCostUnitsPerRad;
    }

    const CSpaceMap& map_;
    const JointGrid& g_;
    JointVec w_;
    Dirs dirs_;
    NodeStore st_;
    std::vector<HeapEntry> heap_;
    int goal_c_[3] = {0, 0, 0};
    long idx_delta_[27] = {};
    long bit_delta_[27] = {};
    std::chrono::steady_clock::time_point t0_;
};

}  // namespace

SearchResult search_grid(const CSpaceMap& map, size_t start, size_t goal, PlannerKind kind,
                         const JointVec& weights, const SearchLimits& limits) {
    Searcher s(map, weights);
    return s.run(start, goal, kind, limits);
}

}  // namespace armsim
