/* The servo in closed loop with the toy arm (firmware/host/toy_arm.h), and
 * its command interface: holding, tracking, faults, bad inputs, status. */
#include "armsil_test.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "../../firmware/host/toy_arm.h"
#include "armfw/gravity.h"
#include "armfw/servo.h"
#include "fw_test_util.h"

#define DT 1e-3

static servo_t g_s, g_twin, g_snapshot;

static servo_t *fresh_servo_ff(int gravity_ff, int velocity_ff)
{
    servo_cfg_t cfg;
    servo_default_cfg(&cfg);
    cfg.gravity_ff = (uint8_t)gravity_ff;
    cfg.velocity_ff = (uint8_t)velocity_ff;
    cfg.friction_ff = 0; /* the toy arm has no static friction to compensate */
    memset(&g_s, 0x5A, sizeof g_s);
    assert_int_equal(servo_init(&g_s, &cfg), ARMFW_OK);
    return &g_s;
}

static servo_t *fresh_servo(int gravity_ff) { return fresh_servo_ff(gravity_ff, 1); }

/* One closed-loop tick: encoder counts of the arm in, voltages to the arm. */
static void tick(servo_t *s, toy_arm_t *arm)
{
    int32_t counts[3];
    q16_t v[3];
    toy_arm_counts(arm, counts);
    servo_step(s, counts, v);
    const double volts[3] = {q16_d(v[0]), q16_d(v[1]), q16_d(v[2])};
    toy_arm_step(arm, volts, DT, 10);
}

static tracker_plan_t make_plan(int32_t id, int shaping, const q16_t *wp, uint32_t n)
{
    return plan_with_limits(id, shaping, wp, n, 0.5, 1.0);
}

static double max_deviation_deg(const toy_arm_t *arm, const double q0[3])
{
    double d = 0.0;
    for (int j = 0; j < 3; ++j) {
        d = fmax(d, fabs(arm->q[j] - q0[j]) / DEG);
    }
    return d;
}

static void test_servo_holds_the_first_pose_before_any_plan(void **state)
{
    (void)state;
    const double q0[3] = {30 * DEG, 20 * DEG, -40 * DEG};
    double worst[2] = {0.0, 0.0};
    for (int ff = 1; ff >= 0; --ff) {
        servo_t *s = fresh_servo(ff);
        toy_arm_t arm;
        toy_arm_init(&arm, q0, 1);
        for (int k = 0; k < 3000; ++k) {
            tick(s, &arm);
            worst[ff] = fmax(worst[ff], max_deviation_deg(&arm, q0));
        }
        servo_status_t st;
        servo_get_status(s, &st);
        assert_int_equal(st.mode, TRACKER_MODE_IDLE);
        assert_int_equal(st.plan_id, 0);
        if (ff) {
            assert_true(max_deviation_deg(&arm, q0) < 0.1); /* on the first pose */
            /* the holding voltage is the gravity feed-forward */
            q16_t g[3];
            gravity_ff_volts(st.measured_q16[1], st.measured_q16[2], g);
            assert_true(fabs(q16_d(st.voltage_q16[1]) - q16_d(g[1])) < 0.2);
            assert_true(fabs(q16_d(st.voltage_q16[2]) - q16_d(g[2])) < 0.2);
        }
    }
    /* with the feed-forward the arm does not sag; without it, it sags until
     * the (slow) integrator has loaded the holding voltage */
    assert_true(worst[1] < 0.1);
    assert_true(worst[0] > 10.0 * worst[1]);
}

