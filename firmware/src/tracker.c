/* Waypoint tracker: validation, ring queue, tolerance switching, shaping.
 * Behaviour and formats in armfw/tracker.h; here: why the arithmetic is
 * shaped the way it is.
 *
 * Internal formats: the reference, the unwrapped target and the line's
 * start/delta are Q32.32 rad, so that the low-pass filter has no dead band
 * (a Q16.16 state would stall once c (w - r) rounds to 0 lsb, up to 0.5 deg
 * short of the goal at 1 kHz).  Every state is bounded by +/-4 pi (sigma/eta
 * references lie between measured poses, which the servo clamps to
 * +/-2 pi, and waypoints inside the joint ranges; alpha is re-centred at
 * each segment start), i.e. |x| < 2^35.7 in Q32.32; the products below are
 * sized against that bound. */
#include "armfw/tracker.h"

#include "armfw/status.h"

#define RING_MASK (TRACKER_CAPACITY - 1u)

/* Joint ranges of arm_params.h in Q16.16 rad.  Alpha's range is accepted
 * as the closed [-pi, pi]: +pi and -pi are the same angle, and a planner
 * rounding pi - epsilon to Q16.16 may land on it. */
static const q16_t k_joint_min[ARM_NUM_JOINTS] = {
    Q16_DEG(ARM_ALPHA_MIN_DEG), Q16_DEG(ARM_SIGMA_MIN_DEG), Q16_DEG(ARM_ETA_MIN_DEG)};
static const q16_t k_joint_max[ARM_NUM_JOINTS] = {
    Q16_DEG(ARM_ALPHA_MAX_DEG), Q16_DEG(ARM_SIGMA_MAX_DEG), Q16_DEG(ARM_ETA_MAX_DEG)};

static q16_t joint_error(int j, q16_t goal, q16_t meas)
{
    const q16_t d = q16_sub(goal, meas);
    return tracker_joint_wraps(j) ? fx_wrap_pi(d) : d;
}

static int waypoints_in_range(const q16_t *wp, uint32_t count)
{
    for (uint32_t k = 0; k < count; ++k) {
        for (int j = 0; j < ARM_NUM_JOINTS; ++j) {
            const q16_t v = wp[k * ARM_NUM_JOINTS + (uint32_t)j];
            if (v < k_joint_min[j] || v > k_joint_max[j]) {
                return 0;
            }
        }
    }
    return 1;
}

/* 1 - exp(-x) by its Taylor series to x^5 in UQ0.32; x = p T <= 0.0182 for
 * the longest tick (20 ms), where the truncation error x^6/720 < 5e-14 is
 * far below the 2.3e-10 lsb. */
static uq32_t lowpass_coefficient(uq32_t dt)
{
    const uint64_t p = (uint64_t)Q32_CONST(ARM_SHAPING_POLE_PER_S);
    const uint64_t x = (p * dt) >> 32;
    const uint64_t x2 = (x * x) >> 32;
    const uint64_t x3 = (x2 * x) >> 32;
    const uint64_t x4 = (x3 * x) >> 32;
    const uint64_t x5 = (x4 * x) >> 32;
    return (uq32_t)(x - x2 / 2u + x3 / 6u - x4 / 24u + x5 / 120u);
}

static void hold_pose(tracker_t *t, const q16_t pose[ARM_NUM_JOINTS])
{
    for (int j = 0; j < ARM_NUM_JOINTS; ++j) {
        t->goal[j] = pose[j];
        t->target[j] = q32_from_q16(pose[j]);
        t->ref[j] = t->target[j];
        t->rate[j] = 0;
    }
    t->shaping = TRACKER_SHAPING_STEP;
    t->line.active = 0;
    t->segment_pending = 0;
}

int tracker_init(tracker_t *t, uint32_t tick_us)
{
    if (t == 0) {
        return ARMFW_E_NULL;
    }
    if (tick_us < FX_TICK_US_MIN || tick_us > FX_TICK_US_MAX) {
        return ARMFW_E_CONFIG;
    }
    t->dt = fx_tick_uq32(tick_us);
    t->lowpass_c = lowpass_coefficient(t->dt);
    tracker_reset(t);
    return ARMFW_OK;
}

void tracker_reset(tracker_t *t)
{
    const q16_t zero[ARM_NUM_JOINTS] = {0};
    hold_pose(t, zero);
    t->mode = TRACKER_MODE_IDLE;
    t->have_pose = 0;
    t->plan_id = 0;
    t->tolerance = Q16_DEG(0.5);
    for (int j = 0; j < ARM_NUM_JOINTS; ++j) {
        t->max_velocity[j] = 0;
        t->max_accel[j] = 0;
    }
    t->head = 0;
    t->total = 0;
}

