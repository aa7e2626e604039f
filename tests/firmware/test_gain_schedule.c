/* Gain schedule: exact at breakpoints, means at midpoints, bilinear inside,
 * clamped outside, validation codes, other grid spacings. */
#include "armsil_test.h"

#include <math.h>
#include <string.h>

#include "armfw/gain_schedule.h"
#include "armfw/status.h"
#include "fw_test_util.h"

#define NS 12
#define NE 17

static gain_point_t g_points[NS * NE];

/* A table on the default grid with random, all-different gains. */
static gain_table_t random_table(uint64_t seed)
{
    uint64_t rng = seed;
    for (int k = 0; k < NS * NE; ++k) {
        for (int j = 0; j < ARM_NUM_JOINTS; ++j) {
            g_points[k].joint[j].kp = d_q16(rng_uniform(&rng, 10.0, 300.0));
            g_points[k].joint[j].ki = d_q16(rng_uniform(&rng, 0.0, 100.0));
            g_points[k].joint[j].kd = d_q16(rng_uniform(&rng, 1.0, 30.0));
        }
    }
    gain_table_t t = gain_table_default;
    t.points = g_points;
    return t;
}

static q16_t gain_of(const pid_gains_t *g, int which)
{
    return which == 0 ? g->kp : which == 1 ? g->ki : g->kd;
}

static void test_default_table_is_valid_and_spans_the_joint_ranges(void **state)
{
    (void)state;
    const gain_table_t *t = &gain_table_default;
    assert_int_equal(gain_table_validate(t), ARMFW_OK);
    assert_int_equal(t->n_sigma, 12);
    assert_int_equal(t->n_eta, 17);
    assert_true(fabs(q16_d(t->sigma0) - (-40.0 * DEG)) <= 0.5 / 65536);
    assert_true(fabs(q16_d(t->sigma_step) - 20.0 * DEG) <= 0.5 / 65536);
    assert_true(fabs(q16_d(t->eta0) - (-180.0 * DEG)) <= 0.5 / 65536);
    /* last breakpoints at 180 and 140 deg (11 and 16 rounded steps away) */
    assert_true(fabs(q16_d(t->sigma0 + 11 * t->sigma_step) - 180.0 * DEG) < 12.0 / 65536);
    assert_true(fabs(q16_d(t->eta0 + 16 * t->eta_step) - 140.0 * DEG) < 17.0 / 65536);
    gain_schedule_t gs;
    assert_int_equal(gain_schedule_init(&gs, t), ARMFW_OK);
    pid_gains_t g[ARM_NUM_JOINTS];
    gain_schedule_lookup(&gs, 0, 0, g);
    for (int j = 0; j < ARM_NUM_JOINTS; ++j) { /* within the documented design range */
        assert_true(q16_d(g[j].kp) >= 60.0 && q16_d(g[j].kp) <= 150.0);
        assert_true(q16_d(g[j].kd) >= 5.0 && q16_d(g[j].kd) <= 20.0);
        assert_true(g[j].ki > 0 && g[j].ki < g[j].kp);
    }
}

static void test_lookup_is_exact_at_every_breakpoint(void **state)
{
    (void)state;
    const gain_table_t t = random_table(21);
    gain_schedule_t gs;
    assert_int_equal(gain_schedule_init(&gs, &t), ARMFW_OK);
    for (int i = 0; i < NS; ++i) {
        for (int k = 0; k < NE; ++k) {
            pid_gains_t g[ARM_NUM_JOINTS];
            gain_schedule_lookup(&gs, t.sigma0 + i * t.sigma_step, t.eta0 + k * t.eta_step, g);
            assert_memory_equal(g, g_points[i * NE + k].joint, sizeof g);
        }
    }
}