/* Distance (deg) from point x to the segment a -> b in joint space. */
static double segment_distance_deg(const double x[3], const double a[3], const double b[3])
{
    double dd = 0.0, xd = 0.0;
    for (int j = 0; j < 3; ++j) {
        dd += (b[j] - a[j]) * (b[j] - a[j]);
        xd += (x[j] - a[j]) * (b[j] - a[j]);
    }
    const double u = dd > 0 ? fmin(fmax(xd / dd, 0.0), 1.0) : 0.0;
    double dist2 = 0.0;
    for (int j = 0; j < 3; ++j) {
        const double r = x[j] - a[j] - u * (b[j] - a[j]);
        dist2 += r * r;
    }
    return sqrt(dist2) / DEG;
}

/* Closed-loop tracking: every waypoint reached, the measured joints stay
 * near the planned polyline, the tracker ends up holding. */
static void test_servo_tracks_a_linear_plan_along_the_lines(void **state)
{
    (void)state;
    servo_t *s = fresh_servo(1);
    const double q0[3] = {0, 10 * DEG, 20 * DEG};
    toy_arm_t arm;
    toy_arm_init(&arm, q0, 1);
    for (int k = 0; k < 200; ++k) {
        tick(s, &arm);
    }
    q16_t wp[5][3];
    pose_deg(wp[0], 20, 30, 0);
    pose_deg(wp[1], 40, 60, -30);
    pose_deg(wp[2], -10, 90, -90);
    pose_deg(wp[3], -40, 45, 30);
    pose_deg(wp[4], 0, 10, 20);
    const tracker_plan_t p = make_plan(3, TRACKER_SHAPING_LINEAR, &wp[0][0], 5);
    assert_int_equal(servo_load_plan(s, &p), ARMFW_OK);
    /* the polyline: the start pose, then each waypoint */
    double corner[6][3];
    for (int j = 0; j < 3; ++j) {
        corner[0][j] = q0[j];
        for (int i = 0; i < 5; ++i) {
            corner[i + 1][j] = q16_d(wp[i][j]);
        }
    }
    double worst = 0.0;
    int k = 0;
    servo_status_t st;
    for (; k < 60000; ++k) {
        tick(s, &arm);
        servo_get_status(s, &st);
        /* nearest of the segment being tracked and the one before it (the
         * arm turns a corner within the switch tolerance) */
        const int i = st.waypoint_index;
        double d = segment_distance_deg(arm.q, corner[i], corner[i + 1]);
        if (i > 0) {
            d = fmin(d, segment_distance_deg(arm.q, corner[i - 1], corner[i]));
        }
        worst = fmax(worst, d);
        if (st.mode == TRACKER_MODE_HOLDING) {
            break;
        }
    }
    assert_int_equal(st.mode, TRACKER_MODE_HOLDING);
    assert_int_equal(st.waypoint_index, 4);
    assert_int_equal(st.waypoint_count, 5);
    for (int j = 0; j < 3; ++j) {
        assert_true(fabs(arm.q[j] - q16_d(wp[4][j])) <= 0.5 * DEG);
    }
    /* Stated bound: within 1 deg of the planned path, half the thesis's
     * 2 deg steady-state allowance in the C-space safety margin.  The servo
     * feeds gravity and velocity forward but not inertia, so while the
     * profile accelerates each joint lags by about J a / ((N km/Ra) Kp),
     * 0.7 deg for the stretched arm's yaw at 1 rad/s^2, unequally per joint. */
    printf("closed-loop path deviation %.3f deg, %.1f s\n", worst, k * DT);
    assert_true(worst < 1.0);
    assert_true(k * DT < 20.0);
}

/* Mean |reference - measured| while following one straight segment. */
static double mean_lag_deg(int velocity_ff, int shaping)
{
    servo_t *s = fresh_servo_ff(1, velocity_ff);
    const double q0[3] = {0, 0, 0};
    toy_arm_t arm;
    toy_arm_init(&arm, q0, 1);
    q16_t wp[3];
    pose_deg(wp, 40, 40, 40);
    const tracker_plan_t p = make_plan(1, shaping, wp, 1);
    assert_int_equal(servo_load_plan(s, &p), ARMFW_OK);
    double sum = 0.0;
    for (int k = 0; k < 2000; ++k) {
        tick(s, &arm);
        servo_status_t st;
        servo_get_status(s, &st);
        for (int j = 0; j < 3; ++j) {
            sum += fabs(q16_d(st.reference_q16[j]) - arm.q[j]) / DEG;
        }
    }
    return sum / (3 * 2000);
}

