/* Waypoint tracker: switching rule, profiles of the path parameter, the
 * tube's time scaling (against a double reference), breaches, alpha wrap,
 * plan replacement, streaming, queue overflow and input validation.
 *
 * Most tests move the arm as an ideal follower (the measured pose is the
 * reference of the tick before, so the error is one tick of motion) and use
 * the widest tube (fw_test_util.h), so that the profiles run at full speed;
 * the tube tests narrow it. */
#include "armsil_test.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "armfw/status.h"
#include "armfw/tracker.h"
#include "fw_test_util.h"

#define TICK_US 1000u
#define DT 1e-3
#define LSB (1.0 / 65536.0)

static tracker_t g_t;  /* 3 KB each: static rather than on the test stack */
static tracker_t g_t2;
static tracker_t g_snapshot;

static tracker_t *fresh(void)
{
    memset(&g_t, 0xA5, sizeof g_t); /* init must not rely on zeroed memory */
    assert_int_equal(tracker_init(&g_t, TICK_US), ARMFW_OK);
    return &g_t;
}

static tracker_plan_t make_plan(int32_t id, int shaping, const q16_t *wp, uint32_t n)
{
    return plan_with_limits(id, shaping, wp, n, 1.0, 2.0);
}

static void step(tracker_t *t, const q16_t meas[3], q16_t ref[3], q16_t err[3])
{
    tracker_step(t, meas, ref, err);
}

/* One tick with the arm exactly where the reference was a tick ago (alpha
 * measured wrapped, as the servo does); ref holds that reference on entry
 * and the new one on return. */
static void follow(tracker_t *t, q16_t ref[3], q16_t err[3])
{
    const q16_t meas[3] = {fx_wrap_pi(ref[0]), ref[1], ref[2]};
    tracker_step(t, meas, ref, err);
}

static void test_idle_holds_the_first_measured_pose(void **state)
{
    (void)state;
    tracker_t *t = fresh();
    q16_t p0[3], p1[3], ref[3], err[3];
    pose_deg(p0, 10, 20, -30);
    pose_deg(p1, 11, 25, -20);
    step(t, p0, ref, err);
    assert_int_equal(tracker_mode(t), TRACKER_MODE_IDLE);
    assert_memory_equal(ref, p0, sizeof ref);
    for (int k = 0; k < 100; ++k) {
        step(t, p1, ref, err);
    }
    assert_memory_equal(ref, p0, sizeof ref); /* the first pose, not the latest */
    for (int j = 0; j < 3; ++j) {
        assert_int_equal(err[j], p0[j] - p1[j]);
    }
    assert_int_equal(tracker_plan_id(t), 0);
    assert_int_equal(tracker_waypoint_count(t), 0);
}

static void test_never_switches_when_only_two_joints_are_inside_tolerance(void **state)
{
    (void)state;
    q16_t wp[2][3];
    pose_deg(wp[0], 10, 30, 40);
    pose_deg(wp[1], 20, 40, 50);
    for (int outside = 0; outside < 3; ++outside) {
        tracker_t *t = fresh();
        tracker_plan_t p = make_plan(1, TRACKER_SHAPING_STEP, &wp[0][0], 2);
        assert_int_equal(tracker_load(t, &p), ARMFW_OK);
        q16_t meas[3], ref[3], err[3];
        memcpy(meas, wp[0], sizeof meas);
        meas[outside] += p.tolerance + 1; /* one lsb outside */
        for (int k = 0; k < 2000; ++k) {
            step(t, meas, ref, err);
            assert_int_equal(tracker_waypoint_index(t), 0);
            assert_int_equal(tracker_mode(t), TRACKER_MODE_TRACKING);
        }
        meas[outside] -= 1; /* exactly on the tolerance: inside */
        step(t, meas, ref, err);
        assert_int_equal(tracker_waypoint_index(t), 1);
    }
}

static void test_switches_in_order_and_holds_at_the_last_waypoint(void **state)
{
    (void)state;
    tracker_t *t = fresh();
    q16_t wp[3][3], ref[3], err[3];
    pose_deg(wp[0], 0, 10, 10);
    pose_deg(wp[1], 5, 15, 15);
    pose_deg(wp[2], 10, 20, 20);
    tracker_plan_t p = make_plan(7, TRACKER_SHAPING_STEP, &wp[0][0], 3);
    assert_int_equal(tracker_load(t, &p), ARMFW_OK);
    for (uint32_t i = 0; i < 3; ++i) {
        step(t, wp[i], ref, err); /* the arm is exactly at waypoint i */
    }
    step(t, wp[2], ref, err);
    assert_int_equal(tracker_mode(t), TRACKER_MODE_HOLDING);
    assert_int_equal(tracker_waypoint_index(t), 2);
    q16_t away[3];
    pose_deg(away, 12, 18, 25);
    for (int k = 0; k < 500; ++k) {
        step(t, away, ref, err);
    }
    assert_memory_equal(ref, wp[2], sizeof ref); /* holds, even when pushed away */
    assert_int_equal(tracker_mode(t), TRACKER_MODE_HOLDING);
    assert_int_equal(tracker_plan_id(t), 7);
}

