#include "armfw/app/fw_node.h"

#include <string.h>

#include "armfw/gain_table_tuned.h"

void fw_node_default_cfg(fw_node_cfg_t *cfg)
{
    servo_default_cfg(&cfg->servo);
    /* In the loop (SIL, PIL) the arm runs the GA-tuned schedule that
     * `make tune` writes (docs/data/gain_table_tuned.json, docs/tuning.md). */
    cfg->servo.gain_table = &gain_table_tuned;
    cfg->heartbeat_timeout_ticks = FW_NODE_HEARTBEAT_TIMEOUT_TICKS_DEFAULT;
}

int fw_node_init(fw_node_t *n, const fw_node_cfg_t *cfg)
{
    int rc;
    if (n == 0 || cfg == 0) {
        return ARMFW_E_NULL;
    }
    if (cfg->heartbeat_timeout_ticks < 0) {
        return ARMFW_E_CONFIG;
    }
    memset(n, 0, sizeof *n);
    rc = servo_init(&n->servo, &cfg->servo);
    if (rc != ARMFW_OK) {
        return rc;
    }
    n->tick_us = cfg->servo.tick_us;
    n->heartbeat_timeout_ticks = cfg->heartbeat_timeout_ticks;
    n->last_tick = -1;
    n->last_utime = -1;
    n->heartbeat_tick = 0;
    return ARMFW_OK;
}

void fw_node_status(const fw_node_t *n, fw_status_msg_t *st)
{
    servo_status_t s;
    const servo_status_t *src = &s;
    fw_status_msg_t *dst = st;
    servo_get_status(&n->servo, &s);
    memset(st, 0, sizeof *st);
    st->utime = n->last_utime;
    st->tick = n->last_tick;
    ARMFW_STATUS_COPY_FIELDS(ARMFW_SERVO_STATUS_FIELDS);
    st->missed_ticks = n->missed_ticks;
}

/* A rejection after the last step changes the counters (and last_error) but
 * not the motion: the reply cached for a repeated tick must say so, or a
 * plant that only repeats that tick (waiting for a plan) never learns of it. */
static void refresh_cached_counters(fw_node_t *n, const fw_status_msg_t *now)
{
    if (n->last_tick < 0) {
        return;
    }
    n->last_status.last_error = now->last_error;
    n->last_status.rejected_plans = now->rejected_plans;
    n->last_status.rejected_messages = now->rejected_messages;
    n->last_status.missed_ticks = now->missed_ticks;
}

/* The tick is within FW_NODE_TICK_WINDOW_TICKS ahead of the last stepped
 * one (of 0 before the first step) and not negative.  A tick beyond the
 * window is a forgery or a broken plant: taken, it would make every real
 * tick after it stale (the firmware would freeze). */
static int tick_in_window(const fw_node_t *n, int64_t tick)
{
    const int64_t base = n->last_tick >= 0 ? n->last_tick : 0;
    return tick >= 0 && tick - base <= (int64_t)FW_NODE_TICK_WINDOW_TICKS;
}

/* A message refused here: counted, and visible in the cached reply too. */
static void count_refused(fw_node_t *n)
{
    fw_status_msg_t now;
    servo_reject_message(&n->servo, ARMFW_E_MESSAGE);
    fw_node_status(n, &now);
    refresh_cached_counters(n, &now);
}

static int reject_sensor(fw_node_t *n)
{
    count_refused(n);
    return FW_SENSOR_REJECTED;
}

int fw_node_on_sensor(fw_node_t *n, const fw_sensor_msg_t *in, fw_actuator_msg_t *act,
                      fw_status_msg_t *st)
{
    q16_t volts[ARM_NUM_JOINTS];
    int j;
    if (in->tick < 0) {
        return reject_sensor(n); /* no plant sends one: forged, or a broken link */
    }
    if (n->last_tick >= 0 && in->tick == n->last_tick) {
        *act = n->last_act;
        *st = n->last_status;
        return FW_SENSOR_REPEAT;
    }
    if (n->last_tick >= 0 && in->tick < n->last_tick) {
        if (n->missed_ticks < INT32_MAX) {
            ++n->missed_ticks;
        }
        return FW_SENSOR_STALE;
    }
    if (!tick_in_window(n, in->tick)) {
        return reject_sensor(n);
    }
    if (n->last_tick >= 0 && in->tick > n->last_tick + 1) {
        /* Skipped ticks (free-running mode): counted, saturating; the window
         * bounds the gap, so nothing here overflows. */
        const int64_t gap = in->tick - n->last_tick - 1;
        const int64_t sum = (int64_t)n->missed_ticks + gap;
        n->missed_ticks = sum > INT32_MAX ? INT32_MAX : (int32_t)sum;
    }
    /* The watchdog counts sim ticks, not wall time, so a lockstep run that is
     * paused (or runs at 20x real time) never trips it spuriously.  It is
     * checked before the step so the faulted step already holds. */
    if (n->heartbeat_timeout_ticks > 0 &&
        in->tick > n->heartbeat_tick + (int64_t)n->heartbeat_timeout_ticks) {
        servo_status_t s;
        servo_get_status(&n->servo, &s);
        if (((uint32_t)s.fault_flags & ARMFW_FAULT_HEARTBEAT) == 0u) {
            servo_fault(&n->servo, ARMFW_FAULT_HEARTBEAT);
        }
    }
    servo_step(&n->servo, in->encoder_counts, volts);
    n->last_tick = in->tick;
    n->last_utime = in->utime;

    act->utime = in->utime;
    act->tick = in->tick;
    for (j = 0; j < ARM_NUM_JOINTS; ++j) {
        act->voltage_q16[j] = volts[j];
    }
    fw_node_status(n, st);
    act->mode = st->mode;
    n->last_act = *act;
    n->last_status = *st;
    return FW_SENSOR_STEPPED;
}

