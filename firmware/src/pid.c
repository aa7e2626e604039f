/* Per-joint PID: derivative on measurement, bumpless integrator, anti-windup.
 * Contract and formats in armfw/pid.h. */
#include "armfw/pid.h"

#include "armfw/status.h"

int pid_init(pid_state_t *p, const pid_cfg_t *cfg)
{
    if (p == 0 || cfg == 0) {
        return ARMFW_E_NULL;
    }
    if (cfg->tick_us < FX_TICK_US_MIN || cfg->tick_us > FX_TICK_US_MAX ||
        cfg->d_filter_tau_us > PID_D_TAU_US_MAX || cfg->out_limit <= 0 ||
        cfg->out_limit > Q16_CONST(32767.0) || cfg->i_limit < 0 ||
        cfg->i_limit > cfg->out_limit) {
        return ARMFW_E_CONFIG;
    }
    const uint32_t tick = cfg->tick_us;
    pid_state_t s = {0};
    s.dt = fx_tick_uq32(tick);
    s.inv_dt = fx_tick_rate_q16(tick);
    /* Backward-Euler first-order filter 1/(tau s + 1): beta = dt/(tau + dt);
     * tau = 0 passes the raw difference quotient through. */
    const uint32_t den = cfg->d_filter_tau_us + tick;
    s.beta = (q30_t)((((uint64_t)tick << 30) + den / 2) / den);
    s.out_limit = cfg->out_limit;
    s.out_limit32 = q32_from_q16(cfg->out_limit);
    s.i_limit = q32_from_q16(cfg->i_limit);
    *p = s;
    return ARMFW_OK;
}

void pid_reset(pid_state_t *p)
{
    p->integ = 0;
    p->vel_f = 0;
    p->meas_prev = 0;
    p->out = 0;
    p->primed = 0;
}

static q16_t clamp_gain(q16_t g, q16_t max) { return g < 0 ? 0 : g > max ? max : g; }

void pid_set_gains(pid_state_t *p, const pid_gains_t *g)
{
    p->g.kp = clamp_gain(g->kp, PID_KP_MAX);
    p->g.ki = clamp_gain(g->ki, PID_KI_MAX);
    p->g.kd = clamp_gain(g->kd, PID_KD_MAX);
}

int pid_gains_check(const pid_gains_t *g)
{
    if (g == 0) {
        return ARMFW_E_NULL;
    }
    if (g->kp < 0 || g->kp > PID_KP_MAX || g->ki < 0 || g->ki > PID_KI_MAX || g->kd < 0 ||
        g->kd > PID_KD_MAX) {
        return ARMFW_E_GAIN_VALUE;
    }
    return ARMFW_OK;
}

q16_t pid_step(pid_state_t *p, q16_t err, q16_t meas, q16_t ff)
{
    if (!p->primed) {
        p->meas_prev = meas;
        p->primed = 1;
    }
    /* Derivative of the measurement, not of the error: no kick when the
     * reference steps.  Wrapping the per-tick difference keeps a circular
     * joint's +/-pi crossing from looking like a 2 pi jump. */
    const q16_t dmeas = fx_wrap_pi(q16_sub(meas, p->meas_prev));
    p->meas_prev = meas;
    /* |dmeas| <= pi (2^17.7) and inv_dt <= 2^30.3: product < 2^48. */
    const q16_t vel_raw = q16_sat(((int64_t)dmeas * p->inv_dt + (INT64_C(1) << 15)) >> 16);
    p->vel_f = q16_sat(p->vel_f + ((((int64_t)vel_raw - p->vel_f) * p->beta + (INT64_C(1) << 29)) >> 30));

    /* Terms in Q32.32 V.  Bounds with the gain maxima: |P| < 2^58,
     * |D| < 2^55, |ff| < 2^47, |I| <= 2^47: the sum cannot overflow. */
    const int64_t p_term = (int64_t)p->g.kp * err;
    const int64_t d_term = -(int64_t)p->g.kd * p->vel_f;
    const int64_t base = p_term + d_term + q32_from_q16(ff);

    /* Ki*dt per tick in Q32.32 V/rad (< 2^39.4); times the clamped error
     * (< 2^20 in Q16) stays below 2^60 before the shift back to Q32.32. */
    const q16_t e_int = q16_clamp(err, -PID_INT_ERR_MAX, PID_INT_ERR_MAX);
    const int64_t ki_dt = ((int64_t)p->g.ki * p->dt + (INT64_C(1) << 15)) >> 16;
    const int64_t inc = (ki_dt * e_int + (INT64_C(1) << 15)) >> 16;

    /* Conditional integration: if the output is already beyond a limit,
     * integrate only in the direction that brings it back. */
    const int64_t pre = base + p->integ;
    const int push_up = pre >= p->out_limit32 && inc > 0;
    const int push_down = pre <= -p->out_limit32 && inc < 0;
    if (!push_up && !push_down) {
        int64_t i = p->integ + inc;
        i = i > p->i_limit ? p->i_limit : i < -p->i_limit ? -p->i_limit : i;
        p->integ = i;
    }

    int64_t u = base + p->integ;
    u = u > p->out_limit32 ? p->out_limit32 : u < -p->out_limit32 ? -p->out_limit32 : u;
    p->out = q16_from_q32(u);
    return p->out;
}

q16_t pid_integrator(const pid_state_t *p) { return q16_from_q32(p->integ); }
