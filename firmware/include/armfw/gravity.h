/**
 * @file gravity.h
 * @brief Gravity torque of the arm and the motor voltage that holds it
 *        (feed-forward, thesis Fig. 5-18).
 *
 * From docs/arm_model.md section 3 (lumped masses, eta relative to link 2):
 *
 *     g1 = 0
 *     g2 = g (m2 c2 + m3 l2) cos(sigma) + g m3 c3 cos(sigma + eta)
 *     g3 = g m3 c3 cos(sigma + eta)
 *
 * and the steady-state motor voltage that produces a joint torque tau is
 * V = tau / (N km) * Ra (no motion, so no back-EMF; the inductance plays no
 * part in steady state).  The amplitudes g (m2 c2 + m3 l2) = 4.363 N m and
 * g m3 c3 = 2.694 N m (12.12 V and 7.48 V) are folded from arm_params.h at
 * compile time.
 *
 * There is no instance: the terms depend only on the pose and on the
 * compile-time arm constants, so these are pure functions.
 *
 * Formats: angles Q16.16 rad (any value), torques Q16.16 N m, voltages
 * Q16.16 V.  Products are formed in Q16.46 and rounded once per output.
 * Error against the same formula evaluated exactly (IEEE binary64): cos error
 * (<= 5.0e-6, FX_SINCOS_MAX_ERR_Q30) times the amplitudes plus constant and
 * output rounding; bounded by ::GRAVITY_TORQUE_MAX_ERR and
 * ::GRAVITY_VOLTS_MAX_ERR.  Outputs never exceed 7.1 N m / 19.7 V, so they
 * never saturate.
 */
#ifndef ARMFW_GRAVITY_H
#define ARMFW_GRAVITY_H

#include "armfw/arm_params.h"
#include "armfw/fixed.h"

#ifdef __cplusplus
extern "C" {
#endif

/** Worst-case |torque - exact formula|: 5.0e-6 * 7.06 N m + 2 lsb = 6.6e-5 N m, in Q16.16. */
#define GRAVITY_TORQUE_MAX_ERR ((q16_t)5)
/** Worst-case |voltage - exact formula|: 5.0e-6 * 19.6 V + 2 lsb = 1.3e-4 V, in Q16.16. */
#define GRAVITY_VOLTS_MAX_ERR ((q16_t)9)

/**
 * Gravity torque on each joint at pose (sigma, eta), Q16.16 N m; element 0
 * (alpha, a vertical axis) is always 0.  @p tau_out must hold ARM_NUM_JOINTS.
 */
void gravity_torque(q16_t sigma, q16_t eta, q16_t tau_out[ARM_NUM_JOINTS]);

/**
 * Motor voltage that holds the arm still against gravity at (sigma, eta),
 * Q16.16 V; element 0 is always 0.  @p volts_out must hold ARM_NUM_JOINTS.
 */
void gravity_ff_volts(q16_t sigma, q16_t eta, q16_t volts_out[ARM_NUM_JOINTS]);

#ifdef __cplusplus
}
#endif

#endif /* ARMFW_GRAVITY_H */