static void test_lookup_at_cell_midpoints_is_the_mean_of_the_corners(void **state)
{
    (void)state;
    const gain_table_t t = random_table(22);
    gain_schedule_t gs;
    assert_int_equal(gain_schedule_init(&gs, &t), ARMFW_OK);
    assert_int_equal(t.sigma_step % 2, 0); /* the midpoint is representable */
    for (int i = 0; i + 1 < NS; ++i) {
        for (int k = 0; k + 1 < NE; ++k) {
            const q16_t s = t.sigma0 + i * t.sigma_step + t.sigma_step / 2;
            const q16_t e = t.eta0 + k * t.eta_step + t.eta_step / 2;
            pid_gains_t mid[ARM_NUM_JOINTS], edge[ARM_NUM_JOINTS];
            gain_schedule_lookup(&gs, s, e, mid);
            gain_schedule_lookup(&gs, s, t.eta0 + k * t.eta_step, edge);
            const gain_point_t *c00 = &g_points[i * NE + k], *c01 = c00 + 1;
            const gain_point_t *c10 = c00 + NE, *c11 = c10 + 1;
            for (int j = 0; j < ARM_NUM_JOINTS; ++j) {
                for (int w = 0; w < 3; ++w) {
                    const double mean4 = ((double)gain_of(&c00->joint[j], w) + gain_of(&c01->joint[j], w) +
                                          gain_of(&c10->joint[j], w) + gain_of(&c11->joint[j], w)) / 4.0;
                    const double mean2 =
                        ((double)gain_of(&c00->joint[j], w) + gain_of(&c10->joint[j], w)) / 2.0;
                    assert_true(fabs(gain_of(&mid[j], w) - mean4) <= 1.0);
                    assert_true(fabs(gain_of(&edge[j], w) - mean2) <= 0.5);
                }
            }
        }
    }
}

static void test_lookup_matches_double_bilinear_at_random_points(void **state)
{
    (void)state;
    const gain_table_t t = random_table(23);
    gain_schedule_t gs;
    assert_int_equal(gain_schedule_init(&gs, &t), ARMFW_OK);
    uint64_t rng = 24;
    for (int n = 0; n < 20000; ++n) {
        const q16_t s = d_q16(rng_uniform(&rng, -40.0 * DEG, 180.0 * DEG));
        const q16_t e = d_q16(rng_uniform(&rng, -180.0 * DEG, 140.0 * DEG));
        const double us = (double)(s - t.sigma0) / t.sigma_step;
        const double ue = (double)(e - t.eta0) / t.eta_step;
        int i = (int)floor(us), k = (int)floor(ue);
        i = i > NS - 2 ? NS - 2 : i;
        k = k > NE - 2 ? NE - 2 : k;
        const double fs = fmin(us - i, 1.0), fe = fmin(ue - k, 1.0);
        pid_gains_t g[ARM_NUM_JOINTS];
        gain_schedule_lookup(&gs, s, e, g);
        const gain_point_t *c00 = &g_points[i * NE + k], *c01 = c00 + 1;
        const gain_point_t *c10 = c00 + NE, *c11 = c10 + 1;
        for (int j = 0; j < ARM_NUM_JOINTS; ++j) {
            for (int w = 0; w < 3; ++w) {
                const double a = gain_of(&c00->joint[j], w), b = gain_of(&c01->joint[j], w);
                const double c = gain_of(&c10->joint[j], w), d = gain_of(&c11->joint[j], w);
                const double exact = (1 - fs) * ((1 - fe) * a + fe * b) + fs * ((1 - fe) * c + fe * d);
                /* Stated tolerance (gain_schedule.h): 1.5 lsb of rounding plus
                 * the Q0.16 weight resolution on both axes, 2/65536 of the
                 * spread across the cell. */
                const double spread = fmax(fmax(a, b), fmax(c, d)) - fmin(fmin(a, b), fmin(c, d));
                assert_true(fabs(gain_of(&g[j], w) - exact) <= 1.5 + 2.0 * spread / 65536.0);
            }
        }
    }
}

