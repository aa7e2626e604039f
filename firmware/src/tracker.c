/* Waypoint tracker: validation, ring queue, tolerance switching, the path
 * parameter, its profiles and the tube's time scaling.  Behaviour and
 * formats in armfw/tracker.h; here: why the arithmetic is shaped the way
 * it is.
 *
 * Internal formats: the reference, the unwrapped target and the segment's
 * start/delta are Q32.32 rad, so that the profiles have no dead band (a
 * Q16.16 state would stall once a step rounds to 0 lsb).  Every state is
 * bounded by +/-4 pi (sigma/eta references lie between measured poses,
 * which the servo clamps to +/-2 pi, and waypoints inside the joint ranges;
 * alpha is re-centred at each segment start), i.e. |x| < 2^35.7 in Q32.32;
 * the products below are sized against that bound.  The path parameter u
 * is Q4.60 in [0, 1]; the reference is S + (u >> 33) * D >> 27, so u has
 * 27 bits (7.5e-9 of the segment) where it meets the joints. */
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

/* goal - meas, alpha wrapped.  Both are bounded (waypoints and references
 * within +-4 pi, measurements within +-2 pi: see above), so the difference
 * (< 2^21 lsb) needs no saturation. */
static q16_t joint_error(int j, q16_t goal, q16_t meas)
{
    const q16_t d = goal - meas;
    return tracker_joint_wraps(j) ? fx_wrap_pi(d) : d;
}

/* Q32.32 -> Q16.16 rounded, for the bounded states above (|x| < 2^38 in
 * Q32.32: no saturation needed). */
static q16_t round_q16(q32_t x) { return (q16_t)((x + (INT64_C(1) << 15)) >> 16); }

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
    t->path.done = 1;
    t->segment_pending = 0;
    t->speed_scale = Q16_ONE;
}

/* No plan, no tube: nothing is watched until the next tracker_load(). */
static void drop_tube(tracker_t *t)
{
    t->breached = 0;
    for (int j = 0; j < ARM_NUM_JOINTS; ++j) {
        t->lag[j] = 0;
        t->tube[j] = 0;
        t->tube_stop[j] = 0;
        t->tube_cap[j] = 0;
        t->tube_inv[j] = 0;
    }
}

