/* Helpers shared by the firmware unit tests: a seeded RNG and conversions
 * between the firmware's fixed-point formats and double. */
#ifndef FW_TEST_UTIL_H
#define FW_TEST_UTIL_H

#include <math.h>
#include <stdint.h>

#include "armfw/fixed.h"
#include "armfw/tracker.h"

#define TEST_PI 3.14159265358979323846
#define DEG (TEST_PI / 180.0)

/* splitmix64: small, deterministic, explicitly seeded. */
static inline uint64_t rng_next(uint64_t *s)
{
    uint64_t z = (*s += UINT64_C(0x9E3779B97F4A7C15));
    z = (z ^ (z >> 30)) * UINT64_C(0xBF58476D1CE4E5B9);
    z = (z ^ (z >> 27)) * UINT64_C(0x94D049BB133111EB);
    return z ^ (z >> 31);
}

/* Uniform in [lo, hi). */
static inline double rng_uniform(uint64_t *s, double lo, double hi)
{
    return lo + (hi - lo) * ((double)(rng_next(s) >> 11) * (1.0 / 9007199254740992.0));
}

/* Any int32 with a random bit length (1..32), so small and large magnitudes
 * are equally represented. */
static inline int32_t rng_i32_wide(uint64_t *s)
{
    const uint64_t r = rng_next(s);
    const unsigned bits = 1u + (unsigned)(r & 31u);
    const int64_t mag = (int64_t)((r >> 8) & ((UINT64_C(1) << (bits - 1)) - 1u));
    int64_t v = (r & 32u) ? -mag - 1 : mag;
    return (int32_t)v;
}

static inline double q16_d(q16_t x) { return (double)x / 65536.0; }
static inline double q30_d(q30_t x) { return (double)x / 1073741824.0; }
static inline q16_t d_q16(double x) { return (q16_t)llround(x * 65536.0); }

/* A pose (alpha, sigma, eta) given in degrees, in Q16.16 rad. */
static inline void pose_deg(q16_t out[3], double a, double s, double e)
{
    out[0] = d_q16(a * DEG);
    out[1] = d_q16(s * DEG);
    out[2] = d_q16(e * DEG);
}

/* A plan with a 0.5 deg tolerance, the widest tube (TRACKER_TOL_MAX, so
 * that only tests about the tube see it act) and the same limits (rad/s,
 * rad/s^2) on every joint. */
static inline tracker_plan_t plan_with_limits(int32_t id, int shaping, const q16_t *wp, uint32_t n,
                                              double v, double a)
{
    tracker_plan_t p = {.plan_id = id, .shaping = shaping, .tolerance = Q16_DEG(0.5),
                        .count = n, .waypoints = wp};
    for (int j = 0; j < 3; ++j) {
        p.tube[j] = TRACKER_TOL_MAX;
        p.max_velocity[j] = d_q16(v);
        p.max_accel[j] = d_q16(a);
    }
    return p;
}

#endif