int tracker_validate_plan(const tracker_plan_t *plan)
{
    if (plan == 0) {
        return ARMFW_E_NULL;
    }
    if (plan->plan_id <= 0) {
        return ARMFW_E_PLAN_ID;
    }
    if (plan->shaping != TRACKER_SHAPING_LOWPASS && plan->shaping != TRACKER_SHAPING_LINEAR &&
        plan->shaping != TRACKER_SHAPING_STEP) {
        return ARMFW_E_SHAPING;
    }
    if (plan->tolerance <= 0 || plan->tolerance > TRACKER_TOL_MAX) {
        return ARMFW_E_TOLERANCE;
    }
    if (plan->count == 0u) {
        return ARMFW_E_PLAN_EMPTY;
    }
    if (plan->count > TRACKER_CAPACITY) {
        return ARMFW_E_PLAN_TOO_LONG;
    }
    if (plan->waypoints == 0) { /* after the count: an empty message may carry no array */
        return ARMFW_E_NULL;
    }
    if (plan->shaping == TRACKER_SHAPING_LINEAR) {
        for (int j = 0; j < ARM_NUM_JOINTS; ++j) {
            if (plan->max_velocity[j] < TRACKER_VEL_MIN || plan->max_velocity[j] > TRACKER_VEL_MAX ||
                plan->max_accel[j] < TRACKER_ACC_MIN || plan->max_accel[j] > TRACKER_ACC_MAX) {
                return ARMFW_E_LIMITS;
            }
        }
    }
    if (!waypoints_in_range(plan->waypoints, plan->count)) {
        return ARMFW_E_ANGLE_RANGE;
    }
    return ARMFW_OK;
}

int tracker_load(tracker_t *t, const tracker_plan_t *plan)
{
    if (t == 0) {
        return ARMFW_E_NULL;
    }
    if (t->mode == TRACKER_MODE_FAULT) {
        return ARMFW_E_FAULT;
    }
    const int rc = tracker_validate_plan(plan);
    if (rc != ARMFW_OK) {
        return rc;
    }
    if (plan->plan_id == t->plan_id) {
        return ARMFW_E_PLAN_ID;
    }
    t->plan_id = plan->plan_id;
    t->shaping = (uint8_t)plan->shaping;
    t->tolerance = plan->tolerance;
    for (int j = 0; j < ARM_NUM_JOINTS; ++j) {
        t->max_velocity[j] = plan->max_velocity[j];
        t->max_accel[j] = plan->max_accel[j];
    }
    for (uint32_t k = 0; k < plan->count; ++k) {
        for (int j = 0; j < ARM_NUM_JOINTS; ++j) {
            t->queue[k][j] = plan->waypoints[k * ARM_NUM_JOINTS + (uint32_t)j];
        }
    }
    t->head = 0;
    t->total = plan->count;
    t->mode = TRACKER_MODE_TRACKING;
    t->segment_pending = 1; /* starts from the present reference: no jump */
    return ARMFW_OK;
}

int tracker_append(tracker_t *t, int32_t plan_id, const q16_t *waypoints, uint32_t count)
{
    if (t == 0) {
        return ARMFW_E_NULL;
    }
    if (t->mode == TRACKER_MODE_FAULT) {
        return ARMFW_E_FAULT;
    }
    if (plan_id <= 0 || plan_id != t->plan_id) {
        return ARMFW_E_PLAN_ID;
    }
    if (count == 0u) {
        return ARMFW_E_PLAN_EMPTY;
    }
    if (waypoints == 0) {
        return ARMFW_E_NULL;
    }
    /* Slots still needed: from the current waypoint on, except while holding
     * the last one, which the append moves past.  Unsigned differences stay
     * right across a wrap of the 32-bit indices. */
    const uint32_t first_live = t->mode == TRACKER_MODE_HOLDING ? t->total : t->head;
    const uint32_t live = t->total - first_live;
    if (count > TRACKER_CAPACITY - live) {
        return ARMFW_E_QUEUE_FULL;
    }
    if (!waypoints_in_range(waypoints, count)) {
        return ARMFW_E_ANGLE_RANGE;
    }
    for (uint32_t k = 0; k < count; ++k) {
        for (int j = 0; j < ARM_NUM_JOINTS; ++j) {
            t->queue[(t->total + k) & RING_MASK][j] = waypoints[k * ARM_NUM_JOINTS + (uint32_t)j];
        }
    }
    if (t->mode == TRACKER_MODE_HOLDING) {
        t->head = t->total;
        t->mode = TRACKER_MODE_TRACKING;
        t->segment_pending = 1;
    }
    t->total += count;
    return ARMFW_OK;
}

