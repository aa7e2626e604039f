/* PID: anti-windup, derivative on measurement, bumpless gain changes,
 * saturation, and agreement with a double-precision reference. */
#include "armsil_test.h"

#include <math.h>
#include <string.h>

#include "armfw/pid.h"
#include "armfw/status.h"
#include "fw_test_util.h"

#define TICK_US 1000u
#define DT 1e-3
#define TAU_US 2000u
#define LIMIT_V 55.0
#define ILIMIT_V 20.0
#define LSB (1.0 / 65536.0)

static pid_cfg_t default_cfg(void)
{
    const pid_cfg_t c = {.tick_us = TICK_US,
                         .d_filter_tau_us = TAU_US,
                         .out_limit = d_q16(LIMIT_V),
                         .i_limit = d_q16(ILIMIT_V)};
    return c;
}

static pid_state_t make_pid(double kp, double ki, double kd)
{
    pid_state_t p;
    const pid_cfg_t c = default_cfg();
    assert_int_equal(pid_init(&p, &c), ARMFW_OK);
    const pid_gains_t g = {d_q16(kp), d_q16(ki), d_q16(kd)};
    pid_set_gains(&p, &g);
    return p;
}

static double step_d(pid_state_t *p, double err, double meas, double ff)
{
    return q16_d(pid_step(p, d_q16(err), d_q16(meas), d_q16(ff)));
}

static void test_proportional_term_is_kp_times_error(void **state)
{
    (void)state;
    pid_state_t p = make_pid(37.5, 0.0, 0.0);
    uint64_t rng = 11;
    for (int i = 0; i < 10000; ++i) {
        const q16_t e = d_q16(rng_uniform(&rng, -1.4, 1.4));
        const double got = q16_d(pid_step(&p, e, 0, 0));
        assert_true(fabs(got - 37.5 * q16_d(e)) <= 0.5 * LSB);
    }
}

static void test_output_saturates_at_supply_limit(void **state)
{
    (void)state;
    pid_state_t p = make_pid(1000.0, 0.0, 0.0);
    assert_int_equal(pid_step(&p, d_q16(1.0), 0, 0), d_q16(LIMIT_V));
    assert_int_equal(pid_step(&p, d_q16(-1.0), 0, 0), -d_q16(LIMIT_V));
    assert_int_equal(pid_step(&p, Q16_MAX, 0, Q16_MAX), d_q16(LIMIT_V));
    assert_int_equal(pid_step(&p, Q16_MIN, 0, Q16_MIN), -d_q16(LIMIT_V));
}

static void test_integrator_stops_growing_when_output_saturates(void **state)
{
    (void)state;
    /* P alone (100 V) is beyond the limit: nothing may be integrated. */
    pid_state_t p = make_pid(100.0, 100.0, 0.0);
    for (int k = 0; k < 5000; ++k) {
        assert_int_equal(pid_step(&p, d_q16(1.0), 0, 0), d_q16(LIMIT_V));
    }
    assert_int_equal(pid_integrator(&p), 0);

    /* P = 50 V: the integrator fills the last 5 V, then stops (one step of
     * Ki e dt = 0.1 V of slack at most). */
    pid_state_t q = make_pid(50.0, 100.0, 0.0);
    for (int k = 0; k < 2000; ++k) {
        (void)pid_step(&q, d_q16(1.0), 0, 0);
    }
    const q16_t i_sat = pid_integrator(&q);
    assert_true(q16_d(i_sat) >= 5.0 && q16_d(i_sat) <= 5.0 + 0.1 + LSB);
    for (int k = 0; k < 10000; ++k) {
        assert_int_equal(pid_step(&q, d_q16(1.0), 0, 0), d_q16(LIMIT_V));
    }
    assert_int_equal(pid_integrator(&q), i_sat);
}

