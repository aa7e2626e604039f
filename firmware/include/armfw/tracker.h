/**
 * @file tracker.h
 * @brief Waypoint tracker: a static waypoint queue, a reference that moves
 *        along the planned polyline by a time-scaled path parameter, and the
 *        certified tube it keeps the arm in (thesis ch. 5.5, 7.3, 8).
 *
 * A plan (mirror of lcm_types/plan_t.lcm) is a list of joint-space waypoints
 * (alpha, sigma, eta) in Q16.16 rad plus the TUBE: per joint, the half-width
 * the planner certified around its polyline (the joint margin e_ss + e_s).
 * Every configuration within the tube of the polyline is collision-free, so
 * the tracker's job is to keep the arm there.
 *
 * The path.  Segment k runs straight in joint space from the reference at
 * its start S (waypoint k-1, or the reference when the plan was loaded) to
 * waypoint W = waypoint k: r = S + u (W - S), u in [0, 1] (alpha the short
 * way).  The reference passes through every waypoint exactly: a segment is
 * done only when u = 1 (r = W) AND every joint's measured angle is within
 * the switch tolerance of W; then u restarts at 0 on the next segment, or at
 * the last waypoint the tracker enters ::TRACKER_MODE_HOLDING.  The
 * tolerance therefore decides only when a segment counts as done; it never
 * lets the reference cut a corner.
 *
 * Profiles of u (each segment starts from the current reference, so neither
 * a new waypoint nor a new plan makes the reference jump):
 *  - ::TRACKER_SHAPING_LOWPASS: the thesis filter F(s) = p / (s + p),
 *    p = ARM_SHAPING_POLE_PER_S, applied to u with the target 1 + eps,
 *    eps = tolerance / max_j |W_j - S_j| (at most ::TRACKER_LOWPASS_EPS_MAX),
 *    and stopped at u = 1:
 *    u[k+1] = u[k] + c (1 + eps - u[k]), c = 1 - exp(-p T) (step-invariant).
 *    Each joint's reference is the thesis filter's response to a step of
 *    (1 + eps)(W - S) until it reaches W, which is when the plain filter
 *    would have come within the tolerance of W (the old switching point).
 *  - ::TRACKER_SHAPING_LINEAR: a trapezoidal (or triangular) speed profile
 *    of u sized so that EVERY joint respects its velocity and acceleration
 *    limit; all joints start and arrive together.  Time scaling keeps the
 *    velocity limit; the acceleration limit holds while the speed scale is
 *    constant (a change of scale adds its rate times the speed).  Unscaled
 *    it is exact in
 *    discrete time (integer tick counts, see tracker.c), |reference - line|
 *    <= 1 lsb per joint, and the reference equals W exactly at arrival.
 *  - ::TRACKER_SHAPING_STEP: no profile: u moves as fast as the tube
 *    allows (at once to 1 when the whole segment fits in the tube).
 *
 * Time scaling (online trajectory time-scaling, Dahl & Nielsen 1990).  Each
 * tick the tracker compares the arm with the reference (which lies on the
 * polyline): e_j = reference - measured (alpha wrapped), and the lag l_j, e_j
 * low-passed over ::TRACKER_LAG_TAU_US (20 ms, so that a vibrating joint
 * does not stop the reference at every swing).  With ratio = max_j |l_j| /
 * tube_j the profile's step of u is multiplied by the speed scale
 *     k = min(tracker_speed_law(ratio), k_prev + dt / TRACKER_SCALE_RISE_US)
 *  - tracker_speed_law() is 1 (full speed) while ratio <= ::TRACKER_TUBE_SLOW
 *    (0.5), falls linearly to 0 at ::TRACKER_TUBE_STOP (0.75) and is 0 beyond:
 *    the reference stops before the lag reaches the tube;
 *  - k falls at once but rises over at most TRACKER_SCALE_RISE_US (0.25 s),
 *    from 0 at every LOWPASS segment start longer than the tolerance (that
 *    profile starts at its highest speed, p (1 + eps) |W - S|) and after a
 *    breach, so the reference never jumps from rest to full speed and kicks
 *    the arm.
 * LINEAR's clock advances by k per tick, LOWPASS's filter constant is
 * multiplied by k.  On top, the step is capped so that no joint's lag goes
 * beyond TRACKER_TUBE_STOP x tube_j and no joint's error beyond
 * ::TRACKER_TUBE_CAP (7/8) x tube_j: whatever the profile's speed, the
 * reference never runs away from the arm.  If a joint is nevertheless
 * outside the tube (|e_j| > tube_j: a disturbance, a stuck joint), the
 * reference is held where it is, no segment is switched,
 * tracker_tube_breached() is 1 and every such tick is counted
 * (tracker_tube_breaches()); once the arm is back inside the reference
 * resumes by itself, by the law above.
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
 * the pose given to tracker_fault(); plans refused).  The tube is watched
 * (and breaches counted) whenever a plan is loaded, holding included.
 *
 * The queue is a ring of ::TRACKER_CAPACITY waypoints: a plan may stream in
 * parts (tracker_append()); at most TRACKER_CAPACITY waypoints that are not
 * yet reached (the current one included) are stored.  Every entry point
 * that takes external data validates all of it first; on any error nothing
 * is changed (the motion goes on exactly as before) and a distinct negative
 * code from status.h is returned.
 *
 * Formats: angles, errors, tubes, tolerance Q16.16 rad; the reference and
 * the segment Q32.32 rad; u Q4.60; the speed scale and the error ratio
 * Q16.16 (1.0 = 65536).  Overflow behaviour of each product: tracker.c.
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

/** Largest switch tolerance, and largest tube half-width, accepted: pi/2. */
#define TRACKER_TOL_MAX FX_HALF_PI_Q16