int tracker_set_tolerance(tracker_t *t, q16_t tol)
{
    if (t == 0) {
        return ARMFW_E_NULL;
    }
    if (tol <= 0 || tol > TRACKER_TOL_MAX) {
        return ARMFW_E_TOLERANCE;
    }
    t->tolerance = tol;
    return ARMFW_OK;
}

void tracker_fault(tracker_t *t, const q16_t pose[ARM_NUM_JOINTS])
{
    if (pose != 0) {
        hold_pose(t, pose);
        t->have_pose = 1;
    } else {
        t->have_pose = 0; /* the next measurement is latched and held */
    }
    t->shaping = TRACKER_SHAPING_STEP;
    t->line.active = 0;
    t->segment_pending = 0;
    t->mode = TRACKER_MODE_FAULT;
    t->plan_id = 0;
    t->head = 0;
    t->total = 0;
}

void tracker_clear_fault(tracker_t *t)
{
    if (t->mode == TRACKER_MODE_FAULT) {
        t->mode = TRACKER_MODE_HOLDING;
    }
}

static uint64_t ceil_div(uint64_t n, uint64_t d) { return n / d + (n % d != 0u); }

/* Plan the synchronised straight line from the reference to the target.
 *
 * Discrete trapezoid on the path parameter s (0 -> 1): the speed rises by a
 * per tick for n ticks, stays at a n for m ticks, falls by a per tick for n
 * ticks.  Its length is a n (n + m) = a n N with N = n + m, so
 * a = 1 / (n N) lands exactly on s = 1.  Joint j then moves at most |D_j|/N
 * per tick and accelerates by |D_j|/(n N) per tick^2, so the limits hold if
 *     N   >= T_v = max_j |D_j| / (v_j dt)        (ticks)
 *     n N >= T_a = max_j |D_j| / (a_j dt^2)      (ticks^2).
 * Shortest profile: N = ceil(T_v), n = ceil(T_a / N) (trapezoid); if that
 * gives n > N the speed limit is never reached and n = N = ceil(sqrt(T_a))
 * (triangle).  Only the joint needing the most time sets each bound; all
 * joints share s, so they start and arrive together on the line. */
static void line_start(tracker_t *t)
{
    tracker_line_t *l = &t->line;
    uint64_t t_v = 0;
    uint64_t t_a = 0;
    for (int j = 0; j < ARM_NUM_JOINTS; ++j) {
        l->start[j] = t->ref[j];
        l->delta[j] = t->target[j] - t->ref[j];
        const uint64_t d = (uint64_t)(l->delta[j] < 0 ? -l->delta[j] : l->delta[j]);
        if (d == 0u) {
            continue;
        }
        /* v dt and a dt^2 in Q16.48 rad per tick (^2); d << 16 is Q16.48 too
         * (< 2^52).  Both are > 0 for the smallest limits and tick. */
        const uint64_t v_tick = (uint64_t)t->max_velocity[j] * t->dt;
        const uint64_t a_tick = ((((uint64_t)t->max_accel[j] * t->dt) >> 16) * t->dt) >> 16;
        const uint64_t nv = ceil_div(d << 16, v_tick);
        const uint64_t na = ceil_div(d << 16, a_tick);
        t_v = nv > t_v ? nv : t_v;
        t_a = na > t_a ? na : t_a;
    }
    if (t_v == 0u) { /* already there */
        l->active = 0;
        for (int j = 0; j < ARM_NUM_JOINTS; ++j) {
            t->ref[j] = t->target[j];
        }
        return;
    }
    uint64_t n_total = t_v;
    uint64_t n_acc = ceil_div(t_a, n_total);
    if (n_acc > n_total) {
        uint64_t r = fx_isqrt64(t_a);
        r += (r * r < t_a);
        n_acc = r;
        n_total = r;
    }
    /* t_v < 2^28 and t_a < 2^43 for the extreme limits, so n N < 2^44 and
     * the path acceleration keeps >= 16 significant bits. */
    l->accel = (q60_t)(((uint64_t)Q60_ONE) / (n_acc * n_total));
    l->n_acc = (uint32_t)n_acc;
    l->n_cruise = (uint32_t)(n_total - n_acc);
    l->tick = 0;
    l->s = 0;
    l->active = 1;
}

