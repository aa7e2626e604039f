/**
 * @file fixed.h
 * @brief Fixed-point formats and saturating arithmetic of the firmware core.
 *
 * The firmware core has no floating point at all (it is compiled with
 * -mgeneral-regs-only).  Every quantity is an integer in one of the formats
 * below.  Qm.n means m integer bits (sign included) and n fractional bits:
 * value = raw / 2^n.
 *
 * | type     | storage  | format | range                         | lsb          | used for |
 * |----------|----------|--------|-------------------------------|--------------|----------|
 * | q16_t    | int32_t  | Q16.16 | [-32768, 32768 - 2^-16]       | 1.53e-5      | angles (rad), volts, gains, torques: the public unit |
 * | q30_t    | int32_t  | Q2.30  | [-2, 2 - 2^-30]               | 9.31e-10     | sin/cos results, unit-range coefficients |
 * | uq32_t   | uint32_t | UQ0.32 | [0, 1 - 2^-32]                | 2.33e-10     | tick period in s, filter coefficients |
 * | q32_t    | int64_t  | Q32.32 | [-2^31, 2^31 - 2^-32]         | 2.33e-10     | integrator and reference states (no dead band) |
 * | q48_t    | int64_t  | Q16.48 | [-32768, 32768 - 2^-48]       | 3.55e-15     | per-tick velocity/acceleration of a profile |
 * | q60_t    | int64_t  | Q4.60  | [-8, 8 - 2^-60]               | 8.67e-19     | path parameter of a profile, in [0, 1] |
 * | bam32_t  | uint32_t | turns  | [0, 1) turn, modulo 2^32      | 1.46e-9 rad  | binary angle inside sin/cos |
 *
 * Rules every function here follows (and states):
 * - intermediates are int64_t; the result is saturated ONCE at the end to
 *   the output format (never wraps);
 * - rounding is to nearest, ties towards +infinity (floor(x + 1/2)) unless
 *   stated otherwise;
 * - right shifts of negative values are arithmetic (checked at compile time
 *   below; true of GCC, Clang, IAR and Arm Compiler on every supported core).
 *
 * Constants: write Q16_CONST(1.75) etc.  The argument is a compile-time
 * constant expression that the compiler folds into an integer; no floating
 * point instruction is ever emitted (the -mgeneral-regs-only build proves it).
 */
#ifndef ARMFW_FIXED_H
#define ARMFW_FIXED_H

#include <stdint.h>