static void test_lowpass_reference_is_the_thesis_filter_step_response(void **state)
{
    (void)state;
    tracker_t *t = fresh();
    q16_t p0[3], wp[3], ref[3], err[3];
    pose_deg(p0, -30, 0, 20);
    pose_deg(wp, 30, 60, -40);
    step(t, p0, ref, err);
    tracker_plan_t p = make_plan(1, TRACKER_SHAPING_LOWPASS, wp, 1);
    assert_int_equal(tracker_load(t, &p), ARMFW_OK);
    /* The filter's response to a step of (1 + eps)(W - S), eps = tolerance
     * / max_j |W_j - S_j|, stopped at W: it gets there when the plain
     * filter would have come within the tolerance of W.  In the first
     * TRACKER_SCALE_RISE_US the speed scale rises from 0 to 1 (the filter
     * starts at its highest speed); from then on it is the plain filter,
     * delayed by half the rise time. */
    double dmax = 0.0;
    for (int j = 0; j < 3; ++j) {
        dmax = fmax(dmax, fabs(q16_d(wp[j]) - q16_d(p0[j])));
    }
    const double eps = q16_d(p.tolerance) / dmax;
    const double c = 1.0 - exp(-ARM_SHAPING_POLE_PER_S * DT);
    const double rise = floor(65536.0 * TICK_US / TRACKER_SCALE_RISE_US) / 65536.0; /* as stored */
    const double t_arrive = log((1.0 + eps) / eps) / ARM_SHAPING_POLE_PER_S + 0.5 * TRACKER_SCALE_RISE_US * 1e-6;
    double worst = 0.0, u = 0.0;
    int arrived = -1;
    for (int k = 1; k <= 8000 && arrived < 0; ++k) {
        follow(t, ref, err);
        const double kappa = fmin(1.0, k * rise);
        u = fmin(1.0, u + kappa * c * (1.0 + eps - u));
        for (int j = 0; j < 3; ++j) {
            const double want = q16_d(p0[j]) + (q16_d(wp[j]) - q16_d(p0[j])) * u;
            worst = fmax(worst, fabs(q16_d(ref[j]) - want));
        }
        assert_int_equal(tracker_speed_scale(t), d_q16(kappa)); /* the ramp only */
        if (memcmp(ref, wp, sizeof ref) == 0) {
            arrived = k;
        }
    }
    assert_true(worst <= 2 * LSB); /* samples of the filter, to 2 lsb */
    /* it lands on the waypoint exactly, at the predicted tick */
    assert_true(fabs(arrived * DT - t_arrive) <= 2.5 * DT);
    for (int k = 0; k < 3 && tracker_mode(t) != TRACKER_MODE_HOLDING; ++k) {
        follow(t, ref, err);
    }
    assert_int_equal(tracker_mode(t), TRACKER_MODE_HOLDING);
    assert_memory_equal(ref, wp, sizeof ref);
}

/* One straight-line segment from the held pose a to waypoint b with the
 * given limits; records the reference at every tick until it arrives. */
#define MAX_TICKS 20000
static q16_t g_trace[MAX_TICKS][3];

static int run_line(const q16_t a[3], const q16_t b[3], const double v[3], const double acc[3])
{
    tracker_t *t = fresh();
    q16_t ref[3], err[3];
    step(t, a, ref, err);
    q16_t wp[3];
    memcpy(wp, b, sizeof wp);
    tracker_plan_t p = make_plan(1, TRACKER_SHAPING_LINEAR, wp, 1);
    for (int j = 0; j < 3; ++j) {
        p.max_velocity[j] = d_q16(v[j]);
        p.max_accel[j] = d_q16(acc[j]);
    }
    assert_int_equal(tracker_load(t, &p), ARMFW_OK);
    for (int k = 0; k < MAX_TICKS; ++k) {
        follow(t, ref, err);
        memcpy(g_trace[k], ref, sizeof ref);
        if (memcmp(g_trace[k], b, sizeof ref) == 0) {
            return k + 1;
        }
    }
    fail_msg("the line never arrived");
    return -1;
}

static void random_segment(uint64_t *rng, q16_t a[3], q16_t b[3], double v[3], double acc[3])
{
    pose_deg(a, rng_uniform(rng, -90, 90), rng_uniform(rng, -40, 180), rng_uniform(rng, -180, 140));
    pose_deg(b, rng_uniform(rng, -90, 90), rng_uniform(rng, -40, 180), rng_uniform(rng, -180, 140));
    for (int j = 0; j < 3; ++j) {
        v[j] = rng_uniform(rng, 0.3, 3.0);
        acc[j] = rng_uniform(rng, 0.5, 10.0);
    }
}

static void test_linear_profile_keeps_the_reference_on_the_line(void **state)
{
    (void)state;
    uint64_t rng = 41;
    double worst = 0.0;
    for (int run = 0; run < 20; ++run) {
        q16_t a[3], b[3];
        double v[3], acc[3];
        random_segment(&rng, a, b, v, acc);
        const int n = run_line(a, b, v, acc);
        int lead = 0; /* the joint with the longest move defines s */
        for (int j = 1; j < 3; ++j) {
            lead = abs(b[j] - a[j]) > abs(b[lead] - a[lead]) ? j : lead;
        }
        const double dl = (double)b[lead] - a[lead];
        for (int k = 0; k < n; ++k) {
            const double s = ((double)g_trace[k][lead] - a[lead]) / dl;
            for (int j = 0; j < 3; ++j) {
                const double on_line = a[j] + s * ((double)b[j] - a[j]);
                worst = fmax(worst, fabs(g_trace[k][j] - on_line));
            }
        }
    }
    /* stated bound: 1 lsb per joint (each joint is S + round(s D) at a
     * common s; reading s back from the lead joint adds <= 0.5 lsb) */
    assert_true(worst <= 1.5);
}

/* Progress of a joint through its move, 0..1. */
static double progress(const q16_t a[3], const q16_t b[3], int k, int j)
{
    return ((double)g_trace[k][j] - a[j]) / ((double)b[j] - a[j]);
}

static void test_linear_profile_starts_and_arrives_together(void **state)
{
    (void)state;
    uint64_t rng = 42;
    for (int run = 0; run < 20; ++run) {
        q16_t a[3], b[3];
        double v[3], acc[3];
        do { /* moves of at least 20 deg, so that 1 % is many lsb */
            random_segment(&rng, a, b, v, acc);
        } while (abs(b[0] - a[0]) < Q16_DEG(20) || abs(b[1] - a[1]) < Q16_DEG(20) ||
                 abs(b[2] - a[2]) < Q16_DEG(20));
        const int n = run_line(a, b, v, acc);
        /* the tick at which each joint has done 1 % of its move, and 99 % */
        int start[3] = {-1, -1, -1}, arrive[3] = {-1, -1, -1};
        for (int k = 0; k < n; ++k) {
            for (int j = 0; j < 3; ++j) {
                if (start[j] < 0 && progress(a, b, k, j) >= 0.01) {
                    start[j] = k;
                }
                if (arrive[j] < 0 && progress(a, b, k, j) >= 0.99) {
                    arrive[j] = k;
                }
            }
        }
        for (int j = 1; j < 3; ++j) { /* same tick, up to 1 lsb of rounding */
            assert_true(abs(start[j] - start[0]) <= 2);
            assert_true(abs(arrive[j] - arrive[0]) <= 2);
        }
        /* and all land on their waypoints at the final tick together */
        assert_memory_equal(g_trace[n - 1], b, sizeof b);
        for (int j = 0; j < 3; ++j) {
            assert_true(progress(a, b, n - 2, j) > 0.999);
        }
    }
}

