/**
 * @file equations_of_motion.hpp
 * @brief The one evaluator of the arm's equations of motion (dynamics.hpp),
 *        shared by armsim::Plant and forward_dynamics().
 *
 * One call gives the joint accelerations, the motor current rates and the
 * holding torques of stuck joints at one state, for either model:
 *
 *   rigid (coordinates alpha, sigma, eta):
 *     b1 = tau1 + 2 ad (P sd + Q ed)
 *     b2 = tau2 - P ad^2 + B sin(e) ed (2 sd + ed) - g2
 *     b3 = tau3 - Q ad^2 - B sin(e) sd^2          - g3
 *     P = m2 c2 r2 sin s + m3 r3 (l2 sin s + c3 sin(s+e)),  Q = m3 c3 r3 sin(s+e),
 *     B = m3 l2 c3: the Christoffel terms of dynamics.hpp's M(q);
 *   thesis (coordinates alpha, sigma, E = sigma + eta; eqs. 4.10, 4.27, 4.35):
 *     b1 = tau1
 *     b2 = tau2 - g2 - (m3 l2 r3 + m2 c2 r2) sin s ad^2 - B sin(s-E) (k sd^2 + Ed^2)
 *     b3 = tau3 - g3 - m3 r3 sin E ad^2 - k m3 l2 sin(s-E) sd^2,   k = +1 as printed,
 *                                                                  -1 sign-fixed;
 * less friction, then M qdd = b solved with M12 = M13 = 0 (alpha decouples;
 * the thesis model has M23 = 0).  A stuck joint gets qdd = 0 and drops out
 * of the solve; its holding torque is what the friction must supply.
 *
 * Order.  The same sums are evaluated in one of two orders, and the plant's
 * output is pinned to the bit to both:
 *  - Order::kFast (the plant's every-substep path, forward_dynamics()):
 *    terms that depend on the angles only (gravity, inverse masses) first,
 *    rate-dependent ones last, so that RK4's stage-to-stage dependency chain
 *    -- which is what limits the plant's speed -- stays short;
 *  - Order::kAsWritten (the plant's stick/slip decisions, its diagnostics,
 *    and the thesis model's substeps while a joint is stuck): the sums
 *    left to right as printed above, divisions by the masses.  The thesis
 *    model's runaway of scenario 1 is chaotic and runs on this path; a test
 *    asserts when it ends, so its rounding is part of the behaviour.
 * The two orders differ in rounding only (about 1 ulp per term).
 *
 * Header-only and always inlined: it is the plant's innermost loop.
 */
#pragma once

#include "armsim/arm_model.hpp"
#include "armsim/dynamics.hpp"

