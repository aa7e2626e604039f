#include "armsim/ndplan/occupancy.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <stdexcept>

#include <time.h>

namespace armsim {
namespace nd {

const char* to_string(OccupancyMethod m) {
    switch (m) {
        case OccupancyMethod::kAuto: return "auto";
        case OccupancyMethod::kHalfspace: return "halfspace";
        case OccupancyMethod::kLp: return "lp";
    }
    return "unknown";
}

bool occupancy_from_string(const std::string& s, OccupancyMethod* out) {
    for (OccupancyMethod m : {OccupancyMethod::kAuto, OccupancyMethod::kHalfspace, OccupancyMethod::kLp})
        if (s == to_string(m)) {
            *out = m;
            return true;
        }
    return false;
}

HullOccupancy::HullOccupancy(const NdGrid& grid, std::vector<ConvexPiece> pieces, const double* margin,
                             OccupancyMethod method)
    : grid_(grid), pieces_(std::move(pieces)), method_(method) {
    const auto t0 = std::chrono::steady_clock::now();
    const int n = grid_.dim;
    if (method_ == OccupancyMethod::kAuto)
        method_ = n <= kAutoHalfspaceMaxDim ? OccupancyMethod::kHalfspace : OccupancyMethod::kLp;
    for (int a = 0; a < n; ++a) {
        if (!std::isfinite(margin[a]) || margin[a] < 0)
            throw std::invalid_argument("margin on axis " + std::to_string(a) + " must be finite and >= 0");
        r_[a] = grid_.step[a] / 2 + margin[a];
    }
    stats_.pieces = pieces_.size();
    std::vector<Values> lo(pieces_.size()), hi(pieces_.size());
    for (size_t p = 0; p < pieces_.size(); ++p) {
        const ConvexPiece& pc = pieces_[p];
        if (pc.points.size() % static_cast<size_t>(n) != 0)
            throw std::invalid_argument("piece " + std::to_string(p) + ": point data is not a multiple of " +
                                        std::to_string(n) + " coordinates");
        const size_t k = pc.count(n);
        try {
            check_hull_points(pc.points.data(), k, n);
        } catch (const std::invalid_argument& e) {
            throw std::invalid_argument("piece " + std::to_string(p) + ": " + e.what());
        }
        for (int a = 0; a < n; ++a) {
            lo[p][a] = HUGE_VAL;
            hi[p][a] = -HUGE_VAL;
        }
        for (size_t j = 0; j < k; ++j)
            for (int a = 0; a < n; ++a) {
                lo[p][a] = std::min(lo[p][a], pc.points[j * n + a]);
                hi[p][a] = std::max(hi[p][a], pc.points[j * n + a]);
            }
    }
    hs_.resize(pieces_.size());
    hs_state_.assign(pieces_.size(), 0);
    lp_.resize(pieces_.size());

    // Entries: every piece, plus copies one period over on wrapping axes
    // where its grown box reaches past an end of the axis.
    for (size_t p = 0; p < pieces_.size(); ++p) {
        std::vector<Values> shifts(1, Values{});
        for (int a = 0; a < n; ++a) {
            if (!grid_.wrap[a]) continue;
            const double period = grid_.count[a] * grid_.step[a];
            const double first = grid_.lo[a], last = grid_.value(a, grid_.count[a] - 1);
            const long m0 = static_cast<long>(std::floor((first - (hi[p][a] + r_[a])) / period));
            const long m1 = static_cast<long>(std::ceil((last - (lo[p][a] - r_[a])) / period));
            std::vector<Values> next;
            for (const Values& s : shifts)
                for (long m = m0; m <= m1; ++m) {
                    const double sh = m * period;
                    if (hi[p][a] + r_[a] + sh < first || lo[p][a] - r_[a] + sh > last) continue;
                    Values t = s;
                    t[a] = sh;
                    next.push_back(t);
                }
            shifts.swap(next);
        }
        for (const Values& s : shifts) {
            entries_.push_back({p, s});
            Values blo{}, bhi{};
            for (int a = 0; a < n; ++a) {
                blo[a] = lo[p][a] - r_[a] + s[a];
                bhi[a] = hi[p][a] + r_[a] + s[a];
            }
            box_lo_.push_back(blo);
            box_hi_.push_back(bhi);
        }
    }
    stats_.entries = entries_.size();

    // Prefilter bitsets.  A coordinate a hair outside a box still counts as
    // inside (the prefilter may only pass more than the exact test).
    words_ = (entries_.size() + 63) / 64;
    size_t total = 0;
    for (int a = 0; a < n; ++a) {
        axis_base_.push_back(total);
        total += static_cast<size_t>(grid_.count[a]) * words_;
    }
    table_.assign(total, 0);
    for (size_t e = 0; e < entries_.size(); ++e)
        for (int a = 0; a < n; ++a) {
            const double tol = 1e-9 * (std::fabs(box_lo_[e][a]) + std::fabs(box_hi_[e][a]) + grid_.step[a]);
            const long c0 = std::max<long>(0, static_cast<long>(std::ceil((box_lo_[e][a] - tol - grid_.lo[a]) / grid_.step[a])));
            const long c1 = std::min<long>(grid_.count[a] - 1,
                                           static_cast<long>(std::floor((box_hi_[e][a] + tol - grid_.lo[a]) / grid_.step[a])));
            for (long c = c0; c <= c1; ++c) table_[axis_base_[a] + c * words_ + e / 64] |= uint64_t{1} << (e % 64);
        }
    scratch_.resize(words_);
    stats_.bytes += table_.size() * sizeof(uint64_t);
    stats_.setup_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

namespace {
double thread_cpu() {
    timespec t{};
    clock_gettime(CLOCK_THREAD_CPUTIME_ID, &t);
    return t.tv_sec + 1e-9 * t.tv_nsec;
}
}  // namespace

// Half-spaces of piece p; false when Qhull failed (the piece then uses the LP).
bool HullOccupancy::build(size_t p) {
    if (hs_state_[p] == 0) {
        const auto t0 = std::chrono::steady_clock::now();
        const double c0 = thread_cpu();
        const int n = grid_.dim;
        try {
            hs_[p] = grown_halfspaces(pieces_[p].points.data(), pieces_[p].count(n), n, r_.data(), &stats_.qhull);
            hs_state_[p] = 1;
            ++stats_.hulled;
            stats_.halfspaces += hs_[p].size();
            stats_.bytes += hs_[p].size() * (n + 1) * sizeof(double);
        } catch (const std::runtime_error&) {
            hs_state_[p] = 2;
            ++stats_.qhull_fallbacks;
        }
        stats_.build_cpu_s += thread_cpu() - c0;
        stats_.build_s += std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    }
    return hs_state_[p] == 1;
}

const HalfSpaces& HullOccupancy::halfspaces(size_t i) {
    build(i);
    return hs_[i];
}

HullOccupancy::~HullOccupancy() = default;

bool HullOccupancy::exact(size_t e, const double* x) {
    const Entry& en = entries_[e];
    // Building a piece's half-spaces is hull time, not test time.
    const bool use_hs = method_ == OccupancyMethod::kHalfspace && build(en.piece);
    const auto t0 = std::chrono::steady_clock::now();
    const int n = grid_.dim;
    double y[kMaxDim];
    for (int a = 0; a < n; ++a) y[a] = x[a] - en.shift[a];
    bool in = false;
    if (use_hs) {
        in = hs_[en.piece].contains(y);
    } else {
        const ConvexPiece& pc = pieces_[en.piece];
        const size_t k = pc.count(n);
        for (size_t j = 0; j < k && !in; ++j) {
            bool near = true;
            for (int a = 0; a < n && near; ++a) near = std::fabs(pc.points[j * n + a] - y[a]) <= r_[a];
            in = near;
        }
        if (in) {
            ++stats_.point_hits;
        } else {
            std::unique_ptr<LpHull>& lp = lp_[en.piece];
            if (!lp) {
                lp.reset(new LpHull(pc.points.data(), k, n));
                stats_.bytes += k * (n + 1) * sizeof(double);
            }
            const uint64_t f0 = lp->failures();
            in = lp->contains(y, r_.data());
            ++stats_.lp_solves;
            stats_.lp_failures += lp->failures() - f0;
        }
    }
    stats_.exact_s += std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    return in;
}

// Exact test of x against the entries whose bit is set in mask.
bool HullOccupancy::candidates(const double* x, const uint64_t* mask) {
    for (size_t w = 0; w < words_; ++w)
        for (uint64_t m = mask[w]; m; m &= m - 1) {
            ++stats_.candidates;
            if (exact(w * 64 + static_cast<size_t>(__builtin_ctzll(m)), x)) return true;
        }
    return false;
}

bool HullOccupancy::blocked(const int* c) {
    ++stats_.queries;
    const int n = grid_.dim;
    uint64_t* acc = scratch_.data();
    const uint64_t* row = &table_[axis_base_[0] + static_cast<size_t>(c[0]) * words_];
    uint64_t any = 0;
    for (size_t w = 0; w < words_; ++w) any |= acc[w] = row[w];
    for (int a = 1; a < n && any; ++a) {
        row = &table_[axis_base_[a] + static_cast<size_t>(c[a]) * words_];
        any = 0;
        for (size_t w = 0; w < words_; ++w) any |= acc[w] &= row[w];
    }
    if (!any) return false;
    const Values x = grid_.values(c);
    const bool b = candidates(x.data(), acc);
    stats_.blocked += b;
    return b;
}

bool HullOccupancy::blocked_point(const double* x, bool prefilter) {
    const int n = grid_.dim;
    std::vector<uint64_t> mask(words_, 0);
    for (size_t e = 0; e < entries_.size(); ++e) {
        bool in = true;
        for (int a = 0; a < n && in && prefilter; ++a) in = x[a] >= box_lo_[e][a] && x[a] <= box_hi_[e][a];
        if (in) mask[e / 64] |= uint64_t{1} << (e % 64);
    }
    return candidates(x, mask.data());
}

}  // namespace nd
}  // namespace armsim
