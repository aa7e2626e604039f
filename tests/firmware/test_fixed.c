/* Fixed-point arithmetic against a double reference (seeded random inputs)
 * and at the edges of every format. */
#include "armsil_test.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>

#include "armfw/fixed.h"
#include "armfw/status.h"
#include "fw_test_util.h"

#define N_RANDOM 200000

/* The exact value rounded half up, saturated: what every Q16.16 operation
 * promises.  Tolerance: 0.5 lsb of rounding plus the double's own error. */
static void expect_q16_near(q16_t got, double exact_lsb)
{
    if (exact_lsb >= 2147483647.5) {
        assert_int_equal(got, Q16_MAX);
    } else if (exact_lsb < -2147483648.5) {
        assert_int_equal(got, Q16_MIN);
    } else {
        const double tol = 0.5 + 1e-9 + fabs(exact_lsb) * 1e-15;
        if (fabs((double)got - exact_lsb) > tol) {
            fail_msg("got %d, exact %.6f lsb", got, exact_lsb);
        }
    }
}

static void test_q16_add_sub_match_double_and_saturate(void **state)
{
    (void)state;
    uint64_t rng = 1;
    for (int i = 0; i < N_RANDOM; ++i) {
        const q16_t a = rng_i32_wide(&rng);
        const q16_t b = rng_i32_wide(&rng);
        expect_q16_near(q16_add(a, b), (double)a + (double)b);
        expect_q16_near(q16_sub(a, b), (double)a - (double)b);
    }
    assert_int_equal(q16_add(Q16_MAX, 1), Q16_MAX);
    assert_int_equal(q16_add(Q16_MIN, -1), Q16_MIN);
    assert_int_equal(q16_sub(Q16_MIN, 1), Q16_MIN);
    assert_int_equal(q16_sub(Q16_MAX, -1), Q16_MAX);
    assert_int_equal(q16_add(Q16_MAX, Q16_MIN), -1);
    assert_int_equal(q16_neg(Q16_MIN), Q16_MAX);
    assert_int_equal(q16_abs(Q16_MIN), Q16_MAX);
    assert_int_equal(q16_abs(-5), 5);
}

static void test_q16_mul_matches_double_within_half_lsb(void **state)
{
    (void)state;
    uint64_t rng = 2;
    for (int i = 0; i < N_RANDOM; ++i) {
        const q16_t a = rng_i32_wide(&rng);
        const q16_t b = rng_i32_wide(&rng);
        expect_q16_near(q16_mul(a, b), (double)a * (double)b / 65536.0);
    }
}

static void test_q16_mul_saturates_at_format_edges(void **state)
{
    (void)state;
    assert_int_equal(q16_mul(Q16_MAX, Q16_MAX), Q16_MAX);
    assert_int_equal(q16_mul(Q16_MIN, Q16_MIN), Q16_MAX);
    assert_int_equal(q16_mul(Q16_MIN, Q16_MAX), Q16_MIN);
    assert_int_equal(q16_mul(Q16_MIN, Q16_ONE), Q16_MIN);
    assert_int_equal(q16_mul(Q16_MAX, Q16_ONE), Q16_MAX);
    assert_int_equal(q16_mul(Q16_MIN, -Q16_ONE), Q16_MAX); /* +32768 does not fit */
    assert_int_equal(q16_mul(181 * Q16_ONE, 181 * Q16_ONE), 32761 * Q16_ONE);
    assert_int_equal(q16_mul(182 * Q16_ONE, 181 * Q16_ONE), Q16_MAX); /* 32942 */
    /* rounding: 1 lsb * 0.5 = 0.5 lsb -> rounds up to 1; -0.5 lsb -> 0 (ties up) */
    assert_int_equal(q16_mul(1, Q16_HALF), 1);
    assert_int_equal(q16_mul(-1, Q16_HALF), 0);
}

static void test_q16_mul_q30_matches_double_and_saturates(void **state)
{
    (void)state;
    uint64_t rng = 3;
    for (int i = 0; i < N_RANDOM; ++i) {
        const q16_t a = rng_i32_wide(&rng);
        const q30_t b = rng_i32_wide(&rng);
        expect_q16_near(q16_mul_q30(a, b), (double)a * (double)b / 1073741824.0);
    }
    assert_int_equal(q16_mul_q30(Q16_MAX, Q30_ONE), Q16_MAX);
    assert_int_equal(q16_mul_q30(Q16_MAX, INT32_MAX), Q16_MAX); /* x ~2 */
    assert_int_equal(q16_mul_q30(Q16_MIN, INT32_MIN), Q16_MAX); /* x -2 */
    assert_int_equal(q16_mul_q30(Q16_MIN, INT32_MAX), Q16_MIN);
}