/** Time-scaling law thresholds, Q16.16 fractions of the tube half-width:
 *  full speed up to SLOW, none from STOP on (tracker_speed_law()). */
#define TRACKER_TUBE_SLOW ((q16_t)(Q16_ONE / 2))
#define TRACKER_TUBE_STOP ((q16_t)(3 * Q16_ONE / 4))
/** No step of the reference puts the error itself beyond this fraction of
 *  the tube (the law watches the low-passed lag, which trails the error;
 *  the rest of the tube is left to the encoder and the arm's dynamics). */
#define TRACKER_TUBE_CAP ((q16_t)(7 * Q16_ONE / 8))
/* The law's slope 1 / (STOP - SLOW) = 4 is applied as a shift. */
ARMFW_STATIC_ASSERT(TRACKER_TUBE_STOP - TRACKER_TUBE_SLOW == Q16_ONE / 4, "slope must be 4");

/** The speed scale rises by at most 1 in this many microseconds (it falls at
 *  once): after a stop, and from every segment start, the reference speeds
 *  up smoothly instead of jumping to its profile's speed. */
#define TRACKER_SCALE_RISE_US 250000u

/** LOWPASS: the largest eps (6): a segment far shorter than the tolerance
 *  (e.g. from the present pose to a plan's first waypoint) still takes
 *  ln(7/6) / p = 0.17 s, smoothly, instead of a jump of the reference. */
#define TRACKER_LOWPASS_EPS_MAX 6u

/** The lag the speed law and the cap look at is the error low-passed with
 *  this time constant (20 ms): a joint that vibrates (a poorly damped pose)
 *  does not stop the reference at every swing.  Breaches are judged on the
 *  error itself. */