static void test_velocity_feed_forward_removes_the_tracking_lag(void **state)
{
    (void)state;
    const double lag_off = mean_lag_deg(0, TRACKER_SHAPING_LINEAR);
    const double lag_on = mean_lag_deg(1, TRACKER_SHAPING_LINEAR);
    assert_true(lag_on < lag_off / 5.0);
    /* a raw step has no reference velocity: both behave the same */
    assert_true(fabs(mean_lag_deg(0, TRACKER_SHAPING_STEP) - mean_lag_deg(1, TRACKER_SHAPING_STEP)) < 1e-9);
}

static void test_servo_tracks_a_lowpass_plan_to_the_goal(void **state)
{
    (void)state;
    servo_t *s = fresh_servo(1);
    const double q0[3] = {0, 0, 0};
    toy_arm_t arm;
    toy_arm_init(&arm, q0, 1);
    q16_t wp[2][3];
    pose_deg(wp[0], 10, 10, 10);
    pose_deg(wp[1], 20, 30, -20);
    const tracker_plan_t p = make_plan(8, TRACKER_SHAPING_LOWPASS, &wp[0][0], 2);
    assert_int_equal(servo_load_plan(s, &p), ARMFW_OK);
    servo_status_t st;
    for (int k = 0; k < 30000; ++k) {
        tick(s, &arm);
        servo_get_status(s, &st);
        if (st.mode == TRACKER_MODE_HOLDING) {
            break;
        }
    }
    assert_int_equal(st.mode, TRACKER_MODE_HOLDING);
    for (int j = 0; j < 3; ++j) {
        assert_true(abs(st.error_q16[j]) <= p.tolerance);
    }
}

static void test_servo_alpha_crosses_pi_the_short_way(void **state)
{
    (void)state;
    servo_t *s = fresh_servo(1);
    const double q0[3] = {175 * DEG, 0, 0};
    toy_arm_t arm;
    toy_arm_init(&arm, q0, 1);
    q16_t wp[3];
    pose_deg(wp, -175, 0, 0);
    const tracker_plan_t p = make_plan(2, TRACKER_SHAPING_LINEAR, wp, 1);
    assert_int_equal(servo_load_plan(s, &p), ARMFW_OK);
    servo_status_t st;
    for (int k = 0; k < 10000; ++k) {
        tick(s, &arm);
        assert_true(arm.q[0] > 174 * DEG && arm.q[0] < 186 * DEG); /* +10 deg, not -350 */
        servo_get_status(s, &st);
        if (st.mode == TRACKER_MODE_HOLDING) {
            break;
        }
    }
    assert_int_equal(st.mode, TRACKER_MODE_HOLDING);
    assert_true(fabs(arm.q[0] - 185 * DEG) <= 0.5 * DEG);
}

