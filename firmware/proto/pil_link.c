#include "pil_link.h"

#include <string.h>

static void tx_frame(pil_link_t *l, uint8_t id, size_t len)
{
    const int n = frame_encode(l->tx, sizeof l->tx, l->tx_seq, id, l->payload, len);
    if (n > 0) {
        l->tx_seq = (uint8_t)(l->tx_seq + 1u);
        l->write(l->ctx, l->tx, (size_t)n);
    }
}

static void send_status(pil_link_t *l, const fw_status_msg_t *s)
{
    pil_status_t m;
    m.utime = s->utime;
    m.tick = s->tick;
    m.mode = s->mode;
    m.plan_id = s->plan_id;
    m.waypoint_index = s->waypoint_index;
    m.waypoint_count = s->waypoint_count;
    for (int j = 0; j < ARM_NUM_JOINTS; j++) {
        m.reference_q16[j] = s->reference_q16[j];
        m.measured_q16[j] = s->measured_q16[j];
        m.error_q16[j] = s->error_q16[j];
        m.voltage_q16[j] = s->voltage_q16[j];
        m.kp_q16[j] = s->kp_q16[j];
        m.ki_q16[j] = s->ki_q16[j];
        m.kd_q16[j] = s->kd_q16[j];
    }
    m.fault_flags = s->fault_flags;
    m.last_error = s->last_error;
    m.rejected_plans = s->rejected_plans;
    m.rejected_messages = s->rejected_messages;
    m.missed_ticks = s->missed_ticks;
    m.tube_breaches = s->tube_breaches;
    m.speed_scale_q16 = s->speed_scale_q16;
    tx_frame(l, PIL_MSG_STATUS, pil_pack_status(l->payload, &m));
}

static void send_actuator(pil_link_t *l, const fw_actuator_msg_t *a)
{
    pil_actuator_t m;
    m.utime = a->utime;
    m.tick = a->tick;
    for (int j = 0; j < ARM_NUM_JOINTS; j++)
        m.voltage_q16[j] = a->voltage_q16[j];
    m.mode = a->mode;
    tx_frame(l, PIL_MSG_ACTUATOR, pil_pack_actuator(l->payload, &m));
}

static void send_done(pil_link_t *l, uint8_t seq, int32_t result)
{
    pil_done_t m;
    m.seq = seq;
    m.result = result;
    tx_frame(l, PIL_MSG_DONE, pil_pack_done(l->payload, &m));
}

/* As hal_lcm.c's reject(): count it, answer with a status once a tick ran. */
static void reject(pil_link_t *l, int code)
{
    fw_status_msg_t ack;
    if (fw_node_reject(&l->node, code, &ack))
        send_status(l, &ack);
}

static void abandon_plan(pil_link_t *l)
{
    if (!l->assembling)
        return;
    l->assembling = 0;
    if (l->plans_abandoned != UINT32_MAX)
        l->plans_abandoned++;
    reject(l, ARMFW_E_MESSAGE);
}

static int32_t plan_complete(pil_link_t *l)
{
    fw_status_msg_t ack;
    l->assembling = 0;
    const int r = fw_node_on_plan(&l->node, &l->plan, &ack);
    if (r != FW_PLAN_DEFERRED)
        send_status(l, &ack);
    return r;
}

static int32_t on_sensor(pil_link_t *l, const frame_t *f)
{
    pil_sensor_t m;
    fw_sensor_msg_t in;
    fw_actuator_msg_t act;
    fw_status_msg_t st;
    fw_status_msg_t ack;
    (void)pil_unpack_sensor(f->payload, f->len, &m); /* length checked by the decoder */
    in.utime = m.utime;
    in.tick = m.tick;
    for (int j = 0; j < ARM_NUM_JOINTS; j++)
        in.encoder_counts[j] = m.encoder_counts[j];
    if (l->tick_source == PIL_TICK_SYSTICK) {
        for (int j = 0; j < ARM_NUM_JOINTS; j++)
            l->sample[j] = m.encoder_counts[j];
        l->have_sample = 1u;
        l->stepped = 1u;
        return PIL_LINK_SAMPLED;
    }
    const int r = fw_node_on_sensor(&l->node, &in, &act, &st);
    l->stepped = 1u;
    if (r == FW_SENSOR_STALE)
        return r;
    send_status(l, &st);
    send_actuator(l, &act);
    if (r == FW_SENSOR_STEPPED && fw_node_take_pending_plan(&l->node, &ack))
        send_status(l, &ack);
    return r;
}

