#include "armfw/pil_msg.h"

/* Explicit byte-by-byte little-endian access: the payload sits at an odd
 * offset in the frame, and the host (x86-64) and the target (Cortex-M4)
 * must produce the same bytes whatever their alignment rules. */
static uint8_t *put8(uint8_t *p, uint8_t v)
{
    *p = v;
    return p + 1;
}

static uint8_t *put16(uint8_t *p, uint16_t v)
{
    p[0] = (uint8_t)v;
    p[1] = (uint8_t)(v >> 8);
    return p + 2;
}

static uint8_t *put32(uint8_t *p, uint32_t v)
{
    for (int i = 0; i < 4; i++)
        p[i] = (uint8_t)(v >> (8 * i));
    return p + 4;
}

static uint8_t *put64(uint8_t *p, uint64_t v)
{
    for (int i = 0; i < 8; i++)
        p[i] = (uint8_t)(v >> (8 * i));
    return p + 8;
}

static uint8_t *put32s(uint8_t *p, const int32_t *v, int n)
{
    for (int i = 0; i < n; i++)
        p = put32(p, (uint32_t)v[i]);
    return p;
}

static uint16_t get16(const uint8_t **pp)
{
    const uint8_t *p = *pp;
    *pp = p + 2;
    return (uint16_t)(p[0] | (p[1] << 8));
}

static uint32_t get32(const uint8_t **pp)
{
    const uint8_t *p = *pp;
    uint32_t v = 0;
    for (int i = 3; i >= 0; i--)
        v = (v << 8) | p[i];
    *pp = p + 4;
    return v;
}

static uint64_t get64(const uint8_t **pp)
{
    const uint8_t *p = *pp;
    uint64_t v = 0;
    for (int i = 7; i >= 0; i--)
        v = (v << 8) | p[i];
    *pp = p + 8;
    return v;
}

static uint8_t get8(const uint8_t **pp)
{
    const uint8_t v = **pp;
    (*pp)++;
    return v;
}

/* Two's complement reinterpretation without implementation-defined
 * conversions of out-of-range unsigned values. */
static int32_t s32(uint32_t v)
{
    return v <= (uint32_t)INT32_MAX ? (int32_t)v : -(int32_t)(~v) - 1;
}

static int64_t s64(uint64_t v)
{
    return v <= (uint64_t)INT64_MAX ? (int64_t)v : -(int64_t)(~v) - 1;
}

static int16_t s16(uint16_t v) { return (int16_t)(v <= 0x7FFFu ? (int)v : (int)v - 0x10000); }

static int8_t s8(uint8_t v) { return (int8_t)(v <= 0x7Fu ? (int)v : (int)v - 0x100); }

static void get32s(const uint8_t **pp, int32_t *v, int n)
{
    for (int i = 0; i < n; i++)
        v[i] = s32(get32(pp));
}

const frame_rule_t pil_rules_to_target[] = {
    {PIL_MSG_SENSOR, PIL_LEN_SENSOR, PIL_LEN_SENSOR, 0},
    {PIL_MSG_PLAN_BEGIN, PIL_LEN_PLAN_BEGIN, PIL_LEN_PLAN_BEGIN, 0},
    {PIL_MSG_PLAN_POINTS, PIL_LEN_POINTS_HEADER + PIL_LEN_WAYPOINT,
     PIL_LEN_POINTS_HEADER + PIL_POINTS_PER_FRAME * PIL_LEN_WAYPOINT, PIL_LEN_WAYPOINT},
    {PIL_MSG_HEARTBEAT, PIL_LEN_HEARTBEAT, PIL_LEN_HEARTBEAT, 0},
    {PIL_MSG_REJECT, PIL_LEN_REJECT, PIL_LEN_REJECT, 0},
    {PIL_MSG_STATS_REQUEST, 0, 0, 0},
    {PIL_MSG_CONFIG, PIL_LEN_CONFIG, PIL_LEN_CONFIG, 0},
};
const size_t pil_rules_to_target_count = sizeof pil_rules_to_target / sizeof pil_rules_to_target[0];

const frame_rule_t pil_rules_to_host[] = {
    {PIL_MSG_HELLO, PIL_LEN_HELLO, PIL_LEN_HELLO, 0},
    {PIL_MSG_ACTUATOR, PIL_LEN_ACTUATOR, PIL_LEN_ACTUATOR, 0},
    {PIL_MSG_STATUS, PIL_LEN_STATUS, PIL_LEN_STATUS, 0},
    {PIL_MSG_DONE, PIL_LEN_DONE, PIL_LEN_DONE, 0},
    {PIL_MSG_LINK_STATS, PIL_LEN_LINK_STATS, PIL_LEN_LINK_STATS, 0},
};
const size_t pil_rules_to_host_count = sizeof pil_rules_to_host / sizeof pil_rules_to_host[0];