static void test_servo_fault_holds_the_current_pose(void **state)
{
    (void)state;
    servo_t *s = fresh_servo(1);
    const double q0[3] = {0, 0, 0};
    toy_arm_t arm;
    toy_arm_init(&arm, q0, 1);
    q16_t wp[3];
    pose_deg(wp, 60, 60, 60);
    tracker_plan_t p = make_plan(1, TRACKER_SHAPING_LINEAR, wp, 1);
    assert_int_equal(servo_load_plan(s, &p), ARMFW_OK);
    for (int k = 0; k < 1500; ++k) { /* moving at about 0.5 rad/s */
        tick(s, &arm);
    }
    servo_status_t st;
    servo_get_status(s, &st);
    const double at_fault[3] = {q16_d(st.measured_q16[0]), q16_d(st.measured_q16[1]),
                                q16_d(st.measured_q16[2])};
    servo_fault(s, ARMFW_FAULT_HEARTBEAT);
    for (int k = 0; k < 3000; ++k) {
        tick(s, &arm);
    }
    servo_get_status(s, &st);
    assert_int_equal(st.mode, TRACKER_MODE_FAULT);
    assert_int_equal(st.fault_flags, (int32_t)ARMFW_FAULT_HEARTBEAT);
    assert_int_equal(st.plan_id, 0);
    assert_true(max_deviation_deg(&arm, at_fault) < 0.1); /* stopped where it was */
    for (int j = 0; j < 3; ++j) {
        assert_true(fabs(arm.q[j] - q16_d(wp[j])) > 10 * DEG); /* not at the goal */
    }
    p.plan_id = 2;
    assert_int_equal(servo_load_plan(s, &p), ARMFW_E_FAULT);
    servo_fault(s, ARMFW_FAULT_ESTOP); /* adds a flag, keeps the pose */
    servo_get_status(s, &st);
    assert_int_equal(st.fault_flags, (int32_t)(ARMFW_FAULT_HEARTBEAT | ARMFW_FAULT_ESTOP));
    servo_clear_fault(s);
    servo_get_status(s, &st);
    assert_int_equal(st.mode, TRACKER_MODE_HOLDING);
    assert_int_equal(st.fault_flags, 0);
    assert_int_equal(servo_load_plan(s, &p), ARMFW_OK);
}

static void test_servo_counts_each_bad_input_and_leaves_the_motion_untouched(void **state)
{
    (void)state;
    servo_t *s = fresh_servo(1);
    const double q0[3] = {0, 0, 0};
    toy_arm_t arm;
    toy_arm_init(&arm, q0, 1);
    q16_t wp[2][3], bad[3];
    pose_deg(wp[0], 30, 30, 30);
    pose_deg(wp[1], 0, 45, 0);
    const tracker_plan_t good = make_plan(1, TRACKER_SHAPING_LINEAR, &wp[0][0], 2);
    assert_int_equal(servo_load_plan(s, &good), ARMFW_OK);
    for (int k = 0; k < 500; ++k) {
        tick(s, &arm);
    }
    memcpy(&g_twin, s, sizeof *s);
    toy_arm_t twin_arm = arm;

    tracker_plan_t p;
    p = make_plan(2, TRACKER_SHAPING_LINEAR, &wp[0][0], 2);
    p.tolerance = 0;
    assert_int_equal(servo_load_plan(s, &p), ARMFW_E_TOLERANCE);
    p = make_plan(2, 9, &wp[0][0], 2);
    assert_int_equal(servo_load_plan(s, &p), ARMFW_E_SHAPING);
    pose_deg(bad, 0, -60, 0);
    p = make_plan(2, TRACKER_SHAPING_LINEAR, bad, 1);
    assert_int_equal(servo_load_plan(s, &p), ARMFW_E_ANGLE_RANGE);
    p = make_plan(2, TRACKER_SHAPING_LINEAR, &wp[0][0], TRACKER_CAPACITY + 1);
    assert_int_equal(servo_load_plan(s, &p), ARMFW_E_PLAN_TOO_LONG);
    p = make_plan(2, TRACKER_SHAPING_LINEAR, &wp[0][0], 2);
    p.tube[1] = 0; /* a plan without its tube */
    assert_int_equal(servo_load_plan(s, &p), ARMFW_E_TUBE);
    assert_int_equal(servo_append(s, 1, bad, 1), ARMFW_E_ANGLE_RANGE);
    assert_int_equal(servo_append(s, 7, &wp[1][0], 1), ARMFW_E_PLAN_ID);
    assert_int_equal(servo_set_tolerance(s, -5), ARMFW_E_TOLERANCE);
    servo_reject_message(s, ARMFW_E_MESSAGE);

    servo_status_t st;
    servo_get_status(s, &st);
    assert_int_equal(st.rejected_plans, 7);
    assert_int_equal(st.rejected_messages, 2);
    assert_int_equal(st.last_error, ARMFW_E_MESSAGE);
    assert_int_equal(st.rejects_by_code[-ARMFW_E_TOLERANCE], 2);
    assert_int_equal(st.rejects_by_code[-ARMFW_E_SHAPING], 1);
    assert_int_equal(st.rejects_by_code[-ARMFW_E_ANGLE_RANGE], 2);
    assert_int_equal(st.rejects_by_code[-ARMFW_E_PLAN_TOO_LONG], 1);
    assert_int_equal(st.rejects_by_code[-ARMFW_E_PLAN_ID], 1);
    assert_int_equal(st.rejects_by_code[-ARMFW_E_MESSAGE], 1);
    assert_int_equal(st.rejects_by_code[-ARMFW_E_TUBE], 1);
    assert_int_equal(st.rejects_by_code[0], 0);
    assert_int_equal(st.plan_id, 1);

    /* the motion is exactly that of the twin that saw no bad input */
    for (int k = 0; k < 5000; ++k) {
        int32_t c1[3], c2[3];
        q16_t v1[3], v2[3];
        toy_arm_counts(&arm, c1);
        toy_arm_counts(&twin_arm, c2);
        servo_step(s, c1, v1);
        servo_step(&g_twin, c2, v2);
        assert_memory_equal(v1, v2, sizeof v1);
        const double d1[3] = {q16_d(v1[0]), q16_d(v1[1]), q16_d(v1[2])};
        toy_arm_step(&arm, d1, DT, 10);
        toy_arm_step(&twin_arm, d1, DT, 10);
    }
}

