#include "armsim/graph_search.hpp"

#include <chrono>
#include <cmath>
#include <algorithm>
#include <deque>
#include <limits>
#include <memory>
#include <new>

#include "armsim/zero_pages.hpp"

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
// bit (closed for A*, queued for Bellman-Ford).  Four bytes a node keep
// 1-deg searches in cache better than label + index did.
constexpr uint32_t kInf = 0x7FFFFFFFu;
constexpr uint32_t kFlag = 0x80000000u;

// Per-node search state: one flat array over the whole grid, mapped
// anonymously so the kernel supplies zero pages on first touch (a search
// near the start of a 25-million-node grid pays only for the pages it sees,
// and there is no page table of our own to look up on every access, which
// the earlier 4096-node pages cost).  The word is stored XOR kInf so that
// the kernel's zero means "never reached".
class NodeStore {
public:
    explicit NodeStore(size_t n) : a_(n) {}

    uint32_t get(size_t i) const { return a_[i] ^ kInf; }
    void set(size_t i, uint32_t w) { a_[i] = w ^ kInf; }
    uint32_t g_or_inf(size_t i) const { return get(i) & kInf; }
    /** Bytes of the array the search has touched (resident pages). */
    size_t bytes() const { return a_.resident_bytes(); }

private:
    ZeroPages<uint32_t> a_;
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
                D.cost[D.count] = static_cast<uint32_t>(step_cost_units(len));
                ++D.count;
            }
    return D;
}

// x / d for x < 2^32 by one multiply: m = ceil(2^64 / d) gives
// floor(x m / 2^64) = floor(x / d) exactly, because the error x (m d - 2^64)
// / (d 2^64) stays below 1/d when x and m d - 2^64 < d are both < 2^32.
// Dijkstra turns every settled node's index back into coordinates; the two
// hardware divisions that took were a tenth of its time.
class DivU32 {
public:
    explicit DivU32(uint32_t d) : d_(d), m_(d > 1 ? ~uint64_t{0} / d + 1 : 0) {}
    uint32_t div(uint32_t x) const {
        if (d_ <= 1) return x;
        return static_cast<uint32_t>((static_cast<unsigned __int128>(x) * m_) >> 64);
    }

private:
    uint32_t d_;
    uint64_t m_;
};

// Dial's bucket queue for Dijkstra: step costs are integers no larger than
// max_cost, so every label in the open set lies in [cur, cur + max_cost] and
// a ring of max_cost + 1 buckets, one per integer label, holds them exactly.
// Taking the lowest non-empty bucket is taking a node of least label, i.e.
// Dijkstra's own order (ties, which Dijkstra leaves free, in bucket order).
// A bitmap of non-empty buckets skips the empty ones a word at a time.  The
// ring is kept per thread and reused, so a plan allocates nothing here after
// the first.
struct DialRing {
    std::vector<std::vector<uint32_t>> bucket;
    std::vector<uint64_t> nonempty;

    void reset(size_t n) {
        if (bucket.size() != n) {
            bucket.assign(n, {});
            nonempty.assign((n + 63) / 64, 0);
        }
    }
    void add(size_t b, uint32_t node) {
        bucket[b].push_back(node);
        nonempty[b >> 6] |= uint64_t{1} << (b & 63);
    }
    void clear(size_t b) {
        bucket[b].clear();
        nonempty[b >> 6] &= ~(uint64_t{1} << (b & 63));
    }
    // First non-empty bucket at or after b going round the ring (the caller
    // knows one exists).
    size_t next(size_t b) const {
        const size_t nw = nonempty.size();
        size_t w = b >> 6;
        uint64_t m = nonempty[w] & (~uint64_t{0} << (b & 63));
        for (size_t k = 0; !m; ++k) {
            w = (w + 1 == nw) ? 0 : w + 1;
            m = nonempty[w];
            if (k > nw) return b;  // unreachable: the open set is not empty
        }
        return (w << 6) | static_cast<size_t>(__builtin_ctzll(m));
    }
    size_t bytes() const {
        size_t b = bucket.capacity() * sizeof(bucket[0]) + nonempty.capacity() * sizeof(uint64_t);
        for (const auto& v : bucket) b += v.capacity() * sizeof(uint32_t);
        return b;
    }
};

