/* The servo tick and its command interface.  Contract in armfw/servo.h. */
#include "armfw/servo.h"

#include "armfw/gravity.h"

/* Volts per rad/s of joint speed that the motor needs at constant speed:
 * back-EMF N kb plus the kinetic friction b converted at stall, b Ra/(N km). */
#define VEL_FF_V_PER_RAD_S                                                                 \
    (ARM_GEAR_RATIO * ARM_MOTOR_KB_VS_PER_RAD +                                            \
     ARM_FRICTION_KINETIC_NMS * ARM_MOTOR_RA_OHM / (ARM_GEAR_RATIO * ARM_MOTOR_KM_NM_PER_A))

/* Volts that hold the static friction s at rest: s Ra / (N km). */
#define STATIC_FRICTION_V (ARM_FRICTION_STATIC_NM * ARM_MOTOR_RA_OHM / (ARM_GEAR_RATIO * ARM_MOTOR_KM_NM_PER_A))

/* round(65536 exp(-k/8)), k = 0..32: exp(-|qd|) of the friction model. */
static const uint16_t k_exp_neg_eighths[33] = {
    0xFFFF, 57835, 51039, 45042, 39750, 35079, 30957, 27319, 24109, 21276, 18776,
    16570,  14623, 12905, 11388, 10050, 8869,  7827,  6907,  6096,  5380,  4747,
    4190,   3697,  3263,  2879,  2541,  2243,  1979,  1746,  1541,  1360,  1200};

q16_t servo_friction_volts(q16_t err, q16_t vel)
{
    const uint32_t v = (uint32_t)(vel < 0 ? -(int64_t)vel : vel);
    if (v >= (4u << 16)) {
        return 0; /* exp(-4) = 2 %: no compensation beyond 4 rad/s */
    }
    /* index = |vel| * 8 (>> 13), fraction 13 bits; the table's first entry
     * is 1 - 2^-16 so that it fits 16 bits. */
    const uint32_t i = v >> 13;
    const int32_t a = k_exp_neg_eighths[i];
    const int32_t b = k_exp_neg_eighths[i + 1u];
    const int64_t w = a + (((b - a) * (int32_t)(v & 0x1FFFu)) >> 13);
    /* Direction, Q16.16 in [-1, 1]: that of the reference's motion, blended
     * over [0, 1 / SERVO_FRICTION_MOVING_INV] rad/s with that of the error
     * (clamped to the band) for a reference at rest.  |vel| * MOVING_INV
     * < 2^16 in the blend; each part is < 2^17. */
    int64_t dir;
    if (v >= Q16_ONE / SERVO_FRICTION_MOVING_INV) {
        dir = vel < 0 ? -Q16_ONE : Q16_ONE;
    } else {
        const int64_t moving = (int64_t)v * SERVO_FRICTION_MOVING_INV;
        const int64_t e = q16_clamp(err, -SERVO_FRICTION_BAND, SERVO_FRICTION_BAND);
        dir = (vel < 0 ? -moving : moving) + ((e * (Q16_ONE - moving)) >> SERVO_FRICTION_BAND_SHIFT);
    }
    /* V_s (< 2^17) times dir (<= 2^16) < 2^33, times w (< 2^16) < 2^49. */
    return (q16_t)(((((int64_t)Q16_CONST(STATIC_FRICTION_V) * dir) >> 16) * w) >> 16);
}

static int32_t sat_add1(int32_t c) { return c < INT32_MAX ? c + 1 : c; }

static int16_t sat_i16(uint32_t v) { return v > (uint32_t)INT16_MAX ? INT16_MAX : (int16_t)v; }

void servo_default_cfg(servo_cfg_t *cfg)
{
    cfg->tick_us = 1000000u / ARM_TICK_HZ;
    cfg->counts_per_rev = ARM_ENCODER_COUNTS_PER_REV;
    cfg->gain_table = &gain_table_default;
    cfg->gravity_ff = 1;
    cfg->velocity_ff = 1;
    cfg->friction_ff = 1;
    /* 1 ms, not more: with 2 ms the filter's lag, the motors' 2.9 ms
     * electrical lag and the tick together turn the derivative term into a
     * 50-60 Hz sigma/eta limit cycle at straight-arm poses (eta near 0) with
     * the tuned gains (docs/firmware.md, "Derivative filter"). */
    cfg->d_filter_tau_us = 1000u;
    cfg->supply_v = Q16_CONST(ARM_SUPPLY_V);
    cfg->integrator_limit_v = Q16_CONST(20.0);
}