#ifdef __cplusplus
extern "C" {
#endif

/* ---- formats ------------------------------------------------------------ */

typedef int32_t q16_t;   /**< Q16.16: [-32768, 32768 - 2^-16], lsb 2^-16 */
typedef int32_t q30_t;   /**< Q2.30: [-2, 2 - 2^-30], lsb 2^-30 */
typedef uint32_t uq32_t; /**< UQ0.32 unsigned: [0, 1 - 2^-32], lsb 2^-32 */
typedef int64_t q32_t;   /**< Q32.32: [-2^31, 2^31 - 2^-32], lsb 2^-32 */
typedef int64_t q48_t;   /**< Q16.48: [-32768, 32768 - 2^-48], lsb 2^-48 */
typedef int64_t q60_t;   /**< Q4.60: [-8, 8 - 2^-60], lsb 2^-60 */
typedef uint32_t bam32_t; /**< binary angle: 2^32 = one full turn (wraps naturally) */

#define Q16_ONE ((q16_t)0x00010000)      /**< 1.0 in Q16.16 */
#define Q16_HALF ((q16_t)0x00008000)     /**< 0.5 in Q16.16 */
#define Q16_MAX ((q16_t)INT32_MAX)       /**< largest Q16.16 value, 32768 - 2^-16 */
#define Q16_MIN ((q16_t)INT32_MIN)       /**< smallest Q16.16 value, -32768 */
#define Q30_ONE ((q30_t)0x40000000)      /**< 1.0 in Q2.30 */
#define Q32_ONE ((q32_t)INT64_C(0x100000000)) /**< 1.0 in Q32.32 */
#define Q60_ONE ((q60_t)(INT64_C(1) << 60))   /**< 1.0 in Q4.60 */

/** pi as a literal, for compile-time conversions only (never a runtime value). */
#define FX_PI_LITERAL 3.14159265358979323846

/** round(pi * 2^16) = 205887 (error 0.42 lsb). */
#define FX_PI_Q16 ((q16_t)205887)
/** round(pi/2 * 2^16). */
#define FX_HALF_PI_Q16 ((q16_t)102944)
/** round(2 pi * 2^16) = 411775 (error 0.17 lsb): the period used by fx_wrap_pi(). */
#define FX_TWO_PI_Q16 ((q16_t)411775)
/** round(2 pi * 2^32), 2 pi in Q32.32. */
#define FX_TWO_PI_Q32 ((q32_t)INT64_C(26986075409))

/**
 * Compile-time conversion of a constant expression @p x to Q16.16, rounded to
 * nearest (ties away from zero).  @p x must lie inside the Q16.16 range; the
 * compiler folds the expression, so no floating-point code is generated.
 */
#define Q16_CONST(x) ((q16_t)((x) * 65536.0 + ((x) >= 0 ? 0.5 : -0.5)))
/** Compile-time conversion to Q2.30 (|x| < 2). */
#define Q30_CONST(x) ((q30_t)((x) * 1073741824.0 + ((x) >= 0 ? 0.5 : -0.5)))
/** Compile-time conversion to Q32.32 (|x| < 2^31). */
#define Q32_CONST(x) ((q32_t)((x) * 4294967296.0 + ((x) >= 0 ? 0.5 : -0.5)))
/** Compile-time conversion of degrees to Q16.16 radians. */
#define Q16_DEG(deg) Q16_CONST((deg) * (FX_PI_LITERAL / 180.0))

/** Compile-time check, spelled for C11 and for C++ (which includes these headers). */
#ifdef __cplusplus
#define ARMFW_STATIC_ASSERT(cond, msg) static_assert(cond, msg)
#else
#define ARMFW_STATIC_ASSERT(cond, msg) _Static_assert(cond, msg)
#endif

/* Arithmetic right shift of negative values is implementation-defined in
 * C11; the whole core relies on it being arithmetic (floor division). */
ARMFW_STATIC_ASSERT((-1 >> 1) == -1, "arithmetic right shift of int required");
ARMFW_STATIC_ASSERT((INT64_C(-1) >> 1) == INT64_C(-1), "arithmetic right shift of int64_t required");

/* ---- saturating Q16.16 arithmetic (inline: used on every tick) ---------- */

/** Saturate an int64 to the int32/Q16.16 range.  Input and output have the same scale. */
static inline q16_t q16_sat(int64_t x)
{
    return x > INT32_MAX ? (q16_t)INT32_MAX : x < INT32_MIN ? (q16_t)INT32_MIN : (q16_t)x;
}

/** Q16.16 + Q16.16 -> Q16.16, saturating at Q16_MIN/Q16_MAX. Exact otherwise. */
static inline q16_t q16_add(q16_t a, q16_t b) { return q16_sat((int64_t)a + b); }

/** Q16.16 - Q16.16 -> Q16.16, saturating. Exact otherwise. */
static inline q16_t q16_sub(q16_t a, q16_t b) { return q16_sat((int64_t)a - b); }

/** -a, saturating (-Q16_MIN gives Q16_MAX). */
static inline q16_t q16_neg(q16_t a) { return q16_sat(-(int64_t)a); }

/** |a|, saturating (|Q16_MIN| gives Q16_MAX). */
static inline q16_t q16_abs(q16_t a) { return a < 0 ? q16_neg(a) : a; }

/** Clamp @p x to [lo, hi] (requires lo <= hi). */
static inline q16_t q16_clamp(q16_t x, q16_t lo, q16_t hi)
{
    return x < lo ? lo : x > hi ? hi : x;
}

/**
 * Q16.16 * Q16.16 -> Q16.16.  The 64-bit product is exact; it is rounded to
 * nearest (ties up) and saturated once.  Error <= 0.5 lsb inside the range.
 */
static inline q16_t q16_mul(q16_t a, q16_t b)
{
    return q16_sat(((int64_t)a * b + (INT64_C(1) << 15)) >> 16);
}

/**
 * Q16.16 * Q2.30 -> Q16.16 (e.g. an amplitude times a sine).  Rounded to
 * nearest, saturated once (only possible when |b| > 1).
 */
static inline q16_t q16_mul_q30(q16_t a, q30_t b)
{
    return q16_sat(((int64_t)a * b + (INT64_C(1) << 29)) >> 30);
}

/** int32 -> Q16.16, saturating outside [-32768, 32767]. */
static inline q16_t q16_from_int(int32_t i) { return q16_sat((int64_t)i * 65536); }

/** Q16.16 -> int32, rounded to nearest, ties up: floor(a + 1/2).  Never overflows. */
static inline int32_t q16_to_int(q16_t a)
{
    return (int32_t)(((int64_t)a + (INT64_C(1) << 15)) >> 16);
}

/** Q16.16 -> Q32.32, exact. */
static inline q32_t q32_from_q16(q16_t a) { return (q32_t)a * 65536; }

/** Q32.32 -> Q16.16, rounded to nearest (ties up), saturating. */
static inline q16_t q16_from_q32(q32_t x)
{
    /* x + 2^15 cannot overflow: |x| < 2^63 - 2^15 for every state we keep. */
    return q16_sat((x + (INT64_C(1) << 15)) >> 16);
}

/* ---- out-of-line functions (fixed.c) ------------------------------------ */

/**
 * Q16.16 / Q16.16 -> Q16.16, rounded to nearest (ties away from zero),
 * saturating.  Division by zero saturates by the sign of @p a
 * (Q16_MAX for a > 0, Q16_MIN for a < 0) and gives 0 for 0/0.
 * Uses one 64-bit division: keep it out of per-tick paths on small cores.
 */
q16_t q16_div(q16_t a, q16_t b);

/**
 * Maximum absolute error of fx_sin()/fx_cos() against the exact sine of the
 * input angle, in Q2.30 lsb: 5.0e-6 (the bound of linear interpolation over
 * a 1024-segment full wave, (2 pi/1024)^2 / 8 = 4.71e-6, plus rounding).
 */
#define FX_SINCOS_MAX_ERR_Q30 ((q30_t)5369)

/**
 * Sine of a Q16.16 angle in radians (any value; the period is the exact
 * 2 pi), result in Q2.30 within [-1, 1].  Quarter-wave table of 257 points
 * with linear interpolation; |error| <= ::FX_SINCOS_MAX_ERR_Q30 (5.0e-6).
 * sin(0) is exactly 0.  Never overflows.
 */
q30_t fx_sin(q16_t angle);

/** Cosine, same format and error as fx_sin(); cos(0) is exactly 1.0. */
q30_t fx_cos(q16_t angle);

/** Sine and cosine of one angle (one range reduction).  Both pointers required. */
void fx_sincos(q16_t angle, q30_t *sin_out, q30_t *cos_out);

/**
 * Wrap a Q16.16 angle to [-FX_PI_Q16, FX_TWO_PI_Q16 - FX_PI_Q16), i.e. to
 * [-pi, pi) within one lsb, by subtracting a multiple of FX_TWO_PI_Q16.
 * Exact integer arithmetic, defined for every input, never overflows; inputs
 * already in range are returned unchanged.
 */
q16_t fx_wrap_pi(q16_t angle);

/**
 * Integer square root: floor(sqrt(x)) for any x (bit-by-bit, no division).
 */
uint32_t fx_isqrt64(uint64_t x);

/** Allowed control tick periods, microseconds (20 kHz .. 50 Hz). */
#define FX_TICK_US_MIN 50u
#define FX_TICK_US_MAX 20000u

/**
 * Tick period @p tick_us (microseconds) -> seconds in UQ0.32, rounded to
 * nearest (1000 us -> 4294967, relative error 7e-8).  Requires
 * FX_TICK_US_MIN <= tick_us <= FX_TICK_US_MAX (callers validate).
 */
uq32_t fx_tick_uq32(uint32_t tick_us);

/**
 * Tick rate 1/T in Q16.16 Hz, rounded to nearest (1000 us -> exactly 1000 Hz).
 * Same precondition as fx_tick_uq32() (the result is then < 2^31).
 */
q16_t fx_tick_rate_q16(uint32_t tick_us);

/* ---- encoder counts <-> radians ------------------------------------------ */

/** Allowed encoder resolutions, counts per revolution. */
#define FX_ENCODER_CPR_MIN 16
#define FX_ENCODER_CPR_MAX (1 << 24)

/** Precomputed scale factors of one encoder (see fx_encoder_init()). */
typedef struct {
    int32_t counts_per_rev;  /**< N */
    int64_t rad_per_count;   /**< 2 pi / N in rad with 47 fraction bits (Q16.47) */
} fx_encoder_t;

/**
 * Prepare the conversions for an encoder with @p counts_per_rev counts per
 * revolution.
 * @retval ARMFW_OK         done
 * @retval ARMFW_E_NULL     @p enc is NULL
 * @retval ARMFW_E_CONFIG   counts_per_rev outside [FX_ENCODER_CPR_MIN, FX_ENCODER_CPR_MAX]
 */
int fx_encoder_init(fx_encoder_t *enc, int32_t counts_per_rev);

/**
 * Encoder counts -> Q16.16 radians, q = counts * 2 pi / N, rounded to nearest.
 * |error| <= 0.5 lsb + 1e-8 relative.  Saturates at Q16_MIN/Q16_MAX (more
 * than 5215 turns).  No wrapping is applied.
 */
q16_t fx_counts_to_rad(const fx_encoder_t *enc, int32_t counts);

/**
 * Q16.16 radians -> encoder counts, floor(q / (2 pi) * N + 1/2) (the wire
 * convention of sensor_t).  The product is formed to within N * 5e-10
 * counts (8e-6 at N = 16384), so only inputs that close to a tie can round
 * the other way.  Saturates at INT32_MIN/INT32_MAX (possible only when
 * N > 2^18).  No wrapping.
 */
int32_t fx_rad_to_counts(const fx_encoder_t *enc, q16_t rad);

#ifdef __cplusplus
}
#endif

#endif /* ARMFW_FIXED_H */