static void test_linear_profile_respects_limits_in_near_minimum_time(void **state)
{
    (void)state;
    uint64_t rng = 43;
    for (int run = 0; run < 30; ++run) {
        q16_t a[3], b[3];
        double v[3], acc[3];
        random_segment(&rng, a, b, v, acc);
        if (run % 3 == 0) { /* also short moves (triangular profiles) */
            for (int j = 0; j < 3; ++j) {
                b[j] = a[j] + (b[j] - a[j]) / 50;
            }
        }
        const int n = run_line(a, b, v, acc);
        double vs = INFINITY, as = INFINITY; /* continuous-time shared limits on s */
        for (int j = 0; j < 3; ++j) {
            const double d = fabs(q16_d(b[j]) - q16_d(a[j]));
            if (d > 0) {
                vs = fmin(vs, q16_d(d_q16(v[j])) / d);
                as = fmin(as, q16_d(d_q16(acc[j])) / d);
            }
            q16_t prev = a[j], prev_d = 0;
            for (int k = 0; k < n; ++k) {
                const q16_t dq = g_trace[k][j] - prev;
                assert_true(fabs(q16_d(dq)) <= v[j] * DT + 1.5 * LSB);
                assert_true(fabs(q16_d(dq - prev_d)) <= acc[j] * DT * DT + 2.5 * LSB);
                prev = g_trace[k][j];
                prev_d = dq;
            }
        }
        const double t_min = (vs * vs / as < 1.0) ? 1.0 / vs + vs / as : 2.0 / sqrt(as);
        /* Integer tick counts cost at most 3 ticks over the continuous-time
         * minimum; the reference may read "arrived" a few ticks before the
         * profile ends, when the remaining distance rounds to 0 lsb. */
        assert_true(n * DT <= t_min + 3 * DT);
        assert_true(n * DT >= t_min - 5 * DT);
    }
}

static void test_step_shaping_jumps_to_the_waypoint_when_the_tube_allows(void **state)
{
    (void)state;
    tracker_t *t = fresh();
    q16_t p0[3], wp[3], ref[3], err[3];
    pose_deg(p0, 0, 0, 0);
    pose_deg(wp, 45, 60, -60); /* within 0.75 of the 90 deg tube */
    step(t, p0, ref, err);
    tracker_plan_t p = make_plan(1, TRACKER_SHAPING_STEP, wp, 1);
    assert_int_equal(tracker_load(t, &p), ARMFW_OK);
    step(t, p0, ref, err);
    assert_memory_equal(ref, wp, sizeof ref);
    for (int j = 0; j < 3; ++j) {
        assert_int_equal(err[j], wp[j] - p0[j]);
    }
}

static void test_alpha_goes_the_short_way_across_pi(void **state)
{
    (void)state;
    const int shapings[] = {TRACKER_SHAPING_LOWPASS, TRACKER_SHAPING_LINEAR};
    for (int si = 0; si < 2; ++si) {
        tracker_t *t = fresh();
        q16_t p0[3], wp[3][3], ref[3], err[3];
        pose_deg(p0, 179, 10, 10);
        pose_deg(wp[0], -179, 10, 10);
        pose_deg(wp[1], -170, 10, 10);
        pose_deg(wp[2], 175, 10, 10);
        step(t, p0, ref, err);
        tracker_plan_t p = make_plan(1, shapings[si], &wp[0][0], 3);
        assert_int_equal(tracker_load(t, &p), ARMFW_OK);
        q16_t prev = ref[0];
        int reached[3] = {0, 0, 0};
        for (int k = 0; k < 60000 && tracker_mode(t) != TRACKER_MODE_HOLDING; ++k) {
            /* the arm follows the reference exactly; measured alpha wrapped */
            q16_t meas[3] = {fx_wrap_pi(ref[0]), ref[1], ref[2]};
            step(t, meas, ref, err);
            const uint32_t i = tracker_waypoint_index(t);
            reached[i] = 1;
            /* continuous as an angle (the number is re-expressed in
             * [-pi, pi) at segment starts), never through alpha = 0 */
            assert_true(abs(fx_wrap_pi(ref[0] - prev)) < Q16_DEG(0.2));
            assert_true(abs(fx_wrap_pi(ref[0])) > Q16_DEG(160));
            assert_true(abs(err[0]) <= Q16_DEG(20)); /* wrapped error */
            if (i == 0) { /* first segment: +2 deg across +180, not -358 deg */
                assert_true(ref[0] >= p0[0] - 1);
            }
            prev = ref[0];
        }
        assert_int_equal(tracker_mode(t), TRACKER_MODE_HOLDING);
        assert_true(reached[0] && reached[1] && reached[2]);
        assert_true(abs(fx_wrap_pi(ref[0] - wp[2][0])) <= p.tolerance);
    }
}

static void test_new_plan_starts_from_the_current_reference_without_a_jump(void **state)
{
    (void)state;
    const int shapings[] = {TRACKER_SHAPING_LOWPASS, TRACKER_SHAPING_LINEAR};
    for (int first = 0; first < 2; ++first) {
        for (int second = 0; second < 2; ++second) {
            tracker_t *t = fresh();
            q16_t p0[3], a[3], b[3], ref[3], err[3], prev[3];
            pose_deg(p0, 0, 0, 0);
            pose_deg(a, 60, 90, -60);
            pose_deg(b, -60, -30, 100);
            step(t, p0, ref, err);
            tracker_plan_t pa = make_plan(1, shapings[first], a, 1);
            assert_int_equal(tracker_load(t, &pa), ARMFW_OK);
            for (int k = 0; k < 700; ++k) {
                step(t, p0, ref, err);
            }
            memcpy(prev, ref, sizeof prev);
            tracker_plan_t pb = make_plan(2, shapings[second], b, 1);
            assert_int_equal(tracker_load(t, &pb), ARMFW_OK);
            assert_int_equal(tracker_plan_id(t), 2);
            step(t, p0, ref, err);
            for (int j = 0; j < 3; ++j) { /* at most one tick of motion */
                assert_true(abs(ref[j] - prev[j]) <= Q16_DEG(0.2));
                assert_int_equal(err[j], b[j] - p0[j]); /* now aiming at plan 2 */
            }
        }
    }
}

