/**
 * @file gain_schedule.h
 * @brief PID gains scheduled on the arm's pose (sigma, eta): const tables,
 *        bilinear interpolation in fixed point, clamped at the edges.
 *
 * The dynamics of the arm depend on sigma and eta only (alpha does not
 * change them), so the thesis (ch. 5) tunes one gain set per joint for each
 * cell of a (sigma, eta) grid and looks gains up from tables.  Here a table
 * holds the gains at the grid's BREAKPOINTS; between them the gains are
 * interpolated bilinearly.
 *
 * Table format (what a generator writes; see firmware/src/gain_table_default.c):
 *
 *     static const gain_point_t my_points[N_SIGMA * N_ETA] = {
 *         // row-major: point (i_sigma, i_eta) is my_points[i_sigma * N_ETA + i_eta]
 *         {{{kp, ki, kd}, {kp, ki, kd}, {kp, ki, kd}}},   // joints alpha, sigma, eta
 *         ...
 *     };
 *     const gain_table_t my_table = {
 *         .n_sigma = N_SIGMA, .n_eta = N_ETA,
 *         .sigma0 = ..., .sigma_step = ..., .eta0 = ..., .eta_step = ...,
 *         .points = my_points,
 *     };
 *
 * All values are Q16.16 integers (a generator writes plain integers, or
 * Q16_CONST()/Q16_DEG() of constants).  Breakpoint i of an axis is exactly
 * origin + i * step in Q16.16 radians (e.g. Q16_DEG(-40) + i * Q16_DEG(20)),
 * so a lookup at that value returns the table entry bit for bit.
 *
 * Interpolation: for an axis value x the cell index and fraction are
 * i = floor((x - origin) / step) and f = (x - origin - i step) / step in
 * Q0.16 (0..65536, computed without division from a precomputed reciprocal,
 * |error| <= 0.85 / 65536 for steps up to 1 rad); outside
 * [origin, origin + (n-1) step] x is clamped to the nearest end.  The gains
 * are lerped along eta, then along sigma, each lerp rounded to nearest: a
 * result is within 1.5 lsb + 2 * spread / 65536 of the exact bilinear value
 * (spread = largest minus smallest gain of the cell's four corners), exact
 * at breakpoints, and within 1 lsb of the corners' mean at a cell's centre.
 */
#ifndef ARMFW_GAIN_SCHEDULE_H
#define ARMFW_GAIN_SCHEDULE_H

#include <stdint.h>

#include "armfw/arm_params.h"
#include "armfw/fixed.h"
#include "armfw/pid.h"

#ifdef __cplusplus
extern "C" {
#endif

/** Breakpoints per axis: at least 2 (one cell), at most this many. */
#define GAIN_TABLE_MAX_BREAKPOINTS 1024u

/** Gains of all joints at one breakpoint. */
typedef struct {
    pid_gains_t joint[ARM_NUM_JOINTS]; /**< alpha, sigma, eta */
} gain_point_t;

/** A gain table over the (sigma, eta) grid.  Lives in flash (const). */
typedef struct {
    uint16_t n_sigma;           /**< breakpoints along sigma, [2, GAIN_TABLE_MAX_BREAKPOINTS] */
    uint16_t n_eta;             /**< breakpoints along eta, [2, GAIN_TABLE_MAX_BREAKPOINTS] */
    q16_t sigma0;               /**< first sigma breakpoint, Q16.16 rad */
    q16_t sigma_step;           /**< sigma spacing, Q16.16 rad, >= 2 lsb */
    q16_t eta0;                 /**< first eta breakpoint, Q16.16 rad */
    q16_t eta_step;             /**< eta spacing, Q16.16 rad, >= 2 lsb */
    const gain_point_t *points; /**< n_sigma * n_eta points, row-major (sigma major) */
} gain_table_t;

/**
 * The default table: 20-degree breakpoints over sigma [-40, 180] and
 * eta [-180, 140] deg (12 x 17 breakpoints, 11 x 16 cells), conservative
 * uniform gains (justified in gain_table_default.c).
 */
extern const gain_table_t gain_table_default;

/**
 * Validate a table.
 * @retval ARMFW_OK           usable
 * @retval ARMFW_E_NULL       @p t or t->points is NULL
 * @retval ARMFW_E_GAIN_TABLE a dimension is outside [2, GAIN_TABLE_MAX_BREAKPOINTS],
 *                            a step is < 2 lsb, or the last breakpoint is not
 *                            representable in Q16.16
 * @retval ARMFW_E_GAIN_VALUE a gain is negative or above PID_*_MAX (pid_gains_check())
 */
int gain_table_validate(const gain_table_t *t);

/** A lookup bound to one table (caches the reciprocal of each step). */
typedef struct {
    const gain_table_t *table;
    uint32_t sigma_inv; /* ceil(2^32 / sigma_step) */
    uint32_t eta_inv;   /* ceil(2^32 / eta_step) */
} gain_schedule_t;

/**
 * Bind @p gs to table @p t after validating it; on failure @p gs is unchanged.
 * @return the code of gain_table_validate(), or ARMFW_E_NULL if @p gs is NULL.
 */
int gain_schedule_init(gain_schedule_t *gs, const gain_table_t *t);

/**
 * Gains of all joints at pose (sigma, eta), Q16.16 rad in, Q16.16 gains out,
 * bilinear in the cell, clamped outside the table.  Never fails.
 */
void gain_schedule_lookup(const gain_schedule_t *gs, q16_t sigma, q16_t eta,
                          pid_gains_t out[ARM_NUM_JOINTS]);

#ifdef __cplusplus
}
#endif

#endif /* ARMFW_GAIN_SCHEDULE_H */
