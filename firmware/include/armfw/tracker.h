/**
 * @file tracker.h
 * @brief Waypoint tracker: a static waypoint queue, tolerance switching and
 *        reference shaping (thesis ch. 5.5, 7.3, 8).
 *
 * A plan (mirror of lcm_types/plan_t.lcm) is a list of joint-space waypoints
 * (alpha, sigma, eta) in Q16.16 rad.  Each tick the tracker:
 *  1. compares the measured pose with the CURRENT waypoint; the error is
 *     waypoint - measured, wrapped to [-pi, pi) for alpha.  When ALL joints
 *     are within the tolerance it moves to the next waypoint (if any) or,
 *     at the last one, enters ::TRACKER_MODE_HOLDING and keeps holding it;
 *  2. advances the shaped reference towards the current waypoint.
 *
 * Shapings (each segment starts from the current reference, so neither a
 * new waypoint nor a new plan makes the reference jump):
 *  - ::TRACKER_SHAPING_LOWPASS: the waypoint step through the thesis filter
 *    F(s) = p / (s + p), p = ARM_SHAPING_POLE_PER_S (0.9091 1/s),
 *    discretised step-invariantly (exact at the ticks for a piecewise
 *    constant input): r[k+1] = r[k] + c (w - r[k]), c = 1 - exp(-p T).
 *  - ::TRACKER_SHAPING_LINEAR: a straight line in joint space,
 *    r = S + s (W - S), s in [0, 1], with s following a trapezoidal (or
 *    triangular) velocity profile sized so that EVERY joint respects its
 *    velocity and acceleration limit; all joints start and arrive together.
 *    The profile is exact in discrete time (integer tick counts, see
 *    tracker.c), |reference - line| <= 1 lsb per joint, and the reference
 *    equals the waypoint exactly at the arrival tick.
 *  - ::TRACKER_SHAPING_STEP: the reference is the waypoint (no shaping).
 *
 * Alpha is circular: every segment goes the short way (179 -> -179 deg
 * moves +2 deg), so alpha's reference may leave [-pi, pi) continuously
 * (by less than pi) during a segment.  At the next segment start its value
 * is re-expressed in [-pi, pi) (a step of FX_TWO_PI_Q16 in the number, none
 * in the angle).  All errors on alpha are computed wrapped.
 *
 * Modes: ::TRACKER_MODE_IDLE before any plan (the first measured pose is
 * held), ::TRACKER_MODE_TRACKING, ::TRACKER_MODE_HOLDING (at the last
 * waypoint, or after a fault was cleared), ::TRACKER_MODE_FAULT (holding
 * the pose given to tracker_fault(); plans refused).
 *
 * The queue is a ring of ::TRACKER_CAPACITY waypoints: a plan may stream in
 * parts (tracker_append()); at most TRACKER_CAPACITY waypoints that are not
 * yet reached (the current one included) are stored.  Every entry point
 * that takes external data validates all of it first; on any error nothing
 * is changed (the motion goes on exactly as before) and a distinct negative
 * code from status.h is returned.
 */
#ifndef ARMFW_TRACKER_H
#define ARMFW_TRACKER_H

#include <stdint.h>

#include "armfw/arm_params.h"
#include "armfw/fixed.h"