static void line_step(tracker_t *t)
{
    tracker_line_t *l = &t->line;
    const uint32_t k = ++l->tick;
    const uint32_t n = l->n_acc;
    const uint32_t end = 2u * n + l->n_cruise;
    q60_t v;
    if (k <= n) {
        v = l->accel * k;
    } else if (k <= n + l->n_cruise) {
        v = l->accel * n;
    } else if (k < end) {
        v = l->accel * (end - k);
    } else {
        /* Arrival: the accumulated s misses 1 only by the rounding of accel
         * (< n N lsb of Q4.60); land on the waypoint exactly. */
        for (int j = 0; j < ARM_NUM_JOINTS; ++j) {
            t->ref[j] = t->target[j];
        }
        l->active = 0;
        return;
    }
    l->s += v;
    /* s in Q4.27 (s <= 1) times delta (< 2^35.7 in Q32.32) stays < 2^63. */
    const int64_t s27 = l->s >> 33;
    for (int j = 0; j < ARM_NUM_JOINTS; ++j) {
        t->ref[j] = l->start[j] + ((s27 * l->delta[j]) >> 27);
    }
}

/* Make the current waypoint the goal and start shaping towards it from the
 * present reference. */
static void segment_start(tracker_t *t)
{
    const q16_t *w = t->queue[t->head & RING_MASK];
    for (int j = 0; j < ARM_NUM_JOINTS; ++j) {
        t->goal[j] = w[j];
        if (tracker_joint_wraps(j)) {
            /* Re-centre the reference into [-pi, pi) by a whole number of
             * FX_TWO_PI_Q16 (invisible: alpha errors are wrapped), then aim
             * the short way.  Both operands are then within pi, so the
             * difference fits and the target is within 2 pi. */
            const q16_t r16 = q16_from_q32(t->ref[j]);
            const q16_t rc = fx_wrap_pi(r16);
            t->ref[j] += q32_from_q16(rc) - q32_from_q16(r16);
            t->target[j] = q32_from_q16(rc) + q32_from_q16(fx_wrap_pi(w[j] - rc));
        } else {
            t->target[j] = q32_from_q16(w[j]);
        }
    }
    t->line.active = 0;
    if (t->shaping == TRACKER_SHAPING_LINEAR) {
        line_start(t);
    } else if (t->shaping == TRACKER_SHAPING_STEP) {
        for (int j = 0; j < ARM_NUM_JOINTS; ++j) {
            t->ref[j] = t->target[j];
        }
    }
}

static void shape(tracker_t *t)
{
    q32_t before[ARM_NUM_JOINTS];
    for (int j = 0; j < ARM_NUM_JOINTS; ++j) {
        before[j] = t->ref[j];
    }
    if (t->shaping == TRACKER_SHAPING_LOWPASS) {
        /* r += c (w - r): c < 2^26.2 (20 ms tick) times |w - r| < 2^35.7. */
        for (int j = 0; j < ARM_NUM_JOINTS; ++j) {
            const int64_t diff = t->target[j] - t->ref[j];
            t->ref[j] += ((int64_t)t->lowpass_c * diff + (INT64_C(1) << 31)) >> 32;
        }
    } else if (t->shaping == TRACKER_SHAPING_LINEAR && t->line.active) {
        line_step(t);
    }
    for (int j = 0; j < ARM_NUM_JOINTS; ++j) {
        t->rate[j] = t->ref[j] - before[j];
    }
}

void tracker_step(tracker_t *t, const q16_t meas[ARM_NUM_JOINTS], q16_t ref_out[ARM_NUM_JOINTS],
                  q16_t err_out[ARM_NUM_JOINTS])
{
    if (!t->have_pose) {
        /* First measurement (or first after a fault without a pose): the
         * reference starts here; idle and fault also hold it. */
        for (int j = 0; j < ARM_NUM_JOINTS; ++j) {
            t->ref[j] = q32_from_q16(meas[j]);
            t->target[j] = t->ref[j];
            if (t->mode == TRACKER_MODE_IDLE || t->mode == TRACKER_MODE_FAULT) {
                t->goal[j] = meas[j];
            }
        }
        t->have_pose = 1;
    }

    if (t->segment_pending) {
        t->segment_pending = 0;
        segment_start(t);
    }
    if (t->mode == TRACKER_MODE_TRACKING) {
        int all_inside = 1;
        for (int j = 0; j < ARM_NUM_JOINTS; ++j) {
            if (q16_abs(joint_error(j, t->goal[j], meas[j])) > t->tolerance) {
                all_inside = 0;
            }
        }
        if (all_inside) {
            if (t->total - t->head > 1u) {
                ++t->head;
                segment_start(t);
            } else {
                t->mode = TRACKER_MODE_HOLDING;
            }
        }
    }
    shape(t);

    for (int j = 0; j < ARM_NUM_JOINTS; ++j) {
        ref_out[j] = q16_from_q32(t->ref[j]);
        if (err_out != 0) {
            err_out[j] = joint_error(j, t->goal[j], meas[j]);
        }
    }
}