static int32_t on_plan_begin(pil_link_t *l, const frame_t *f)
{
    pil_plan_begin_t m;
    (void)pil_unpack_plan_begin(f->payload, f->len, &m);
    if (m.count > TRACKER_CAPACITY) {
        /* The host should have refused it already (hal_lcm.c does). */
        reject(l, ARMFW_E_PLAN_TOO_LONG);
        return ARMFW_E_PLAN_TOO_LONG;
    }
    l->plan.utime = m.utime;
    l->plan.plan_id = m.plan_id;
    l->plan.shaping = m.shaping;
    l->plan.tolerance_q16 = m.tolerance_q16;
    for (int j = 0; j < ARM_NUM_JOINTS; j++) {
        l->plan.tube_q16[j] = m.tube_q16[j];
        l->plan.max_velocity_q16[j] = m.max_velocity_q16[j];
        l->plan.max_accel_q16[j] = m.max_accel_q16[j];
    }
    l->plan.count = m.count;
    l->plan_received = 0;
    l->assembling = 1u;
    if (m.count == 0u)
        return plan_complete(l); /* the firmware refuses it (ARMFW_E_PLAN_EMPTY), as in SIL */
    return PIL_LINK_MORE_POINTS;
}

static int32_t on_plan_points(pil_link_t *l, const frame_t *f)
{
    pil_plan_points_t m;
    (void)pil_unpack_plan_points(f->payload, f->len, &m);
    if (!l->assembling || m.plan_id != l->plan.plan_id || m.first != l->plan_received ||
        l->plan_received + m.count > l->plan.count) {
        if (l->assembling)
            abandon_plan(l); /* counted there */
        else
            reject(l, ARMFW_E_MESSAGE);
        return ARMFW_E_MESSAGE;
    }
    for (unsigned i = 0; i < m.count; i++)
        for (int j = 0; j < ARM_NUM_JOINTS; j++)
            l->plan.waypoints_q16[l->plan_received + i][j] = m.waypoints_q16[i][j];
    l->plan_received += m.count;
    if (l->plan_received < l->plan.count)
        return PIL_LINK_MORE_POINTS;
    return plan_complete(l);
}

static int32_t on_config(pil_link_t *l, const frame_t *f)
{
    pil_config_t m;
    fw_node_cfg_t cfg = l->cfg;
    (void)pil_unpack_config(f->payload, f->len, &m);
    if (l->stepped || m.heartbeat_timeout_ticks < 0 || m.tick_source > PIL_TICK_SYSTICK)
        return PIL_LINK_REFUSED;
    /* The board's SysTick runs at ARM_TICK_HZ. */
    if (m.tick_source == PIL_TICK_SYSTICK && m.tick_us != 1000000u / ARM_TICK_HZ)
        return PIL_LINK_REFUSED;
    cfg.servo.tick_us = m.tick_us;
    cfg.heartbeat_timeout_ticks = m.heartbeat_timeout_ticks;
    /* Nothing has run yet, so restarting loses nothing.  fw_node_init()
     * clears the node before the servo validates the configuration: on a
     * refusal, restart with the configuration that worked. */
    const int rc = fw_node_init(&l->node, &cfg);
    if (rc != ARMFW_OK) {
        (void)fw_node_init(&l->node, &l->cfg);
        return rc;
    }
    l->cfg = cfg;
    l->tick_source = m.tick_source;
    return ARMFW_OK;
}

int pil_link_tick(pil_link_t *l, uint32_t elapsed)
{
    fw_sensor_msg_t in;
    fw_actuator_msg_t act;
    fw_status_msg_t st;
    fw_status_msg_t ack;
    if (l->tick_source != PIL_TICK_SYSTICK || !l->have_sample || elapsed == 0u)
        return 0;
    /* The first tick is 0; later ones advance by the SysTick periods that
     * passed, so a late loop shows up as missed ticks in the status. */
    l->own_tick = l->own_tick < 0 ? 0 : l->own_tick + (int64_t)elapsed;
    in.tick = l->own_tick;
    in.utime = l->own_tick * (int64_t)l->cfg.servo.tick_us;
    for (int j = 0; j < ARM_NUM_JOINTS; j++)
        in.encoder_counts[j] = l->sample[j];
    if (fw_node_on_sensor(&l->node, &in, &act, &st) != FW_SENSOR_STEPPED)
        return 0;
    send_status(l, &st);
    send_actuator(l, &act);
    if (fw_node_take_pending_plan(&l->node, &ack))
        send_status(l, &ack);
    return 1;
}