static void test_servo_init_refuses_bad_configuration_and_leaves_the_servo(void **state)
{
    (void)state;
    servo_t *s = fresh_servo(1);
    memcpy(&g_snapshot, s, sizeof *s);
    gain_table_t small_table = gain_table_default;
    small_table.n_sigma = 1;
    gain_point_t bad_points[12 * 17];
    memcpy(bad_points, gain_table_default.points, sizeof bad_points);
    bad_points[5].joint[0].ki = -1;
    gain_table_t bad_gains = gain_table_default;
    bad_gains.points = bad_points;

    for (int c = 0; c < 10; ++c) {
        servo_cfg_t cfg;
        servo_default_cfg(&cfg);
        int expected = ARMFW_E_CONFIG;
        switch (c) {
        case 0: cfg.tick_us = 10; break;
        case 1: cfg.counts_per_rev = 4; break;
        case 2: cfg.supply_v = 0; break;
        case 3: cfg.integrator_limit_v = cfg.supply_v + 1; break;
        case 4: cfg.gravity_ff = 2; break;
        case 8: cfg.velocity_ff = 7; break;
        case 9: cfg.friction_ff = 2; break;
        case 5: cfg.d_filter_tau_us = PID_D_TAU_US_MAX + 1; break;
        case 6: cfg.gain_table = &small_table; expected = ARMFW_E_GAIN_TABLE; break;
        case 7: cfg.gain_table = &bad_gains; expected = ARMFW_E_GAIN_VALUE; break;
        }
        assert_int_equal(servo_init(s, &cfg), expected);
        assert_memory_equal(s, &g_snapshot, sizeof *s);
    }
    assert_int_equal(servo_init(NULL, NULL), ARMFW_E_NULL);
}

