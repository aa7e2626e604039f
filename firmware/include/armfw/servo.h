/**
 * @file servo.h
 * @brief The servo: encoder counts in, motor voltages out, one call per tick.
 *
 * servo_step() runs, for the three joints (alpha, sigma, eta):
 *  1. counts -> Q16.16 rad (fx_counts_to_rad()); alpha wrapped to [-pi, pi);
 *     sigma/eta more than one turn from zero are implausible: clamped to
 *     +/-2 pi and ::ARMFW_FAULT_ENCODER is raised;
 *  2. the tracker (tracker.h): waypoint switching and the shaped reference;
 *  3. gains from the gain schedule at the measured (sigma, eta);
 *  4. feed-forward voltage (each part optional): the gravity holding
 *     voltage at the measured pose (gravity.h), and the voltage that the
 *     shaped reference's velocity r' needs, (Kd + K_v) r' with
 *     K_v = N kb + b Ra / (N km) = 1.74 V s/rad (back-EMF plus the kinetic
 *     friction of arm_params.h).  The Kd r' part gives back, for a smooth
 *     reference, the damping that derivative-on-measurement takes away, so
 *     the joints do not lag a moving reference; a reference STEP has no
 *     velocity and still causes no derivative kick;
 *     and the static friction compensation (arm_params.h: the joint friction
 *     s exp(-|qd|), s = 0.6 N m): V_s exp(-|r'|) d, V_s = s Ra / (N km) =
 *     1.667 V (the voltage that holds s at rest).  The direction d is the
 *     reference's, sign(r'), while it moves (|r'| >= 0.05 rad/s,
 *     ::SERVO_FRICTION_MOVING_INV)
 *     -- pure feed-forward, no gain on the error, so it cannot destabilise
 *     the loop -- and clamp(e / E_sf, -1, 1) for a reference at rest (e =
 *     reference - measured, E_sf = ::SERVO_FRICTION_BAND = 2.5 counts),
 *     blended linearly in between.  Without it a joint at rest stays stuck
 *     until Kp e + the integrator exceed V_s: the stick-slip creep of
 *     docs/firmware.md;
 *  5. one PID per joint on error = reference - measured (alpha wrapped).
 *
 * Before any plan arrives the servo holds the first measured pose (mode
 * idle, with gravity feed-forward).  servo_fault() holds the pose measured
 * at that moment (mode fault) until servo_clear_fault().
 *
 * Encoder convention (sensor_t): count = floor(q / (2 pi) * N + 1/2), signed;
 * alpha wrapped to [-N/2, N/2), sigma and eta not wrapped.
 *
 * No heap, no globals: the caller owns the servo_t (3.8 KB on x86-64, of
 * which 3 KB is the waypoint queue).  Every function that takes external
 * data validates it, returns a distinct code from status.h on failure,
 * leaves the motion untouched and counts the rejection in the status.
 */
#ifndef ARMFW_SERVO_H
#define ARMFW_SERVO_H

#include <stdint.h>

#include "armfw/arm_params.h"
#include "armfw/fixed.h"
#include "armfw/gain_schedule.h"
#include "armfw/pid.h"
#include "armfw/status.h"
#include "armfw/status_fields.h"
#include "armfw/tracker.h"