static void on_frame(void *ctx, const frame_t *f)
{
    pil_link_t *l = (pil_link_t *)ctx;
    int32_t r = 0;
    if (l->assembling && f->id != PIL_MSG_PLAN_POINTS)
        abandon_plan(l);
    switch (f->id) {
    case PIL_MSG_SENSOR:
        r = on_sensor(l, f);
        break;
    case PIL_MSG_PLAN_BEGIN:
        r = on_plan_begin(l, f);
        break;
    case PIL_MSG_PLAN_POINTS:
        r = on_plan_points(l, f);
        break;
    case PIL_MSG_HEARTBEAT: {
        int64_t utime;
        (void)pil_unpack_heartbeat(f->payload, f->len, &utime);
        fw_node_on_heartbeat(&l->node, utime);
        break;
    }
    case PIL_MSG_REJECT: {
        int32_t code;
        (void)pil_unpack_reject(f->payload, f->len, &code);
        reject(l, code);
        r = code;
        break;
    }
    case PIL_MSG_CONFIG:
        r = on_config(l, f);
        break;
    case PIL_MSG_STATS_REQUEST: {
        pil_link_stats_t s;
        pil_link_stats(l, &s);
        tx_frame(l, PIL_MSG_LINK_STATS, pil_pack_link_stats(l->payload, &s));
        break;
    }
    default:
        /* Unreachable: the decoder only delivers ids in its rule table. */
        r = PIL_LINK_REFUSED;
        break;
    }
    send_done(l, f->seq, r);
}

static void on_drop(void *ctx, int reason)
{
    pil_link_t *l = (pil_link_t *)ctx;
    (void)reason; /* counted per reason by the decoder */
    reject(l, ARMFW_E_MESSAGE);
}

int pil_link_init(pil_link_t *l, const fw_node_cfg_t *cfg, pil_link_write_fn write, void *ctx)
{
    if (l == NULL || cfg == NULL || write == NULL)
        return ARMFW_E_NULL;
    memset(l, 0, sizeof *l);
    l->cfg = *cfg;
    l->own_tick = -1;
    l->write = write;
    l->ctx = ctx;
    (void)frame_decoder_init(&l->dec, pil_rules_to_target, pil_rules_to_target_count, on_frame,
                             on_drop, l);
    return fw_node_init(&l->node, &l->cfg);
}

void pil_link_hello(pil_link_t *l)
{
    pil_hello_t m;
    m.protocol = PIL_PROTOCOL_VERSION;
    m.queue_capacity = (uint16_t)TRACKER_CAPACITY;
    m.points_per_frame = (uint8_t)PIL_POINTS_PER_FRAME;
    m.tick_us = l->cfg.servo.tick_us;
    m.heartbeat_timeout_ticks = l->cfg.heartbeat_timeout_ticks;
    tx_frame(l, PIL_MSG_HELLO, pil_pack_hello(l->payload, &m));
}

void pil_link_rx(pil_link_t *l, const uint8_t *bytes, size_t n) { frame_decoder_feed(&l->dec, bytes, n); }

void pil_link_idle(pil_link_t *l) { frame_decoder_idle(&l->dec); }

int pil_link_busy(const pil_link_t *l) { return frame_decoder_busy(&l->dec); }

void pil_link_set_counters(pil_link_t *l, pil_link_counters_fn fn) { l->counters = fn; }

void pil_link_stats(const pil_link_t *l, pil_link_stats_t *out)
{
    const frame_stats_t *s = frame_decoder_stats(&l->dec);
    out->frames = s->frames;
    for (int i = 0; i < FRAME_DROP_COUNT; i++)
        out->dropped[i] = s->dropped[i];
    out->seq_gaps = s->seq_gaps;
    out->skipped_bytes = s->skipped_bytes;
    out->plans_abandoned = l->plans_abandoned;
    out->uart_overruns = 0;
    out->stack_used = 0;
    if (l->counters != NULL)
        l->counters(&out->uart_overruns, &out->stack_used);
}
