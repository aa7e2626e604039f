/* Gain-schedule lookup: validation and bilinear interpolation.
 * Table format and rounding contract in armfw/gain_schedule.h. */
#include "armfw/gain_schedule.h"

#include "armfw/status.h"

static int axis_ok(uint16_t n, q16_t origin, q16_t step)
{
    if (n < 2u || n > GAIN_TABLE_MAX_BREAKPOINTS || step < 2) {
        return 0;
    }
    /* The last breakpoint must be a Q16.16 value; then every offset inside
     * the table is < 2^32 and fits the uint32 arithmetic of locate(). */
    return (int64_t)origin + (int64_t)(n - 1u) * step <= INT32_MAX;
}

int gain_table_validate(const gain_table_t *t)
{
    if (t == 0 || t->points == 0) {
        return ARMFW_E_NULL;
    }
    if (!axis_ok(t->n_sigma, t->sigma0, t->sigma_step) ||
        !axis_ok(t->n_eta, t->eta0, t->eta_step)) {
        return ARMFW_E_GAIN_TABLE;
    }
    const uint32_t n = (uint32_t)t->n_sigma * t->n_eta;
    for (uint32_t k = 0; k < n; ++k) {
        for (int j = 0; j < ARM_NUM_JOINTS; ++j) {
            if (pid_gains_check(&t->points[k].joint[j]) != ARMFW_OK) {
                return ARMFW_E_GAIN_VALUE;
            }
        }
    }
    return ARMFW_OK;
}

/* ceil(2^32 / step); step >= 2 keeps it <= 2^31.  Rounding up makes the
 * fraction at an exact half step come out as exactly 0x8000 and never lets
 * the index estimate fall short (see locate()). */
static uint32_t reciprocal(q16_t step)
{
    return (uint32_t)(((UINT64_C(1) << 32) + (uint64_t)step - 1u) / (uint64_t)step);
}

int gain_schedule_init(gain_schedule_t *gs, const gain_table_t *t)
{
    if (gs == 0) {
        return ARMFW_E_NULL;
    }
    const int rc = gain_table_validate(t);
    if (rc != ARMFW_OK) {
        return rc;
    }
    gs->table = t;
    gs->sigma_inv = reciprocal(t->sigma_step);
    gs->eta_inv = reciprocal(t->eta_step);
    return ARMFW_OK;
}

typedef struct {
    uint32_t index; /* cell, 0..n-2 */
    uint32_t frac;  /* Q0.16 weight of breakpoint index+1, 0..65536 */
} cell_pos_t;

static cell_pos_t locate(q16_t x, q16_t origin, q16_t step, uint32_t inv, uint16_t n)
{
    const int64_t off = (int64_t)x - origin;
    const int64_t span = (int64_t)(n - 1u) * step;
    cell_pos_t c = {0u, 0u};
    if (off <= 0) {
        return c; /* clamped below the table: first breakpoint */
    }
    if (off >= span) {
        c.index = n - 2u; /* clamped above: last breakpoint exactly */
        c.frac = 65536u;
        return c;
    }
    /* Index without a divide: with inv rounded up the estimate is the true
     * floor(off/step) or one more (error < off/2^32 < 1), so one correction
     * makes it exact and the remainder exact. */
    const uint32_t u = (uint32_t)off;
    uint32_t i = (uint32_t)(((uint64_t)u * inv) >> 32);
    int64_t rem = (int64_t)u - (int64_t)i * step;
    if (rem < 0) {
        --i;
        rem += step;
    }
    /* Rounded weight: |error| <= 0.5 + step/2^16 units of 2^-16; an exact
     * half step still gives exactly 0x8000. */
    uint32_t f = (uint32_t)(((uint64_t)rem * inv + (1u << 15)) >> 16);
    c.index = i;
    c.frac = f > 65536u ? 65536u : f; /* only reachable for steps > 1 rad */
    return c;
}

/* a + (b - a) f, f in Q0.16 (0..65536), rounded to nearest; exact at f = 0
 * and f = 65536, and always between a and b. */
static q16_t lerp(q16_t a, q16_t b, uint32_t f)
{
    return (q16_t)(a + ((((int64_t)b - a) * f + (1 << 15)) >> 16));
}

static q16_t bilerp(q16_t g00, q16_t g01, q16_t g10, q16_t g11, uint32_t fs, uint32_t fe)
{
    return lerp(lerp(g00, g01, fe), lerp(g10, g11, fe), fs);
}

void gain_schedule_lookup(const gain_schedule_t *gs, q16_t sigma, q16_t eta,
                          pid_gains_t out[ARM_NUM_JOINTS])
{
    const gain_table_t *t = gs->table;
    const cell_pos_t s = locate(sigma, t->sigma0, t->sigma_step, gs->sigma_inv, t->n_sigma);
    const cell_pos_t e = locate(eta, t->eta0, t->eta_step, gs->eta_inv, t->n_eta);
    const gain_point_t *p00 = &t->points[s.index * t->n_eta + e.index];
    const gain_point_t *p01 = p00 + 1;
    const gain_point_t *p10 = p00 + t->n_eta;
    const gain_point_t *p11 = p10 + 1;
    for (int j = 0; j < ARM_NUM_JOINTS; ++j) {
        out[j].kp = bilerp(p00->joint[j].kp, p01->joint[j].kp, p10->joint[j].kp,
                           p11->joint[j].kp, s.frac, e.frac);
        out[j].ki = bilerp(p00->joint[j].ki, p01->joint[j].ki, p10->joint[j].ki,
                           p11->joint[j].ki, s.frac, e.frac);
        out[j].kd = bilerp(p00->joint[j].kd, p01->joint[j].kd, p10->joint[j].kd,
                           p11->joint[j].kd, s.frac, e.frac);
    }
}