#ifdef __cplusplus
extern "C" {
#endif

/** Waypoint queue capacity (a power of two). */
#define TRACKER_CAPACITY 256u
ARMFW_STATIC_ASSERT((TRACKER_CAPACITY & (TRACKER_CAPACITY - 1u)) == 0u, "capacity must be 2^k");

/** Bit j set: joint j is circular and wraps at +/-pi (alpha only). */
#define TRACKER_WRAP_MASK 0x1u

/** 1 if joint @p j is circular (its angles and errors wrap at +/-pi). */
static inline int tracker_joint_wraps(int j) { return (int)((TRACKER_WRAP_MASK >> j) & 1u); }

/** Largest switch tolerance accepted: pi/2. */
#define TRACKER_TOL_MAX FX_HALF_PI_Q16

/** Velocity limits accepted by straight-line shaping, Q16.16 rad/s: [1/1024, 64]. */
#define TRACKER_VEL_MIN ((q16_t)64)
#define TRACKER_VEL_MAX ((q16_t)(64 * 65536))
/** Acceleration limits accepted, Q16.16 rad/s^2: [1/1024, 1024]. */
#define TRACKER_ACC_MIN ((q16_t)64)
#define TRACKER_ACC_MAX ((q16_t)(1024 * 65536))

/** Shaping modes; the values are those of plan_t.SHAPING_*. */
enum tracker_shaping {
    TRACKER_SHAPING_LOWPASS = 0, /**< thesis F(s) = 0.9091/(s + 0.9091) */
    TRACKER_SHAPING_LINEAR = 1,  /**< synchronised straight line, v/a limited */
    TRACKER_SHAPING_STEP = 2     /**< raw waypoint steps */
};

/** Modes; the values are those of status_t.MODE_*. */
enum tracker_mode {
    TRACKER_MODE_IDLE = 0,
    TRACKER_MODE_TRACKING = 1,
    TRACKER_MODE_HOLDING = 2,
    TRACKER_MODE_FAULT = 3
};

/** A plan as received (plan_t); the waypoints are copied by tracker_load(). */
typedef struct {
    int32_t plan_id;                        /**< > 0, different from the current plan's */
    int32_t shaping;                        /**< enum tracker_shaping */
    q16_t tolerance;                        /**< switch tolerance, (0, TRACKER_TOL_MAX] rad */
    q16_t max_velocity[ARM_NUM_JOINTS];     /**< rad/s, [TRACKER_VEL_MIN, TRACKER_VEL_MAX] (LINEAR only) */
    q16_t max_accel[ARM_NUM_JOINTS];        /**< rad/s^2, [TRACKER_ACC_MIN, TRACKER_ACC_MAX] (LINEAR only) */
    uint32_t count;                         /**< waypoints, [1, TRACKER_CAPACITY] */
    const q16_t *waypoints;                 /**< count * ARM_NUM_JOINTS values, Q16.16 rad:
                                                 (alpha, sigma, eta) of waypoint 0, then 1, ... */
} tracker_plan_t;

/** Straight-line segment state (private). */
typedef struct {
    q32_t start[ARM_NUM_JOINTS]; /* S, Q32.32 rad */
    q32_t delta[ARM_NUM_JOINTS]; /* W - S, Q32.32 rad */
    q60_t s;                     /* path parameter, Q4.60, 0..1 */
    q60_t accel;                 /* path acceleration per tick^2, Q4.60 */
    uint32_t tick;               /* ticks since the segment start */
    uint32_t n_acc;              /* ticks of acceleration (= of deceleration) */
    uint32_t n_cruise;           /* ticks at constant speed */
    uint8_t active;
} tracker_line_t;

/** Tracker state.  Fields are private: use the functions. */
typedef struct {
    uq32_t dt;               /* tick, UQ0.32 s */
    uq32_t lowpass_c;        /* 1 - exp(-p T), UQ0.32 */
    uint8_t mode;            /* enum tracker_mode */
    uint8_t shaping;         /* enum tracker_shaping */
    uint8_t have_pose;       /* a measurement has been latched */
    uint8_t segment_pending; /* start a segment towards goal on the next tick */
    int32_t plan_id;         /* 0: none */
    q16_t tolerance;
    q16_t max_velocity[ARM_NUM_JOINTS];
    q16_t max_accel[ARM_NUM_JOINTS];
    uint32_t head;           /* absolute index of the current waypoint */
    uint32_t total;          /* waypoints received for this plan */
    q16_t goal[ARM_NUM_JOINTS];   /* current waypoint (or hold pose), as given */
    q32_t target[ARM_NUM_JOINTS]; /* goal unwrapped next to the reference, Q32.32 */
    q32_t ref[ARM_NUM_JOINTS];    /* shaped reference, Q32.32 rad */
    q32_t rate[ARM_NUM_JOINTS];   /* shaped reference change in the last tick, Q32.32 rad */
    tracker_line_t line;
    q16_t queue[TRACKER_CAPACITY][ARM_NUM_JOINTS];
} tracker_t;

/**
 * Initialise: mode idle, no plan, no pose yet (the first tracker_step()
 * latches the measured pose and holds it).  Default tolerance 0.5 deg.
 * @retval ARMFW_OK        done
 * @retval ARMFW_E_NULL    @p t is NULL
 * @retval ARMFW_E_CONFIG  tick_us outside [FX_TICK_US_MIN, FX_TICK_US_MAX]; @p t unchanged
 */
int tracker_init(tracker_t *t, uint32_t tick_us);

/** Back to the state after tracker_init() (keeps the tick period). */
void tracker_reset(tracker_t *t);

/**
 * Check a plan without touching any tracker.  Checks, in this order:
 * @retval ARMFW_OK              valid
 * @retval ARMFW_E_NULL          @p plan is NULL
 * @retval ARMFW_E_PLAN_ID       plan_id <= 0
 * @retval ARMFW_E_SHAPING       unknown shaping
 * @retval ARMFW_E_TOLERANCE     tolerance <= 0 or > TRACKER_TOL_MAX
 * @retval ARMFW_E_PLAN_EMPTY    count == 0
 * @retval ARMFW_E_PLAN_TOO_LONG count > TRACKER_CAPACITY
 * @retval ARMFW_E_NULL          the waypoints pointer is NULL
 * @retval ARMFW_E_LIMITS        (LINEAR) a velocity or acceleration limit outside its range
 * @retval ARMFW_E_ANGLE_RANGE   a waypoint outside the joint ranges of arm_params.h
 *                               (alpha accepted in [-pi, pi] inclusive)
 */
int tracker_validate_plan(const tracker_plan_t *plan);

/**
 * Replace the current plan by @p plan (validated first).  Tracking starts
 * on the next tick at waypoint 0, from the current reference (no jump).
 * @return the codes of tracker_validate_plan(), and
 * @retval ARMFW_E_PLAN_ID  plan_id equals the current plan's id (duplicate)
 * @retval ARMFW_E_FAULT    the tracker is in fault mode
 */
int tracker_load(tracker_t *t, const tracker_plan_t *plan);

/**
 * Append @p count waypoints (@p waypoints holds count * ARM_NUM_JOINTS
 * values, laid out as in tracker_plan_t) to the current plan @p plan_id.
 * All of them are appended, or none.  If the tracker was holding the last
 * waypoint it resumes tracking with the first appended one.
 * Checks, in this order:
 * @retval ARMFW_OK             appended
 * @retval ARMFW_E_NULL         @p t is NULL
 * @retval ARMFW_E_FAULT        the tracker is in fault mode
 * @retval ARMFW_E_PLAN_ID      no current plan, or @p plan_id is not its id
 * @retval ARMFW_E_PLAN_EMPTY   @p count == 0
 * @retval ARMFW_E_NULL         @p waypoints is NULL
 * @retval ARMFW_E_QUEUE_FULL   more than TRACKER_CAPACITY waypoints would be pending
 * @retval ARMFW_E_ANGLE_RANGE  a waypoint outside the joint ranges
 */
int tracker_append(tracker_t *t, int32_t plan_id, const q16_t *waypoints, uint32_t count);

/**
 * Change the switch tolerance of the current and later waypoints.
 * @retval ARMFW_OK           done
 * @retval ARMFW_E_NULL       @p t is NULL
 * @retval ARMFW_E_TOLERANCE  @p tol <= 0 or > TRACKER_TOL_MAX
 */
int tracker_set_tolerance(tracker_t *t, q16_t tol);

/**
 * Enter fault mode: drop the plan and hold @p pose (Q16.16 rad), or the next
 * measured pose if @p pose is NULL.  Plans are refused until
 * tracker_clear_fault().
 */
void tracker_fault(tracker_t *t, const q16_t pose[ARM_NUM_JOINTS]);

/** Leave fault mode: keep holding the same pose, mode holding, accept plans. */
void tracker_clear_fault(tracker_t *t);

/**
 * One tick.
 * @param t        tracker
 * @param meas     measured pose, Q16.16 rad (alpha in [-pi, pi))
 * @param ref_out  shaped reference, Q16.16 rad (alpha may be outside [-pi, pi))
 * @param err_out  current waypoint - measured, Q16.16 rad (alpha wrapped), may be NULL
 */
void tracker_step(tracker_t *t, const q16_t meas[ARM_NUM_JOINTS], q16_t ref_out[ARM_NUM_JOINTS],
                  q16_t err_out[ARM_NUM_JOINTS]);

/** Current mode (enum tracker_mode). */
static inline int tracker_mode(const tracker_t *t) { return t->mode; }
/** Current plan id, 0 if none. */
static inline int32_t tracker_plan_id(const tracker_t *t) { return t->plan_id; }
/** Index of the current waypoint within the plan (0 if none). */
static inline uint32_t tracker_waypoint_index(const tracker_t *t) { return t->head; }
/** Waypoints received for the current plan (0 if none). */
static inline uint32_t tracker_waypoint_count(const tracker_t *t) { return t->total; }
/** Switch tolerance in use, Q16.16 rad. */
static inline q16_t tracker_tolerance(const tracker_t *t) { return t->tolerance; }
/** How far the shaping moved joint @p j's reference in the last tracker_step(),
 *  Q32.32 rad per tick.  Steps (STEP shaping, holding a new pose after a
 *  fault, re-expressing alpha) are not motion and count as 0. */
static inline q32_t tracker_ref_rate(const tracker_t *t, int j) { return t->rate[j]; }

#ifdef __cplusplus
}
#endif

#endif /* ARMFW_TRACKER_H */
