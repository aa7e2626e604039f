// The joint grid and the bit-packed occupancy map over it (cspace_map.hpp).
#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

#include "armsim/cspace_map.hpp"
#include "armsim/kinematics.hpp"

namespace armsim {

JointGrid JointGrid::make(const ArmModel& arm, double spacing_deg) {
    if (!(spacing_deg >= 0.1) || !std::isfinite(spacing_deg))
        throw std::invalid_argument("grid spacing must be a finite number >= 0.1 deg, got " +
                                    std::to_string(spacing_deg));
    JointGrid g;
    g.spacing = spacing_deg * kRadPerDeg;
    const double range_a = (arm.q_max[0] - arm.q_min[0]) * kDegPerRad;
    g.wrap_alpha = std::fabs(range_a - 360.0) < 1e-9;
    for (int j = 0; j < 3; ++j) {
        const double range_deg = (arm.q_max[j] - arm.q_min[j]) * kDegPerRad;
        if (!(range_deg >= 0))
            throw std::invalid_argument("joint " + std::to_string(j) + " range is empty");
        g.lo[j] = arm.q_min[j];
        const double k = range_deg / spacing_deg;
        if (j == 0 && g.wrap_alpha) {
            const double kr = std::round(k);
            if (std::fabs(k - kr) > 1e-6)
                throw std::invalid_argument("grid spacing " + std::to_string(spacing_deg) +
                                            " deg does not divide the 360 deg alpha circle");
            g.n[j] = static_cast<int>(kr);  // no node duplicated at +180
        } else {
            // Nodes at the breakpoints, both ends included when they fall on one.
            g.n[j] = static_cast<int>(std::floor(k + 1e-9)) + 1;
        }
    }
    return g;
}

JointVec JointGrid::node(int ia, int is, int ie) const {
    return JointVec(lo[0] + ia * spacing, lo[1] + is * spacing, lo[2] + ie * spacing);
}

JointVec JointGrid::node(size_t idx) const {
    int c[3];
    coords(idx, c);
    return node(c[0], c[1], c[2]);
}

bool JointGrid::nearest(const JointVec& q, int* c) const {
    for (int j = 0; j < 3; ++j) {
        double v = q[j] - lo[j];
        if (j == 0 && wrap_alpha) v = wrap_angle(v - kPi) + kPi;  // to [0, 2pi)
        long k = std::lround(v / spacing);
        if (j == 0 && wrap_alpha) {
            k %= n[0];
            if (k < 0) k += n[0];
        } else if (k < 0 || k >= n[j]) {
            if (v < -0.5 * spacing - 1e-12 || v > (n[j] - 1 + 0.5) * spacing + 1e-12) return false;
            k = std::clamp<long>(k, 0, n[j] - 1);
        }
        c[j] = static_cast<int>(k);
    }
    return true;
}

CSpaceMap::CSpaceMap(const JointGrid& g, MapMethod m) : grid_(g), method_(m) {
    const size_t slab = static_cast<size_t>(g.n[1]) * g.n[2];
    slab_bits_ = (slab + 63) / 64 * 64;
    bits_.assign(slab_bits_ / 64 * g.n[0], 0);
}

size_t CSpaceMap::count_free() const {
    size_t n = 0;
    for (uint64_t w : bits_) n += static_cast<size_t>(__builtin_popcountll(w));
    return n;
}

}  // namespace armsim
