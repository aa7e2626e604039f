/* The default gain table: uniform, conservative gains on the standard
 * 20-degree (sigma, eta) grid, used until the tuning tool generates real
 * scheduled tables in this same format (see armfw/gain_schedule.h).
 *
 * Why these gains.  Per joint, with the motor's electrical pole (La/Ra =
 * 2.9 ms) far above the loop bandwidth, the plant seen by the PID is
 *     J qdd = (N km/Ra) V - (N^2 km kb/Ra + b) qd,
 *     N km/Ra = 0.36 N m/V,  N^2 km kb/Ra = 0.227 N m s/rad,  b = 0.4 N m s/rad,
 * with J = M_ii(sigma, eta) + N^2 Jm (N^2 Jm = 1.6e-3 kg m^2).  Over the
 * joint ranges J spans 0.015..0.53 kg m^2 for joint 1 (folded upright ..
 * stretched horizontal), 0.023..0.39 for joint 2 and 0.0755 for joint 3.
 * Uniform gains must be stable over that whole span:
 *   - Kp = 120 V/rad: 43 N m/rad of stiffness, wn = 9 rad/s at J = 0.53;
 *     a 1-degree error gives 2.1 V, above the 1.67 V that breaks the 0.6 N m
 *     static friction.
 *   - Kd = 15 V s/rad: 5.4 N m s/rad of damping, zeta = 0.63 at J = 0.53 and
 *     overdamped for the light poses.  With the 2 ms derivative filter and
 *     the 1 ms tick the lightest pose (J = 0.015) goes unstable near
 *     Kd = 27: a gain margin of 1.8 on Kd.
 *   - Ki = 20 V/(rad s): a slow integral (zero at 0.17 rad/s) that removes
 *     the residual static-friction and model error; with the gravity
 *     feed-forward the integrator only carries small voltages.
 * A discrete-time model of this loop (1 ms ZOH tick, motor inductance, the
 * derivative filter) settles a raw unit step within 2 % in 1.3 s with
 * <= 10 % overshoot at every inertia above (shaped references overshoot
 * less).  Ki and Kp leave wide margins on both (Kp alone goes unstable
 * near 1500 V/rad). */
#include "armfw/gain_schedule.h"

#define GS_KP Q16_CONST(120.0)
#define GS_KI Q16_CONST(20.0)
#define GS_KD Q16_CONST(15.0)

/* One breakpoint: the same gains for alpha, sigma and eta. */
#define GS_POINT                                                                     \
    {                                                                                \
        {                                                                            \
            {GS_KP, GS_KI, GS_KD}, {GS_KP, GS_KI, GS_KD}, { GS_KP, GS_KI, GS_KD }  \
        }                                                                            \
    }
/* A sigma row: 17 eta breakpoints, -180..140 deg. */
#define GS_ROW                                                                       \
    GS_POINT, GS_POINT, GS_POINT, GS_POINT, GS_POINT, GS_POINT, GS_POINT, GS_POINT, \
        GS_POINT, GS_POINT, GS_POINT, GS_POINT, GS_POINT, GS_POINT, GS_POINT,       \
        GS_POINT, GS_POINT

#define GS_STEP_DEG 20
#define GS_N_SIGMA ((ARM_SIGMA_MAX_DEG - ARM_SIGMA_MIN_DEG) / GS_STEP_DEG + 1)
#define GS_N_ETA ((ARM_ETA_MAX_DEG - ARM_ETA_MIN_DEG) / GS_STEP_DEG + 1)
_Static_assert(GS_N_SIGMA == 12 && GS_N_ETA == 17, "default grid is 12 x 17 breakpoints");

/* 12 sigma rows, -40..180 deg. */
static const gain_point_t default_points[GS_N_SIGMA * GS_N_ETA] = {
    GS_ROW, GS_ROW, GS_ROW, GS_ROW, GS_ROW, GS_ROW,
    GS_ROW, GS_ROW, GS_ROW, GS_ROW, GS_ROW, GS_ROW,
};

const gain_table_t gain_table_default = {
    .n_sigma = GS_N_SIGMA,
    .n_eta = GS_N_ETA,
    .sigma0 = Q16_DEG(ARM_SIGMA_MIN_DEG),
    .sigma_step = Q16_DEG(GS_STEP_DEG),
    .eta0 = Q16_DEG(ARM_ETA_MIN_DEG),
    .eta_step = Q16_DEG(GS_STEP_DEG),
    .points = default_points,
};