#define TRACKER_LAG_TAU_US 20000u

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
    q16_t tube[ARM_NUM_JOINTS];             /**< certified tube half-width per joint,
                                                 (0, TRACKER_TOL_MAX] rad */
    q16_t max_velocity[ARM_NUM_JOINTS];     /**< rad/s, [TRACKER_VEL_MIN, TRACKER_VEL_MAX] (LINEAR only) */
    q16_t max_accel[ARM_NUM_JOINTS];        /**< rad/s^2, [TRACKER_ACC_MIN, TRACKER_ACC_MAX] (LINEAR only) */
    uint32_t count;                         /**< waypoints, [1, TRACKER_CAPACITY] */
    const q16_t *waypoints;                 /**< count * ARM_NUM_JOINTS values, Q16.16 rad:
                                                 (alpha, sigma, eta) of waypoint 0, then 1, ... */
} tracker_plan_t;

/** The current segment and its profile (private). */
typedef struct {
    q32_t start[ARM_NUM_JOINTS]; /* S, Q32.32 rad */
    q32_t delta[ARM_NUM_JOINTS]; /* W - S, Q32.32 rad */
    uint32_t u_per_rad[ARM_NUM_JOINTS]; /* 2^31 / |W_j - S_j| (Q16.16 lsb): u per lsb of
                                           joint motion, Q1.31; 0: the joint does not move */
    q60_t u;                     /* path parameter, Q4.60, [0, 1] */
    q60_t u_end;                 /* LOWPASS: filter target 1 + eps, Q4.60, (1, 7] */
    q60_t accel;                 /* LINEAR: path acceleration per tick^2, Q4.60 */
    uint64_t tau;                /* LINEAR: scaled profile time, ticks in UQ48.16 */
    uint32_t n_acc;              /* LINEAR: ticks of acceleration (= of deceleration) */
    uint32_t n_cruise;           /* LINEAR: ticks at constant speed */
    uint8_t done;                /* u = 1: the reference is at W */
} tracker_path_t;