int servo_init(servo_t *s, const servo_cfg_t *cfg)
{
    if (s == 0 || cfg == 0) {
        return ARMFW_E_NULL;
    }
    /* Validate everything into small locals first so that a refused
     * configuration leaves *s untouched. */
    fx_encoder_t enc;
    int rc = fx_encoder_init(&enc, cfg->counts_per_rev);
    if (rc != ARMFW_OK) {
        return rc;
    }
    gain_schedule_t sched;
    rc = gain_schedule_init(&sched, cfg->gain_table != 0 ? cfg->gain_table : &gain_table_default);
    if (rc != ARMFW_OK) {
        return rc;
    }
    const pid_cfg_t pc = {
        .tick_us = cfg->tick_us,
        .d_filter_tau_us = cfg->d_filter_tau_us,
        .out_limit = cfg->supply_v,
        .i_limit = cfg->integrator_limit_v,
    };
    pid_state_t pid;
    rc = pid_init(&pid, &pc);
    if (rc != ARMFW_OK) {
        return rc;
    }
    if (cfg->gravity_ff > 1u || cfg->velocity_ff > 1u || cfg->friction_ff > 1u) {
        return ARMFW_E_CONFIG;
    }
    /* pid_init() accepted the tick, so tracker_init() cannot fail. */
    (void)tracker_init(&s->tracker, cfg->tick_us);
    s->enc = enc;
    s->sched = sched;
    for (int j = 0; j < ARM_NUM_JOINTS; ++j) {
        s->pid[j] = pid;
    }
    s->gravity_ff = cfg->gravity_ff;
    s->velocity_ff = cfg->velocity_ff;
    s->friction_ff = cfg->friction_ff;
    s->inv_dt = fx_tick_rate_q16(cfg->tick_us);
    servo_reset(s);
    return ARMFW_OK;
}

void servo_reset(servo_t *s)
{
    tracker_reset(&s->tracker);
    for (int j = 0; j < ARM_NUM_JOINTS; ++j) {
        pid_reset(&s->pid[j]);
        s->meas[j] = 0;
        s->ref[j] = 0;
        s->err[j] = 0;
        s->volts[j] = 0;
        s->gains[j] = pid_gains(&s->pid[j]);
    }
    for (int k = 0; k < ARMFW_STATUS_COUNT; ++k) {
        s->rejects[k] = 0;
    }
    s->have_meas = 0;
    s->fault_flags = 0;
    s->last_error = 0;
    s->rejected_plans = 0;
    s->rejected_messages = 0;
    s->ticks = 0;
}

static int index_of(int code)
{
    return (code < 0 && code > -ARMFW_STATUS_COUNT) ? -code : -ARMFW_E_MESSAGE;
}

/* Record a refusal in last_error, in *counter and in the per-code counter. */
static int count_refusal(servo_t *s, int rc, int32_t *counter)
{
    if (rc != ARMFW_OK) {
        s->last_error = rc;
        *counter = sat_add1(*counter);
        s->rejects[index_of(rc)] = sat_add1(s->rejects[index_of(rc)]);
    }
    return rc;
}

static int count_plan(servo_t *s, int rc) { return count_refusal(s, rc, &s->rejected_plans); }

static int count_message(servo_t *s, int rc) { return count_refusal(s, rc, &s->rejected_messages); }