static void test_plan_loaded_before_the_first_measurement_starts_there(void **state)
{
    (void)state;
    tracker_t *t = fresh();
    q16_t p0[3], wp[3], ref[3], err[3];
    pose_deg(p0, 20, 50, -50);
    pose_deg(wp, 25, 55, -45);
    tracker_plan_t p = make_plan(3, TRACKER_SHAPING_LINEAR, wp, 1);
    assert_int_equal(tracker_load(t, &p), ARMFW_OK);
    step(t, p0, ref, err);
    for (int j = 0; j < 3; ++j) {
        assert_true(abs(ref[j] - p0[j]) <= Q16_DEG(0.1));
    }
}

static void test_append_extends_the_plan_and_resumes_from_holding(void **state)
{
    (void)state;
    tracker_t *t = fresh();
    q16_t w0[3], more[2][3], ref[3], err[3];
    pose_deg(w0, 0, 0, 0);
    pose_deg(more[0], 1, 1, 1);
    pose_deg(more[1], 2, 2, 2);
    tracker_plan_t p = make_plan(5, TRACKER_SHAPING_STEP, w0, 1);
    assert_int_equal(tracker_load(t, &p), ARMFW_OK);
    step(t, w0, ref, err);
    step(t, w0, ref, err);
    assert_int_equal(tracker_mode(t), TRACKER_MODE_HOLDING);
    assert_int_equal(tracker_append(t, 5, &more[0][0], 2), ARMFW_OK);
    assert_int_equal(tracker_mode(t), TRACKER_MODE_TRACKING);
    assert_int_equal(tracker_waypoint_count(t), 3);
    step(t, w0, ref, err);
    assert_int_equal(tracker_waypoint_index(t), 1);
    assert_memory_equal(ref, more[0], sizeof ref);
    step(t, more[0], ref, err);
    step(t, more[1], ref, err);
    assert_int_equal(tracker_mode(t), TRACKER_MODE_HOLDING);
    assert_int_equal(tracker_waypoint_index(t), 2);
    assert_memory_equal(ref, more[1], sizeof ref);
}

static q16_t g_wp[2 * TRACKER_CAPACITY][3];

static void fill_many_waypoints(void)
{
    for (int i = 0; i < 2 * (int)TRACKER_CAPACITY; ++i) { /* all distinct */
        pose_deg(g_wp[i], -170 + 0.6 * i, -30 + 0.4 * i, -170 + 0.5 * i);
    }
}

static void test_queue_overflow_is_rejected_and_nothing_is_lost(void **state)
{
    (void)state;
    fill_many_waypoints();
    tracker_t *t = fresh();
    tracker_plan_t p = make_plan(9, TRACKER_SHAPING_STEP, &g_wp[0][0], 200);
    assert_int_equal(tracker_load(t, &p), ARMFW_OK);
    assert_int_equal(tracker_append(t, 9, &g_wp[200][0], 57), ARMFW_E_QUEUE_FULL);
    assert_int_equal(tracker_waypoint_count(t), 200);
    assert_int_equal(tracker_append(t, 9, &g_wp[200][0], 56), ARMFW_OK); /* exactly full */
    memcpy(&g_snapshot, t, sizeof *t);
    assert_int_equal(tracker_append(t, 9, &g_wp[256][0], 1), ARMFW_E_QUEUE_FULL);
    assert_memory_equal(t, &g_snapshot, sizeof *t);

    /* Walk the arm through the plan: every waypoint comes out, in order. */
    q16_t ref[3], err[3];
    uint32_t next_append = 256;
    for (uint32_t i = 0; i < 2 * TRACKER_CAPACITY; ++i) {
        step(t, g_wp[i], ref, err);
        if (i + 1 < 2 * TRACKER_CAPACITY) {
            assert_int_equal(tracker_waypoint_index(t), i + 1);
            assert_memory_equal(ref, g_wp[i + 1], sizeof ref);
        }
        /* streaming: consumed slots are reused, 64 at a time */
        if (next_append < 2 * TRACKER_CAPACITY && tracker_waypoint_index(t) >= next_append - 192) {
            assert_int_equal(tracker_append(t, 9, &g_wp[next_append][0], 64), ARMFW_OK);
            next_append += 64;
        }
    }
    assert_int_equal(tracker_mode(t), TRACKER_MODE_HOLDING);
    assert_int_equal(tracker_waypoint_count(t), 2 * TRACKER_CAPACITY);
}

typedef struct {
    const char *what;
    int expected;
} bad_case_t;