size_t pil_pack_sensor(uint8_t *p, const pil_sensor_t *m)
{
    uint8_t *q = p;
    q = put64(q, (uint64_t)m->utime);
    q = put64(q, (uint64_t)m->tick);
    q = put32s(q, m->encoder_counts, 3);
    return (size_t)(q - p);
}

int pil_unpack_sensor(const uint8_t *p, size_t len, pil_sensor_t *m)
{
    if (len != PIL_LEN_SENSOR)
        return -1;
    m->utime = s64(get64(&p));
    m->tick = s64(get64(&p));
    get32s(&p, m->encoder_counts, 3);
    return 0;
}

size_t pil_pack_plan_begin(uint8_t *p, const pil_plan_begin_t *m)
{
    uint8_t *q = p;
    q = put64(q, (uint64_t)m->utime);
    q = put32(q, (uint32_t)m->plan_id);
    q = put8(q, (uint8_t)m->shaping);
    q = put32(q, (uint32_t)m->tolerance_q16);
    q = put32s(q, m->tube_q16, 3);
    q = put32s(q, m->max_velocity_q16, 3);
    q = put32s(q, m->max_accel_q16, 3);
    q = put16(q, m->count);
    return (size_t)(q - p);
}

int pil_unpack_plan_begin(const uint8_t *p, size_t len, pil_plan_begin_t *m)
{
    if (len != PIL_LEN_PLAN_BEGIN)
        return -1;
    m->utime = s64(get64(&p));
    m->plan_id = s32(get32(&p));
    m->shaping = s8(get8(&p));
    m->tolerance_q16 = s32(get32(&p));
    get32s(&p, m->tube_q16, 3);
    get32s(&p, m->max_velocity_q16, 3);
    get32s(&p, m->max_accel_q16, 3);
    m->count = get16(&p);
    return 0;
}

size_t pil_pack_plan_points(uint8_t *p, const pil_plan_points_t *m)
{
    uint8_t *q = p;
    unsigned k = m->count;
    if (k < 1u)
        k = 1u;
    if (k > PIL_POINTS_PER_FRAME)
        k = PIL_POINTS_PER_FRAME;
    q = put32(q, (uint32_t)m->plan_id);
    q = put16(q, m->first);
    for (unsigned i = 0; i < k; i++)
        q = put32s(q, m->waypoints_q16[i], 3);
    return (size_t)(q - p);
}

int pil_unpack_plan_points(const uint8_t *p, size_t len, pil_plan_points_t *m)
{
    if (len < PIL_LEN_POINTS_HEADER + PIL_LEN_WAYPOINT ||
        len > PIL_LEN_POINTS_HEADER + PIL_POINTS_PER_FRAME * PIL_LEN_WAYPOINT ||
        (len - PIL_LEN_POINTS_HEADER) % PIL_LEN_WAYPOINT != 0u)
        return -1;
    m->plan_id = s32(get32(&p));
    m->first = get16(&p);
    m->count = (uint8_t)((len - PIL_LEN_POINTS_HEADER) / PIL_LEN_WAYPOINT);
    for (unsigned i = 0; i < m->count; i++)
        get32s(&p, m->waypoints_q16[i], 3);
    return 0;
}

size_t pil_pack_heartbeat(uint8_t *p, int64_t utime) { return (size_t)(put64(p, (uint64_t)utime) - p); }

int pil_unpack_heartbeat(const uint8_t *p, size_t len, int64_t *utime)
{
    if (len != PIL_LEN_HEARTBEAT)
        return -1;
    *utime = s64(get64(&p));
    return 0;
}

size_t pil_pack_reject(uint8_t *p, int32_t code) { return (size_t)(put32(p, (uint32_t)code) - p); }

int pil_unpack_reject(const uint8_t *p, size_t len, int32_t *code)
{
    if (len != PIL_LEN_REJECT)
        return -1;
    *code = s32(get32(&p));
    return 0;
}

size_t pil_pack_config(uint8_t *p, const pil_config_t *m)
{
    uint8_t *q = p;
    q = put32(q, m->tick_us);
    q = put32(q, (uint32_t)m->heartbeat_timeout_ticks);
    q = put8(q, m->tick_source);
    return (size_t)(q - p);
}

int pil_unpack_config(const uint8_t *p, size_t len, pil_config_t *m)
{
    if (len != PIL_LEN_CONFIG)
        return -1;
    m->tick_us = get32(&p);
    m->heartbeat_timeout_ticks = s32(get32(&p));
    m->tick_source = get8(&p);
    return 0;
}

size_t pil_pack_hello(uint8_t *p, const pil_hello_t *m)
{
    uint8_t *q = p;
    q = put16(q, m->protocol);
    q = put16(q, m->queue_capacity);
    q = put8(q, m->points_per_frame);
    q = put32(q, m->tick_us);
    q = put32(q, (uint32_t)m->heartbeat_timeout_ticks);
    return (size_t)(q - p);
}

