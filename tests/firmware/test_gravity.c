/* Gravity feed-forward against the double formula of docs/arm_model.md section 3. */
#include "armsil_test.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>

#include "armfw/arm_params.h"
#include "armfw/gravity.h"
#include "fw_test_util.h"

static void exact_torque(double s, double e, double tau[3])
{
    const double g = ARM_GRAVITY_MPS2;
    tau[0] = 0.0;
    tau[2] = g * ARM_M3_KG * ARM_C3_M * cos(s + e);
    tau[1] = g * (ARM_M2_KG * ARM_C2_M * cos(s) + ARM_M3_KG * (ARM_L2_M * cos(s) + ARM_C3_M * cos(s + e)));
}

static const double k_volts_per_nm = ARM_MOTOR_RA_OHM / (ARM_GEAR_RATIO * ARM_MOTOR_KM_NM_PER_A);

static void test_gravity_torque_matches_double_formula_over_random_poses(void **state)
{
    (void)state;
    uint64_t rng = 31;
    double worst = 0.0;
    for (int n = 0; n < 200000; ++n) {
        /* the joint ranges, and beyond them (a hanging arm, several turns) */
        const double lim = (n & 1) ? 4.0 * TEST_PI : 1.0;
        const q16_t s = d_q16((n & 1) ? rng_uniform(&rng, -lim, lim) : rng_uniform(&rng, -40 * DEG, 180 * DEG));
        const q16_t e = d_q16((n & 1) ? rng_uniform(&rng, -lim, lim) : rng_uniform(&rng, -180 * DEG, 140 * DEG));
        q16_t tau[3];
        double ref[3];
        gravity_torque(s, e, tau);
        exact_torque(q16_d(s), q16_d(e), ref);
        assert_int_equal(tau[0], 0);
        for (int j = 1; j < 3; ++j) {
            worst = fmax(worst, fabs(q16_d(tau[j]) - ref[j]));
        }
    }
    printf("gravity torque max |error| = %.3g N m (bound %.3g)\n", worst, q16_d(GRAVITY_TORQUE_MAX_ERR));
    assert_true(worst <= q16_d(GRAVITY_TORQUE_MAX_ERR));
}

static void test_gravity_feed_forward_volts_match_double_formula(void **state)
{
    (void)state;
    uint64_t rng = 32;
    double worst = 0.0;
    for (int n = 0; n < 200000; ++n) {
        const q16_t s = d_q16(rng_uniform(&rng, -TEST_PI, TEST_PI));
        const q16_t e = d_q16(rng_uniform(&rng, -TEST_PI, TEST_PI));
        q16_t v[3];
        double ref[3];
        gravity_ff_volts(s, e, v);
        exact_torque(q16_d(s), q16_d(e), ref);
        assert_int_equal(v[0], 0);
        for (int j = 1; j < 3; ++j) {
            worst = fmax(worst, fabs(q16_d(v[j]) - ref[j] * k_volts_per_nm));
        }
    }
    printf("gravity feed-forward max |error| = %.3g V (bound %.3g)\n", worst, q16_d(GRAVITY_VOLTS_MAX_ERR));
    assert_true(worst <= q16_d(GRAVITY_VOLTS_MAX_ERR));
}

/* docs/arm_model.md section 3, eqs. 4.44-4.46: 7.06 N m and 2.69 N m. */
static void test_holding_torques_of_the_horizontal_arm_match_the_thesis(void **state)
{
    (void)state;
    q16_t tau[3];
    gravity_torque(0, 0, tau);
    assert_true(fabs(q16_d(tau[1]) - 7.06) < 0.005);
    assert_true(fabs(q16_d(tau[2]) - 2.69) < 0.005);
    q16_t v[3];
    gravity_ff_volts(0, 0, v);
    assert_true(fabs(q16_d(v[1]) - 7.06 * k_volts_per_nm) < 0.02); /* ~19.6 V */
}

static void test_no_gravity_torque_when_the_arm_points_straight_up_or_down(void **state)
{
    (void)state;
    const q16_t poses[][2] = {{FX_HALF_PI_Q16, 0}, {-FX_HALF_PI_Q16, 0}, {FX_HALF_PI_Q16, FX_PI_Q16}};
    for (size_t i = 0; i < sizeof poses / sizeof poses[0]; ++i) {
        q16_t tau[3];
        gravity_torque(poses[i][0], poses[i][1], tau);
        for (int j = 0; j < 3; ++j) {
            assert_true(abs(tau[j]) <= GRAVITY_TORQUE_MAX_ERR);
        }
    }
}

static void test_mirrored_pose_gives_opposite_torques(void **state)
{
    (void)state;
    uint64_t rng = 33;
    for (int n = 0; n < 10000; ++n) {
        const q16_t s = d_q16(rng_uniform(&rng, -1.0, 2.0));
        const q16_t e = d_q16(rng_uniform(&rng, -3.0, 2.4));
        q16_t a[3], b[3];
        gravity_torque(s, e, a);
        gravity_torque(FX_PI_Q16 - s, -e, b); /* reflected about the vertical */
        for (int j = 1; j < 3; ++j) {
            assert_true(abs(a[j] + b[j]) <= 2 * GRAVITY_TORQUE_MAX_ERR);
        }
    }
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_gravity_torque_matches_double_formula_over_random_poses),
        cmocka_unit_test(test_gravity_feed_forward_volts_match_double_formula),
        cmocka_unit_test(test_holding_torques_of_the_horizontal_arm_match_the_thesis),
        cmocka_unit_test(test_no_gravity_torque_when_the_arm_points_straight_up_or_down),
        cmocka_unit_test(test_mirrored_pose_gives_opposite_torques),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