static void test_each_bad_input_has_its_code_and_leaves_the_motion_untouched(void **state)
{
    (void)state;
    q16_t wp[4][3];
    for (int i = 0; i < 4; ++i) {
        pose_deg(wp[i], 10 * i, 20 + 10 * i, -10 * i);
    }
    tracker_t *t = fresh();
    q16_t p0[3], ref[3], err[3];
    pose_deg(p0, -20, 10, 10);
    step(t, p0, ref, err);
    tracker_plan_t good = make_plan(4, TRACKER_SHAPING_LINEAR, &wp[0][0], 2);
    assert_int_equal(tracker_load(t, &good), ARMFW_OK);
    for (int k = 0; k < 300; ++k) {
        step(t, p0, ref, err); /* mid-segment */
    }
    memcpy(&g_t2, t, sizeof *t); /* a twin that receives nothing bad */

    q16_t bad_wp[3];
    int seen[ARMFW_STATUS_COUNT] = {0};
    fill_many_waypoints();
    for (int c = 0; c < 29; ++c) {
        tracker_plan_t p = make_plan(11, TRACKER_SHAPING_LOWPASS, &wp[2][0], 2);
        int expected = 0, rc = 0;
        memcpy(bad_wp, wp[2], sizeof bad_wp);
        memcpy(&g_snapshot, t, sizeof *t);
        switch (c) {
        case 0: expected = ARMFW_E_NULL; rc = tracker_load(t, NULL); break;
        case 1: expected = ARMFW_E_NULL; p.waypoints = NULL; rc = tracker_load(t, &p); break;
        case 2: expected = ARMFW_E_PLAN_ID; p.plan_id = 0; rc = tracker_load(t, &p); break;
        case 3: expected = ARMFW_E_PLAN_ID; p.plan_id = -3; rc = tracker_load(t, &p); break;
        case 4: expected = ARMFW_E_PLAN_ID; p.plan_id = 4; rc = tracker_load(t, &p); break; /* duplicate */
        case 5: expected = ARMFW_E_SHAPING; p.shaping = 3; rc = tracker_load(t, &p); break;
        case 6: expected = ARMFW_E_SHAPING; p.shaping = -1; rc = tracker_load(t, &p); break;
        case 7: expected = ARMFW_E_TOLERANCE; p.tolerance = 0; rc = tracker_load(t, &p); break;
        case 8: expected = ARMFW_E_TOLERANCE; p.tolerance = -Q16_DEG(1); rc = tracker_load(t, &p); break;
        case 9: expected = ARMFW_E_TOLERANCE; p.tolerance = TRACKER_TOL_MAX + 1; rc = tracker_load(t, &p); break;
        case 10: expected = ARMFW_E_PLAN_EMPTY; p.count = 0; rc = tracker_load(t, &p); break;
        case 11: expected = ARMFW_E_PLAN_TOO_LONG; p.count = TRACKER_CAPACITY + 1; rc = tracker_load(t, &p); break;
        case 12: expected = ARMFW_E_LIMITS; p.shaping = TRACKER_SHAPING_LINEAR; p.max_velocity[1] = 0;
                 rc = tracker_load(t, &p); break;
        case 13: expected = ARMFW_E_LIMITS; p.shaping = TRACKER_SHAPING_LINEAR;
                 p.max_accel[2] = TRACKER_ACC_MAX + 1; rc = tracker_load(t, &p); break;
        case 14: expected = ARMFW_E_ANGLE_RANGE; bad_wp[0] = FX_PI_Q16 + 1; p.waypoints = bad_wp; p.count = 1;
                 rc = tracker_load(t, &p); break;
        case 15: expected = ARMFW_E_ANGLE_RANGE; bad_wp[1] = Q16_DEG(-41); p.waypoints = bad_wp; p.count = 1;
                 rc = tracker_load(t, &p); break;
        case 16: expected = ARMFW_E_ANGLE_RANGE; bad_wp[1] = Q16_DEG(181); p.waypoints = bad_wp; p.count = 1;
                 rc = tracker_load(t, &p); break;
        case 17: expected = ARMFW_E_ANGLE_RANGE; bad_wp[2] = Q16_DEG(-181); p.waypoints = bad_wp; p.count = 1;
                 rc = tracker_load(t, &p); break;
        case 18: expected = ARMFW_E_ANGLE_RANGE; bad_wp[2] = Q16_DEG(141); p.waypoints = bad_wp; p.count = 1;
                 rc = tracker_load(t, &p); break;
        case 19: expected = ARMFW_E_PLAN_ID; rc = tracker_append(t, 5, &wp[2][0], 1); break;
        case 20: expected = ARMFW_E_PLAN_EMPTY; rc = tracker_append(t, 4, &wp[2][0], 0); break;
        case 21: expected = ARMFW_E_ANGLE_RANGE; bad_wp[1] = Q16_DEG(200); rc = tracker_append(t, 4, bad_wp, 1); break;
        case 22: expected = ARMFW_E_NULL; rc = tracker_append(t, 4, NULL, 1); break;
        case 25: expected = ARMFW_E_PLAN_EMPTY; p.count = 0; p.waypoints = NULL; rc = tracker_load(t, &p); break;
        case 23: expected = ARMFW_E_TOLERANCE; rc = tracker_set_tolerance(t, 0); break;
        case 24: expected = ARMFW_E_QUEUE_FULL; rc = tracker_append(t, 4, &g_wp[0][0], TRACKER_CAPACITY - 1);
                 break;
        case 26: expected = ARMFW_E_TUBE; p.tube[0] = 0; rc = tracker_load(t, &p); break; /* missing */
        case 27: expected = ARMFW_E_TUBE; p.tube[1] = -Q16_DEG(1); rc = tracker_load(t, &p); break;
        case 28: expected = ARMFW_E_TUBE; p.tube[2] = TRACKER_TOL_MAX + 1; rc = tracker_load(t, &p); break;
        }
        assert_int_equal(rc, expected);
        assert_memory_equal(t, &g_snapshot, sizeof *t); /* nothing written */
        seen[-expected] = 1;
    }
    /* the motion goes on exactly as in the twin that saw no bad input */
    q16_t ref2[3], err2[3];
    for (int k = 0; k < 3000; ++k) {
        step(t, p0, ref, err);
        step(&g_t2, p0, ref2, err2);
        assert_memory_equal(ref, ref2, sizeof ref);
    }
    int distinct = 0;
    for (int i = 0; i < ARMFW_STATUS_COUNT; ++i) {
        distinct += seen[i];
    }
    assert_int_equal(distinct, 10); /* ten reasons, ten codes */
    assert_int_equal(tracker_set_tolerance(NULL, 5), ARMFW_E_NULL);
    assert_int_equal(tracker_validate_plan(&good), ARMFW_OK);
}

static void test_alpha_accepts_both_plus_and_minus_pi(void **state)
{
    (void)state;
    tracker_t *t = fresh();
    q16_t wp[2][3];
    pose_deg(wp[0], 0, 0, 0);
    pose_deg(wp[1], 0, 0, 0);
    wp[0][0] = FX_PI_Q16;
    wp[1][0] = -FX_PI_Q16;
    tracker_plan_t p = make_plan(1, TRACKER_SHAPING_LOWPASS, &wp[0][0], 2);
    assert_int_equal(tracker_load(t, &p), ARMFW_OK);
}

static void test_fault_holds_the_pose_and_refuses_plans_until_cleared(void **state)
{
    (void)state;
    tracker_t *t = fresh();
    q16_t p0[3], wp[3], hold[3], ref[3], err[3];
    pose_deg(p0, 0, 0, 0);
    pose_deg(wp, 40, 40, 40);
    pose_deg(hold, 5, 6, 7);
    step(t, p0, ref, err);
    tracker_plan_t p = make_plan(1, TRACKER_SHAPING_LOWPASS, wp, 1);
    assert_int_equal(tracker_load(t, &p), ARMFW_OK);
    for (int k = 0; k < 100; ++k) {
        step(t, p0, ref, err);
    }
    tracker_fault(t, hold);
    assert_int_equal(tracker_mode(t), TRACKER_MODE_FAULT);
    assert_int_equal(tracker_plan_id(t), 0);
    for (int k = 0; k < 100; ++k) {
        step(t, p0, ref, err);
        assert_memory_equal(ref, hold, sizeof ref);
    }
    p.plan_id = 2;
    assert_int_equal(tracker_load(t, &p), ARMFW_E_FAULT);
    assert_int_equal(tracker_append(t, 1, wp, 1), ARMFW_E_FAULT);
    tracker_clear_fault(t);
    assert_int_equal(tracker_mode(t), TRACKER_MODE_HOLDING);
    step(t, p0, ref, err);
    assert_memory_equal(ref, hold, sizeof ref);
    assert_int_equal(tracker_load(t, &p), ARMFW_OK);

    /* a fault without a pose holds the next measurement */
    tracker_fault(t, NULL);
    step(t, p0, ref, err);
    assert_memory_equal(ref, p0, sizeof ref);
}