namespace armsim {
namespace eom {

/** Constants of the equations of motion and the drives, from an ArmModel. */
struct Coeffs {
    bool thesis, friction;
    double sd2;  ///< sign of the thesis's sigma-rate-squared terms (k above)
    double l1, l2, c2, c3, m2, m2c2, m3, m3l2, m3c3;
    double i1;   ///< alpha inertia not moving with the links: m1 c1^2 (+ rotor)
    double a22;  ///< M22 without its cos(e) part
    double b;    ///< B = m3 l2 c3
    double d23;  ///< M23 without its cos(e) part (0 in the thesis model)
    double m33;  ///< M33
    double g2, g3;  ///< gravity torque factors: g2 cos s + g3 cos(s+e), g3 cos(s+e)
    double fk, fs;  ///< kinetic and static friction
    double nkm, ra_la, kbn_la, inv_la, vmax;  ///< N km, Ra/La, kb N/La, 1/La, supply (V)
};

/**
 * The constants for `model`.  The thesis models have no rotor inertia (thesis
 * ch. 4.3); the rigid model adds N^2 Jm to every joint.  No validation (see
 * Plant's constructor).
 */
Coeffs make_coeffs(const ArmModel& arm, DynamicsModel model, bool friction);

/** sin/cos of sigma and of link 3's absolute elevation sigma + eta. */
struct Trig {
    double ss, cs, s3, c3;
};

/** The drive terms, held over a step: tau = tau0 + tk i, di/dt = vl - ra i - kb rate. */
struct Drive {
    double tau0[3];  ///< torque-mode command, 0 for voltage joints
    double tk[3];    ///< N km for voltage joints, else 0
    double vl[3], ra[3], kb[3];  ///< V/La, Ra/La, kb N/La (0 for torque joints)
};

enum class Order { kFast, kAsWritten };

namespace detail {
// A x y as a product of three: as written (A x) y; fast A (x y), the rates'
// product last.
template <Order kOrder>
[[gnu::always_inline]] inline double mul3(double a, double x, double y) {
    return kOrder == Order::kFast ? a * (x * y) : (a * x) * y;
}
// A S x^2 of the thesis's centripetal terms: as printed ((A x) x) S; fast
// (A S) (x x).
template <Order kOrder>
[[gnu::always_inline]] inline double mul_sq(double a, double s, double x) {
    return kOrder == Order::kFast ? (a * s) * (x * x) : ((a * x) * x) * s;
}
}  // namespace detail

/**
 * Evaluate the equations once (file comment), in the model's coordinates.
 *
 * @param v      rates (rad/s): (alpha, sigma, eta), or (alpha, sigma, E) for the thesis model
 * @param cur    motor currents (A)
 * @param fst    static friction torque of each sliding joint at this state
 *               (fs exp(-|v|) times its direction); 0 for stuck joints.
 *               Ignored unless kFriction.
 * @param stuck  bit i set: joint i is held by static friction
 * @param xdd    out: accelerations (0 for stuck joints)
 * @param di     out: current rates (A/s)
 * @param hold   out, may be null with kFast: for each stuck joint the torque
 *               friction must supply to hold it (the other entries are
 *               unspecified with kFast, 0 with kAsWritten)
 */
template <bool kThesis, bool kFriction, Order kOrder>
[[gnu::always_inline]] inline void evaluate(const Coeffs& k, const Trig& tr, const double v[3],
                                            const double cur[3], const Drive& c, const double fst[3],
                                            unsigned stuck, double xdd[3], double di[3], double hold[3]) {
    using detail::mul3;
    using detail::mul_sq;
    constexpr bool kFast = kOrder == Order::kFast;
    const double ss = tr.ss, cs = tr.cs, s3 = tr.s3, c3 = tr.c3;
    const double ad = v[0], sd = v[1], ed = v[2];
    // Distances of m2 and m3 from the base axis.
    const double r2 = k.l1 + k.c2 * cs;
    const double r3 = k.l1 + k.l2 * cs + k.c3 * c3;
    const double M11 = k.i1 + k.m2 * r2 * r2 + k.m3 * r3 * r3;
    const double grav2 = k.g2 * cs + k.g3 * c3, grav3 = k.g3 * c3;
    double tau[3];
    for (int i = 0; i < 3; ++i) tau[i] = c.tau0[i] + c.tk[i] * cur[i];
    di[0] = c.vl[0] - c.ra[0] * cur[0] - c.kb[0] * ad;
    di[1] = c.vl[1] - c.ra[1] * cur[1] - c.kb[1] * sd;
    di[2] = c.vl[2] - c.ra[2] * cur[2] - c.kb[2] * (kThesis ? ed - sd : ed);  // the elbow motor sees the relative rate
    double b1, b2, b3, M22, M23, M33;
    if (!kThesis) {
        // sin/cos of eta from sigma and sigma + eta.
        const double se = s3 * cs - c3 * ss, ce = c3 * cs + s3 * ss;
        const double P = k.m2c2 * r2 * ss + k.m3 * r3 * (k.l2 * ss + k.c3 * s3);
        const double Q = k.m3c3 * r3 * s3;
        const double bse = k.b * se;
        M22 = k.a22 + 2.0 * k.b * ce;
        M23 = k.d23 + k.b * ce;
        M33 = k.m33;
        // 2 x is exact, so this grouping equals 2 ad (P sd + Q ed) to the bit.
        b1 = tau[0] + ad * (2.0 * P * sd + 2.0 * Q * ed);
        b2 = (kFast ? tau[1] - grav2 : tau[1]) - mul3<kOrder>(P, ad, ad) + mul3<kOrder>(bse, ed, 2.0 * sd + ed);
        b3 = (kFast ? tau[2] - grav3 : tau[2]) - mul3<kOrder>(Q, ad, ad) - mul3<kOrder>(bse, sd, sd);
        if (!kFast) {
            b2 -= grav2;
            b3 -= grav3;
        }
    } else {
        const double sin_se = ss * c3 - cs * s3, cos_se = cs * c3 + ss * s3;  // of sigma - E
        M22 = k.a22 + 2.0 * k.b * cos_se;
        M23 = 0.0;
        M33 = k.m33;
        b1 = tau[0];
        // k.sd2 = -1 flips the two sigma-rate-squared terms (thesis_signfix);
        // times +-1 is exact, so sd2 (sd sd) = (sd2 sd) sd.
        b2 = (tau[1] - grav2) - mul_sq<kOrder>(k.m3l2 * r3 + k.m2c2 * r2, ss, ad) -
             (k.b * sin_se) * (k.sd2 * (sd * sd) + ed * ed);
        b3 = (tau[2] - grav3) - mul_sq<kOrder>(k.m3 * r3, s3, ad) - mul3<kOrder>(k.sd2 * k.m3l2 * sin_se, sd, sd);
    }
    if (kFast) {
        if (kFriction) {
            // Kinetic part first; the static part (the end of the chain) last.
            b1 = (b1 - k.fk * ad) - fst[0];
            b2 = (b2 - k.fk * sd) - fst[1];
            b3 = (b3 - k.fk * ed) - fst[2];
        }
        // Multiplications by reciprocals that depend on the angles only: the
        // divisions run off the chain.  The stuck set is constant over a
        // substep, so these branches predict well.
        xdd[0] = stuck & 1u ? 0.0 : b1 * (1.0 / M11);
        if (!kThesis) {
            switch (stuck & 6u) {
                case 0: {
                    const double inv = 1.0 / (M22 * M33 - M23 * M23);
                    const double A = M33 * inv, B = M23 * inv, C = M22 * inv;
                    xdd[1] = A * b2 - B * b3;
                    xdd[2] = C * b3 - B * b2;
                    break;
                }
                case 2: xdd[1] = 0.0; xdd[2] = b3 * (1.0 / M33); break;
                case 4: xdd[2] = 0.0; xdd[1] = b2 * (1.0 / M22); break;
                default: xdd[1] = xdd[2] = 0.0;
            }
        } else {
            xdd[1] = stuck & 2u ? 0.0 : b2 * (1.0 / M22);
            xdd[2] = stuck & 4u ? 0.0 : b3 * (1.0 / M33);
        }
        if (hold) {
            hold[0] = b1;
            hold[1] = b2 - M23 * xdd[2];
            hold[2] = b3 - M23 * xdd[1];
        }
        return;
    }
    // As written: friction f = fk v + fst on the sliding joints, divisions,
    // and the 2x2 (sigma, eta) block by Cramer's rule for both models.
    double r[3] = {b1, b2, b3};
    if (kFriction)
        for (int i = 0; i < 3; ++i)
            if (!(stuck & (1u << i))) r[i] = r[i] - (k.fk * v[i] + fst[i]);
    if (stuck & 1u) {
        xdd[0] = 0.0;
        hold[0] = b1;
    } else {
        xdd[0] = r[0] / M11;
        hold[0] = 0.0;
    }
    switch (stuck & 6u) {
        case 0: {
            const double inv = 1.0 / (M22 * M33 - M23 * M23);
            xdd[1] = (M33 * r[1] - M23 * r[2]) * inv;
            xdd[2] = (M22 * r[2] - M23 * r[1]) * inv;
            hold[1] = hold[2] = 0.0;
            break;
        }
        case 2:  // sigma stuck
            xdd[1] = 0.0;
            xdd[2] = r[2] / M33;
            hold[1] = b2 - M23 * xdd[2];
            hold[2] = 0.0;
            break;
        case 4:  // elbow stuck
            xdd[2] = 0.0;
            xdd[1] = r[1] / M22;
            hold[2] = b3 - M23 * xdd[1];
            hold[1] = 0.0;
            break;
        default:
            xdd[1] = xdd[2] = 0.0;
            hold[1] = b2;
            hold[2] = b3;
    }
}

}  // namespace eom
}  // namespace armsim
