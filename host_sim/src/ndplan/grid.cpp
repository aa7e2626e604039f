#include "armsim/ndplan/grid.hpp"

#include <cmath>
#include <sstream>
#include <stdexcept>
#include <string>

#include "armsim/graph_search.hpp"

namespace armsim {
namespace nd {

namespace {
std::string num(double v) {
    std::ostringstream os;
    os << v;
    return os.str();
}
[[noreturn]] void bad(int axis, const std::string& why) {
    throw std::invalid_argument("axis " + std::to_string(axis) + ": " + why);
}
}  // namespace

NdGrid NdGrid::make(int dim, const double* lo, const double* hi, const double* step, const bool* wrap) {
    if (dim < kMinDim || dim > kMaxDim)
        throw std::invalid_argument("dimension must be an integer in [" + std::to_string(kMinDim) + ", " +
                                    std::to_string(kMaxDim) + "], got " + std::to_string(dim));
    NdGrid g;
    g.dim = dim;
    long double total = 1;
    for (int a = 0; a < dim; ++a) {
        if (!std::isfinite(lo[a]) || !std::isfinite(hi[a]) || !(hi[a] > lo[a]))
            bad(a, "range must be finite with hi > lo, got [" + num(lo[a]) + ", " + num(hi[a]) + "]");
        const double range = hi[a] - lo[a];
        if (!std::isfinite(step[a]) || !(step[a] > 0) || step[a] > range)
            bad(a, "step must be in (0, " + num(range) + "] (the range), got " + num(step[a]));
        const double k = range / step[a];
        g.lo[a] = lo[a];
        g.step[a] = step[a];
        g.wrap[a] = wrap && wrap[a];
        if (g.wrap[a]) {
            const double kr = std::round(k);
            if (std::fabs(k - kr) > 1e-6 || kr < 3)
                bad(a, "a wrapping range must be a whole number (>= 3) of steps, got " + num(range) + " / " +
                           num(step[a]) + " = " + num(k));
            g.count[a] = static_cast<int>(kr);
        } else {
            if (k + 1 > 2147483647.0) bad(a, "more than 2^31 nodes");
            g.count[a] = static_cast<int>(std::floor(k + 1e-9)) + 1;
        }
        total *= g.count[a];
    }
    if (total > 4611686018427387904.0L)
        throw std::invalid_argument("the grid has more than 2^62 nodes (" + num(static_cast<double>(total)) +
                                    "): use a larger step");
    uint64_t s = 1;
    for (int a = dim - 1; a >= 0; --a) {
        g.stride[a] = s;
        s *= static_cast<uint64_t>(g.count[a]);
    }
    g.total = s;
    return g;
}

Values NdGrid::values(const int* c) const {
    Values v{};
    for (int a = 0; a < dim; ++a) v[a] = value(a, c[a]);
    return v;
}

bool NdGrid::nearest(const double* x, int* c) const {
    for (int a = 0; a < dim; ++a) {
        const double k = std::round((x[a] - lo[a]) / step[a]);
        if (wrap[a]) {
            double m = std::fmod(k, static_cast<double>(count[a]));
            if (m < 0) m += count[a];
            c[a] = static_cast<int>(m);
            continue;
        }
        const double u = (x[a] - lo[a]) / step[a];
        if (!(u >= -0.5 - 1e-9) || !(u <= count[a] - 0.5 + 1e-9)) return false;
        c[a] = static_cast<int>(std::min<double>(std::max<double>(k, 0), count[a] - 1));
    }
    return true;
}

uint64_t direction_count(int dim, int max_axes) {
    uint64_t total = 0, binom = 1;
    for (int j = 1; j <= max_axes && j <= dim; ++j) {
        binom = binom * static_cast<uint64_t>(dim - j + 1) / static_cast<uint64_t>(j);
        total += binom << j;
    }
    return total;
}

std::vector<Direction> make_directions(const NdGrid& g, const double* weights, int max_axes) {
    if (max_axes < 1 || max_axes > g.dim)
        throw std::invalid_argument("max_axes must be in [1, " + std::to_string(g.dim) + "], got " +
                                    std::to_string(max_axes));
    for (int a = 0; a < g.dim; ++a)
        if (!std::isfinite(weights[a]) || !(weights[a] > 0)) bad(a, "weight must be > 0, got " + num(weights[a]));
    std::vector<Direction> out;
    out.reserve(direction_count(g.dim, max_axes));
    int d[kMaxDim];
    for (int a = 0; a < g.dim; ++a) d[a] = -1;
    for (;;) {
        int nz = 0;
        for (int a = 0; a < g.dim; ++a) nz += d[a] != 0;
        if (nz >= 1 && nz <= max_axes) {
            Direction s;
            // The length is s0 sqrt(sum w^2 (s_i/s0)^2 d^2): with equal steps
            // the ratios are exactly 1 and the sum is term for term the 3-D
            // planner's spacing * sqrt(w0^2 da^2 + w1^2 ds^2 + w2^2 de^2), so
            // the rounded-up integers agree to the unit.
            double acc = 0;
            for (int a = 0; a < g.dim; ++a) {
                const double r = g.step[a] / g.step[0];
                acc += weights[a] * weights[a] * r * r * d[a] * d[a];
                s.d[a] = static_cast<int8_t>(d[a]);
                s.delta += d[a] * static_cast<int64_t>(g.stride[a]);
            }
            s.cost = step_cost_units(g.step[0] * std::sqrt(acc));
            out.push_back(s);
        }
        int a = g.dim - 1;
        while (a >= 0 && d[a] == 1) d[a--] = -1;
        if (a < 0) break;
        ++d[a];
    }
    return out;
}

}  // namespace nd
}  // namespace armsim