static void test_reference_rate_is_the_shaped_motion_only(void **state)
{
    (void)state;
    const int shapings[] = {TRACKER_SHAPING_LOWPASS, TRACKER_SHAPING_LINEAR, TRACKER_SHAPING_STEP};
    for (int si = 0; si < 3; ++si) {
        tracker_t *t = fresh();
        q16_t p0[3], wp[3], ref[3], err[3];
        pose_deg(p0, 178, 0, 0);
        pose_deg(wp, -150, 20, -20); /* alpha crosses pi */
        step(t, p0, ref, err);
        tracker_plan_t p = make_plan(1, shapings[si], wp, 1);
        assert_int_equal(tracker_load(t, &p), ARMFW_OK);
        q32_t prev[3];
        for (int j = 0; j < 3; ++j) {
            prev[j] = t->ref[j];
        }
        for (int k = 0; k < 3000; ++k) {
            follow(t, ref, err);
            for (int j = 0; j < 3; ++j) {
                const q32_t expect = shapings[si] == TRACKER_SHAPING_STEP ? 0 : t->ref[j] - prev[j];
                assert_int_equal(tracker_ref_rate(t, j), expect);
                prev[j] = t->ref[j];
            }
        }
        tracker_fault(t, p0); /* holding a new pose is not motion */
        for (int j = 0; j < 3; ++j) {
            assert_int_equal(tracker_ref_rate(t, j), 0);
        }
    }
}

/* ---- the tube ---------------------------------------------------------- */

/* The law in double: 1 up to 0.5, 4 (0.75 - r) between, 0 from 0.75. */
static double speed_law_d(double ratio) { return fmin(1.0, fmax(0.0, 4.0 * (0.75 - ratio))); }

static void test_speed_law_and_error_ratio_match_their_double_reference(void **state)
{
    (void)state;
    uint64_t rng = 7;
    double worst_law = 0.0, worst_ratio = 0.0;
    for (int i = 0; i < 200000; ++i) {
        /* tubes from 1 lsb to the maximum, errors anywhere inside */
        const q16_t tube = (q16_t)(1 + rng_next(&rng) % (uint64_t)TRACKER_TOL_MAX);
        const q16_t err = (q16_t)(rng_next(&rng) % ((uint64_t)tube + 1u));
        const q16_t r = tracker_error_ratio(err, tracker_tube_inverse(tube));
        const double exact = (double)err / tube;
        /* never below the exact ratio (the safe side), above by < 3 lsb */
        assert_true(q16_d(r) >= exact - 1e-12);
        worst_ratio = fmax(worst_ratio, q16_d(r) - exact);
        const q16_t k = tracker_speed_law(r);
        worst_law = fmax(worst_law, fabs(q16_d(k) - speed_law_d(q16_d(r))));
    }
    assert_true(worst_ratio < 3 * LSB);
    assert_true(worst_law == 0.0); /* exact for every Q16.16 ratio */
    /* the thresholds themselves */
    assert_int_equal(tracker_speed_law(TRACKER_TUBE_SLOW), Q16_ONE);
    assert_int_equal(tracker_speed_law(TRACKER_TUBE_SLOW + 1), Q16_ONE - 4);
    assert_int_equal(tracker_speed_law(TRACKER_TUBE_STOP - 1), 4);
    assert_int_equal(tracker_speed_law(TRACKER_TUBE_STOP), 0);
    assert_int_equal(tracker_speed_law(Q16_ONE), 0);
    assert_int_equal(tracker_tube_inverse(1), UINT32_MAX);
}

/* A narrow-tube plan of one segment with the given shaping. */
static tracker_plan_t tube_plan(int32_t id, int shaping, const q16_t *wp, uint32_t n, double tube_deg)
{
    tracker_plan_t p = plan_with_limits(id, shaping, wp, n, 1.0, 2.0);
    for (int j = 0; j < 3; ++j) {
        p.tube[j] = Q16_DEG(tube_deg);
    }
    return p;
}

/* Largest |ref_j - meas_j| / tube_j over the joints. */
static double lead_ratio(const q16_t ref[3], const q16_t meas[3], q16_t tube)
{
    double r = 0.0;
    for (int j = 0; j < 3; ++j) {
        r = fmax(r, fabs((double)fx_wrap_pi(ref[j] - meas[j])) / tube);
    }
    return r;
}

static void test_reference_stops_before_the_error_reaches_the_tube(void **state)
{
    (void)state;
    const int shapings[] = {TRACKER_SHAPING_LOWPASS, TRACKER_SHAPING_LINEAR, TRACKER_SHAPING_STEP};
    for (int si = 0; si < 3; ++si) {
        tracker_t *t = fresh();
        q16_t p0[3], wp[3], ref[3], err[3];
        pose_deg(p0, 170, 10, -20);
        pose_deg(wp, -160, 50, 20); /* alpha the short way across pi */
        step(t, p0, ref, err);
        tracker_plan_t p = tube_plan(1, shapings[si], wp, 1, 1.0);
        assert_int_equal(tracker_load(t, &p), ARMFW_OK);
        double worst = 0.0;
        for (int k = 0; k < 20000; ++k) { /* the arm is stuck at p0 */
            step(t, p0, ref, err);
            worst = fmax(worst, lead_ratio(ref, p0, p.tube[0]));
            assert_int_equal(tracker_tube_breached(t), 0);
        }
        /* the error never beyond 7/8 of the tube (+1 lsb of rounding), and
         * the reference waits between 0.75 (where the lag stops it) and 7/8
         * (where the cap would) */
        assert_true(worst <= 0.875 + 1.0 / p.tube[0]);
        const double settled = lead_ratio(ref, p0, p.tube[0]);
        assert_true(settled >= 0.74);
        assert_int_equal(tracker_speed_scale(t) < Q16_ONE / 8, 1);
        assert_int_equal(tracker_tube_breaches(t), 0);
        assert_int_equal(tracker_mode(t), TRACKER_MODE_TRACKING);
    }
}