static void test_q16_div_matches_double_and_saturates(void **state)
{
    (void)state;
    uint64_t rng = 4;
    for (int i = 0; i < N_RANDOM; ++i) {
        const q16_t a = rng_i32_wide(&rng);
        q16_t b = rng_i32_wide(&rng);
        if (b == 0) {
            b = 1;
        }
        expect_q16_near(q16_div(a, b), (double)a * 65536.0 / (double)b);
    }
    assert_int_equal(q16_div(Q16_ONE, 0), Q16_MAX);
    assert_int_equal(q16_div(-Q16_ONE, 0), Q16_MIN);
    assert_int_equal(q16_div(0, 0), 0);
    assert_int_equal(q16_div(Q16_MAX, 1), Q16_MAX);
    assert_int_equal(q16_div(Q16_MIN, 1), Q16_MIN);
    assert_int_equal(q16_div(Q16_MIN, -Q16_ONE), Q16_MAX);
    assert_int_equal(q16_div(3 * Q16_ONE, 2 * Q16_ONE), 3 * Q16_HALF);
    assert_int_equal(q16_div(-3 * Q16_ONE, 2 * Q16_ONE), -3 * Q16_HALF);
}

static void test_int_conversions_round_half_up_and_saturate(void **state)
{
    (void)state;
    assert_int_equal(q16_from_int(32767), 32767 * 65536);
    assert_int_equal(q16_from_int(-32768), Q16_MIN);
    assert_int_equal(q16_from_int(32768), Q16_MAX);
    assert_int_equal(q16_from_int(-32769), Q16_MIN);
    assert_int_equal(q16_from_int(INT32_MAX), Q16_MAX);
    assert_int_equal(q16_from_int(INT32_MIN), Q16_MIN);
    assert_int_equal(q16_to_int(3 * Q16_HALF), 2);   /* 1.5 -> 2 */
    assert_int_equal(q16_to_int(-3 * Q16_HALF), -1); /* -1.5 -> -1: floor(x + 0.5) */
    assert_int_equal(q16_to_int(3 * Q16_HALF - 1), 1);
    assert_int_equal(q16_to_int(Q16_MAX), 32768);
    assert_int_equal(q16_to_int(Q16_MIN), -32768);
    uint64_t rng = 5;
    for (int i = 0; i < N_RANDOM; ++i) {
        const q16_t a = rng_i32_wide(&rng);
        assert_int_equal(q16_to_int(a), (int32_t)floor((double)a / 65536.0 + 0.5));
    }
}

static void test_q32_conversions_round_and_saturate(void **state)
{
    (void)state;
    assert_int_equal(q32_from_q16(-7), INT64_C(-7) * 65536);
    assert_int_equal(q16_from_q32(q32_from_q16(123456)), 123456);
    assert_int_equal(q16_from_q32(INT64_C(0x7FFF)), 0);  /* < 0.5 lsb */
    assert_int_equal(q16_from_q32(INT64_C(0x8000)), 1);  /* 0.5 lsb, ties up */
    assert_int_equal(q16_from_q32(-INT64_C(0x8000)), 0); /* -0.5 lsb -> 0 */
    assert_int_equal(q16_from_q32(INT64_C(1) << 50), Q16_MAX);
    assert_int_equal(q16_from_q32(-(INT64_C(1) << 50)), Q16_MIN);
}

static void test_compile_time_constants_are_correctly_rounded(void **state)
{
    (void)state;
    assert_int_equal(FX_PI_Q16, (q16_t)llround(TEST_PI * 65536.0));
    assert_int_equal(FX_HALF_PI_Q16, (q16_t)llround(TEST_PI / 2 * 65536.0));
    assert_int_equal(FX_TWO_PI_Q16, (q16_t)llround(2 * TEST_PI * 65536.0));
    assert_true(llabs(FX_TWO_PI_Q32 - llround(2 * TEST_PI * 4294967296.0)) <= 1);
    assert_int_equal(Q16_CONST(-1.5), -3 * Q16_HALF);
    assert_int_equal(Q16_CONST(55.0), 55 * Q16_ONE);
    assert_int_equal(Q16_DEG(180), FX_PI_Q16);
    assert_int_equal(Q16_DEG(-40), (q16_t)llround(-40 * DEG * 65536.0));
    assert_int_equal(Q30_CONST(0.5), Q30_ONE / 2);
}

/* Exhaustive over [-4 pi, 4 pi] at every lsb, plus random angles over the
 * whole Q16.16 range: the error bound of fixed.h must hold everywhere. */
