/* Gravity torque and holding voltage.  Equations in armfw/gravity.h. */
#include "armfw/gravity.h"

/* Torque amplitudes, N m (docs/arm_model.md section 3). */
#define G_LINK23_NM (ARM_GRAVITY_MPS2 * (ARM_M2_KG * ARM_C2_M + ARM_M3_KG * ARM_L2_M))
#define G_LINK3_NM (ARM_GRAVITY_MPS2 * ARM_M3_KG * ARM_C3_M)
/* Ohm per N m of joint torque at stall: V = tau * Ra / (N km). */
#define VOLTS_PER_NM (ARM_MOTOR_RA_OHM / (ARM_GEAR_RATIO * ARM_MOTOR_KM_NM_PER_A))

/* Amplitudes in Q16.16, folded at compile time.  The voltage amplitudes
 * are converted directly (not as torque * Q16 factor) so that only one
 * rounding enters each constant. */
static const q16_t k_tau2 = Q16_CONST(G_LINK23_NM);
static const q16_t k_tau3 = Q16_CONST(G_LINK3_NM);
static const q16_t k_volt2 = Q16_CONST(G_LINK23_NM * VOLTS_PER_NM);
static const q16_t k_volt3 = Q16_CONST(G_LINK3_NM * VOLTS_PER_NM);

/* a2 cos(sigma) + a3 cos(sigma + eta) and a3 cos(sigma + eta): the products
 * are Q16.16 * Q2.30 = Q16.46 (< 2^47); summing before the single rounding
 * keeps the sum within one lsb of exact. */
static void two_link_terms(q16_t sigma, q16_t eta, q16_t a2, q16_t a3, q16_t out[ARM_NUM_JOINTS])
{
    /* sigma + eta may leave Q16.16 only for absurd inputs; fx_cos() is
     * periodic, so saturating the sum is the one safe choice. */
    const q30_t c2 = fx_cos(sigma);
    const q30_t c23 = fx_cos(q16_add(sigma, eta));
    const int64_t t3 = (int64_t)a3 * c23;
    const int64_t t2 = (int64_t)a2 * c2 + t3;
    const int64_t half = INT64_C(1) << 29;
    out[0] = 0;
    out[1] = (q16_t)((t2 + half) >> 30);
    out[2] = (q16_t)((t3 + half) >> 30);
}

void gravity_torque(q16_t sigma, q16_t eta, q16_t tau_out[ARM_NUM_JOINTS])
{
    two_link_terms(sigma, eta, k_tau2, k_tau3, tau_out);
}

void gravity_ff_volts(q16_t sigma, q16_t eta, q16_t volts_out[ARM_NUM_JOINTS])
{
    two_link_terms(sigma, eta, k_volt2, k_volt3, volts_out);
}