static void test_arm_outside_the_tube_holds_the_reference_counts_and_resumes(void **state)
{
    (void)state;
    tracker_t *t = fresh();
    q16_t p0[3], wp[3], ref[3], err[3];
    pose_deg(p0, 0, 20, 0);
    pose_deg(wp, 30, 40, -20);
    step(t, p0, ref, err);
    tracker_plan_t p = tube_plan(1, TRACKER_SHAPING_LOWPASS, wp, 1, 2.0);
    assert_int_equal(tracker_load(t, &p), ARMFW_OK);
    for (int k = 0; k < 500; ++k) {
        follow(t, ref, err);
    }
    assert_int_equal(tracker_mode(t), TRACKER_MODE_TRACKING);
    /* a push on sigma: one lsb beyond the tube */
    q16_t held[3], meas[3];
    memcpy(held, ref, sizeof held);
    memcpy(meas, ref, sizeof meas);
    meas[1] = ref[1] - p.tube[1] - 1;
    for (int k = 1; k <= 300; ++k) {
        step(t, meas, ref, err);
        assert_memory_equal(ref, held, sizeof ref); /* not a lsb of motion */
        assert_int_equal(tracker_tube_breached(t), 1);
        assert_int_equal(tracker_tube_breaches(t), k);
        assert_int_equal(tracker_speed_scale(t), 0);
        for (int j = 0; j < 3; ++j) {
            assert_int_equal(tracker_ref_rate(t, j), 0);
        }
    }
    /* exactly on the tube is inside: no longer a breach, but still no motion
     * (the law has stopped the reference short of the tube) */
    meas[1] = ref[1] - p.tube[1];
    step(t, meas, ref, err);
    assert_int_equal(tracker_tube_breached(t), 0);
    assert_memory_equal(ref, held, sizeof ref);
    /* back with the reference: it resumes by itself and reaches the goal */
    for (int k = 0; k < 20000 && tracker_mode(t) != TRACKER_MODE_HOLDING; ++k) {
        follow(t, ref, err);
    }
    assert_int_equal(tracker_mode(t), TRACKER_MODE_HOLDING);
    assert_memory_equal(ref, wp, sizeof ref);
    assert_int_equal(tracker_tube_breaches(t), 300);
    /* holding is watched too */
    meas[0] = wp[0] + p.tube[0] + 1;
    meas[1] = wp[1];
    meas[2] = wp[2];
    step(t, meas, ref, err);
    assert_int_equal(tracker_tube_breached(t), 1);
    assert_int_equal(tracker_tube_breaches(t), 301);
}

static void test_a_segment_is_done_only_at_its_waypoint_and_inside_the_tube(void **state)
{
    (void)state;
    tracker_t *t = fresh();
    q16_t wp[3][3], ref[3], err[3];
    pose_deg(wp[0], 0, 10, 10);
    pose_deg(wp[1], 20, 10, 10); /* a right-angle corner at wp[1] */
    pose_deg(wp[2], 20, 30, 10);
    step(t, wp[0], ref, err);
    /* a tolerance (2 deg) wider than the tube (0.5 deg): the tube decides */
    tracker_plan_t p = tube_plan(1, TRACKER_SHAPING_LOWPASS, &wp[0][0], 3, 0.5);
    p.tolerance = Q16_DEG(2.0);
    assert_int_equal(tracker_load(t, &p), ARMFW_OK);
    double corner = 0.0; /* how far the reference strays from the polyline */
    for (int k = 0; k < 60000 && tracker_mode(t) != TRACKER_MODE_HOLDING; ++k) {
        follow(t, ref, err);
        /* distance from the two legs of the corner: alpha < 20 on sigma = 10,
         * or alpha = 20 */
        const double da = fabs(q16_d(ref[0]) - 20 * DEG), ds = fabs(q16_d(ref[1]) - 10 * DEG);
        corner = fmax(corner, fmin(da, ds));
        if (tracker_waypoint_index(t) == 2 && tracker_ref_rate(t, 1) != 0) {
            /* the second leg only starts once the first was run to its end */
            assert_true(da <= LSB);
        }
    }
    assert_int_equal(tracker_mode(t), TRACKER_MODE_HOLDING);
    assert_true(corner <= LSB); /* no corner is cut */

    /* within the tolerance of the waypoint but outside the tube: no switch */
    tracker_t *t2 = fresh();
    step(t2, wp[0], ref, err);
    p.plan_id = 2;
    assert_int_equal(tracker_load(t2, &p), ARMFW_OK);
    for (int k = 0; k < 60000 && tracker_waypoint_index(t2) < 1; ++k) {
        follow(t2, ref, err);
    }
    for (int k = 0; k < 60000 && !t2->path.done; ++k) {
        follow(t2, ref, err);
    }
    assert_int_equal(tracker_waypoint_index(t2), 1);
    q16_t off[3];
    memcpy(off, wp[1], sizeof off);
    off[2] += Q16_DEG(1.0); /* 1 deg: inside the 2 deg tolerance, outside the 0.5 deg tube */
    for (int k = 0; k < 100; ++k) {
        step(t2, off, ref, err);
        assert_int_equal(tracker_waypoint_index(t2), 1);
        assert_int_equal(tracker_tube_breached(t2), 1);
    }
    off[2] = wp[1][2] + Q16_DEG(0.3); /* inside both */
    step(t2, off, ref, err);
    assert_int_equal(tracker_waypoint_index(t2), 2);
}

/* The double reference of a time-scaled profile: the same law, the same
 * cap, in double, fed the same measurements.  The arm here creeps along the
 * segment at a fixed speed far below the profile's, so the tube throttles
 * the reference for most of the run. */