static void test_sin_cos_max_error_is_below_documented_bound(void **state)
{
    (void)state;
    double max_err = 0.0;
    const q16_t lim = 4 * FX_PI_Q16;
    for (q16_t a = -lim; a <= lim; ++a) {
        const double x = q16_d(a);
        q30_t s, c;
        fx_sincos(a, &s, &c);
        const double es = fabs(q30_d(s) - sin(x));
        const double ec = fabs(q30_d(c) - cos(x));
        max_err = fmax(max_err, fmax(es, ec));
        if (a % 97 == 0) { /* the single-function entry points agree */
            assert_int_equal(fx_sin(a), s);
            assert_int_equal(fx_cos(a), c);
        }
    }
    uint64_t rng = 6;
    for (int i = 0; i < N_RANDOM; ++i) {
        const q16_t a = (q16_t)rng_next(&rng);
        const double x = q16_d(a);
        max_err = fmax(max_err, fabs(q30_d(fx_sin(a)) - sin(x)));
        max_err = fmax(max_err, fabs(q30_d(fx_cos(a)) - cos(x)));
    }
    printf("sin/cos max |error| = %.3g (bound %.3g)\n", max_err, q30_d(FX_SINCOS_MAX_ERR_Q30));
    assert_true(max_err <= q30_d(FX_SINCOS_MAX_ERR_Q30));
    assert_true(max_err > 1e-6); /* the bound is tight, not vacuous */
}

static void test_sin_cos_exact_at_zero_and_bounded_by_one(void **state)
{
    (void)state;
    assert_int_equal(fx_sin(0), 0);
    assert_int_equal(fx_cos(0), Q30_ONE);
    assert_true(fx_sin(FX_HALF_PI_Q16) <= Q30_ONE);
    assert_true(Q30_ONE - fx_sin(FX_HALF_PI_Q16) <= FX_SINCOS_MAX_ERR_Q30);
    assert_true(fx_cos(FX_PI_Q16) >= -Q30_ONE);
    assert_true(Q30_ONE + fx_cos(FX_PI_Q16) <= FX_SINCOS_MAX_ERR_Q30);
    for (q16_t a = Q16_MIN; a < Q16_MAX - 9973; a += 9973) {
        assert_true(fx_sin(a) <= Q30_ONE && fx_sin(a) >= -Q30_ONE);
    }
}

static void test_wrap_pi_lands_in_range_and_keeps_the_angle(void **state)
{
    (void)state;
    const q16_t lo = -FX_PI_Q16;
    const q16_t hi = FX_TWO_PI_Q16 - FX_PI_Q16;
    uint64_t rng = 7;
    for (int i = 0; i < N_RANDOM; ++i) {
        const q16_t a = (i & 1) ? (q16_t)rng_next(&rng) : rng_i32_wide(&rng);
        const q16_t r = fx_wrap_pi(a);
        assert_true(r >= lo && r < hi);
        assert_int_equal(((int64_t)a - r) % FX_TWO_PI_Q16, 0);
        if (a >= lo && a < hi) {
            assert_int_equal(r, a);
        }
    }
    assert_int_equal(fx_wrap_pi(hi), lo);
    assert_int_equal(fx_wrap_pi(lo - 1), hi - 1);
    assert_true(fx_wrap_pi(Q16_MAX) >= lo && fx_wrap_pi(Q16_MAX) < hi);
    assert_true(fx_wrap_pi(Q16_MIN) >= lo && fx_wrap_pi(Q16_MIN) < hi);
    assert_int_equal(fx_wrap_pi(Q16_DEG(181)), Q16_DEG(181) - FX_TWO_PI_Q16);
}

static void test_counts_to_rad_matches_double(void **state)
{
    (void)state;
    const int32_t resolutions[] = {16384, 4096, 1 << 24, 16, 10000};
    uint64_t rng = 8;
    for (size_t r = 0; r < sizeof resolutions / sizeof resolutions[0]; ++r) {
        const int32_t n = resolutions[r];
        fx_encoder_t enc;
        assert_int_equal(fx_encoder_init(&enc, n), ARMFW_OK);
        for (int i = 0; i < N_RANDOM / 10; ++i) {
            /* within +/-4 turns (what a joint can read) */
            const int32_t c = (int32_t)llround(rng_uniform(&rng, -4.0, 4.0) * n);
            const double exact = (double)c * 2.0 * TEST_PI / n * 65536.0;
            const double got = fx_counts_to_rad(&enc, c);
            assert_true(fabs(got - exact) <= 0.5 + 1e-8 * fabs(exact));
        }
        if (INT32_MAX / n > 5216) { /* beyond 32768 rad */
            assert_int_equal(fx_counts_to_rad(&enc, INT32_MAX), Q16_MAX);
            assert_int_equal(fx_counts_to_rad(&enc, INT32_MIN), Q16_MIN);
        }
    }
    fx_encoder_t enc;
    assert_int_equal(fx_encoder_init(&enc, 16384), ARMFW_OK);
    assert_int_equal(fx_counts_to_rad(&enc, -8192), -FX_PI_Q16);
    assert_int_equal(fx_counts_to_rad(&enc, 4096), FX_HALF_PI_Q16);
    assert_int_equal(fx_counts_to_rad(&enc, INT32_MAX), Q16_MAX);
    assert_int_equal(fx_counts_to_rad(&enc, INT32_MIN), Q16_MIN);
}

