#include "armfw/proto/pil_link.h"

#include <string.h>

static void tx_frame(pil_link_t *l, uint8_t id, size_t len)
{
    const int n = frame_encode(l->tx, sizeof l->tx, l->tx_seq, id, l->payload, len);
    if (n > 0) {
        l->tx_seq = (uint8_t)(l->tx_seq + 1u);
        l->write(l->ctx, l->tx, (size_t)n);
    }
}

static void to_pil_status(const fw_status_msg_t *src, pil_status_t *dst)
{
    ARMFW_STATUS_COPY_FIELDS(ARMFW_STATUS_MSG_FIELDS);
}

/* A full status (STATUS, or STATUS_BASE for a resync) restarts the
 * differences of the compact format on both sides: prev = prev2 = it. */
static void send_full_status(pil_link_t *l, uint8_t id, const pil_status_t *m)
{
    l->st_prev = *m;
    l->st_prev2 = *m;
    l->st_seq = l->tx_seq;
    l->st_valid = 1u;
    tx_frame(l, id, pil_pack_status(l->payload, m));
}

static void send_status(pil_link_t *l, const fw_status_msg_t *src)
{
    pil_status_t m;
    to_pil_status(src, &m);
    send_full_status(l, PIL_MSG_STATUS, &m);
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

/* The compact answer to a tick: one TICK frame.  Returns 0 (send the full
 * frames instead) when the actuator is not the one the host derives from
 * the status, the result does not fit, or the differences do not fit. */
static int send_tick(pil_link_t *l, int req_seq, int32_t result, int done_follows,
                     const fw_actuator_msg_t *act, const fw_status_msg_t *st)
{
    pil_status_t m;
    pil_tick_t h;
    if (l->format != PIL_FORMAT_COMPACT || !l->st_valid || result < INT8_MIN ||
        result > INT8_MAX || act->utime != st->utime || act->tick != st->tick ||
        act->mode != st->mode)
        return 0;
    for (int j = 0; j < ARM_NUM_JOINTS; j++)
        if (act->voltage_q16[j] != st->voltage_q16[j])
            return 0;
    to_pil_status(st, &m);
    h.seq = req_seq < 0 ? 0u : (uint8_t)req_seq;
    h.result = (int8_t)result;
    h.flags = (uint8_t)((done_follows ? PIL_TICK_DONE_FOLLOWS : 0u) |
                        (req_seq < 0 ? PIL_TICK_OWN : 0u));
    h.base_seq = l->st_seq;
    const size_t len = pil_pack_tick(l->payload, &h, &m, &l->st_prev, &l->st_prev2);
    if (len == 0u)
        return 0;
    l->st_prev2 = l->st_prev;
    l->st_prev = m;
    l->st_seq = l->tx_seq;
    tx_frame(l, PIL_MSG_TICK, len);
    return 1;
}

/* A stepped tick: TICK (compact) or STATUS + ACTUATOR, then the status
 * acknowledging a plan deferred to this tick.  @p req_seq: the SENSOR
 * request's, or -1 for a tick of the target's own SysTick.  Returns 1 if
 * the TICK was the request's DONE. */
static int answer_tick(pil_link_t *l, int req_seq, int32_t result, int may_ack,
                       const fw_actuator_msg_t *act, const fw_status_msg_t *st)
{
    fw_status_msg_t ack;
    const int acked = may_ack && fw_node_take_pending_plan(&l->node, &ack);
    const int compact = send_tick(l, req_seq, result, acked, act, st);
    if (!compact) {
        send_status(l, st);
        send_actuator(l, act);
    }
    if (acked)
        send_status(l, &ack);
    return compact && !acked && req_seq >= 0;
}

static int32_t on_sensor(pil_link_t *l, const frame_t *f)
{
    pil_sensor_t m;
    fw_sensor_msg_t in;
    fw_actuator_msg_t act;
    fw_status_msg_t st;
    (void)pil_unpack_sensor(f->payload, f->len, &m); /* length checked by the decoder */
    in.utime = m.utime;
    in.tick = m.tick;
    for (int j = 0; j < ARM_NUM_JOINTS; j++)
        in.encoder_counts[j] = m.encoder_counts[j];
    if (l->tick_source == PIL_TICK_SYSTICK) {
        for (int j = 0; j < ARM_NUM_JOINTS; j++)
            l->sample[j] = m.encoder_counts[j];
        l->have_sample = 1u;
        l->sample_fresh = 1u;
        l->stepped = 1u;
        return PIL_LINK_SAMPLED;
    }
    const int r = fw_node_on_sensor(&l->node, &in, &act, &st);
    l->stepped = 1u;
    if (r == FW_SENSOR_STALE || r == FW_SENSOR_REJECTED)
        return r;
    if (answer_tick(l, f->seq, r, r == FW_SENSOR_STEPPED, &act, &st))
        l->done_sent = 1u;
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
    if (l->stepped || m.heartbeat_timeout_ticks < 0 || m.tick_source > PIL_TICK_SYSTICK ||
        m.link_format > PIL_FORMAT_COMPACT)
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
    l->format = m.link_format;
    return ARMFW_OK;
}

int pil_link_tick(pil_link_t *l, uint32_t elapsed)
{
    fw_sensor_msg_t in;
    fw_actuator_msg_t act;
    fw_status_msg_t st;
    if (l->tick_source != PIL_TICK_SYSTICK || !l->have_sample || elapsed == 0u)
        return 0;
    /* The first tick is 0; later ones advance by the SysTick periods that
     * passed, so a late loop shows up as missed ticks in the status. */
    if (elapsed > (uint32_t)FW_NODE_TICK_WINDOW_TICKS)
        elapsed = (uint32_t)FW_NODE_TICK_WINDOW_TICKS; /* a stalled loop must not jam the node */
    l->own_tick = l->own_tick < 0 ? 0 : l->own_tick + (int64_t)elapsed;
    in.tick = l->own_tick;
    in.utime = l->own_tick * (int64_t)l->cfg.servo.tick_us;
    for (int j = 0; j < ARM_NUM_JOINTS; j++)
        in.encoder_counts[j] = l->sample[j];
    const int r = fw_node_on_own_tick(&l->node, &in, l->sample_fresh, &act, &st);
    l->sample_fresh = 0u;
    if (r != FW_SENSOR_STEPPED)
        return 0;
    (void)answer_tick(l, -1, r, 1, &act, &st); /* no request to answer: never a DONE */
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
        if (pil_unpack_heartbeat(f->payload, f->len, &utime) != 0)
            reject(l, ARMFW_E_MESSAGE);
        else
            (void)fw_node_on_heartbeat(&l->node, utime); /* counted there if refused */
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
    case PIL_MSG_RESYNC:
        /* The host lost a status: send the base of the next TICK again. */
        if (l->st_valid) {
            const pil_status_t base = l->st_prev;
            send_full_status(l, PIL_MSG_STATUS_BASE, &base);
        }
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
    if (!l->done_sent)
        send_done(l, f->seq, r);
    l->done_sent = 0u;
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
