/**
 * @file plant_internal.hpp
 * @brief Pieces of armsim::Plant shared by its source files (private to
 *        host_sim/src/plant): the short series of the fast substep and the
 *        general (as-written) evaluation with friction from exp(-|qd|).
 */
#pragma once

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
