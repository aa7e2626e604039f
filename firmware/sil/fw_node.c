#include "fw_node.h"

#include <string.h>

#include "armfw/gain_table_tuned.h"

void fw_node_default_cfg(fw_node_cfg_t *cfg)
{
    servo_default_cfg(&cfg->servo);
    /* In the loop (SIL, PIL) the arm runs the GA-tuned schedule that
     * `make tune` writes (firmware/src/gain_table_tuned.c, docs/tuning.md). */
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
    int j;
    servo_get_status(&n->servo, &s);
    memset(st, 0, sizeof *st);
    st->utime = n->last_utime;
    st->tick = n->last_tick;
    st->mode = s.mode;
    st->plan_id = s.plan_id;
    st->waypoint_index = s.waypoint_index;
    st->waypoint_count = s.waypoint_count;
    for (j = 0; j < ARM_NUM_JOINTS; ++j) {
        st->reference_q16[j] = s.reference_q16[j];
        st->measured_q16[j] = s.measured_q16[j];
        st->error_q16[j] = s.error_q16[j];
        st->voltage_q16[j] = s.voltage_q16[j];
        st->kp_q16[j] = s.kp_q16[j];
        st->ki_q16[j] = s.ki_q16[j];
        st->kd_q16[j] = s.kd_q16[j];
    }
    st->fault_flags = s.fault_flags;
    st->last_error = s.last_error;
    st->rejected_plans = s.rejected_plans;
    st->rejected_messages = s.rejected_messages;
    st->missed_ticks = n->missed_ticks;
    st->tube_breaches = s.tube_breaches;
    st->speed_scale_q16 = s.speed_scale_q16;
}

int fw_node_on_sensor(fw_node_t *n, const fw_sensor_msg_t *in, fw_actuator_msg_t *act,
                      fw_status_msg_t *st)
{
    q16_t volts[ARM_NUM_JOINTS];
    int j;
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
    if (n->last_tick >= 0 && in->tick > n->last_tick + 1) {
        /* Skipped ticks (free-running mode): counted, saturating. */
        const int64_t gap = in->tick - n->last_tick - 1;
        const int64_t sum = (int64_t)n->missed_ticks + gap;
        n->missed_ticks = sum > INT32_MAX ? INT32_MAX : (int32_t)sum;
    }
    /* The watchdog counts sim ticks, not wall time, so a lockstep run that is
     * paused (or runs at 20x real time) never trips it spuriously.  It is
     * checked before the step so the faulted step already holds. */
    if (n->heartbeat_timeout_ticks > 0 &&
        in->tick - n->heartbeat_tick > (int64_t)n->heartbeat_timeout_ticks) {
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

void fw_node_on_heartbeat(fw_node_t *n, int64_t utime)
{
    const int64_t tick = n->tick_us > 0u ? utime / (int64_t)n->tick_us : 0;
    if (tick > n->heartbeat_tick) {
        n->heartbeat_tick = tick;
    }
}

int fw_node_reject(fw_node_t *n, int code, fw_status_msg_t *ack)
{
    servo_reject_message(&n->servo, code);
    fw_node_status(n, ack);
    return n->last_tick >= 0 ? 1 : 0;
}
