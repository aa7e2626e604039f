#include "armfw/hal/hal_lcm.h"

#include <stddef.h>
#include <string.h>

#include "armfw/hal/lcm_wire.h"
#include "armfw/msg_auth.h"
#include "armsil_actuator_t.h"
#include "armsil_plan_reply_t.h"
#include "armsil_plan_t.h"
#include "armsil_sensor_t.h"
#include "armsil_status_t.h"

/* The generated status_t has the fields of ARMFW_STATUS_MSG_FIELDS, of the
 * same types, in the same order (so fw_status_msg_t, declared from the list,
 * has its layout field for field), then the authentication tail
 * (armfw/msg_auth.h), and no other field. */
#define SAME_AS_LCM(name, bits)                                                           \
    _Static_assert(_Generic(((armsil_status_t *)0)->name, int##bits##_t: 1, default: 0) &&  \
                       offsetof(armsil_status_t, name) == offsetof(fw_status_msg_t, name), \
                   "status_t." #name " is not the int" #bits "_t of ARMFW_STATUS_MSG_FIELDS");
#define SAME_AS_LCM_ARRAY(name, bits)                                                       \
    _Static_assert(_Generic(((armsil_status_t *)0)->name[0], int##bits##_t: 1, default: 0) && \
                       sizeof(((armsil_status_t *)0)->name) ==                               \
                           sizeof(((fw_status_msg_t *)0)->name) &&                           \
                       offsetof(armsil_status_t, name) == offsetof(fw_status_msg_t, name),   \
                   "status_t." #name " is not the int" #bits "_t[3] of ARMFW_STATUS_MSG_FIELDS");
ARMFW_STATUS_MSG_FIELDS(SAME_AS_LCM, SAME_AS_LCM_ARRAY)
_Static_assert(offsetof(armsil_status_t, auth_seq) == sizeof(fw_status_msg_t) &&
                   offsetof(armsil_status_t, auth_mac) ==
                       sizeof(fw_status_msg_t) + MSG_AUTH_SEQ_BYTES &&
                   sizeof(((armsil_status_t *)0)->auth_mac) == MSG_AUTH_MAC_BYTES &&
                   sizeof(armsil_status_t) == sizeof(fw_status_msg_t) + MSG_AUTH_TAIL_BYTES,
               "status_t is not ARMFW_STATUS_MSG_FIELDS followed by the authentication tail");

static void publish_status(hal_lcm_t *h, const fw_status_msg_t *src)
{
    armsil_status_t m;
    armsil_status_t *dst = &m;
    int n;
    memset(&m, 0, sizeof m);
    ARMFW_STATUS_COPY_FIELDS(ARMFW_STATUS_MSG_FIELDS);
    n = armsil_status_t_encode(h->st_buf, 0, (int)sizeof h->st_buf, &m);
    if (n > 0 && msg_auth_sign(&h->key, h->st_buf, (size_t)n, ++h->status_seq) == ARMFW_OK) {
        h->publish(h->ctx, LCM_WIRE_CH_STATUS, h->st_buf, n);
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
    if (n > 0 && msg_auth_sign(&h->key, h->act_buf, (size_t)n, ++h->actuator_seq) == ARMFW_OK) {
        h->publish(h->ctx, LCM_WIRE_CH_ACTUATOR, h->act_buf, n);
        ++h->published;
    }
}

/* LCM hands sizes as int; a negative one is an empty message. */
static size_t wire_size(int size)
{
    return size < 0 ? 0u : (size_t)size;
}

static void reject(hal_lcm_t *h, int code)
{
    fw_status_msg_t ack;
    if (fw_node_reject(&h->node, code, &ack)) {
        publish_status(h, &ack);
    }
}

/* The message is from a holder of the run key and newer than the last one
 * accepted on its channel; otherwise it is refused (ARMFW_E_AUTH) and
 * changes nothing else. */
static int authentic(hal_lcm_t *h, msg_auth_channel_t *ch, const void *data, int size)
{
    if (msg_auth_accept(&h->key, ch, (const uint8_t *)data, wire_size(size)) != ARMFW_OK) {
        ++h->rejected_auth;
        reject(h, ARMFW_E_AUTH);
        return 0;
    }
    return 1;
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
    if (!authentic(h, &h->rx_sensor, data, size)) {
        return; /* no answer: the plant's lost-reply rules resend */
    }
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
    if (r == FW_SENSOR_STALE || r == FW_SENSOR_REJECTED) {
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
    armsil_plan_t m;
    fw_status_msg_t ack;
    int i;
    int j;
    int r;
    /* Checked on the raw bytes first: the generated decoder allocates per
     * waypoint and cannot be cleaned up after a failure part-way through. */
    r = lcm_wire_check_plan(data, wire_size(size), __armsil_plan_t_get_hash(), TRACKER_CAPACITY,
                            NULL);
    if (r != ARMFW_OK) {
        reject(h, r);
        return;
    }
    if (!authentic(h, &h->rx_plan, data, size)) {
        return; /* the arm keeps its current plan */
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
    int n;
    /* The generated decoder allocates the message string before checking
     * its length against the buffer, so the length is checked here first. */
    if (lcm_wire_check_plan_reply(data, wire_size(size), __armsil_plan_reply_t_get_hash()) !=
        ARMFW_OK) {
        reject(h, ARMFW_E_MESSAGE);
        return;
    }
    if (!authentic(h, &h->rx_reply, data, size)) {
        return; /* not a heartbeat */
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
    (void)fw_node_on_heartbeat(&h->node, utime); /* counted there if refused */
}

int hal_lcm_init(hal_lcm_t *h, const fw_node_cfg_t *cfg, const uint8_t key[MSG_AUTH_KEY_BYTES],
                 hal_lcm_publish_fn publish, void *ctx)
{
    if (h == 0 || publish == 0 || key == 0) {
        return ARMFW_E_NULL;
    }
    memset(h, 0, sizeof *h);
    hmac_sha256_init(&h->key, key, MSG_AUTH_KEY_BYTES);
    h->publish = publish;
    h->ctx = ctx;
    return fw_node_init(&h->node, cfg);
}

void hal_lcm_receive(hal_lcm_t *h, const char *channel, const void *data, int size)
{
    ++h->received;
    if (strcmp(channel, LCM_WIRE_CH_SENSOR) == 0) {
        on_sensor(h, data, size);
    } else if (strcmp(channel, LCM_WIRE_CH_PLAN) == 0) {
        on_plan(h, data, size);
    } else if (strcmp(channel, LCM_WIRE_CH_PLAN_REPLY) == 0) {
        on_plan_reply(h, data, size);
    }
}
