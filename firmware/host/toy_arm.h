/* A toy plant for host demos and tests (floating point; not firmware):
 * three independent joints driven by the arm's DC motors,
 *     J_j qdd_j = (N km / Ra) V_j - (N^2 km kb / Ra + b) qd_j - g_j(q),
 * with the joint inertia of the stretched arm, the motor constants and the
 * kinetic friction b of arm_params.h, and (optionally) the gravity torques
 * of docs/arm_model.md section 3.  The motor inductance, the static friction and
 * the inertial coupling are left out: it is the "double integrator with
 * damping" the servo is designed around, not the real plant. */
#ifndef ARMSIL_TOY_ARM_H
#define ARMSIL_TOY_ARM_H

#include <math.h>
#include <stdint.h>

#include "armfw/arm_params.h"

typedef struct {
    double q[3];   /* rad: alpha, sigma, eta (eta relative to link 2) */
    double qd[3];  /* rad/s */
    double inertia[3];
    int gravity;   /* 1: gravity torques act on joints 2 and 3 */
} toy_arm_t;

static inline void toy_arm_init(toy_arm_t *a, const double q0[3], int gravity)
{
    const double reflected = ARM_GEAR_RATIO * ARM_GEAR_RATIO * ARM_MOTOR_JM_KGM2;
    const double r2 = ARM_L1_M + ARM_C2_M, r3 = ARM_L1_M + ARM_L2_M + ARM_C3_M;
    a->inertia[0] = ARM_M1_KG * ARM_C1_M * ARM_C1_M + ARM_M2_KG * r2 * r2 + ARM_M3_KG * r3 * r3 + reflected;
    a->inertia[1] = ARM_M2_KG * ARM_C2_M * ARM_C2_M +
                    ARM_M3_KG * (ARM_L2_M + ARM_C3_M) * (ARM_L2_M + ARM_C3_M) + reflected;
    a->inertia[2] = ARM_M3_KG * ARM_C3_M * ARM_C3_M + reflected;
    for (int j = 0; j < 3; ++j) {
        a->q[j] = q0[j];
        a->qd[j] = 0.0;
    }
    a->gravity = gravity;
}

/* Advance by dt seconds in n semi-implicit Euler substeps, voltages held. */
static inline void toy_arm_step(toy_arm_t *a, const double volts[3], double dt, int n)
{
    const double k_v = ARM_GEAR_RATIO * ARM_MOTOR_KM_NM_PER_A / ARM_MOTOR_RA_OHM;
    const double b = ARM_GEAR_RATIO * ARM_GEAR_RATIO * ARM_MOTOR_KM_NM_PER_A * ARM_MOTOR_KB_VS_PER_RAD /
                         ARM_MOTOR_RA_OHM + ARM_FRICTION_KINETIC_NMS;
    const double h = dt / n;
    for (int i = 0; i < n; ++i) {
        double g[3] = {0.0, 0.0, 0.0};
        if (a->gravity) {
            const double c2 = cos(a->q[1]), c23 = cos(a->q[1] + a->q[2]);
            g[2] = ARM_GRAVITY_MPS2 * ARM_M3_KG * ARM_C3_M * c23;
            g[1] = ARM_GRAVITY_MPS2 * (ARM_M2_KG * ARM_C2_M * c2 + ARM_M3_KG * ARM_L2_M * c2) + g[2];
        }
        for (int j = 0; j < 3; ++j) {
            a->qd[j] += h * (k_v * volts[j] - b * a->qd[j] - g[j]) / a->inertia[j];
            a->q[j] += h * a->qd[j];
        }
    }
}

/* Encoder counts on the wire: floor(q / (2 pi) * N + 1/2), alpha wrapped to
 * [-N/2, N/2), sigma and eta not wrapped. */
static inline void toy_arm_counts(const toy_arm_t *a, int32_t counts[3])
{
    const double n = ARM_ENCODER_COUNTS_PER_REV;
    for (int j = 0; j < 3; ++j) {
        int64_t c = (int64_t)floor(a->q[j] / (2.0 * 3.14159265358979323846) * n + 0.5);
        if (j == 0) {
            const int64_t nn = ARM_ENCODER_COUNTS_PER_REV;
            c = ((c + nn / 2) % nn + nn) % nn - nn / 2;
        }
        counts[j] = (int32_t)c;
    }
}

#endif