// LSD radix sort of node indices (three 11-bit digits, stable, so the
// result is the same on every run).
void radix_sort(std::vector<uint32_t>* v) {
    thread_local std::vector<uint32_t> tmp;
    tmp.resize(v->size());
    uint32_t* src = v->data();
    uint32_t* dst = tmp.data();
    const size_t n = v->size();
    for (int shift = 0; shift < 33; shift += 11) {
        size_t cnt[2049] = {};
        for (size_t i = 0; i < n; ++i) ++cnt[((src[i] >> shift) & 2047) + 1];
        for (int k = 0; k < 2048; ++k) cnt[k + 1] += cnt[k];
        for (size_t i = 0; i < n; ++i) dst[cnt[(src[i] >> shift) & 2047]++] = src[i];
        std::swap(src, dst);
    }
    if (src != v->data()) std::copy(src, src + n, v->data());
}

// A*'s open set: a radix heap (Ahuja, Mehlhorn, Orlin & Tarjan 1990) on the
// f value.  With a consistent heuristic f never drops along an edge, so no
// key pushed is below the last one taken, which is all a radix heap needs:
// bucket k > 0 holds the keys whose highest bit differing from the last key
// is bit k - 1, bucket 0 the keys equal to it.  Taking the least key empties
// the lowest non-empty bucket into lower ones, each entry moving at most 32
// times in all; pushes are appends.  Entries of equal f leave last pushed
// first (deeper nodes first, as the heap's larger-g tie rule did), in an
// order fixed by the search alone, so runs repeat exactly.  The buckets are
// kept per thread and reused.
class RadixQueue {
public:
    struct Entry {
        uint32_t f, g, node;
    };

    void clear() {
        for (auto& b : bucket_) b.clear();
        last_ = 0;
        size_ = 0;
    }
    bool empty() const { return size_ == 0; }
    size_t size() const { return size_; }
    void push(uint32_t f, uint32_t g, uint32_t node) {
        bucket_[slot(f)].push_back({f, g, node});
        ++size_;
    }
    // The caller knows the queue is not empty.
    Entry pop() {
        if (bucket_[0].empty()) {
            int k = 1;
            while (bucket_[k].empty()) ++k;
            std::vector<Entry>& b = bucket_[k];
            uint32_t least = b[0].f;
            for (const Entry& e : b) least = std::min(least, e.f);
            last_ = least;
            for (const Entry& e : b) bucket_[slot(e.f)].push_back(e);
            b.clear();
        }
        const Entry e = bucket_[0].back();
        bucket_[0].pop_back();
        --size_;
        return e;
    }
    size_t bytes() const {
        size_t n = 0;
        for (const auto& b : bucket_) n += b.capacity() * sizeof(Entry);
        return n;
    }

private:
    int slot(uint32_t f) const { return f == last_ ? 0 : 32 - __builtin_clz(f ^ last_); }
    std::vector<Entry> bucket_[33];
    uint32_t last_ = 0;
    size_t size_ = 0;
};