void servo_step(servo_t *s, const int32_t counts[ARM_NUM_JOINTS], q16_t volts_out[ARM_NUM_JOINTS])
{
    int implausible = 0;
    for (int j = 0; j < ARM_NUM_JOINTS; ++j) {
        q16_t m = fx_counts_to_rad(&s->enc, counts[j]);
        if (tracker_joint_wraps(j)) {
            m = fx_wrap_pi(m);
        } else if (m > FX_TWO_PI_Q16 || m < -FX_TWO_PI_Q16) {
            /* sigma and eta span less than a turn: a reading beyond one
             * turn is a sensor fault.  Clamping also keeps every reference
             * within the +/-4 pi that tracker.c's arithmetic is sized for. */
            m = q16_clamp(m, -FX_TWO_PI_Q16, FX_TWO_PI_Q16);
            implausible = 1;
        }
        s->meas[j] = m;
    }
    s->have_meas = 1;
    if (implausible && !(s->fault_flags & ARMFW_FAULT_ENCODER)) {
        servo_fault(s, ARMFW_FAULT_ENCODER);
    }

    tracker_step(&s->tracker, s->meas, s->ref, s->err);
    gain_schedule_lookup(&s->sched, s->meas[1], s->meas[2], s->gains);

    q16_t ff[ARM_NUM_JOINTS] = {0};
    if (s->gravity_ff) {
        gravity_ff_volts(s->meas[1], s->meas[2], ff);
    }
    for (int j = 0; j < ARM_NUM_JOINTS; ++j) {
        pid_set_gains(&s->pid[j], &s->gains[j]);
        const q16_t e = q16_sub(s->ref[j], s->meas[j]);
        const q16_t err = tracker_joint_wraps(j) ? fx_wrap_pi(e) : e;
        /* rate (Q32.32 rad per tick) * 1/dt (Q16.16 Hz) is the reference
         * speed in Q16.48; it is at most the 64 rad/s velocity limit
         * (< 2^55). */
        const q16_t vel =
            q16_sat((tracker_ref_rate(&s->tracker, j) * s->inv_dt + (INT64_C(1) << 31)) >> 32);
        if (s->velocity_ff) {
            /* (Kd + K_v) (< 2^24 in Q16.16 V s/rad) times the Q16.16 speed
             * (< 2^22), rounded once. */
            const int64_t k = (int64_t)pid_gains(&s->pid[j]).kd + Q16_CONST(VEL_FF_V_PER_RAD_S);
            ff[j] = q16_add(ff[j], q16_sat((k * vel + (1 << 15)) >> 16));
        }
        if (s->friction_ff) {
            ff[j] = q16_add(ff[j], servo_friction_volts(err, vel));
        }
        s->volts[j] = pid_step(&s->pid[j], err, s->meas[j], ff[j]);
        volts_out[j] = s->volts[j];
    }
    ++s->ticks;
}

int servo_load_plan(servo_t *s, const tracker_plan_t *plan)
{
    if (s == 0) {
        return ARMFW_E_NULL;
    }
    return count_plan(s, tracker_load(&s->tracker, plan));
}

int servo_append(servo_t *s, int32_t plan_id, const q16_t *waypoints, uint32_t count)
{
    if (s == 0) {
        return ARMFW_E_NULL;
    }
    return count_plan(s, tracker_append(&s->tracker, plan_id, waypoints, count));
}

int servo_set_tolerance(servo_t *s, q16_t tol)
{
    if (s == 0) {
        return ARMFW_E_NULL;
    }
    return count_message(s, tracker_set_tolerance(&s->tracker, tol));
}

int servo_set_gain_table(servo_t *s, const gain_table_t *table)
{
    if (s == 0) {
        return ARMFW_E_NULL;
    }
    return count_message(s, gain_schedule_init(&s->sched, table));
}

void servo_fault(servo_t *s, uint32_t flag)
{
    if (flag == 0u) {
        return;
    }
    const int already = s->fault_flags != 0u;
    s->fault_flags |= flag;
    if (!already) {
        tracker_fault(&s->tracker, s->have_meas ? s->meas : 0);
    }
}

void servo_clear_fault(servo_t *s)
{
    s->fault_flags = 0;
    tracker_clear_fault(&s->tracker);
}

void servo_reject_message(servo_t *s, int code)
{
    (void)count_message(s, code < 0 ? code : ARMFW_E_MESSAGE);
}

void servo_get_status(const servo_t *s, servo_status_t *out)
{
    const tracker_t *t = &s->tracker;
    out->mode = (int8_t)tracker_mode(t);
    out->plan_id = tracker_plan_id(t);
    out->waypoint_index = sat_i16(tracker_waypoint_index(t));
    out->waypoint_count = sat_i16(tracker_waypoint_count(t));
    for (int j = 0; j < ARM_NUM_JOINTS; ++j) {
        out->reference_q16[j] = s->ref[j];
        out->measured_q16[j] = s->meas[j];
        out->error_q16[j] = s->err[j];
        out->voltage_q16[j] = s->volts[j];
        out->kp_q16[j] = s->gains[j].kp;
        out->ki_q16[j] = s->gains[j].ki;
        out->kd_q16[j] = s->gains[j].kd;
    }
    const uint32_t flags = s->fault_flags | (tracker_tube_breached(t) ? ARMFW_FAULT_TUBE : 0u);
    out->fault_flags = (int32_t)(flags & 0x7FFFFFFFu) | ((flags & 0x80000000u) ? INT32_MIN : 0);
    out->tube_breaches = tracker_tube_breaches(t);
    out->speed_scale_q16 = tracker_speed_scale(t);
    out->last_error = s->last_error;
    out->rejected_plans = s->rejected_plans;
    out->rejected_messages = s->rejected_messages;
    for (int k = 0; k < ARMFW_STATUS_COUNT; ++k) {
        out->rejects_by_code[k] = s->rejects[k];
    }
    out->ticks = s->ticks;
}