uint32_t tracker_tube_inverse(q16_t tube)
{
    const uint64_t d = (uint64_t)(uint32_t)tube;
    const uint64_t inv = ((UINT64_C(1) << 32) + d - 1u) / d;
    return inv > UINT32_MAX ? UINT32_MAX : (uint32_t)inv;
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
    /* dt / (tau + dt) in Q16.16, tau = TRACKER_LAG_TAU_US */
    t->lag_beta = (q16_t)(((uint64_t)tick_us << 16) / (TRACKER_LAG_TAU_US + tick_us));
    /* tick / rise time in Q16.16: >= 13 (50 us), <= 5243 (20 ms) */
    t->scale_rise = (q16_t)(((uint64_t)tick_us << 16) / TRACKER_SCALE_RISE_US);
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
    t->breach_ticks = 0;
    t->scale = 0;
    drop_tube(t);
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
    for (int j = 0; j < ARM_NUM_JOINTS; ++j) {
        if (plan->tube[j] <= 0 || plan->tube[j] > TRACKER_TOL_MAX) {
            return ARMFW_E_TUBE;
        }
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
        t->tube[j] = plan->tube[j];
        t->tube_stop[j] = (q16_t)(((int64_t)plan->tube[j] * TRACKER_TUBE_STOP) >> 16);
        t->tube_cap[j] = (q16_t)(((int64_t)plan->tube[j] * TRACKER_TUBE_CAP) >> 16);
        t->tube_inv[j] = tracker_tube_inverse(plan->tube[j]);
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
    t->path.done = 1;
    t->segment_pending = 0;
    t->speed_scale = Q16_ONE;
    drop_tube(t);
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

/* Plan the synchronised straight line's speed profile over |delta|.
 *
 * Discrete trapezoid on the path parameter u (0 -> 1): the speed rises by a
 * per tick for n ticks, stays at a n for m ticks, falls by a per tick for n
 * ticks.  Its length is a n (n + m) = a n N with N = n + m, so
 * a = 1 / (n N) lands exactly on u = 1.  Joint j then moves at most |D_j|/N
 * per tick and accelerates by |D_j|/(n N) per tick^2, so the limits hold if
 *     N   >= T_v = max_j |D_j| / (v_j dt)        (ticks)
 *     n N >= T_a = max_j |D_j| / (a_j dt^2)      (ticks^2).
 * Shortest profile: N = ceil(T_v), n = ceil(T_a / N) (trapezoid); if that
 * gives n > N the speed limit is never reached and n = N = ceil(sqrt(T_a))
 * (triangle).  Only the joint needing the most time sets each bound; all
 * joints share u, so they start and arrive together on the line.  Time
 * scaling only ever slows the profile (speed scale k <= 1), so the
 * velocity limit holds for the scaled profile too; the acceleration limit
 * holds while k is constant (a change of k adds k' times the speed). */
static void line_plan(tracker_t *t)
{
    tracker_path_t *pa = &t->path;
    uint64_t t_v = 0;
    uint64_t t_a = 0;
    for (int j = 0; j < ARM_NUM_JOINTS; ++j) {
        const uint64_t d = (uint64_t)(pa->delta[j] < 0 ? -pa->delta[j] : pa->delta[j]);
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
    pa->accel = (q60_t)(((uint64_t)Q60_ONE) / (n_acc * n_total));
    pa->n_acc = (uint32_t)n_acc;
    pa->n_cruise = (uint32_t)(n_total - n_acc);
    pa->tau = 0;
}

/* Make the current waypoint the goal and start a segment towards it from
 * the present reference. */
static void segment_start(tracker_t *t)
{
    tracker_path_t *pa = &t->path;
    const q16_t *w = t->queue[t->head & RING_MASK];
    uint32_t u_per_rad_min = UINT32_MAX;
    int moves = 0;
    for (int j = 0; j < ARM_NUM_JOINTS; ++j) {
        t->goal[j] = w[j];
        if (tracker_joint_wraps(j)) {
            /* Re-centre the reference into [-pi, pi) by a whole number of
             * FX_TWO_PI_Q16 (invisible: alpha errors are wrapped), then aim
             * the short way.  Both operands are then within pi, so the
             * difference fits and the target is within 2 pi. */
            const q16_t r16 = round_q16(t->ref[j]);
            const q16_t rc = fx_wrap_pi(r16);
            t->ref[j] += q32_from_q16(rc) - q32_from_q16(r16);
            t->target[j] = q32_from_q16(rc) + q32_from_q16(fx_wrap_pi(w[j] - rc));
        } else {
            t->target[j] = q32_from_q16(w[j]);
        }
        pa->start[j] = t->ref[j];
        pa->delta[j] = t->target[j] - t->ref[j];
        moves |= pa->delta[j] != 0;
        /* |D| in Q16.16 lsb is < 2^20 (|D| < 4 pi): a 32-bit division; a
         * joint moving less than one lsb over the whole segment needs no cap
         * (u_per_rad 0). */
        const uint32_t d16 = (uint32_t)((uint64_t)(pa->delta[j] < 0 ? -pa->delta[j] : pa->delta[j]) >> 16);
        pa->u_per_rad[j] = d16 != 0u ? 0x80000000u / d16 : 0u;
        if (pa->u_per_rad[j] != 0u && pa->u_per_rad[j] < u_per_rad_min) {
            u_per_rad_min = pa->u_per_rad[j];
        }
    }
    pa->u = 0;
    pa->done = !moves;
    if (!moves) {
        for (int j = 0; j < ARM_NUM_JOINTS; ++j) {
            t->ref[j] = t->target[j];
        }
        return;
    }
    t->scale = Q16_ONE;
    if (t->shaping == TRACKER_SHAPING_LOWPASS) {
        /* eps = tolerance / max_j |D_j| = tolerance * min_j u_per_rad (Q1.31,
         * < 2^17 * 2^31), at most TRACKER_LOWPASS_EPS_MAX (a segment
         * shorter than one lsb on every joint has that too): u_end = 1 + eps
         * < 8 in Q4.60.  A segment longer than the tolerance starts at its
         * highest speed, p (1 + eps) |D|: its scale rises from 0 instead; a
         * shorter one is slow from the start (at most 2 p tolerance). */
        uint64_t eps31 = (uint64_t)(uint32_t)t->tolerance * u_per_rad_min;
        const uint64_t eps_max = (uint64_t)TRACKER_LOWPASS_EPS_MAX << 31;
        eps31 = u_per_rad_min == UINT32_MAX || eps31 > eps_max ? eps_max : eps31;
        pa->u_end = Q60_ONE + (q60_t)(eps31 << 29);
        if (eps31 < (UINT64_C(1) << 31)) {
            t->scale = 0;
        }
    } else if (t->shaping == TRACKER_SHAPING_LINEAR) {
        line_plan(t); /* starts from rest by itself */
    }
}

/* x * k >> 16 for x in Q4.60 (0 <= x < 2^62) and k in [0, Q16_ONE]: exact
 * at k = Q16_ONE, else x >> 16 (< 2^46) times k (<= 2^16) < 2^62. */
static q60_t scale_q60(q60_t x, q16_t k)
{
    return k == Q16_ONE ? x : (q60_t)((uint64_t)(x >> 16) * (uint32_t)k);
}

/* The profile's step of u for this tick at speed scale k (before the tube
 * cap).  LINEAR advances its clock tau by k first. */
static q60_t profile_step(tracker_t *t, q16_t k)
{
    tracker_path_t *pa = &t->path;
    if (t->shaping == TRACKER_SHAPING_LOWPASS) {
        /* c k (u_end - u): k c < 2^26.2 (20 ms tick) in UQ0.32; u_end - u
         * < 7 * 2^60 split into 32-bit halves, so both products stay < 2^59. */
        const uint64_t kc = k == Q16_ONE ? t->lowpass_c : ((uint64_t)t->lowpass_c * (uint32_t)k) >> 16;
        const uint64_t diff = (uint64_t)(pa->u_end - pa->u);
        return (q60_t)((diff >> 32) * kc + (((diff & 0xFFFFFFFFu) * kc) >> 32));
    }
    if (t->shaping == TRACKER_SHAPING_LINEAR) {
        /* tau (ticks, UQ48.16) < end < 2^29 ticks.  Nominal speed at the new
         * tau: a * min(tau, n, end - tau), with a <= 2^60 / (n N): the whole
         * ticks' product is <= a n < 2^60, the fraction's (a >> 16) * 2^16
         * < 2^60 (it drops < 2^-44 of u per tick).  Unscaled (k = 1, tau a
         * whole number k) this is exactly a * min(k, n, end - k): the exact
         * discrete trapezoid; from tau = end the rest of the segment is
         * taken at once (it is < 1 lsb of u unscaled, at most a few ticks'
         * worth scaled), so the reference lands on W exactly. */
        const uint64_t n16 = (uint64_t)pa->n_acc << 16;
        const uint64_t end16 = ((uint64_t)pa->n_acc * 2u + pa->n_cruise) << 16;
        pa->tau += (uint32_t)k;
        if (pa->tau >= end16) {
            return scale_q60(Q60_ONE - pa->u, k);
        }
        uint64_t x = pa->tau < n16 ? pa->tau : n16;
        x = end16 - pa->tau < x ? end16 - pa->tau : x;
        const q60_t v = pa->accel * (q60_t)(x >> 16) + (pa->accel >> 16) * (q60_t)(x & 0xFFFFu);
        return scale_q60(v, k);
    }
    return scale_q60(Q60_ONE - pa->u, k); /* STEP: as far as the tube lets it */
}

/* Advance the reference along the current segment: the speed law on the
 * lag behind the reference, the profile's step at that scale, the tube cap.
 * err, lag: reference - measured per joint at the start of the tick (|err|
 * <= tube: the arm is inside), and its low-passed value (|lag| < 6 pi).
 * Sets the reference, its rate and the speed scale actually taken. */
static void advance(tracker_t *t, const q16_t err[ARM_NUM_JOINTS], const q16_t lag[ARM_NUM_JOINTS])
{
    tracker_path_t *pa = &t->path;
    q16_t ratio = 0;
    uint64_t cap = UINT64_MAX; /* largest step allowed, 2^-31 of the segment */
    for (int j = 0; j < ARM_NUM_JOINTS; ++j) {
        const q32_t d = pa->delta[j];
        /* How far the arm is behind the reference along the segment: signed
         * by the segment's direction (negative: ahead, which must not stop
         * the reference, or the arm runs past it), |lag| for a joint the
         * segment does not move (there every error is across the path).
         * The bounds above keep the negations exact. */
        const q16_t bl = d > 0 ? lag[j] : d < 0 ? -lag[j] : lag[j] < 0 ? -lag[j] : lag[j];
        if (bl > 0) {
            const q16_t r = bl > t->tube[j] ? Q16_ONE : tracker_error_ratio(bl, t->tube_inv[j]);
            ratio = r > ratio ? r : ratio;
        }
        /* Tube cap: the step moves joint j forwards by du |D_j|, which may
         * bring the lag up to TRACKER_TUBE_STOP tube_j and the error up to
         * TRACKER_TUBE_CAP tube_j: du <= room_j * u_per_rad_j.  room < 2^22
         * lsb times u_per_rad <= 2^31 < 2^53; u_per_rad is rounded down, so
         * the cap errs on the safe side.  A joint moving less than one lsb
         * (u_per_rad 0) needs none. */
        if (pa->u_per_rad[j] != 0u) {
            const q16_t be = d > 0 ? err[j] : -err[j];
            const q16_t room_lag = t->tube_stop[j] - bl;
            const q16_t room_err = t->tube_cap[j] - be;
            const q16_t room = room_lag < room_err ? room_lag : room_err;
            const uint64_t c = room > 0 ? (uint64_t)(uint32_t)room * pa->u_per_rad[j] : 0u;
            cap = c < cap ? c : cap;
        }
    }
    const q16_t law = tracker_speed_law(ratio);
    const q16_t up = t->scale + t->scale_rise;
    const q16_t k = law < up ? law : up;
    t->scale = k;

    const q60_t nominal = profile_step(t, k);
    q60_t du = nominal;
    /* A cap >= 2^31 allows the whole segment; below, << 29 is Q4.60. */
    if (cap < (UINT64_C(1) << 31) && (q60_t)(cap << 29) < du) {
        du = (q60_t)(cap << 29);
    }
    t->speed_scale = k;
    if (du < nominal) {
        /* The cap slowed the step further: report the fraction taken, du /
         * nominal in Q16.16 (nominal >> 16 > du >> 16 >= 0 fits the
         * quotient below 2^16; a nominal step under 2^16 lsb is 0 here). */
        const uint64_t den = (uint64_t)nominal >> 16;
        t->speed_scale = den != 0u ? (q16_t)((uint64_t)du / den) : 0;
    }
    /* STEP's jumps are not motion (no velocity feed-forward for them). */
    const int shaped = t->shaping != TRACKER_SHAPING_STEP;
    pa->u += du;
    if (pa->u >= Q60_ONE) {
        pa->u = Q60_ONE;
        pa->done = 1;
        for (int j = 0; j < ARM_NUM_JOINTS; ++j) {
            t->rate[j] = shaped ? t->target[j] - t->ref[j] : 0;
            t->ref[j] = t->target[j];
        }
        return;
    }
    /* u in Q4.27 (u < 1) times delta (< 2^35.7 in Q32.32) stays < 2^63. */
    const int64_t u27 = pa->u >> 33;
    for (int j = 0; j < ARM_NUM_JOINTS; ++j) {
        const q32_t r = pa->start[j] + ((u27 * pa->delta[j]) >> 27);
        t->rate[j] = shaped ? r - t->ref[j] : 0;
        t->ref[j] = r;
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

    /* The tube: where the arm is relative to the reference (which lies on
     * the polyline) before the reference moves this tick.  Breaches are
     * judged on the error itself; the speed law and the cap on the lag, the
     * error low-passed over TRACKER_LAG_TAU_US, so that a vibrating joint
     * does not stop the reference at every swing (stopping kicks the arm:
     * the velocity feed-forward vanishes at once). */
    q16_t err[ARM_NUM_JOINTS] = {0};
    q16_t lag[ARM_NUM_JOINTS] = {0};
    int outside = 0;
    if (t->plan_id != 0) {
        for (int j = 0; j < ARM_NUM_JOINTS; ++j) {
            err[j] = joint_error(j, round_q16(t->ref[j]), meas[j]);
            /* The lag in Q32.32 (no dead band): |error - lag| < 2^21 lsb
             * (6 pi) in Q32.32 is < 2^37, times lag_beta <= 2^16 < 2^53. */
            t->lag[j] += ((q32_from_q16(err[j]) - t->lag[j]) * t->lag_beta) >> 16;
            lag[j] = round_q16(t->lag[j]);
            outside |= (err[j] < 0 ? -err[j] : err[j]) > t->tube[j];
        }
        t->breached = (uint8_t)outside;
        if (outside && t->breach_ticks < INT32_MAX) {
            ++t->breach_ticks;
        }
    }

    /* Never moves on while outside the tube. */
    if (t->mode == TRACKER_MODE_TRACKING && !outside && t->path.done) {
        int all_inside = 1;
        for (int j = 0; j < ARM_NUM_JOINTS; ++j) {
            const q16_t e = joint_error(j, t->goal[j], meas[j]); /* bounded: no saturation */
            if ((e < 0 ? -e : e) > t->tolerance) {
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

    /* The rate is the motion advance() makes: a segment start re-expressing
     * alpha, or holding, is none. */
    for (int j = 0; j < ARM_NUM_JOINTS; ++j) {
        t->rate[j] = 0;
    }
    t->speed_scale = Q16_ONE;
    if (t->mode == TRACKER_MODE_TRACKING && !t->path.done) {
        if (outside) {
            t->speed_scale = 0; /* held where it is */
            t->scale = 0;
        } else {
            advance(t, err, lag);
        }
    }

    for (int j = 0; j < ARM_NUM_JOINTS; ++j) {
        ref_out[j] = round_q16(t->ref[j]);
        if (err_out != 0) {
            err_out[j] = joint_error(j, t->goal[j], meas[j]);
        }
    }
}