static void run_time_scaled_against_double(int shaping, double *worst_lsb, double *scaled_frac)
{
    tracker_t *t = fresh();
    q16_t p0[3], wp[3], ref[3], err[3];
    pose_deg(p0, -10, 30, 40);
    pose_deg(wp, 20, 45, 10);
    step(t, p0, ref, err);
    const double tube_deg = 0.5;
    tracker_plan_t p = tube_plan(1, shaping, wp, 1, tube_deg);
    for (int j = 0; j < 3; ++j) {
        p.max_velocity[j] = d_q16(2.0);
        p.max_accel[j] = d_q16(4.0);
    }
    assert_int_equal(tracker_load(t, &p), ARMFW_OK);
    double S[3], D[3], tube = q16_d(p.tube[0]), dmax = 0.0;
    for (int j = 0; j < 3; ++j) {
        S[j] = q16_d(p0[j]);
        D[j] = q16_d(wp[j]) - S[j];
        dmax = fmax(dmax, fabs(D[j]));
    }
    const double c = 1.0 - exp(-ARM_SHAPING_POLE_PER_S * DT);
    const double u_end = 1.0 + fmin(1.0, q16_d(p.tolerance) / dmax);
    double u = 0.0, tau = 0.0, n = 0.0, end = 0.0, a = 0.0, lag[3] = {0, 0, 0};
    /* the filter and ramp constants as the firmware stores them (Q16.16) */
    const double beta = floor(65536.0 * TICK_US / (TRACKER_LAG_TAU_US + TICK_US)) / 65536.0;
    const double rise = floor(65536.0 * TICK_US / TRACKER_SCALE_RISE_US) / 65536.0; /* as stored */
    double kappa = shaping == TRACKER_SHAPING_LOWPASS ? 0.0 : 1.0;
    const double creep = 0.05; /* rad/s along the segment's largest joint */
    *worst_lsb = 0.0;
    int scaled = 0, ticks = 0;
    for (int k = 1; k < 200000 && u < 1.0; ++k) {
        /* it creeps, but never overtakes the reference (its servo would
         * pull it back) */
        const double s_arm = fmin(u, creep * k * DT / dmax);
        q16_t meas[3];
        double lag_max = 0.0, abs_err[3];
        for (int j = 0; j < 3; ++j) {
            meas[j] = d_q16(S[j] + s_arm * D[j]);
            const double e = S[j] + u * D[j] - q16_d(meas[j]);
            abs_err[j] = fabs(e);
            lag[j] += beta * (e - lag[j]);
            lag_max = fmax(lag_max, fabs(lag[j]));
        }
        step(t, meas, ref, err);
        if (k == 1) { /* the trapezoid's tick counts, as the segment start sized them */
            n = t->path.n_acc;
            end = 2.0 * n + t->path.n_cruise;
            a = 1.0 / (n * (n + t->path.n_cruise));
        }
        kappa = fmin(speed_law_d(lag_max / tube), kappa + rise);
        double du;
        if (shaping == TRACKER_SHAPING_LOWPASS) {
            du = kappa * c * (u_end - u);
        } else {
            tau += kappa;
            du = tau >= end ? kappa * (1.0 - u) : kappa * a * fmin(tau, fmin(n, end - tau));
        }
        for (int j = 0; j < 3; ++j) { /* the cap: lag to 3/4 of the tube, error to 7/8 */
            const double room = fmin(0.75 * tube - fabs(lag[j]), 0.875 * tube - abs_err[j]);
            du = fmin(du, fmax(0.0, room) / fabs(D[j]));
        }
        u = fmin(1.0, u + du);
        for (int j = 0; j < 3; ++j) {
            const double dd = fabs(q16_d(ref[j]) - (S[j] + u * D[j])) / LSB;
            *worst_lsb = fmax(*worst_lsb, dd);
        }
        scaled += tracker_speed_scale(t) < Q16_ONE;
        ++ticks;
    }
    assert_true(u >= 1.0);
    *scaled_frac = (double)scaled / ticks;
}

static void test_time_scaled_profiles_match_their_double_reference(void **state)
{
    (void)state;
    const int shapings[] = {TRACKER_SHAPING_LOWPASS, TRACKER_SHAPING_LINEAR};
    for (int si = 0; si < 2; ++si) {
        double worst = 0.0, scaled = 0.0;
        run_time_scaled_against_double(shapings[si], &worst, &scaled);
        print_message("shaping %d: worst |ref - double| %.2f lsb, %.0f %% of ticks scaled\n",
                      shapings[si], worst, 100.0 * scaled);
        assert_true(scaled > 0.5); /* the law was really at work */
        /* the fixed-point rounding, fed back through the law (slope 4) and
         * the ramp: a few lsb (12 lsb = 0.01 deg) */
        assert_true(worst <= 12.0);
    }
}

static void test_init_rejects_a_bad_tick(void **state)
{
    (void)state;
    tracker_t *t = fresh();
    memcpy(&g_snapshot, t, sizeof *t);
    assert_int_equal(tracker_init(t, FX_TICK_US_MIN - 1), ARMFW_E_CONFIG);
    assert_int_equal(tracker_init(t, FX_TICK_US_MAX + 1), ARMFW_E_CONFIG);
    assert_memory_equal(t, &g_snapshot, sizeof *t);
    assert_int_equal(tracker_init(NULL, TICK_US), ARMFW_E_NULL);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_idle_holds_the_first_measured_pose),
        cmocka_unit_test(test_never_switches_when_only_two_joints_are_inside_tolerance),
        cmocka_unit_test(test_switches_in_order_and_holds_at_the_last_waypoint),
        cmocka_unit_test(test_lowpass_reference_is_the_thesis_filter_step_response),
        cmocka_unit_test(test_linear_profile_keeps_the_reference_on_the_line),
        cmocka_unit_test(test_linear_profile_starts_and_arrives_together),
        cmocka_unit_test(test_linear_profile_respects_limits_in_near_minimum_time),
        cmocka_unit_test(test_step_shaping_jumps_to_the_waypoint_when_the_tube_allows),
        cmocka_unit_test(test_alpha_goes_the_short_way_across_pi),
        cmocka_unit_test(test_new_plan_starts_from_the_current_reference_without_a_jump),
        cmocka_unit_test(test_plan_loaded_before_the_first_measurement_starts_there),
        cmocka_unit_test(test_append_extends_the_plan_and_resumes_from_holding),
        cmocka_unit_test(test_queue_overflow_is_rejected_and_nothing_is_lost),
        cmocka_unit_test(test_each_bad_input_has_its_code_and_leaves_the_motion_untouched),
        cmocka_unit_test(test_alpha_accepts_both_plus_and_minus_pi),
        cmocka_unit_test(test_fault_holds_the_pose_and_refuses_plans_until_cleared),
        cmocka_unit_test(test_reference_rate_is_the_shaped_motion_only),
        cmocka_unit_test(test_init_rejects_a_bad_tick),
        cmocka_unit_test(test_speed_law_and_error_ratio_match_their_double_reference),
        cmocka_unit_test(test_reference_stops_before_the_error_reaches_the_tube),
        cmocka_unit_test(test_arm_outside_the_tube_holds_the_reference_counts_and_resumes),
        cmocka_unit_test(test_a_segment_is_done_only_at_its_waypoint_and_inside_the_tube),
        cmocka_unit_test(test_time_scaled_profiles_match_their_double_reference),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