// Map: const CSpaceMap, or LazyCSpaceMap (which certifies a node when the
// search first looks at it).
template <class Map>
class Searcher {
public:
    Searcher(Map& map, const JointVec& w)
        : map_(map), g_(map.grid()), w_(w), dirs_(make_dirs(map.grid().spacing, w)), st_(map.grid().size()) {
        for (int k = 0; k < dirs_.count; ++k) {
            const int* d = dirs_.d[k];
            idx_delta_[k] = (static_cast<long>(d[0]) * g_.n[1] + d[1]) * g_.n[2] + d[2];
            bit_delta_[k] = static_cast<long>(map_.bit_of(1 + d[0], 1 + d[1], 1 + d[2])) -
                            static_cast<long>(map_.bit_of(1, 1, 1));
        }
        for (int m = 1; m < 8; ++m) {
            double acc = 0;
            for (int j = 0; j < 3; ++j)
                if (m & (1 << j)) acc += w_[j] * w_[j];
            set_len_[m] = g_.spacing * std::sqrt(acc);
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

    // The grid distance on an empty grid, from real step lengths: the least
    // total length of steps whose axis counts are the offsets |d_j|.  The
    // step length f(S) = spacing sqrt(sum_{j in S} w_j^2) of the axis set S
    // is submodular, so the least sum is its Lovasz extension: sort the
    // offsets d1 >= d2 >= d3, take d3 steps on all three axes, d2 - d3 on the
    // two largest, d1 - d2 on the largest alone.  N(d) = that sum is a norm
    // (convex, symmetric, homogeneous) with N(step) = the step's real length
    // <= its integer cost, so N is consistent (triangle inequality), and
    // taking alpha the short way is the smaller of two such distances, still
    // consistent.  Rounded down (heuristic_units): floor(x + y) <= floor(x)
    // + ceil(y) keeps it so against the rounded-up costs.  It is never below
    // the Euclidean distance, so A* expands no more nodes than with it.
    uint32_t heuristic(const int* c) const {
        int d[3];
        for (int j = 0; j < 3; ++j) {
            d[j] = std::abs(c[j] - goal_c_[j]);
            if (j == 0 && g_.wrap_alpha) d[j] = std::min(d[j], g_.n[0] - d[j]);
        }
        // Axis order by offset, largest first (three compares).
        int i1 = 0, i2 = 1, i3 = 2;
        if (d[i1] < d[i2]) std::swap(i1, i2);
        if (d[i2] < d[i3]) std::swap(i2, i3);
        if (d[i1] < d[i2]) std::swap(i1, i2);
        const double len = d[i3] * set_len_[7] + (d[i2] - d[i3]) * set_len_[(1 << i1) | (1 << i2)] +
                           (d[i1] - d[i2]) * set_len_[1 << i1];
        return static_cast<uint32_t>(heuristic_units(len));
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
            case PlannerKind::kDijkstra: ok = dijkstra(start, goal, lim, &r, &timed_out); break;
            case PlannerKind::kAStar: ok = best_first(start, goal, true, lim, &r, &timed_out); break;
            case PlannerKind::kBfs: ok = bfs(start, goal, lim, &r, &timed_out); break;
            case PlannerKind::kBellmanFord: ok = bellman_ford(start, goal, lim, &r, &timed_out); break;
        }
        r.touched_bytes = st_.bytes() + queue_bytes_ + dial_bytes_;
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
    bool over(const SearchLimits& lim, uint64_t expanded) const {
        if (lim.max_expansions && expanded >= lim.max_expansions) return true;
        if (lim.timeout_s > 0 && (expanded & 1023) == 0)
            return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0_).count() > lim.timeout_s;
        return false;
    }

    // Dijkstra with a bucket ring (DialRing), buckets W wide where W is the
    // least step cost (Dial 1969 with Dinitz's 1978 bucket width).  Every
    // open label lies within max_cost of the lowest, so floor(max_cost / W)
    // + 2 buckets cover them.  All labels in the lowest bucket are final: a
    // cheaper path to such a node would leave the settled set through some
    // open node y, costing at least label(y) + W, which is beyond the bucket.
    // So the lowest bucket may be settled in any order, like Dijkstra's ties,
    // and relaxing out of it only ever reaches later buckets; it is scanned
    // once and emptied.  The order matters for speed only: the bucket (a
    // shell one step thick around the start) is radix-sorted by node index,
    // so it is swept through memory and each label and occupancy line is
    // reused by neighbouring expansions while in cache.  One-unit buckets
    // (strict least-label order) scattered the reads over the whole frontier
    // and cost 1.6-2x the time (ch8_2, 2 deg: 195-235 ms against 115-130).  When the lowest bucket holds the goal, the
    // goal's label is final and the search stops, having settled every node
    // of a lower bucket.  Each node is settled once with its exact distance,
    // and the path is read back from labels that are the exact distances for
    // every node nearer than the goal, so it is the path any order of
    // Dijkstra finds (tested against the heap on every scenario).
    bool dijkstra(size_t start, size_t goal, const SearchLimits& lim, SearchResult* r, bool* timed_out) {
        uint32_t max_cost = 0, min_cost = ~uint32_t{0};
        for (int k = 0; k < dirs_.count; ++k) {
            max_cost = std::max(max_cost, dirs_.cost[k]);
            min_cost = std::min(min_cost, dirs_.cost[k]);
        }
        const uint32_t width = std::max<uint32_t>(min_cost, 1);
        const size_t nb = static_cast<size_t>(max_cost / width) + 2;
        const DivU32 divw(width);
        thread_local DialRing ring;
        ring.reset(nb);
        const DivU32 div2(static_cast<uint32_t>(g_.n[2])), div1(static_cast<uint32_t>(g_.n[1]));
        const uint32_t n1 = static_cast<uint32_t>(g_.n[1]), n2 = static_cast<uint32_t>(g_.n[2]);
        int c[3], nc[3];
        st_.set(start, 0);
        ring.add(0, static_cast<uint32_t>(start));
        size_t open = 1;
        uint32_t cur = 0;  // index of the current bucket (labels cur W .. cur W + W - 1)
        size_t cb = 0;     // its ring position
        bool found = false;
        // Local copies: the compiler cannot keep members in registers across
        // the stores into the label array and the buckets.
        long idx_d[26], bit_d[26];
        uint32_t cost_d[26];
        for (int k = 0; k < 26; ++k) {
            idx_d[k] = idx_delta_[k];
            bit_d[k] = bit_delta_[k];
            cost_d[k] = dirs_.cost[k];
        }
        const auto relax = [&](size_t v, uint32_t ng) {
            if (ng >= st_.g_or_inf(v)) return;  // a settled label is never beaten
            st_.set(v, ng);
            size_t b = cb + (divw.div(ng) - cur);
            if (b >= nb) b -= nb;
            ring.add(b, static_cast<uint32_t>(v));
            ++open;
        };
        while (open > 0) {
            const size_t nbk = ring.next(cb);
            cur += static_cast<uint32_t>(nbk >= cb ? nbk - cb : nbk + nb - cb);
            cb = nbk;
            if (divw.div(st_.g_or_inf(goal)) == cur) {
                if (lim.max_expansions && r->expanded >= lim.max_expansions) {
                    *timed_out = true;
                    break;
                }
                ++r->expanded;
                found = true;
                break;
            }
            std::vector<uint32_t>& B = ring.bucket[cb];
            r->peak_open = std::max(r->peak_open, open);
            // Index order: a sweep through memory (see above).  Small buckets
            // are not worth the passes.
            if (B.size() > 256) radix_sort(&B);
            for (size_t i = 0; i < B.size(); ++i) {
                const uint32_t u = B[i];
                const uint32_t gu = st_.get(u);
                // Stale (improved since it was queued) or already settled.
                if ((gu & kFlag) || divw.div(gu) != cur) continue;
                if (over(lim, r->expanded)) {
                    *timed_out = true;
                    break;
                }
                st_.set(u, gu | kFlag);
                ++r->expanded;
                const uint32_t q = div2.div(u);
                c[2] = static_cast<int>(u - q * n2);
                c[0] = static_cast<int>(div1.div(q));
                c[1] = static_cast<int>(q - static_cast<uint32_t>(c[0]) * n1);
                if (interior(c)) {
                    const size_t bu = map_.bit_of(c[0], c[1], c[2]);
                    for (int k = 0; k < 26; ++k)
                        if (map_.free_bit(bu + bit_d[k])) relax(u + idx_d[k], gu + cost_d[k]);
                } else {
                    for (int k = 0; k < dirs_.count; ++k) {
                        size_t v;
                        if (neighbour(c, k, &v, nc)) relax(v, gu + dirs_.cost[k]);
                    }
                }
            }
            if (*timed_out) break;
            open -= B.size();
            ring.clear(cb);
        }
        dial_bytes_ = ring.bytes();
        // Leave the ring empty for the next search on this thread.
        for (size_t w = 0; w < ring.nonempty.size(); ++w)
            while (ring.nonempty[w]) ring.clear((w << 6) | static_cast<size_t>(__builtin_ctzll(ring.nonempty[w])));
        return found;
    }

    // A* (astar) or Dijkstra (h = 0) with lazy deletion: an improved label
    // pushes a new entry and the stale one is skipped when it surfaces.
    bool best_first(size_t start, size_t goal, bool astar, const SearchLimits& lim, SearchResult* r,
                    bool* timed_out) {
        int c[3], nc[3];
        g_.coords(start, c);
        st_.set(start, 0);
        thread_local RadixQueue open;
        open.clear();
        open.push(astar ? heuristic(c) : 0, 0, static_cast<uint32_t>(start));
        bool found = false;
        while (!open.empty()) {
            if (over(lim, r->expanded)) {
                *timed_out = true;
                break;
            }
            r->peak_open = std::max(r->peak_open, open.size());
            const RadixQueue::Entry top = open.pop();
            const size_t u = top.node;
            const uint32_t ru = st_.get(u);
            if ((ru & kFlag) || top.g != ru) continue;  // stale entry
            st_.set(u, ru | kFlag);  // closed
            ++r->expanded;
            if (u == goal) {
                found = true;
                break;
            }
            const uint32_t gu = ru & kInf;
            g_.coords(u, c);
            const bool in = interior(c);
            const size_t bu = in ? map_.bit_of(c[0], c[1], c[2]) : 0;
            for (int k = 0; k < dirs_.count; ++k) {
                size_t v;
                if (in) {
                    if (!map_.free_bit(bu + bit_delta_[k])) continue;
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
                if (ng >= st_.g_or_inf(v)) continue;
                st_.set(v, ng);  // open (again, only ever with an inconsistent heuristic)
                open.push(ng + (astar ? heuristic(nc) : 0), ng, static_cast<uint32_t>(v));
            }
        }
        queue_bytes_ = open.bytes();
        return found;
    }

    bool bfs(size_t start, size_t goal, const SearchLimits& lim, SearchResult* r, bool* timed_out) {
        std::deque<uint32_t> q;
        int c[3], nc[3];
        st_.set(start, 0);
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
            const uint32_t du = st_.get(u);
            g_.coords(u, c);
            for (int k = 0; k < dirs_.count; ++k) {
                size_t v;
                if (!neighbour(c, k, &v, nc)) continue;
                if (st_.get(v) != kInf) continue;
                st_.set(v, du + 1);
                q.push_back(static_cast<uint32_t>(v));
            }
        }
        return false;
    }

    bool bellman_ford(size_t start, size_t goal, const SearchLimits& lim, SearchResult* r, bool* timed_out) {
        std::deque<uint32_t> q;
        int c[3], nc[3];
        st_.set(start, 0 | kFlag);  // label 0, queued
        q.push_back(static_cast<uint32_t>(start));
        while (!q.empty()) {
            if (over(lim, r->expanded)) {
                *timed_out = true;
                return false;
            }
            r->peak_open = std::max(r->peak_open, q.size());
            const size_t u = q.front();
            q.pop_front();
            const uint32_t gu = st_.get(u) & kInf;
            st_.set(u, gu);  // no longer queued
            ++r->expanded;
            // A label no smaller than the goal's cannot improve it (costs > 0).
            if (gu >= st_.g_or_inf(goal)) continue;
            g_.coords(u, c);
            for (int k = 0; k < dirs_.count; ++k) {
                size_t v;
                if (!neighbour(c, k, &v, nc)) continue;
                const uint32_t ng = gu + dirs_.cost[k];
                const uint32_t rv = st_.get(v);
                if (ng >= (rv & kInf)) continue;
                const bool queued = rv & kFlag;
                st_.set(v, ng | kFlag);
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

    Map& map_;
    const JointGrid& g_;
    JointVec w_;
    Dirs dirs_;
    NodeStore st_;
    size_t queue_bytes_ = 0;
    size_t dial_bytes_ = 0;
    int goal_c_[3] = {0, 0, 0};
    long idx_delta_[27] = {};
    long bit_delta_[27] = {};
    double set_len_[8] = {};  // real length of a step on axis set m (bit j = axis j)
    std::chrono::steady_clock::time_point t0_;
};

}  // namespace

SearchResult search_grid(const CSpaceMap& map, size_t start, size_t goal, PlannerKind kind,
                         const JointVec& weights, const SearchLimits& limits) {
    Searcher<const CSpaceMap> s(map, weights);
    return s.run(start, goal, kind, limits);
}

SearchResult search_grid(LazyCSpaceMap& map, size_t start, size_t goal, PlannerKind kind,
                         const JointVec& weights, const SearchLimits& limits) {
    Searcher<LazyCSpaceMap> s(map, weights);
    return s.run(start, goal, kind, limits);
}

}  // namespace armsim