static void test_integrator_unwinds_at_once_when_the_error_reverses(void **state)
{
    (void)state;
    pid_state_t p = make_pid(50.0, 100.0, 0.0);
    for (int k = 0; k < 10000; ++k) {
        (void)pid_step(&p, d_q16(1.0), 0, 0);
    }
    const double i_before = q16_d(pid_integrator(&p));
    /* A small reversed error: a wound-up integrator (10 s * 100 V/rad/s)
     * would keep the output pinned at +55 V for seconds. */
    const double u = step_d(&p, -0.01, 0.0, 0.0);
    assert_true(u < 5.0);
    assert_true(q16_d(pid_integrator(&p)) < i_before);
}

static void test_integrator_is_clamped_at_its_limit(void **state)
{
    (void)state;
    pid_state_t p = make_pid(1.0, 100.0, 0.0);
    for (int k = 0; k < 3000; ++k) { /* 10 V/s for 3 s would be 30 V */
        (void)pid_step(&p, d_q16(0.1), 0, 0);
    }
    assert_int_equal(pid_integrator(&p), d_q16(ILIMIT_V));
    assert_true(fabs(step_d(&p, 0.1, 0.0, 0.0) - (ILIMIT_V + 0.1)) <= LSB);
    for (int k = 0; k < 5000; ++k) { /* +20 V -> -30 V unclamped */
        (void)pid_step(&p, d_q16(-0.1), 0, 0);
    }
    assert_int_equal(pid_integrator(&p), -d_q16(ILIMIT_V));
}

static void test_no_derivative_kick_on_setpoint_step(void **state)
{
    (void)state;
    pid_state_t p = make_pid(100.0, 0.0, 10.0);
    for (int k = 0; k < 100; ++k) {
        (void)step_d(&p, 0.0, 0.3, 0.0);
    }
    /* The reference steps by 0.2 rad (error 0 -> 0.2) while the arm is still:
     * only the proportional change appears (a derivative of the error
     * would add Kd * 0.2 / 1 ms = 2000 V). */
    const double p_term = 100.0 * q16_d(d_q16(0.2));
    const double u = step_d(&p, 0.2, 0.3, 0.0);
    assert_true(fabs(u - p_term) <= LSB);
    const double u2 = step_d(&p, 0.2, 0.3, 0.0);
    assert_true(fabs(u2 - p_term) <= LSB);
}

static void test_derivative_opposes_measured_motion_through_its_filter(void **state)
{
    (void)state;
    const double kd = 10.0;
    pid_state_t p = make_pid(0.0, 0.0, kd);
    const double beta = DT / (TAU_US * 1e-6 + DT);
    double vf = 0.0;
    (void)step_d(&p, 0.0, 0.0, 0.0);
    for (int k = 1; k <= 40; ++k) { /* the arm moves at 1 rad/s */
        const double u = step_d(&p, 0.0, k * DT, 0.0);
        vf += beta * ((q16_d(d_q16(k * DT)) - q16_d(d_q16((k - 1) * DT))) / DT - vf);
        assert_true(fabs(u - (-kd * vf)) < 2e-3);
    }
    assert_true(fabs(step_d(&p, 0.0, 41 * DT, 0.0) + kd) < 0.02); /* settled at -Kd * v */
}

static void test_derivative_ignores_the_wrap_of_a_circular_joint(void **state)
{
    (void)state;
    pid_state_t p = make_pid(0.0, 0.0, 10.0);
    (void)pid_step(&p, 0, FX_PI_Q16 - 66, 0);
    /* pi - 0.001 -> -pi + 0.001 is a 0.002 rad step, not -2 pi */
    const double u = q16_d(pid_step(&p, 0, -FX_PI_Q16 + 65, 0));
    assert_true(u < 0.0 && u > -10.0 * 2.1);
}

static void test_gain_change_is_bumpless(void **state)
{
    (void)state;
    pid_state_t p = make_pid(80.0, 50.0, 5.0);
    for (int k = 0; k < 2000; ++k) {
        (void)step_d(&p, 0.01, 0.5, 0.0);
    }
    /* Now on target and still: the output is the integral term alone. */
    const q16_t u0 = pid_step(&p, 0, d_q16(0.5), 0);
    assert_true(q16_d(u0) > 0.9);
    /* Ten times the integral gain, other gains changed too: stored as
     * Ki * sum(e dt), the integral term does not move. */
    const pid_gains_t g = {d_q16(150.0), d_q16(500.0), d_q16(12.0)};
    pid_set_gains(&p, &g);
    assert_int_equal(pid_step(&p, 0, d_q16(0.5), 0), u0);
}