#ifdef __cplusplus
extern "C" {
#endif

/** Static friction compensation, reference at rest: the error (Q16.16 rad)
 *  at which it reaches its full V_s, 64 lsb = 0.056 deg = 2.5 counts of the
 *  14-bit encoder. */
#define SERVO_FRICTION_BAND_SHIFT 6
#define SERVO_FRICTION_BAND ((q16_t)(1 << SERVO_FRICTION_BAND_SHIFT))
/** The reference speed from which the compensation follows the reference's
 *  direction alone is 1 / SERVO_FRICTION_MOVING_INV = 0.05 rad/s; below it
 *  blends into the error's direction. */
#define SERVO_FRICTION_MOVING_INV 20

/** Servo configuration (read by servo_init(); the gain table must outlive the servo). */
typedef struct {
    uint32_t tick_us;               /**< tick period, [FX_TICK_US_MIN, FX_TICK_US_MAX] us */
    int32_t counts_per_rev;         /**< encoder resolution, [FX_ENCODER_CPR_MIN, FX_ENCODER_CPR_MAX] */
    const gain_table_t *gain_table; /**< gain schedule; NULL selects gain_table_default */
    uint8_t gravity_ff;             /**< 1: add the gravity feed-forward voltage; 0: none */
    uint8_t velocity_ff;            /**< 1: add the reference-velocity feed-forward; 0: none */
    uint8_t friction_ff;            /**< 1: add the static friction compensation; 0: none */
    uint32_t d_filter_tau_us;       /**< PID derivative filter time constant, [0, PID_D_TAU_US_MAX] us */
    q16_t supply_v;                 /**< motor voltage limit, (0, 32767] V */
    q16_t integrator_limit_v;       /**< PID integrator clamp, [0, supply_v] V */
} servo_cfg_t;

/** Servo state.  Fields are private: use the functions. */
typedef struct {
    fx_encoder_t enc;
    gain_schedule_t sched;
    pid_state_t pid[ARM_NUM_JOINTS];
    tracker_t tracker;
    uint8_t gravity_ff;
    uint8_t velocity_ff;
    uint8_t friction_ff;
    uint8_t have_meas;
    q16_t inv_dt; /* 1/tick, Q16.16 Hz */
    q16_t meas[ARM_NUM_JOINTS];
    q16_t ref[ARM_NUM_JOINTS];
    q16_t err[ARM_NUM_JOINTS];
    q16_t volts[ARM_NUM_JOINTS];
    pid_gains_t gains[ARM_NUM_JOINTS];
    uint32_t fault_flags;
    int32_t last_error;
    int32_t rejected_plans;
    int32_t rejected_messages;
    int32_t rejects[ARMFW_STATUS_COUNT];
    uint32_t ticks;
} servo_t;

/**
 * Status/telemetry.  The fields of ARMFW_SERVO_STATUS_FIELDS (status_fields.h,
 * which says what each means): those of lcm_types/status_t.lcm but utime,
 * tick and missed_ticks, which belong to the transport, so an adapter copies
 * them one to one from the list.  rejects_by_code and ticks are extra.
 */
typedef struct {
    ARMFW_SERVO_STATUS_FIELDS(ARMFW_STATUS_DECLARE, ARMFW_STATUS_DECLARE_ARRAY)
    int32_t rejects_by_code[ARMFW_STATUS_COUNT]; /**< refusals per reason, index = -code */
    uint32_t ticks;                        /**< servo_step() calls since init/reset */
} servo_status_t;

/** Fill @p cfg with the defaults: ARM_TICK_HZ, ARM_ENCODER_COUNTS_PER_REV,
 *  gain_table_default, gravity, velocity and friction feed-forward on, 1 ms
 *  derivative filter, ARM_SUPPLY_V, 20 V integrator clamp. */
void servo_default_cfg(servo_cfg_t *cfg);

/**
 * Initialise @p s from @p cfg.  Everything is validated before anything is
 * written: on failure @p s is unchanged.
 * @retval ARMFW_OK           done (mode idle, no pose yet)
 * @retval ARMFW_E_NULL       @p s or @p cfg is NULL
 * @retval ARMFW_E_CONFIG     tick, encoder resolution or a limit out of range
 * @retval ARMFW_E_GAIN_TABLE the gain table's dimensions are invalid
 * @retval ARMFW_E_GAIN_VALUE a gain in the table is out of range
 */
int servo_init(servo_t *s, const servo_cfg_t *cfg);

/** Back to the state after servo_init() (configuration kept, counters cleared). */
void servo_reset(servo_t *s);

/**
 * One control tick: encoder counts in, motor voltages (Q16.16 V, within
 * +/-supply_v) out.  Never fails; both arrays hold ARM_NUM_JOINTS values.
 */
void servo_step(servo_t *s, const int32_t counts[ARM_NUM_JOINTS], q16_t volts_out[ARM_NUM_JOINTS]);

/**
 * Replace the current plan (see tracker_load()); the new plan starts from
 * the present reference.  A refusal is counted in rejected_plans.
 * @return the codes of tracker_load() (::ARMFW_E_FAULT in fault mode)
 */
int servo_load_plan(servo_t *s, const tracker_plan_t *plan);

/**
 * Append waypoints to the current plan (see tracker_append()).  A refusal is
 * counted in rejected_plans.
 * @return the codes of tracker_append()
 */
int servo_append(servo_t *s, int32_t plan_id, const q16_t *waypoints, uint32_t count);

/**
 * Change the switch tolerance (Q16.16 rad).  A refusal is counted in
 * rejected_messages.
 * @retval ARMFW_OK          done
 * @retval ARMFW_E_NULL      @p s is NULL
 * @retval ARMFW_E_TOLERANCE @p tol <= 0 or > TRACKER_TOL_MAX
 */
int servo_set_tolerance(servo_t *s, q16_t tol);

/**
 * Switch to another gain table (bumpless: the integrators are kept).  A
 * refusal is counted in rejected_messages and the old table stays.
 * @return the codes of gain_table_validate()
 */
int servo_set_gain_table(servo_t *s, const gain_table_t *table);

/**
 * Raise fault @p flag (ARMFW_FAULT_*; 0 does nothing): enter fault mode and
 * hold the pose measured by the last servo_step() (the next one if none yet).
 * Further flags only add to fault_flags; the held pose stays.
 */
void servo_fault(servo_t *s, uint32_t flag);

/** Clear all fault flags; the servo keeps holding the same pose (mode holding)
 *  and accepts plans again. */
void servo_clear_fault(servo_t *s);

/**
 * Record an input refused before it reached the servo (e.g. an undecodable
 * message in a transport adapter): sets last_error to @p code and counts it
 * in rejected_messages and in rejects_by_code (codes outside the table are
 * counted as ::ARMFW_E_MESSAGE).
 */
void servo_reject_message(servo_t *s, int code);

/**
 * The static friction compensation voltage (Q16.16 V) for error @p err
 * (Q16.16 rad) and reference velocity @p vel (Q16.16 rad/s), see the file
 * comment.  exp(-|vel|) is interpolated linearly in a table of 1/8 rad/s
 * steps up to 4 rad/s (error < 0.2 % of V_s), 0 beyond.  |result| <= V_s.
 */
q16_t servo_friction_volts(q16_t err, q16_t vel);

/** Copy the status.  Both pointers required. */
void servo_get_status(const servo_t *s, servo_status_t *out);

#ifdef __cplusplus
}
#endif

#endif /* ARMFW_SERVO_H */
