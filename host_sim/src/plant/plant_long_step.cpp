// Integrator::kLongStep of armsim::Plant (plant.hpp): classical RK4 over
// several reference substeps at once where the checks below allow it, the
// reference substep (plant_rk4.cpp) everywhere else.
//
// A long step of length h from y0 is accepted only if all of these hold:
//  - error: the embedded third-order solution y0 + h (k1 + 2 k2 + 2 k3 + k5) / 6,
//    k5 = f(y1) (a classical pair for RK4), differs from RK4's y1 by at most
//    LongStepTolerance in every component.  That difference, h (k4 - k5) / 6,
//    is the local error of the third-order solution, so it over-states
//    RK4's own (one order higher);
//  - no sliding joint stops: its rate keeps its sign at every stage and at
//    the end, with a margin: the smallest |rate| exceeds the second
//    difference of the rates (start, the mean of the two mid stages, end),
//    the most a smooth rate can dip between those points (a quadratic
//    through them dips below its sampled values by at most an eighth of it);
//  - no stuck joint breaks free: the largest |holding torque| at the stages
//    plus their second difference stays at most the static friction.
// So every stick, slip or reversal falls in a step that fails the checks,
// and that interval is integrated by reference substeps, which decide the
// transition at the same substep boundary, by the same code, as
// Integrator::kFixed.  A joint sliding from rest (rate exactly 0) or a stuck
// joint that breaks free at the start also takes reference substeps.
#include <algorithm>
#include <cmath>

#include "armsim/plant.hpp"
#include "plant_internal.hpp"