static void test_lookup_is_clamped_outside_the_table(void **state)
{
    (void)state;
    const gain_table_t t = random_table(25);
    gain_schedule_t gs;
    assert_int_equal(gain_schedule_init(&gs, &t), ARMFW_OK);
    const q16_t s_last = t.sigma0 + (NS - 1) * t.sigma_step;
    const q16_t e_last = t.eta0 + (NE - 1) * t.eta_step;
    const q16_t eta_in = t.eta0 + 3 * t.eta_step + 1234;
    pid_gains_t in[ARM_NUM_JOINTS], out[ARM_NUM_JOINTS];

    gain_schedule_lookup(&gs, t.sigma0, eta_in, in);
    gain_schedule_lookup(&gs, t.sigma0 - Q16_DEG(30), eta_in, out);
    assert_memory_equal(in, out, sizeof in);
    gain_schedule_lookup(&gs, Q16_MIN, eta_in, out);
    assert_memory_equal(in, out, sizeof in);

    gain_schedule_lookup(&gs, s_last, eta_in, in);
    gain_schedule_lookup(&gs, s_last + Q16_DEG(45), eta_in, out);
    assert_memory_equal(in, out, sizeof in);
    gain_schedule_lookup(&gs, Q16_MAX, eta_in, out);
    assert_memory_equal(in, out, sizeof in);

    gain_schedule_lookup(&gs, Q16_MAX, Q16_MAX, out);
    assert_memory_equal(out, g_points[NS * NE - 1].joint, sizeof out);
    gain_schedule_lookup(&gs, Q16_MIN, Q16_MIN, out);
    assert_memory_equal(out, g_points[0].joint, sizeof out);
    gain_schedule_lookup(&gs, Q16_MIN, e_last + 1, out);
    assert_memory_equal(out, g_points[NE - 1].joint, sizeof out);
}

static void test_validate_rejects_bad_tables_with_distinct_codes(void **state)
{
    (void)state;
    const gain_table_t good = random_table(26);
    assert_int_equal(gain_table_validate(&good), ARMFW_OK);
    assert_int_equal(gain_table_validate(NULL), ARMFW_E_NULL);
    gain_table_t t = good;
    t.points = NULL;
    assert_int_equal(gain_table_validate(&t), ARMFW_E_NULL);
    t = good;
    t.n_sigma = 1;
    assert_int_equal(gain_table_validate(&t), ARMFW_E_GAIN_TABLE);
    t = good;
    t.n_eta = GAIN_TABLE_MAX_BREAKPOINTS + 1;
    assert_int_equal(gain_table_validate(&t), ARMFW_E_GAIN_TABLE);
    t = good;
    t.sigma_step = 0;
    assert_int_equal(gain_table_validate(&t), ARMFW_E_GAIN_TABLE);
    t = good;
    t.eta_step = -Q16_DEG(20);
    assert_int_equal(gain_table_validate(&t), ARMFW_E_GAIN_TABLE);
    t = good;
    t.eta_step = 1;
    assert_int_equal(gain_table_validate(&t), ARMFW_E_GAIN_TABLE);
    t = good;
    t.sigma0 = Q16_MAX - 5 * t.sigma_step; /* last breakpoint beyond Q16.16 */
    assert_int_equal(gain_table_validate(&t), ARMFW_E_GAIN_TABLE);

    g_points[77].joint[1].kp = -1;
    assert_int_equal(gain_table_validate(&good), ARMFW_E_GAIN_VALUE);
    g_points[77].joint[1].kp = Q16_CONST(100.0);
    g_points[NS * NE - 1].joint[2].kd = PID_KD_MAX + 1;
    assert_int_equal(gain_table_validate(&good), ARMFW_E_GAIN_VALUE);
    g_points[NS * NE - 1].joint[2].kd = PID_KD_MAX;
    assert_int_equal(gain_table_validate(&good), ARMFW_OK);
}