int fw_node_on_own_tick(fw_node_t *n, const fw_sensor_msg_t *in, int fresh,
                        fw_actuator_msg_t *act, fw_status_msg_t *st)
{
    if (fresh) {
        n->sample_tick = in->tick;
    }
    /* Idle (no plan yet) the servo only holds the first pose; a host still
     * starting up must not latch a fault that refuses every plan. */
    if (n->last_tick >= 0 && n->last_status.mode != TRACKER_MODE_IDLE &&
        in->tick - n->sample_tick > (int64_t)FW_NODE_SAMPLE_AGE_MAX_TICKS) {
        if (n->late_sample_ticks < INT32_MAX) {
            ++n->late_sample_ticks;
        }
        servo_fault(&n->servo, ARMFW_FAULT_SAMPLE_LATE); /* adds the flag once */
    }
    return fw_node_on_sensor(n, in, act, st);
}

int32_t fw_node_late_sample_ticks(const fw_node_t *n)
{
    return n->late_sample_ticks;
}

static int load(fw_node_t *n, const fw_plan_msg_t *p, fw_status_msg_t *ack)
{
    tracker_plan_t tp;
    servo_status_t s;
    int j;
    int rc;
    servo_get_status(&n->servo, &s);
    if (p->plan_id > 0 && p->plan_id == s.plan_id) {
        fw_node_status(n, ack);
        return FW_PLAN_DUPLICATE;
    }
    tp.plan_id = p->plan_id;
    tp.shaping = p->shaping;
    tp.tolerance = p->tolerance_q16;
    for (j = 0; j < ARM_NUM_JOINTS; ++j) {
        tp.tube[j] = p->tube_q16[j];
        tp.max_velocity[j] = p->max_velocity_q16[j];
        tp.max_accel[j] = p->max_accel_q16[j];
    }
    tp.count = p->count;
    tp.waypoints = &p->waypoints_q16[0][0];
    rc = servo_load_plan(&n->servo, &tp);
    fw_node_status(n, ack);
    if (rc != ARMFW_OK) {
        refresh_cached_counters(n, ack);
    }
    return rc == ARMFW_OK ? FW_PLAN_LOADED : rc;
}

int fw_node_on_plan(fw_node_t *n, const fw_plan_msg_t *plan, fw_status_msg_t *ack)
{
    if (plan->count > TRACKER_CAPACITY) {
        /* The transport should have refused it; never read past the buffer. */
        (void)fw_node_reject(n, ARMFW_E_PLAN_TOO_LONG, ack);
        return ARMFW_E_PLAN_TOO_LONG;
    }
    if (n->last_tick < 0) {
        n->pending = *plan;
        n->have_pending = 1u;
        return FW_PLAN_DEFERRED;
    }
    return load(n, plan, ack);
}

int fw_node_take_pending_plan(fw_node_t *n, fw_status_msg_t *ack)
{
    if (!n->have_pending || n->last_tick < 0) {
        return 0;
    }
    n->have_pending = 0u;
    (void)load(n, &n->pending, ack);
    return 1;
}

static int reject_heartbeat(fw_node_t *n)
{
    count_refused(n);
    return ARMFW_E_MESSAGE;
}

int fw_node_on_heartbeat(fw_node_t *n, int64_t utime)
{
    const int64_t base = n->last_tick >= 0 ? n->last_tick : 0;
    int64_t tick;
    if (n->tick_us == 0u || utime < 0) {
        return reject_heartbeat(n);
    }
    tick = utime / (int64_t)n->tick_us;
    /* The planner stamps a heartbeat with the sim time of a status it has
     * seen, so it is never more than FW_NODE_HEARTBEAT_LEAD_TICKS ahead of
     * the tick stepped last: one stamped further ahead is forged, and taken
     * it would keep the watchdog quiet long after the planner died. */
    if (tick - base > (int64_t)FW_NODE_HEARTBEAT_LEAD_TICKS) {
        return reject_heartbeat(n);
    }
    if (tick > n->heartbeat_tick) {
        n->heartbeat_tick = tick;
    }
    return ARMFW_OK;
}

int fw_node_reject(fw_node_t *n, int code, fw_status_msg_t *ack)
{
    servo_reject_message(&n->servo, code);
    fw_node_status(n, ack);
    refresh_cached_counters(n, ack);
    return n->last_tick >= 0 ? 1 : 0;
}