namespace armsim {

using plant_detail::advance;
using plant_detail::kResync;
using plant_detail::kSmall;
using plant_detail::rk4_fast_stages;
using plant_detail::Rk4Stages;
using plant_detail::sgn;
using plant_detail::small_expm;

namespace {
// The largest value of |f| on a step from f at the start, the two mid stages
// and the end, with the dip allowance of the file comment.
inline double bound_abs(double f0, double f2, double f3, double f4, double f5) {
    const double m = std::max(std::max(std::max(std::fabs(f0), std::fabs(f2)), std::max(std::fabs(f3), std::fabs(f4))),
                              std::fabs(f5));
    return m + std::fabs(f0 - (f2 + f3) + f5);
}
// The smallest value of dir f on the step, less the dip allowance.
inline double bound_min(double dir, double f0, double f2, double f3, double f4, double f5) {
    const double m = std::min(std::min(dir * f0, dir * f2), std::min(std::min(dir * f3, dir * f4), dir * f5));
    return m - std::fabs(f0 - (f2 + f3) + f5);
}
}  // namespace

template <bool kFriction>
bool Plant::long_step(double h, double* err_ratio) {
    *err_ratio = -1.0;  // refused for a stick/slip event, not for the error
    constexpr bool kThesis = false;
    const unsigned stuck = kFriction ? stuck_ : 0u;
    double dir[3] = {0, 0, 0}, fsd[3] = {0, 0, 0}, fsv[3] = {0, 0, 0};
    if (kFriction)
        for (int i = 0; i < 3; ++i) {
            if (stuck & (1u << i)) continue;
            if (y_.xd[i] == 0.0) return false;  // sliding from rest: the reference decides
            dir[i] = sgn(y_.xd[i]);
            fsv[i] = k_.fs * dir[i];
            fsd[i] = fsv[i] * ex_[i];
        }
    double a1[3], a5[3], d1[3], d5[3];
    double h1[3], h2[3], h3[3], h4[3], h5[3];
    double* const hold1 = stuck ? h1 : nullptr;
    eom::evaluate<kThesis, kFriction, eom::Order::kFast>(k_, trig_, y_.xd, y_.i, cmd_, fsd, stuck, a1, d1, hold1);
    if (kFriction && stuck)
        for (int i = 0; i < 3; ++i)
            if ((stuck & (1u << i)) && std::fabs(h1[i]) - k_.fs > 0.0) return false;  // breaks free now
    const Y& y0 = y_;
    // The reference substep's stages over the whole step.  Their static
    // friction is that of a rate keeping its sign dir, which is checked
    // below before the step is accepted.
    Rk4Stages st;
    rk4_fast_stages<kThesis, kFriction, true>(k_, trig_, cmd_, y0.x, y0.xd, y0.i, a1, d1, fsd, fsv, dir, stuck, h,
                                        stuck ? h2 : nullptr, stuck ? h3 : nullptr, stuck ? h4 : nullptr, &st);
    const double *const v2 = st.v2, *const v3 = st.v3, *const v4 = st.v4;
    const double *const a4 = st.a4, *const d4 = st.d4, *const dx = st.dx, *const dv = st.dv;
    const double h6 = h / 6.0;
    Y y1;
    for (int i = 0; i < 3; ++i) {
        y1.x[i] = st.x1[i];
        y1.xd[i] = st.xd1[i];
        y1.i[i] = st.i1[i];
    }
    // The end: sign checks first (cheap), then k5 = f(y1).
    if (kFriction)
        for (int i = 0; i < 3; ++i) {
            if (stuck & (1u << i)) continue;
            if (!(bound_min(dir[i], y0.xd[i], v2[i], v3[i], v4[i], y1.xd[i]) > 0.0)) return false;
        }
    const eom::Trig t1 = advance(trig_, dx[1], dx[1] + dx[2], y1.x[1], y1.x[1] + y1.x[2]);
    double ex1[3] = {1, 1, 1}, fst[3] = {0, 0, 0};
    for (int i = 0; i < 3; ++i) {
        if (!kFriction) break;
        const double dca = dir[i] * dv[i];
        ex1[i] = stuck & (1u << i) ? ex_[i] : std::fabs(dca) <= kSmall ? ex_[i] * small_expm(dca)
                                                                         : std::exp(-std::fabs(y1.xd[i]));
        fst[i] = fsv[i] * ex1[i];
    }
    eom::evaluate<kThesis, kFriction, eom::Order::kFast>(k_, t1, y1.xd, y1.i, cmd_, fst, stuck, a5, d5,
                                                         stuck ? h5 : nullptr);
    if (kFriction && stuck)
        for (int i = 0; i < 3; ++i)
            if ((stuck & (1u << i)) && bound_abs(h1[i], h2[i], h3[i], h4[i], h5[i]) > k_.fs) return false;
    const LongStepTolerance& tol = opt_.long_step_tol;
    double ratio = 0.0;
    for (int i = 0; i < 3; ++i) {
        ratio = std::max(ratio, std::fabs(h6 * (v4[i] - y1.xd[i])) * (1.0 / tol.angle_rad));
        ratio = std::max(ratio, std::fabs(h6 * (a4[i] - a5[i])) * (1.0 / tol.rate_rad_s));
        ratio = std::max(ratio, std::fabs(h6 * (d4[i] - d5[i])) * (1.0 / tol.current_a));
    }
    *err_ratio = ratio;
    if (!(ratio <= 1.0)) return false;
    y_ = y1;
    if (kFriction)
        for (int i = 0; i < 3; ++i)
            if (!(stuck & (1u << i))) dir_[i] = dir[i];  // as substep_free() leaves it
    ++substeps_;
    t_ += h;
    if (substeps_ % kResync == 0) {
        sync_trig();
    } else {
        trig_ = t1;
        for (int i = 0; i < 3; ++i) ex_[i] = ex1[i];
    }
    return true;
}

template <bool kFriction>
void Plant::steps_long(long n, double h) {
    // long_m_ is the next long step's length in substeps, set like a
    // classical step-size controller from the error ratio r (error /
    // tolerance, which scales as h^4): 0.9 r^(-1/4) times the step, at most
    // twice it (sqrt is correctly rounded, so this is the same on every
    // machine).  An interval refused for a stick/slip event is integrated by
    // reference substeps, all of it: the event is somewhere inside.
    long pos = 0;
    while (pos < n) {
        const long m = std::min(long_m_, n - pos);
        double r = -1.0;
        const bool taken = m > 1 && long_step<kFriction>(static_cast<double>(m) * h, &r);
        if (!taken && r < 0.0) {
            for (long s = 0; s < m; ++s) substep_t<false, kFriction>(h);
            pos += m;
            if (m == 1) long_m_ = 2;
            continue;
        }
        if (taken) pos += m;
        const double f = r > 0.0 ? 0.9 / std::sqrt(std::sqrt(r)) : 2.0;
        const double next = std::floor(static_cast<double>(m) * std::min(f, 2.0));
        long_m_ = next < 1.0 ? 1 : next > 1e6 ? 1000000L : static_cast<long>(next);
        if (!taken && long_m_ >= m) long_m_ = m - 1;
    }
}

template bool Plant::long_step<true>(double, double*);
template bool Plant::long_step<false>(double, double*);
template void Plant::steps_long<true>(long, double);
template void Plant::steps_long<false>(long, double);

}  // namespace armsim
