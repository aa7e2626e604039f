/**
 * @file pid.h
 * @brief Per-joint PID position controller in fixed point: error in, volts out.
 *
 * One instance per joint, caller-owned storage, no globals.  Per tick:
 *
 *     u = Kp e  +  I  -  Kd v_f  +  ff,     saturated to +/-out_limit
 *     I <- clamp(I + Ki e dt, +/-i_limit)   unless the output is saturated in
 *                                            the direction the step would push
 *     v_f <- v_f + beta (dmeas/dt - v_f)     beta = dt / (tau + dt)
 *
 * - e is the position error (reference - measurement, rad); the derivative
 *   acts on the MEASUREMENT only, so a step of the reference gives no
 *   derivative kick.  dmeas is wrapped to [-pi, pi) so a circular joint
 *   crossing +/-pi does not produce a spike.
 * - The integrator stores Ki * sum(e dt) in volts, not sum(e): changing Ki
 *   (gain scheduling) does not move the output (bumpless).
 * - Anti-windup: clamping of I to +/-i_limit and conditional integration
 *   (no integration while the unclamped output is beyond the limit and the
 *   error would drive it further).
 * - ff (feed-forward, volts, e.g. gravity) is added before the saturation.
 *
 * Formats: e, meas in Q16.16 rad; gains Q16.16 (Kp V/rad, Ki V/(rad s),
 * Kd V s/rad); ff and output Q16.16 V.  I is kept in Q32.32 V and v_f in
 * Q16.16 rad/s.  All sums are formed in int64 (Q32.32) and saturated once.
 * With the gain maxima below, no intermediate can overflow for any input.
 */
#ifndef ARMFW_PID_H
#define ARMFW_PID_H

#include <stdint.h>

#include "armfw/fixed.h"

#ifdef __cplusplus
extern "C" {
#endif

/** Gain maxima (inclusive); gains are >= 0.  Anything above is clamped by
 *  pid_set_gains() and refused by pid_gains_check(). */
#define PID_KP_MAX Q16_CONST(2048.0)   /**< V/rad */
#define PID_KI_MAX Q16_CONST(8192.0)   /**< V/(rad s) */
#define PID_KD_MAX Q16_CONST(256.0)    /**< V s/rad */

/** The error used for integration is clamped to +/-PID_INT_ERR_MAX (16 rad):
 *  larger errors cannot occur after wrapping and would overflow Ki e dt. */
#define PID_INT_ERR_MAX ((q16_t)(16 * 65536))

/** Derivative filter time constants allowed, microseconds (0 = no filter). */
#define PID_D_TAU_US_MAX 1000000u

/** PID gains in Q16.16. */
typedef struct {
    q16_t kp; /**< proportional, V/rad */
    q16_t ki; /**< integral, V/(rad s) */
    q16_t kd; /**< derivative, V s/rad */
} pid_gains_t;

/** Configuration of one PID (copied by pid_init()). */
typedef struct {
    uint32_t tick_us;         /**< tick period, [FX_TICK_US_MIN, FX_TICK_US_MAX] us */
    uint32_t d_filter_tau_us; /**< derivative filter time constant, [0, PID_D_TAU_US_MAX] us */
    q16_t out_limit;          /**< output saturation, (0, 32767] V (e.g. ARM_SUPPLY_V) */
    q16_t i_limit;            /**< integrator clamp, [0, out_limit] V */
} pid_cfg_t;

/** PID state.  Fields are private: use the functions. */
typedef struct {
    pid_gains_t g;       /* gains in use */
    q32_t integ;         /* Ki * sum(e dt), Q32.32 V */
    q32_t i_limit;       /* Q32.32 V */
    q32_t out_limit32;   /* Q32.32 V */
    q16_t out_limit;     /* Q16.16 V */
    uq32_t dt;           /* tick, UQ0.32 s */
    q16_t inv_dt;        /* 1/tick, Q16.16 Hz */
    q30_t beta;          /* derivative filter coefficient, Q2.30 */
    q16_t meas_prev;     /* last measurement, Q16.16 rad */
    q16_t vel_f;         /* filtered measured velocity, Q16.16 rad/s */
    q16_t out;           /* last output, Q16.16 V */
    uint8_t primed;      /* meas_prev valid */
} pid_state_t;

/**
 * Initialise @p p from @p cfg: zero gains, zero integrator, not primed.
 * @retval ARMFW_OK        done
 * @retval ARMFW_E_NULL    @p p or @p cfg is NULL
 * @retval ARMFW_E_CONFIG  a field of @p cfg is outside its documented range
 *                         (@p p is left unchanged)
 */
int pid_init(pid_state_t *p, const pid_cfg_t *cfg);

/**
 * Forget the history: integrator, filtered velocity and previous measurement
 * are cleared (the next pid_step() takes its measurement as the previous
 * one, so it has no derivative term).  Gains and configuration are kept.
 */
void pid_reset(pid_state_t *p);

/**
 * Set the gains used from the next pid_step().  Each gain is clamped into
 * [0, PID_*_MAX].  The integrator is untouched, so the change is bumpless.
 */
void pid_set_gains(pid_state_t *p, const pid_gains_t *g);

/**
 * Check a gain set against the ranges of pid_set_gains().
 * @retval ARMFW_OK           all gains in range
 * @retval ARMFW_E_NULL       @p g is NULL
 * @retval ARMFW_E_GAIN_VALUE a gain is negative or above its maximum
 */
int pid_gains_check(const pid_gains_t *g);

/**
 * One control tick.
 * @param p    state
 * @param err  position error reference - measurement, Q16.16 rad (already
 *             wrapped for a circular joint)
 * @param meas measured position, Q16.16 rad (used for the derivative only)
 * @param ff   feed-forward voltage added before saturation, Q16.16 V
 * @return     motor voltage, Q16.16 V, within +/-out_limit.  Never fails.
 */
q16_t pid_step(pid_state_t *p, q16_t err, q16_t meas, q16_t ff);

/** The integral term Ki * sum(e dt), Q16.16 V (rounded). */
q16_t pid_integrator(const pid_state_t *p);

/** The gains in use. */
static inline pid_gains_t pid_gains(const pid_state_t *p) { return p->g; }

#ifdef __cplusplus
}
#endif

#endif /* ARMFW_PID_H */
