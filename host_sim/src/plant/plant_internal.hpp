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

/** Stages 2-4 of one classical RK4 step and the step's end (rk4_fast_stages()). */
struct Rk4Stages {
    double v2[3], v3[3], v4[3];             ///< the stage rates
    double a2[3], a3[3], a4[3];             ///< the stage accelerations
    double d2[3], d3[3], d4[3];             ///< the stage current rates
    double dx[3], dv[3];                    ///< the step's increments of x and xd
    double x1[3], xd1[3], i1[3];            ///< the state at the end of the step
};

/**
 * One classical RK4 step of length @p h of the fast evaluation
 * (eom::Order::kFast) from (x0, xd0, i0), whose stage 1 (a1, d1) the caller
 * has evaluated (it decides stick and release there): stages 2-4 and the
 * weighted sum.  The one definition of the stages, for the reference
 * substep (Plant::substep_free) and the long step (Plant::long_step).
 *
 * Static friction at a stage of rate v = v0 + c a: fs dir exp(-|v|) =
 * fsd exp(-(|v| - |v0|)), with fsd = fs dir exp(-|v0|) and fsv = fs dir
 * (both 0 for stuck joints); while v keeps the sign dir the exponent's
 * argument is dir c a exactly: no rounding of v, and a shorter chain.
 * kSignKept: the caller refuses the step unless every sliding joint's stage
 * rates keep the sign dir (the long step), so the exponent is taken as
 * dir c a without looking; otherwise (the reference) |v| - |v0| where the
 * sign changes.
 * @p hold2..hold4: the stages' holding torques of the stuck joints, or null.
 */
template <bool kThesis, bool kFriction, bool kSignKept>
[[gnu::always_inline]] inline void rk4_fast_stages(const eom::Coeffs& k, const eom::Trig& trig, const eom::Drive& cmd,
                                                   const double x0[3], const double xd0[3], const double i0[3],
                                                   const double a1[3], const double d1[3], const double fsd[3],
                                                   const double fsv[3], const double dir[3], unsigned stuck, double h,
                                                   double* hold2, double* hold3, double* hold4, Rk4Stages* s) {
    const double hh = 0.5 * h;
    auto static_friction = [&](int i, double v, double dca) {
        const double d = kSignKept || v * dir[i] > 0.0 ? dca : std::fabs(v) - std::fabs(xd0[i]);
        return std::fabs(d) <= kSmall ? fsd[i] * small_expm(d) : fsv[i] * std::exp(-std::fabs(v));
    };
    // The stage at y0 + c (xrate, a, d): rates v, accelerations an, current rates dn.
    auto stage = [&](double c, const double xrate[3], const double a[3], const double d[3], double v[3],
                     double an[3], double dn[3], double* hold) {
        double cur[3], fst[3] = {0, 0, 0};
        for (int i = 0; i < 3; ++i) {
            v[i] = xd0[i] + c * a[i];
            cur[i] = i0[i] + c * d[i];
            if (kFriction) fst[i] = static_friction(i, v[i], (c * dir[i]) * a[i]);
        }
        const double xs = x0[1] + c * xrate[1], xe = x0[2] + c * xrate[2];
        const eom::Trig t = advance(trig, c * xrate[1], c * (kThesis ? xrate[2] : xrate[1] + xrate[2]), xs,
                                    kThesis ? xe : xs + xe);
        eom::evaluate<kThesis, kFriction, eom::Order::kFast>(k, t, v, cur, cmd, fst, stuck, an, dn, hold);
    };
    stage(hh, xd0, a1, d1, s->v2, s->a2, s->d2, hold2);
    stage(hh, s->v2, s->a2, s->d2, s->v3, s->a3, s->d3, hold3);
    stage(h, s->v3, s->a3, s->d3, s->v4, s->a4, s->d4, hold4);
    const double h6 = h / 6.0;
    for (int i = 0; i < 3; ++i) {
        s->dx[i] = h6 * (xd0[i] + 2.0 * (s->v2[i] + s->v3[i]) + s->v4[i]);
        s->dv[i] = h6 * (a1[i] + 2.0 * (s->a2[i] + s->a3[i]) + s->a4[i]);
        s->x1[i] = x0[i] + s->dx[i];
        s->xd1[i] = xd0[i] + s->dv[i];
        s->i1[i] = i0[i] + h6 * (d1[i] + 2.0 * (s->d2[i] + s->d3[i]) + s->d4[i]);
    }
}

}  // namespace plant_detail
}  // namespace armsim