/** Tracker state.  Fields are private: use the functions. */
typedef struct {
    uq32_t dt;               /* tick, UQ0.32 s */
    uq32_t lowpass_c;        /* 1 - exp(-p T), UQ0.32 */
    uint8_t mode;            /* enum tracker_mode */
    uint8_t shaping;         /* enum tracker_shaping */
    uint8_t have_pose;       /* a measurement has been latched */
    uint8_t segment_pending; /* start a segment towards goal on the next tick */
    uint8_t breached;        /* a joint was outside the tube at the last tick */
    int32_t plan_id;         /* 0: none */
    q16_t tolerance;
    q16_t tube[ARM_NUM_JOINTS];       /* half-width, Q16.16 rad */
    q16_t tube_stop[ARM_NUM_JOINTS];  /* TRACKER_TUBE_STOP * tube, Q16.16 rad */
    q16_t tube_cap[ARM_NUM_JOINTS];   /* TRACKER_TUBE_CAP * tube, Q16.16 rad */
    uint32_t tube_inv[ARM_NUM_JOINTS]; /* ceil(2^32 / tube) (saturated), Q16.16 per rad */
    q16_t max_velocity[ARM_NUM_JOINTS];
    q16_t max_accel[ARM_NUM_JOINTS];
    q16_t speed_scale;       /* fraction of the profile's step taken at the last tick, Q16.16 */
    q16_t scale;             /* the rate-limited speed scale k, Q16.16 */
    q32_t lag[ARM_NUM_JOINTS]; /* reference - measured, low-passed, Q32.32 rad */
    q16_t lag_beta;          /* its filter coefficient dt / (tau + dt), Q16.16 */
    q16_t scale_rise;        /* its largest rise per tick, Q16.16 */
    int32_t breach_ticks;    /* ticks outside the tube (saturating) */
    uint32_t head;           /* absolute index of the current waypoint */
    uint32_t total;          /* waypoints received for this plan */
    q16_t goal[ARM_NUM_JOINTS];   /* current waypoint (or hold pose), as given */
    q32_t target[ARM_NUM_JOINTS]; /* goal unwrapped next to the reference, Q32.32 */
    q32_t ref[ARM_NUM_JOINTS];    /* reference, Q32.32 rad */
    q32_t rate[ARM_NUM_JOINTS];   /* reference change in the last tick, Q32.32 rad */
    tracker_path_t path;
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
 * @retval ARMFW_E_TUBE          a tube half-width <= 0 (missing) or > TRACKER_TOL_MAX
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
 * @param ref_out  reference, Q16.16 rad (alpha may be outside [-pi, pi))
 * @param err_out  current waypoint - measured, Q16.16 rad (alpha wrapped), may be NULL
 */
void tracker_step(tracker_t *t, const q16_t meas[ARM_NUM_JOINTS], q16_t ref_out[ARM_NUM_JOINTS],
                  q16_t err_out[ARM_NUM_JOINTS]);

/**
 * The time-scaling law: the speed scale (Q16.16, [0, Q16_ONE]) for an error
 * ratio (Q16.16, max_j |e_j| / tube_j, >= 0): Q16_ONE up to
 * TRACKER_TUBE_SLOW, 4 (TRACKER_TUBE_STOP - ratio) between, 0 from
 * TRACKER_TUBE_STOP on.  Exact (no rounding) for every input.
 */
static inline q16_t tracker_speed_law(q16_t ratio)
{
    if (ratio <= TRACKER_TUBE_SLOW) {
        return Q16_ONE;
    }
    if (ratio >= TRACKER_TUBE_STOP) {
        return 0;
    }
    return (q16_t)((TRACKER_TUBE_STOP - ratio) * 4);
}

/**
 * The error ratio |err| / tube for one joint, given tube_inv =
 * ceil(2^32 / tube) (tracker_tube_inverse()), Q16.16.  Requires
 * 0 <= abs_err <= tube <= TRACKER_TOL_MAX (beyond the tube the tracker does
 * not need the ratio: it holds).  Never below the exact ratio, and above it
 * by less than 3 lsb: (abs_err * tube_inv) >> 16 with abs_err < 2^17 and
 * tube_inv <= 2^32 - 1 stays below 2^49.
 */
static inline q16_t tracker_error_ratio(q16_t abs_err, uint32_t tube_inv)
{
    return (q16_t)(((uint64_t)(uint32_t)abs_err * tube_inv + 0xFFFFu) >> 16);
}

/** ceil(2^32 / tube), saturated to UINT32_MAX (tube = 1 lsb); tube in (0, TRACKER_TOL_MAX]. */
uint32_t tracker_tube_inverse(q16_t tube);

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
/** Tube half-width of joint @p j in use, Q16.16 rad (0 without a plan). */
static inline q16_t tracker_tube(const tracker_t *t, int j) { return t->tube[j]; }
/** 1 if a joint was outside the tube at the last tracker_step() (the
 *  reference was held), else 0. */
static inline int tracker_tube_breached(const tracker_t *t) { return t->breached; }
/** Ticks at which a joint was outside the tube, since the plan was loaded
 *  (saturates at INT32_MAX). */
static inline int32_t tracker_tube_breaches(const tracker_t *t) { return t->breach_ticks; }
/** The fraction of its profile's step the reference took at the last
 *  tracker_step(), Q16.16 in [0, Q16_ONE]: Q16_ONE at full speed and
 *  whenever no segment is in progress (holding, waiting at a waypoint, no
 *  plan), below while the tube slowed or stopped the reference. */
static inline q16_t tracker_speed_scale(const tracker_t *t) { return t->speed_scale; }
/** How far the profile moved joint @p j's reference in the last
 *  tracker_step(), Q32.32 rad per tick.  Steps (STEP shaping, holding a new
 *  pose after a fault, re-expressing alpha) are not motion and count as 0. */
static inline q32_t tracker_ref_rate(const tracker_t *t, int j) { return t->rate[j]; }

#ifdef __cplusplus
}
#endif

#endif /* ARMFW_TRACKER_H */