static void test_feed_forward_is_added_before_saturation(void **state)
{
    (void)state;
    pid_state_t p = make_pid(10.0, 100.0, 0.0);
    assert_true(fabs(step_d(&p, 0.0, 0.0, 12.5) - 12.5) <= LSB);
    pid_reset(&p);
    /* 60 V of feed-forward saturates; the error may not wind up under it */
    for (int k = 0; k < 1000; ++k) {
        assert_int_equal(pid_step(&p, d_q16(0.1), 0, d_q16(60.0)), d_q16(LIMIT_V));
    }
    assert_int_equal(pid_integrator(&p), 0);
    assert_true(fabs(step_d(&p, 0.1, 0.0, -60.0) + LIMIT_V) <= LSB);
}

/* The same equations in double precision. */
typedef struct {
    double kp, ki, kd, integ, vf, prev;
    int primed;
} ref_pid_t;

static double ref_step(ref_pid_t *r, double e, double m, double ff)
{
    const double beta = DT / (TAU_US * 1e-6 + DT);
    if (!r->primed) {
        r->prev = m;
        r->primed = 1;
    }
    r->vf += beta * ((m - r->prev) / DT - r->vf);
    r->prev = m;
    const double base = r->kp * e - r->kd * r->vf + ff;
    const double inc = r->ki * e * DT;
    const double pre = base + r->integ;
    if (!((pre >= LIMIT_V && inc > 0) || (pre <= -LIMIT_V && inc < 0))) {
        r->integ = fmin(fmax(r->integ + inc, -ILIMIT_V), ILIMIT_V);
    }
    return fmin(fmax(base + r->integ, -LIMIT_V), LIMIT_V);
}

static void test_pid_matches_double_reference_over_random_sequences(void **state)
{
    (void)state;
    uint64_t rng = 12;
    double worst = 0.0;
    for (int run = 0; run < 20; ++run) {
        const double kp = q16_d(d_q16(rng_uniform(&rng, 0.0, 200.0)));
        const double ki = q16_d(d_q16(rng_uniform(&rng, 0.0, 100.0)));
        const double kd = q16_d(d_q16(rng_uniform(&rng, 0.0, 20.0)));
        pid_state_t p = make_pid(kp, ki, kd);
        ref_pid_t r = {kp, ki, kd, 0.0, 0.0, 0.0, 0};
        double meas = rng_uniform(&rng, -1.0, 1.0);
        for (int k = 0; k < 2000; ++k) {
            meas += rng_uniform(&rng, -5e-4, 5e-4);
            const q16_t e = d_q16(rng_uniform(&rng, -0.05, 0.05));
            const q16_t m = d_q16(meas);
            const q16_t ff = d_q16(rng_uniform(&rng, -5.0, 5.0));
            const double got = q16_d(pid_step(&p, e, m, ff));
            const double want = ref_step(&r, q16_d(e), q16_d(m), q16_d(ff));
            worst = fmax(worst, fabs(got - want));
        }
    }
    assert_true(worst < 2e-3); /* stated tolerance: 2 mV */
    assert_true(worst > 0.0);
}

