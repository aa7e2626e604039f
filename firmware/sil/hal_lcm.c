#include "hal_lcm.h"

#include <string.h>

#include "armsil_actuator_t.h"
#include "armsil_plan_reply_t.h"
#include "armsil_plan_t.h"
#include "armsil_sensor_t.h"
#include "armsil_status_t.h"

#define CH_SENSOR "ARM_SENSOR"
#define CH_ACTUATOR "ARM_ACTUATOR"
#define CH_PLAN "ARM_PLAN"
#define CH_STATUS "ARM_STATUS"
#define CH_PLAN_REPLY "ARM_PLAN_REPLY"

/* plan_t on the wire (LCM: big-endian, no padding): fingerprint 8, utime 8,
 * plan_id 4, shaping 1, tolerance 4, tube 12, velocity 12, accel 12,
 * count 2, then 12 bytes per waypoint. */
#define PLAN_COUNT_OFFSET 61
#define PLAN_HEADER_BYTES 63
#define PLAN_WAYPOINT_BYTES 12

/* plan_reply_t: fingerprint 8, utime 8, request_id 4, plan_id 4, status 1,
 * message (int32 length incl. NUL, bytes), map 8, plan 8, expanded 4,
 * length 8, waypoint_count 2. */
#define REPLY_STRING_OFFSET 25
#define REPLY_FIXED_BYTES 59

static uint32_t be32(const uint8_t *p)
{
    return ((uint32_t)p[0] << 24) | ((uint32_t)p[1] << 16) | ((uint32_t)p[2] << 8) | p[3];
}

static int64_t be64(const uint8_t *p)
{
    uint64_t v = 0;
    int i;
    for (i = 0; i < 8; ++i) {
        v = (v << 8) | p[i];
    }
    return (int64_t)v;
}

