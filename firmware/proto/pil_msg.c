#include "armfw/proto/pil_msg.h"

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
    {PIL_MSG_RESYNC, 0, 0, 0},
};
const size_t pil_rules_to_target_count = sizeof pil_rules_to_target / sizeof pil_rules_to_target[0];

const frame_rule_t pil_rules_to_host[] = {
    {PIL_MSG_HELLO, PIL_LEN_HELLO, PIL_LEN_HELLO, 0},
    {PIL_MSG_ACTUATOR, PIL_LEN_ACTUATOR, PIL_LEN_ACTUATOR, 0},
    {PIL_MSG_STATUS, PIL_LEN_STATUS, PIL_LEN_STATUS, 0},
    {PIL_MSG_DONE, PIL_LEN_DONE, PIL_LEN_DONE, 0},
    {PIL_MSG_LINK_STATS, PIL_LEN_LINK_STATS, PIL_LEN_LINK_STATS, 0},
    {PIL_MSG_TICK, PIL_LEN_TICK_HEADER, FRAME_MAX_PAYLOAD, 1},
    {PIL_MSG_STATUS_BASE, PIL_LEN_STATUS, PIL_LEN_STATUS, 0},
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
    q = put8(q, m->link_format);
    return (size_t)(q - p);
}

int pil_unpack_config(const uint8_t *p, size_t len, pil_config_t *m)
{
    if (len != PIL_LEN_CONFIG)
        return -1;
    m->tick_us = get32(&p);
    m->heartbeat_timeout_ticks = s32(get32(&p));
    m->tick_source = get8(&p);
    m->link_format = get8(&p);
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

/* STATUS: the fields of ARMFW_STATUS_MSG_FIELDS in order, each at its width
 * (the arrays are int32: put32s/get32s). */
#define PACK_FIELD(name, bits) q = put##bits(q, (uint##bits##_t)m->name);
#define PACK_ARRAY(name, bits) q = put##bits##s(q, m->name, ARM_NUM_JOINTS);
#define UNPACK_FIELD(name, bits) m->name = s##bits(get##bits(&p));
#define UNPACK_ARRAY(name, bits) get##bits##s(&p, m->name, ARM_NUM_JOINTS);

size_t pil_pack_status(uint8_t *p, const pil_status_t *m)
{
    uint8_t *q = p;
    ARMFW_STATUS_MSG_FIELDS(PACK_FIELD, PACK_ARRAY)
    return (size_t)(q - p);
}

int pil_unpack_status(const uint8_t *p, size_t len, pil_status_t *m)
{
    if (len != PIL_LEN_STATUS)
        return -1;
    ARMFW_STATUS_MSG_FIELDS(UNPACK_FIELD, UNPACK_ARRAY)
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

/* ---- TICK: the status as second differences ------------------------------------ */

/* The status fields as one flat list (arrays expanded per joint, in status_t
 * order), each as its two's complement bits in a uint64_t, and their widths. */
#define PIL_FIELD_BITS(name, bits) (bits),
#define PIL_FIELD_BITS_ARRAY(name, bits) (bits), (bits), (bits),
PIL_STATIC_ASSERT(ARM_NUM_JOINTS == 3, "PIL_FIELD_BITS_ARRAY lists three joints");
static const uint8_t status_field_bits[PIL_STATUS_FIELDS] = {
    ARMFW_STATUS_MSG_FIELDS(PIL_FIELD_BITS, PIL_FIELD_BITS_ARRAY)};
PIL_STATIC_ASSERT(sizeof status_field_bits == PIL_STATUS_FIELDS,
                  "PIL_STATUS_FIELDS counts the fields of ARMFW_STATUS_MSG_FIELDS");

#define PIL_TO_BITS(name, bits) v[i++] = (uint64_t)(int64_t)s->name;
#define PIL_TO_BITS_ARRAY(name, bits)            \
    for (int j = 0; j < ARM_NUM_JOINTS; j++)      \
        v[i++] = (uint64_t)(int64_t)s->name[j];
static void status_to_bits(const pil_status_t *s, uint64_t v[PIL_STATUS_FIELDS])
{
    size_t i = 0;
    ARMFW_STATUS_MSG_FIELDS(PIL_TO_BITS, PIL_TO_BITS_ARRAY)
}

/* v (already sign-extended from its field width) back into its field. */
#define PIL_FROM_BITS(name, bits) s->name = (int##bits##_t)s64(v[i++]);
#define PIL_FROM_BITS_ARRAY(name, bits)         \
    for (int j = 0; j < ARM_NUM_JOINTS; j++)     \
        s->name[j] = (int##bits##_t)s64(v[i++]);
static void bits_to_status(const uint64_t v[PIL_STATUS_FIELDS], pil_status_t *s)
{
    size_t i = 0;
    ARMFW_STATUS_MSG_FIELDS(PIL_FROM_BITS, PIL_FROM_BITS_ARRAY)
}

/* The low @p bits of @p v, sign-extended to 64 bits (wrapping arithmetic in
 * the field's own width). */
static uint64_t wrap_to(uint64_t v, unsigned bits)
{
    if (bits >= 64u)
        return v;
    const uint64_t sign = (uint64_t)1 << (bits - 1u);
    v &= (sign << 1) - 1u;
    return (v ^ sign) - sign;
}

/* The value the status would have if every field kept its last change:
 * 2 prev - prev2, in the field's width. */
static uint64_t predict(uint64_t prev, uint64_t prev2, unsigned bits)
{
    return wrap_to(prev + prev - prev2, bits);
}

size_t pil_pack_tick(uint8_t *p, const pil_tick_t *h, const pil_status_t *s,
                     const pil_status_t *prev, const pil_status_t *prev2)
{
    uint64_t v[PIL_STATUS_FIELDS], a[PIL_STATUS_FIELDS], b[PIL_STATUS_FIELDS];
    uint64_t mask = 0;
    status_to_bits(s, v);
    status_to_bits(prev, a);
    status_to_bits(prev2, b);
    uint8_t *q = p + PIL_LEN_TICK_HEADER;
    for (unsigned i = 0; i < PIL_STATUS_FIELDS; i++) {
        const unsigned bits = status_field_bits[i];
        const uint64_t d = wrap_to(v[i] - predict(a[i], b[i], bits), bits);
        if (d == 0u)
            continue;
        mask |= (uint64_t)1 << i;
        /* zigzag: 0, -1, 1, -2, ... -> 0, 1, 2, 3, ...; then 7 bits a byte */
        uint64_t z = (d << 1) ^ ((d >> 63) != 0u ? UINT64_MAX : 0u);
        do {
            if ((size_t)(q - p) >= FRAME_MAX_PAYLOAD)
                return 0;
            const uint8_t low = (uint8_t)(z & 0x7Fu);
            z >>= 7;
            *q++ = (uint8_t)(low | (z != 0u ? 0x80u : 0u));
        } while (z != 0u);
    }
    uint8_t *r = p;
    r = put8(r, h->seq);
    r = put8(r, (uint8_t)h->result);
    r = put8(r, h->flags);
    r = put8(r, h->base_seq);
    (void)put64(r, mask);
    return (size_t)(q - p);
}

int pil_unpack_tick(const uint8_t *p, size_t len, pil_tick_t *h, pil_status_t *s,
                    const pil_status_t *prev, const pil_status_t *prev2)
{
    uint64_t v[PIL_STATUS_FIELDS], a[PIL_STATUS_FIELDS], b[PIL_STATUS_FIELDS];
    if (len < PIL_LEN_TICK_HEADER || len > FRAME_MAX_PAYLOAD)
        return -1;
    const uint8_t *end = p + len;
    h->seq = get8(&p);
    h->result = s8(get8(&p));
    h->flags = get8(&p);
    h->base_seq = get8(&p);
    const uint64_t mask = get64(&p);
    status_to_bits(prev, a);
    status_to_bits(prev2, b);
    for (unsigned i = 0; i < PIL_STATUS_FIELDS; i++) {
        const unsigned bits = status_field_bits[i];
        uint64_t z = 0;
        if (mask & ((uint64_t)1 << i)) {
            unsigned shift = 0;
            uint8_t byte;
            do {
                if (p == end || shift > 63u)
                    return -1; /* cut short, or longer than 64 bits */
                byte = get8(&p);
                z |= (uint64_t)(byte & 0x7Fu) << shift;
                shift += 7u;
            } while (byte & 0x80u);
        }
        const uint64_t d = (z >> 1) ^ ((z & 1u) != 0u ? UINT64_MAX : 0u);
        v[i] = wrap_to(predict(a[i], b[i], bits) + d, bits);
    }
    if (p != end)
        return -1; /* bytes after the last field */
    bits_to_status(v, s);
    return 0;
}