static void test_friction_compensation_matches_its_double_reference(void **state)
{
    (void)state;
    const double vs = ARM_FRICTION_STATIC_NM * ARM_MOTOR_RA_OHM / (ARM_GEAR_RATIO * ARM_MOTOR_KM_NM_PER_A);
    const double band = q16_d(SERVO_FRICTION_BAND);
    uint64_t rng = 11;
    double worst = 0.0;
    for (int i = 0; i < 200000; ++i) {
        const q16_t err = (q16_t)((int64_t)(rng_next(&rng) % 513u) - 256); /* +-4 bands */
        /* speeds over the whole table and, half the time, around the blend */
        const q16_t vel = i % 2 ? (q16_t)((int64_t)(rng_next(&rng) % (10u << 16)) - (5 << 16))
                                : (q16_t)((int64_t)(rng_next(&rng) % 13108u) - 6554); /* +-0.1 rad/s */
        /* the model s exp(-|v|), cut to 0 from 4 rad/s (2 % of s) on; the
         * direction the reference's, blended into the error's below 0.05 rad/s */
        const double v = q16_d(vel);
        const double w = fabs(v) < 4.0 ? exp(-fabs(v)) : 0.0;
        const double moving = fmin(1.0, fabs(v) * SERVO_FRICTION_MOVING_INV);
        const double dir = (v > 0 ? moving : v < 0 ? -moving : 0.0) +
                           (1.0 - moving) * fmax(-1.0, fmin(1.0, q16_d(err) / band));
        const double want = vs * w * dir;
        const double got = q16_d(servo_friction_volts(err, vel));
        worst = fmax(worst, fabs(got - want));
        assert_true(fabs(got) <= vs + 1e-4);
    }
    /* the table's interpolation (< 0.2 %) and one lsb of rounding */
    print_message("worst |friction - double| %.6f V (V_s %.4f V)\n", worst, vs);
    assert_true(worst <= 0.003 * vs + 2.0 / 65536);
    /* at rest: full compensation once the error is a band out; moving: the
     * reference's direction whatever the error (no gain on it); none beyond
     * 4 rad/s */
    assert_true(fabs(q16_d(servo_friction_volts(SERVO_FRICTION_BAND, 0)) - vs) < 1e-4);
    assert_true(fabs(q16_d(servo_friction_volts(-5 * SERVO_FRICTION_BAND, 0)) + vs) < 1e-4);
    assert_int_equal(servo_friction_volts(0, 0), 0);
    const q16_t moving = 2 * Q16_ONE / SERVO_FRICTION_MOVING_INV;
    assert_int_equal(servo_friction_volts(-SERVO_FRICTION_BAND, moving),
                     servo_friction_volts(SERVO_FRICTION_BAND, moving));
    assert_true(servo_friction_volts(-SERVO_FRICTION_BAND, -moving) < 0);
    assert_int_equal(servo_friction_volts(SERVO_FRICTION_BAND, Q16_CONST(4.0)), 0);
}

static void test_servo_status_reports_the_tube(void **state)
{
    (void)state;
    servo_t *s = fresh_servo(1);
    const int32_t c0[3] = {0, 0, 0};
    q16_t v[3], wp[3];
    servo_step(s, c0, v);
    pose_deg(wp, 20, 20, 20);
    tracker_plan_t p = make_plan(1, TRACKER_SHAPING_LOWPASS, wp, 1);
    for (int j = 0; j < 3; ++j) {
        p.tube[j] = Q16_DEG(1.0);
    }
    assert_int_equal(servo_load_plan(s, &p), ARMFW_OK);
    servo_status_t st;
    /* the encoders stay at 0: the reference stops short of the tube */
    for (int k = 0; k < 3000; ++k) {
        servo_step(s, c0, v);
    }
    servo_get_status(s, &st);
    assert_int_equal(st.fault_flags, 0);
    assert_int_equal(st.tube_breaches, 0);
    assert_true(st.speed_scale_q16 < Q16_ONE / 8);
    for (int j = 0; j < 3; ++j) { /* TRACKER_TUBE_CAP: 7/8 of the tube at most */
        assert_true(abs(st.reference_q16[j]) <= Q16_DEG(0.875) + 1);
    }
    /* sigma pushed 2 deg the other way: outside; flagged live, counted */
    const int32_t pushed[3] = {0, -(int32_t)(2.0 / 360.0 * ARM_ENCODER_COUNTS_PER_REV), 0};
    for (int k = 0; k < 10; ++k) {
        servo_step(s, pushed, v);
    }
    servo_get_status(s, &st);
    assert_int_equal(st.fault_flags, (int32_t)ARMFW_FAULT_TUBE);
    assert_int_equal(st.tube_breaches, 10);
    assert_int_equal(st.speed_scale_q16, 0);
    assert_int_equal(st.mode, TRACKER_MODE_TRACKING); /* no fault mode: it waits */
    servo_step(s, c0, v);
    servo_get_status(s, &st);
    assert_int_equal(st.fault_flags, 0);
    assert_int_equal(st.tube_breaches, 10);
}