static void publish_status(hal_lcm_t *h, const fw_status_msg_t *s)
{
    armsil_status_t m;
    int j;
    int n;
    memset(&m, 0, sizeof m);
    m.utime = s->utime;
    m.tick = s->tick;
    m.mode = s->mode;
    m.plan_id = s->plan_id;
    m.waypoint_index = s->waypoint_index;
    m.waypoint_count = s->waypoint_count;
    for (j = 0; j < ARM_NUM_JOINTS; ++j) {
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
    n = armsil_status_t_encode(h->st_buf, 0, (int)sizeof h->st_buf, &m);
    if (n > 0) {
        h->publish(h->ctx, CH_STATUS, h->st_buf, n);
        ++h->published;
    }
}

static void publish_actuator(hal_lcm_t *h, const fw_actuator_msg_t *a)
{
    armsil_actuator_t m;
    int j;
    int n;
    memset(&m, 0, sizeof m);
    m.utime = a->utime;
    m.tick = a->tick;
    for (j = 0; j < ARM_NUM_JOINTS; ++j) {
        m.voltage_q16[j] = a->voltage_q16[j];
    }
    m.mode = a->mode;
    n = armsil_actuator_t_encode(h->act_buf, 0, (int)sizeof h->act_buf, &m);
    if (n > 0) {
        h->publish(h->ctx, CH_ACTUATOR, h->act_buf, n);
        ++h->published;
    }
}

static void reject(hal_lcm_t *h, int code)
{
    fw_status_msg_t ack;
    if (fw_node_reject(&h->node, code, &ack)) {
        publish_status(h, &ack);
    }
}

static void on_sensor(hal_lcm_t *h, const void *data, int size)
{
    armsil_sensor_t m;
    fw_sensor_msg_t in;
    fw_actuator_msg_t act;
    fw_status_msg_t st;
    fw_status_msg_t ack;
    int j;
    int r;
    if (armsil_sensor_t_decode(data, 0, size, &m) != size) {
        reject(h, ARMFW_E_MESSAGE);
        return;
    }
    in.utime = m.utime;
    in.tick = m.tick;
    for (j = 0; j < ARM_NUM_JOINTS; ++j) {
        in.encoder_counts[j] = m.encoder_counts[j];
    }
    r = fw_node_on_sensor(&h->node, &in, &act, &st);
    if (r == FW_SENSOR_STALE) {
        return;
    }
    /* Status first: whoever waits for both sees the status of a tick before
     * its actuator, and a plan acknowledgement (below) only after both. */
    publish_status(h, &st);
    publish_actuator(h, &act);
    if (r == FW_SENSOR_STEPPED && fw_node_take_pending_plan(&h->node, &ack)) {
        publish_status(h, &ack);
    }
}

static void on_plan(hal_lcm_t *h, const void *data, int size)
{
    const uint8_t *b = (const uint8_t *)data;
    armsil_plan_t m;
    fw_status_msg_t ack;
    int count;
    int i;
    int j;
    int r;
    /* Checked on the raw bytes first: the generated decoder allocates per
     * waypoint and cannot be cleaned up after a failure part-way through. */
    if (size < 8 || be64(b) != __armsil_plan_t_get_hash()) {
        reject(h, ARMFW_E_MESSAGE); /* wrong fingerprint: not a plan_t */
        return;
    }
    if (size < PLAN_HEADER_BYTES) {
        reject(h, ARMFW_E_MESSAGE); /* truncated header */
        return;
    }
    count = (int16_t)(((unsigned)b[PLAN_COUNT_OFFSET] << 8) | b[PLAN_COUNT_OFFSET + 1]);
    if (count < 0 || size != PLAN_HEADER_BYTES + PLAN_WAYPOINT_BYTES * count) {
        reject(h, ARMFW_E_MESSAGE); /* truncated, or bytes after the message */
        return;
    }
    if ((unsigned)count > TRACKER_CAPACITY) {
        reject(h, ARMFW_E_PLAN_TOO_LONG);
        return;
    }
    if (armsil_plan_t_decode(data, 0, size, &m) != size) {
        /* Cannot happen after the checks above (the layout is fixed); never
         * clean up a failed decode (see above). */
        reject(h, ARMFW_E_MESSAGE);
        return;
    }
    h->plan.utime = m.utime;
    h->plan.plan_id = m.plan_id;
    h->plan.shaping = m.shaping;
    h->plan.tolerance_q16 = m.tolerance_q16;
    for (j = 0; j < ARM_NUM_JOINTS; ++j) {
        h->plan.tube_q16[j] = m.tube_q16[j];
        h->plan.max_velocity_q16[j] = m.max_velocity_q16[j];
        h->plan.max_accel_q16[j] = m.max_accel_q16[j];
    }
    h->plan.count = (uint32_t)m.count;
    for (i = 0; i < m.count; ++i) {
        for (j = 0; j < ARM_NUM_JOINTS; ++j) {
            h->plan.waypoints_q16[i][j] = m.waypoints_q16[i][j];
        }
    }
    armsil_plan_t_decode_cleanup(&m);
    r = fw_node_on_plan(&h->node, &h->plan, &ack);
    if (r != FW_PLAN_DEFERRED) {
        publish_status(h, &ack);
    }
}

static void on_plan_reply(hal_lcm_t *h, const void *data, int size)
{
    armsil_plan_reply_t m;
    int64_t utime;
    const uint8_t *b = (const uint8_t *)data;
    int32_t len;
    int n;
    /* The generated decoder allocates the message string before checking
     * its length against the buffer, so the length is checked here first. */
    if (size < 8 || be64(b) != __armsil_plan_reply_t_get_hash() || size < REPLY_STRING_OFFSET + 4) {
        reject(h, ARMFW_E_MESSAGE);
        return;
    }
    len = (int32_t)be32(b + REPLY_STRING_OFFSET);
    if (len < 1 || len > size || size != REPLY_FIXED_BYTES + len) {
        reject(h, ARMFW_E_MESSAGE);
        return;
    }
    n = armsil_plan_reply_t_decode(data, 0, size, &m);
    if (n < 0) {
        reject(h, ARMFW_E_MESSAGE);
        return;
    }
    utime = m.utime;
    armsil_plan_reply_t_decode_cleanup(&m);
    if (n != size) {
        reject(h, ARMFW_E_MESSAGE); /* bytes after the message */
        return;
    }
    fw_node_on_heartbeat(&h->node, utime);
}

int hal_lcm_init(hal_lcm_t *h, const fw_node_cfg_t *cfg, hal_lcm_publish_fn publish, void *ctx)
{
    if (h == 0 || publish == 0) {
        return ARMFW_E_NULL;
    }
    memset(h, 0, sizeof *h);
    h->publish = publish;
    h->ctx = ctx;
    return fw_node_init(&h->node, cfg);
}

void hal_lcm_receive(hal_lcm_t *h, const char *channel, const void *data, int size)
{
    ++h->received;
    if (strcmp(channel, CH_SENSOR) == 0) {
        on_sensor(h, data, size);
    } else if (strcmp(channel, CH_PLAN) == 0) {
        on_plan(h, data, size);
    } else if (strcmp(channel, CH_PLAN_REPLY) == 0) {
        on_plan_reply(h, data, size);
    }
}