static void test_init_rejects_bad_configuration_and_leaves_state(void **state)
{
    (void)state;
    pid_state_t p = make_pid(1.0, 2.0, 3.0);
    pid_state_t before;
    memcpy(&before, &p, sizeof p);
    pid_cfg_t c = default_cfg();
    c.tick_us = FX_TICK_US_MIN - 1;
    assert_int_equal(pid_init(&p, &c), ARMFW_E_CONFIG);
    c = default_cfg();
    c.tick_us = FX_TICK_US_MAX + 1;
    assert_int_equal(pid_init(&p, &c), ARMFW_E_CONFIG);
    c = default_cfg();
    c.out_limit = 0;
    assert_int_equal(pid_init(&p, &c), ARMFW_E_CONFIG);
    c = default_cfg();
    c.i_limit = -1;
    assert_int_equal(pid_init(&p, &c), ARMFW_E_CONFIG);
    c = default_cfg();
    c.i_limit = c.out_limit + 1;
    assert_int_equal(pid_init(&p, &c), ARMFW_E_CONFIG);
    c = default_cfg();
    c.d_filter_tau_us = PID_D_TAU_US_MAX + 1;
    assert_int_equal(pid_init(&p, &c), ARMFW_E_CONFIG);
    assert_memory_equal(&p, &before, sizeof p);
    assert_int_equal(pid_init(NULL, &c), ARMFW_E_NULL);
    assert_int_equal(pid_init(&p, NULL), ARMFW_E_NULL);
}

static void test_gains_are_clamped_and_checked_against_their_maxima(void **state)
{
    (void)state;
    pid_state_t p = make_pid(0.0, 0.0, 0.0);
    const pid_gains_t huge = {Q16_MAX, Q16_MAX, Q16_MAX};
    pid_set_gains(&p, &huge);
    assert_int_equal(pid_gains(&p).kp, PID_KP_MAX);
    assert_int_equal(pid_gains(&p).ki, PID_KI_MAX);
    assert_int_equal(pid_gains(&p).kd, PID_KD_MAX);
    /* the worst case cannot overflow: the output is still saturated cleanly */
    assert_int_equal(pid_step(&p, Q16_MAX, Q16_MIN, Q16_MAX), d_q16(LIMIT_V));
    assert_int_equal(pid_step(&p, Q16_MIN, Q16_MAX, Q16_MIN), -d_q16(LIMIT_V));
    const pid_gains_t neg = {-1, -1, -1};
    pid_set_gains(&p, &neg);
    assert_int_equal(pid_gains(&p).kp, 0);
    assert_int_equal(pid_gains_check(&huge), ARMFW_E_GAIN_VALUE);
    assert_int_equal(pid_gains_check(&neg), ARMFW_E_GAIN_VALUE);
    const pid_gains_t ok = {PID_KP_MAX, PID_KI_MAX, PID_KD_MAX};
    assert_int_equal(pid_gains_check(&ok), ARMFW_OK);
    assert_int_equal(pid_gains_check(NULL), ARMFW_E_NULL);
}

static void test_reset_clears_the_history(void **state)
{
    (void)state;
    pid_state_t p = make_pid(10.0, 50.0, 10.0);
    for (int k = 0; k < 500; ++k) {
        (void)step_d(&p, 0.05, k * 1e-3, 0.0);
    }
    assert_true(pid_integrator(&p) != 0);
    pid_reset(&p);
    assert_int_equal(pid_integrator(&p), 0);
    /* first step after a reset: no derivative from the old measurement */
    assert_true(fabs(step_d(&p, 0.0, 3.0, 0.0)) <= LSB);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_proportional_term_is_kp_times_error),
        cmocka_unit_test(test_output_saturates_at_supply_limit),
        cmocka_unit_test(test_integrator_stops_growing_when_output_saturates),
        cmocka_unit_test(test_integrator_unwinds_at_once_when_the_error_reverses),
        cmocka_unit_test(test_integrator_is_clamped_at_its_limit),
        cmocka_unit_test(test_no_derivative_kick_on_setpoint_step),
        cmocka_unit_test(test_derivative_opposes_measured_motion_through_its_filter),
        cmocka_unit_test(test_derivative_ignores_the_wrap_of_a_circular_joint),
        cmocka_unit_test(test_gain_change_is_bumpless),
        cmocka_unit_test(test_feed_forward_is_added_before_saturation),
        cmocka_unit_test(test_pid_matches_double_reference_over_random_sequences),
        cmocka_unit_test(test_init_rejects_bad_configuration_and_leaves_state),
        cmocka_unit_test(test_gains_are_clamped_and_checked_against_their_maxima),
        cmocka_unit_test(test_reset_clears_the_history),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