int pil_unpack_hello(const uint8_t *p, size_t len, pil_hello_t *m)
{
    if (len != PIL_LEN_HELLO)
        return -1;
    m->protocol = get16(&p);
    m->queue_capacity = get16(&p);
    m->points_per_frame = get8(&p);
    m->tick_us = get32(&p);
    m->heartbeat_timeout_ticks = s32(get32(&p));
    return 0;
}

size_t pil_pack_actuator(uint8_t *p, const pil_actuator_t *m)
{
    uint8_t *q = p;
    q = put64(q, (uint64_t)m->utime);
    q = put64(q, (uint64_t)m->tick);
    q = put32s(q, m->voltage_q16, 3);
    q = put8(q, (uint8_t)m->mode);
    return (size_t)(q - p);
}

int pil_unpack_actuator(const uint8_t *p, size_t len, pil_actuator_t *m)
{
    if (len != PIL_LEN_ACTUATOR)
        return -1;
    m->utime = s64(get64(&p));
    m->tick = s64(get64(&p));
    get32s(&p, m->voltage_q16, 3);
    m->mode = s8(get8(&p));
    return 0;
}

size_t pil_pack_status(uint8_t *p, const pil_status_t *m)
{
    uint8_t *q = p;
    q = put64(q, (uint64_t)m->utime);
    q = put64(q, (uint64_t)m->tick);
    q = put8(q, (uint8_t)m->mode);
    q = put32(q, (uint32_t)m->plan_id);
    q = put16(q, (uint16_t)m->waypoint_index);
    q = put16(q, (uint16_t)m->waypoint_count);
    q = put32s(q, m->reference_q16, 3);
    q = put32s(q, m->measured_q16, 3);
    q = put32s(q, m->error_q16, 3);
    q = put32s(q, m->voltage_q16, 3);
    q = put32s(q, m->kp_q16, 3);
    q = put32s(q, m->ki_q16, 3);
    q = put32s(q, m->kd_q16, 3);
    q = put32(q, (uint32_t)m->fault_flags);
    q = put32(q, (uint32_t)m->last_error);
    q = put32(q, (uint32_t)m->rejected_plans);
    q = put32(q, (uint32_t)m->rejected_messages);
    q = put32(q, (uint32_t)m->missed_ticks);
    q = put32(q, (uint32_t)m->tube_breaches);
    q = put32(q, (uint32_t)m->speed_scale_q16);
    return (size_t)(q - p);
}

int pil_unpack_status(const uint8_t *p, size_t len, pil_status_t *m)
{
    if (len != PIL_LEN_STATUS)
        return -1;
    m->utime = s64(get64(&p));
    m->tick = s64(get64(&p));
    m->mode = s8(get8(&p));
    m->plan_id = s32(get32(&p));
    m->waypoint_index = s16(get16(&p));
    m->waypoint_count = s16(get16(&p));
    get32s(&p, m->reference_q16, 3);
    get32s(&p, m->measured_q16, 3);
    get32s(&p, m->error_q16, 3);
    get32s(&p, m->voltage_q16, 3);
    get32s(&p, m->kp_q16, 3);
    get32s(&p, m->ki_q16, 3);
    get32s(&p, m->kd_q16, 3);
    m->fault_flags = s32(get32(&p));
    m->last_error = s32(get32(&p));
    m->rejected_plans = s32(get32(&p));
    m->rejected_messages = s32(get32(&p));
    m->missed_ticks = s32(get32(&p));
    m->tube_breaches = s32(get32(&p));
    m->speed_scale_q16 = s32(get32(&p));
    return 0;
}

size_t pil_pack_done(uint8_t *p, const pil_done_t *m)
{
    uint8_t *q = p;
    q = put8(q, m->seq);
    q = put32(q, (uint32_t)m->result);
    return (size_t)(q - p);
}

int pil_unpack_done(const uint8_t *p, size_t len, pil_done_t *m)
{
    if (len != PIL_LEN_DONE)
        return -1;
    m->seq = get8(&p);
    m->result = s32(get32(&p));
    return 0;
}

size_t pil_pack_link_stats(uint8_t *p, const pil_link_stats_t *m)
{
    uint8_t *q = p;
    q = put32(q, m->frames);
    for (int i = 0; i < FRAME_DROP_COUNT; i++)
        q = put32(q, m->dropped[i]);
    q = put32(q, m->seq_gaps);
    q = put32(q, m->skipped_bytes);
    q = put32(q, m->uart_overruns);
    q = put32(q, m->plans_abandoned);
    q = put32(q, m->stack_used);
    return (size_t)(q - p);
}

int pil_unpack_link_stats(const uint8_t *p, size_t len, pil_link_stats_t *m)
{
    if (len != PIL_LEN_LINK_STATS)
        return -1;
    m->frames = get32(&p);
    for (int i = 0; i < FRAME_DROP_COUNT; i++)
        m->dropped[i] = get32(&p);
    m->seq_gaps = get32(&p);
    m->skipped_bytes = get32(&p);
    m->uart_overruns = get32(&p);
    m->plans_abandoned = get32(&p);
    m->stack_used = get32(&p);
    return 0;
}