static void test_schedule_init_refuses_a_bad_table_and_keeps_the_old_one(void **state)
{
    (void)state;
    gain_schedule_t gs;
    assert_int_equal(gain_schedule_init(&gs, &gain_table_default), ARMFW_OK);
    gain_schedule_t before;
    memcpy(&before, &gs, sizeof gs);
    gain_table_t bad = gain_table_default;
    bad.n_eta = 0;
    assert_int_equal(gain_schedule_init(&gs, &bad), ARMFW_E_GAIN_TABLE);
    assert_int_equal(gain_schedule_init(&gs, NULL), ARMFW_E_NULL);
    assert_memory_equal(&gs, &before, sizeof gs);
    assert_int_equal(gain_schedule_init(NULL, &gain_table_default), ARMFW_E_NULL);
}

/* A generator may pick any spacing: a 10-degree table over a different
 * span whose gains are linear in the angles, which bilinear interpolation
 * must reproduce everywhere. */
static void test_a_table_of_another_spacing_is_read_from_its_header(void **state)
{
    (void)state;
    enum { N_S = 23, N_E = 33 };
    static gain_point_t pts[N_S * N_E];
    gain_table_t t = {.n_sigma = N_S, .n_eta = N_E,
                      .sigma0 = Q16_DEG(-40), .sigma_step = Q16_DEG(10),
                      .eta0 = Q16_DEG(-180), .eta_step = Q16_DEG(10), .points = pts};
    for (int i = 0; i < N_S; ++i) {
        for (int k = 0; k < N_E; ++k) {
            for (int j = 0; j < ARM_NUM_JOINTS; ++j) {
                pts[i * N_E + k].joint[j].kp = (q16_t)(Q16_CONST(100.0) + 40000 * i - 20000 * k + j);
                pts[i * N_E + k].joint[j].ki = (q16_t)(Q16_CONST(10.0) + 1000 * k);
                pts[i * N_E + k].joint[j].kd = (q16_t)(Q16_CONST(8.0) + 500 * i);
            }
        }
    }
    gain_schedule_t gs;
    assert_int_equal(gain_schedule_init(&gs, &t), ARMFW_OK);
    uint64_t rng = 27;
    for (int n = 0; n < 5000; ++n) {
        const q16_t s = t.sigma0 + (q16_t)(rng_next(&rng) % (uint64_t)((N_S - 1) * t.sigma_step));
        const q16_t e = t.eta0 + (q16_t)(rng_next(&rng) % (uint64_t)((N_E - 1) * t.eta_step));
        const double us = (double)(s - t.sigma0) / t.sigma_step;
        const double ue = (double)(e - t.eta0) / t.eta_step;
        pid_gains_t g[ARM_NUM_JOINTS];
        gain_schedule_lookup(&gs, s, e, g);
        /* tolerance: 1.5 lsb + weight resolution (2/65536 of a cell's spread) */
        assert_true(fabs(g[2].kp - (Q16_CONST(100.0) + 40000 * us - 20000 * ue + 2)) <= 3.0);
        assert_true(fabs(g[0].ki - (Q16_CONST(10.0) + 1000 * ue)) <= 2.0);
        assert_true(fabs(g[1].kd - (Q16_CONST(8.0) + 500 * us)) <= 2.0);
    }
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_default_table_is_valid_and_spans_the_joint_ranges),
        cmocka_unit_test(test_lookup_is_exact_at_every_breakpoint),
        cmocka_unit_test(test_lookup_at_cell_midpoints_is_the_mean_of_the_corners),
        cmocka_unit_test(test_lookup_matches_double_bilinear_at_random_points),
        cmocka_unit_test(test_lookup_is_clamped_outside_the_table),
        cmocka_unit_test(test_validate_rejects_bad_tables_with_distinct_codes),
        cmocka_unit_test(test_schedule_init_refuses_a_bad_table_and_keeps_the_old_one),
        cmocka_unit_test(test_a_table_of_another_spacing_is_read_from_its_header),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