static void test_servo_converts_encoder_counts_with_the_wire_convention(void **state)
{
    (void)state;
    servo_t *s = fresh_servo(1);
    const int32_t n = ARM_ENCODER_COUNTS_PER_REV;
    const int32_t counts[3] = {-n / 2, n / 4, -n / 8};
    q16_t v[3];
    servo_step(s, counts, v);
    servo_status_t st;
    servo_get_status(s, &st);
    assert_true(abs(st.measured_q16[0] - d_q16(-TEST_PI)) <= 1);
    assert_true(abs(st.measured_q16[1] - d_q16(TEST_PI / 2)) <= 1);
    assert_true(abs(st.measured_q16[2] - d_q16(-TEST_PI / 4)) <= 1);
    /* a non-conforming alpha count (3 pi) is wrapped, not faulted: to the
     * Q16.16 angle next to +/-pi that lies inside [-pi, pi) */
    const int32_t c2[3] = {n / 2 + n, 0, 0};
    servo_step(s, c2, v);
    servo_get_status(s, &st);
    assert_true(abs(abs(st.measured_q16[0]) - FX_PI_Q16) <= 1);
    assert_true(fabs(q16_d(st.measured_q16[0])) < TEST_PI);
    assert_int_equal(st.fault_flags, 0);
}

static void test_servo_encoder_reading_beyond_a_turn_raises_a_fault(void **state)
{
    (void)state;
    servo_t *s = fresh_servo(1);
    const int32_t n = ARM_ENCODER_COUNTS_PER_REV;
    const int32_t counts[3] = {0, 3 * n, 0};
    q16_t v[3];
    servo_step(s, counts, v);
    servo_status_t st;
    servo_get_status(s, &st);
    assert_int_equal(st.fault_flags, (int32_t)ARMFW_FAULT_ENCODER);
    assert_int_equal(st.mode, TRACKER_MODE_FAULT);
    assert_int_equal(st.measured_q16[1], FX_TWO_PI_Q16);
    assert_true(abs(v[1]) <= Q16_CONST(ARM_SUPPLY_V));
}