static void test_rad_to_counts_follows_the_wire_convention(void **state)
{
    (void)state;
    fx_encoder_t enc;
    assert_int_equal(fx_encoder_init(&enc, 16384), ARMFW_OK);
    uint64_t rng = 9;
    for (int i = 0; i < N_RANDOM; ++i) {
        const q16_t q = (q16_t)rng_next(&rng);
        const double x = q16_d(q) / (2.0 * TEST_PI) * 16384.0 + 0.5;
        if (fabs(x - floor(x) - 0.5) > 0.49999) {
            continue; /* within 1e-5 counts of a tie: either answer is right */
        }
        assert_int_equal(fx_rad_to_counts(&enc, q), (int32_t)floor(x));
    }
    /* counts -> rad -> counts is the identity over one turn (a count is 25 lsb) */
    for (int32_t c = -8192; c < 8192; ++c) {
        assert_int_equal(fx_rad_to_counts(&enc, fx_counts_to_rad(&enc, c)), c);
    }
    fx_encoder_t big;
    assert_int_equal(fx_encoder_init(&big, FX_ENCODER_CPR_MAX), ARMFW_OK);
    assert_int_equal(fx_rad_to_counts(&big, Q16_MAX), INT32_MAX);
    assert_int_equal(fx_rad_to_counts(&big, Q16_MIN), INT32_MIN);
}

static void test_encoder_init_rejects_bad_resolution(void **state)
{
    (void)state;
    fx_encoder_t enc = {.counts_per_rev = 77, .rad_per_count = 5};
    assert_int_equal(fx_encoder_init(&enc, FX_ENCODER_CPR_MIN - 1), ARMFW_E_CONFIG);
    assert_int_equal(fx_encoder_init(&enc, FX_ENCODER_CPR_MAX + 1), ARMFW_E_CONFIG);
    assert_int_equal(fx_encoder_init(&enc, -16384), ARMFW_E_CONFIG);
    assert_int_equal(enc.counts_per_rev, 77); /* untouched */
    assert_int_equal(fx_encoder_init(NULL, 16384), ARMFW_E_NULL);
}

static void test_isqrt64_is_the_floor_of_the_square_root(void **state)
{
    (void)state;
    assert_int_equal(fx_isqrt64(0), 0);
    assert_int_equal(fx_isqrt64(1), 1);
    assert_int_equal(fx_isqrt64(UINT64_MAX), UINT32_MAX);
    uint64_t rng = 10;
    for (int i = 0; i < N_RANDOM; ++i) {
        const uint64_t x = rng_next(&rng) >> (rng_next(&rng) & 63u);
        const uint64_t r = fx_isqrt64(x);
        assert_true(r * r <= x);
        assert_true((r + 1) * (r + 1) > x || r == UINT32_MAX);
    }
}

static void test_tick_period_conversion_is_rounded(void **state)
{
    (void)state;
    for (uint32_t us = FX_TICK_US_MIN; us <= FX_TICK_US_MAX; us += 37) {
        const double exact = us * 1e-6 * 4294967296.0;
        assert_true(fabs((double)fx_tick_uq32(us) - exact) <= 0.5);
    }
    assert_int_equal(fx_tick_uq32(1000), 4294967u);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_q16_add_sub_match_double_and_saturate),
        cmocka_unit_test(test_q16_mul_matches_double_within_half_lsb),
        cmocka_unit_test(test_q16_mul_saturates_at_format_edges),
        cmocka_unit_test(test_q16_mul_q30_matches_double_and_saturates),
        cmocka_unit_test(test_q16_div_matches_double_and_saturates),
        cmocka_unit_test(test_int_conversions_round_half_up_and_saturate),
        cmocka_unit_test(test_q32_conversions_round_and_saturate),
        cmocka_unit_test(test_compile_time_constants_are_correctly_rounded),
        cmocka_unit_test(test_sin_cos_max_error_is_below_documented_bound),
        cmocka_unit_test(test_sin_cos_exact_at_zero_and_bounded_by_one),
        cmocka_unit_test(test_wrap_pi_lands_in_range_and_keeps_the_angle),
        cmocka_unit_test(test_counts_to_rad_matches_double),
        cmocka_unit_test(test_rad_to_counts_follows_the_wire_convention),
        cmocka_unit_test(test_encoder_init_rejects_bad_resolution),
        cmocka_unit_test(test_isqrt64_is_the_floor_of_the_square_root),
        cmocka_unit_test(test_tick_period_conversion_is_rounded),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
