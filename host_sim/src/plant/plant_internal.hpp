/**
 * @file plant_internal.hpp
 * @brief Pieces of armsim::Plant shared by its source files (private to
 *        host_sim/src/plant): the short series of the fast substep and the
 *        general (as-written) evaluation with friction from exp(-|qd|).
 */
#pragma once

#include <cmath>

#include "armsim/equations_of_motion.hpp"

namespace armsim {
namespace plant_detail {

inline double sgn(double v) { return v > 0 ? 1.0 : v < 0 ? -1.0 : 0.0; }

// Within a 0.1 ms substep the angles and rates move by tiny amounts, so the
// stage values of sin/cos and of exp(-|qd|) are obtained from the values at
// the start of the substep and a short series in the increment d, instead of
// 16 libm sin/cos and 12 exp calls per substep (which cost several times the
// rest of the plant).  Up to |d| = kSmall the series below are exact to
// 2.5e-16 (sin: d^7/7!, cos: d^8/8!, exp: d^7/7!), i.e. at the rounding level
// of the torques they feed; beyond that (a joint faster than 200 rad/s, or
// accelerating faster than 1e5 rad/s^2) libm is called.  The start-of-
// substep values are themselves carried forward this way and recomputed
// exactly every kResync substeps, so rounding cannot accumulate.
// Coefficients are multiplications by reciprocals: without -ffast-math
// d / 3.0 is a real division.
constexpr double kSmall = 0.02;
constexpr unsigned kResync = 64;

// Estrin's scheme rather than Horner's: these sit on the RK4 critical path
// (rate -> increment -> series -> acceleration -> next stage), so a short
// dependency chain matters more than the operation count.
inline void small_sincos(double d, double* sn, double* cn) {
    const double d2 = d * d, d4 = d2 * d2;
    *sn = d - (d * d2) * ((1.0 / 6.0) - d2 * (1.0 / 120.0));
    *cn = (1.0 - 0.5 * d2) + d4 * ((1.0 / 24.0) - d2 * (1.0 / 720.0));
}

inline double small_expm(double d) {  // exp(-d)
    const double d2 = d * d, d4 = d2 * d2;
    return ((1.0 - d) + d2 * (0.5 - d * (1.0 / 6.0))) +
           d4 * (((1.0 / 24.0) - d * (1.0 / 120.0)) + d2 * (1.0 / 720.0));
}

// sin/cos of the stage angles: the start-of-substep values rotated by the
// increments (ds of sigma, d3 of link 3's absolute angle), or libm for
// large increments.
[[gnu::always_inline]] inline eom::Trig advance(const eom::Trig& t, double ds, double d3, double s_abs,
                                                 double a3_abs) {
    eom::Trig r;
    if (std::fabs(ds) <= kSmall && std::fabs(d3) <= kSmall) {
        double sn, cn;
        small_sincos(ds, &sn, &cn);
        r.ss = t.ss * cn + t.cs * sn;
        r.cs = t.cs * cn - t.ss * sn;
        small_sincos(d3, &sn, &cn);
        r.s3 = t.s3 * cn + t.c3 * sn;
        r.c3 = t.c3 * cn - t.s3 * sn;
    } else {
        r.ss = std::sin(s_abs);
        r.cs = std::cos(s_abs);
        r.s3 = std::sin(a3_abs);
        r.c3 = std::cos(a3_abs);
    }
    return r;
}

// exp(-|v|) at a stage from e0 = exp(-|v0|) at the substep start.
[[gnu::always_inline]] inline double advance_exp(double e0, double v0, double v) {
    const double d = std::fabs(v) - std::fabs(v0);
    return std::fabs(d) <= kSmall ? e0 * small_expm(d) : std::exp(-std::fabs(v));
}

/**
 * eom::evaluate in the as-written order, the static friction of each sliding
 * joint being fs ex[i] dir[i] (ex = exp(-|rate|), dir its direction).
 */
template <bool kThesis, bool kFriction>
[[gnu::always_inline]] inline void eval_as_written(const eom::Coeffs& k, const eom::Trig& tr, const double ex[3],
                                                   const double v[3], const double cur[3], const eom::Drive& c,
                                                   unsigned stuck, const double dir[3], double xdd[3],
                                                   double di[3], double hold[3]) {
    double fst[3] = {0, 0, 0};
    if (kFriction)
        for (int i = 0; i < 3; ++i) fst[i] = k.fs * ex[i] * dir[i];
    eom::evaluate<kThesis, kFriction, eom::Order::kAsWritten>(k, tr, v, cur, c, fst, stuck, xdd, di, hold);
}

}  // namespace plant_detail
}  // namespace armsim