static void test_servo_status_reports_plan_progress_and_gains(void **state)
{
    (void)state;
    servo_t *s = fresh_servo(1);
    const double q0[3] = {0, 0, 0};
    toy_arm_t arm;
    toy_arm_init(&arm, q0, 1);
    tick(s, &arm);
    q16_t wp[3][3];
    pose_deg(wp[0], 0, 0, 0);
    pose_deg(wp[1], 5, 5, 5);
    pose_deg(wp[2], 10, 10, 10);
    const tracker_plan_t p = make_plan(42, TRACKER_SHAPING_STEP, &wp[0][0], 3);
    assert_int_equal(servo_load_plan(s, &p), ARMFW_OK);
    tick(s, &arm);
    servo_status_t st;
    servo_get_status(s, &st);
    assert_int_equal(st.mode, TRACKER_MODE_TRACKING);
    assert_int_equal(st.plan_id, 42);
    assert_int_equal(st.waypoint_count, 3);
    assert_int_equal(st.waypoint_index, 1); /* waypoint 0 was already reached */
    assert_memory_equal(st.reference_q16, wp[1], sizeof wp[1]);
    for (int j = 0; j < 3; ++j) {
        assert_int_equal(st.error_q16[j], wp[1][j] - st.measured_q16[j]);
        assert_int_equal(st.kp_q16[j], gain_table_default.points[0].joint[j].kp);
        assert_int_equal(st.ki_q16[j], gain_table_default.points[0].joint[j].ki);
        assert_int_equal(st.kd_q16[j], gain_table_default.points[0].joint[j].kd);
    }
    assert_int_equal(st.ticks, 2);
    assert_int_equal(servo_set_tolerance(s, Q16_DEG(2)), ARMFW_OK);
    assert_int_equal(tracker_tolerance(&s->tracker), Q16_DEG(2));
}

static void test_servo_gain_table_switch_is_bumpless_and_checked(void **state)
{
    (void)state;
    servo_t *s = fresh_servo(1);
    const double q0[3] = {10 * DEG, 30 * DEG, -20 * DEG};
    toy_arm_t arm;
    toy_arm_init(&arm, q0, 1);
    for (int k = 0; k < 3000; ++k) {
        tick(s, &arm);
    }
    static gain_point_t pts[12 * 17];
    for (int i = 0; i < 12 * 17; ++i) {
        for (int j = 0; j < 3; ++j) {
            pts[i].joint[j].kp = 2 * gain_table_default.points[i].joint[j].kp;
            pts[i].joint[j].ki = 3 * gain_table_default.points[i].joint[j].ki;
            pts[i].joint[j].kd = gain_table_default.points[i].joint[j].kd;
        }
    }
    gain_table_t stiff = gain_table_default;
    stiff.points = pts;
    servo_status_t before, after;
    servo_get_status(s, &before);
    gain_table_t broken = gain_table_default;
    broken.eta_step = 0;
    assert_int_equal(servo_set_gain_table(s, &broken), ARMFW_E_GAIN_TABLE);
    assert_int_equal(servo_set_gain_table(s, &stiff), ARMFW_OK);
    tick(s, &arm);
    servo_get_status(s, &after);
    for (int j = 0; j < 3; ++j) {
        assert_int_equal(after.kp_q16[j], 2 * before.kp_q16[j]);
        /* at rest on target, the voltage does not jump with the new gains */
        assert_true(fabs(q16_d(after.voltage_q16[j]) - q16_d(before.voltage_q16[j])) < 0.05);
    }
    assert_int_equal(after.rejected_messages, 1);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_servo_holds_the_first_pose_before_any_plan),
        cmocka_unit_test(test_servo_tracks_a_linear_plan_along_the_lines),
        cmocka_unit_test(test_velocity_feed_forward_removes_the_tracking_lag),
        cmocka_unit_test(test_servo_tracks_a_lowpass_plan_to_the_goal),
        cmocka_unit_test(test_servo_alpha_crosses_pi_the_short_way),
        cmocka_unit_test(test_servo_fault_holds_the_current_pose),
        cmocka_unit_test(test_servo_counts_each_bad_input_and_leaves_the_motion_untouched),
        cmocka_unit_test(test_servo_init_refuses_bad_configuration_and_leaves_the_servo),
        cmocka_unit_test(test_friction_compensation_matches_its_double_reference),
        cmocka_unit_test(test_servo_status_reports_the_tube),
        cmocka_unit_test(test_servo_converts_encoder_counts_with_the_wire_convention),
        cmocka_unit_test(test_servo_encoder_reading_beyond_a_turn_raises_a_fault),
        cmocka_unit_test(test_servo_status_reports_plan_progress_and_gains),
        cmocka_unit_test(test_servo_gain_table_switch_is_bumpless_and_checked),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
