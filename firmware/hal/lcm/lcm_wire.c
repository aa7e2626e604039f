#include "armfw/hal/lcm_wire.h"

uint32_t lcm_wire_be32(const uint8_t *p)
{
    return ((uint32_t)p[0] << 24) | ((uint32_t)p[1] << 16) | ((uint32_t)p[2] << 8) | p[3];
}

int64_t lcm_wire_be64(const uint8_t *p)
{
    uint64_t v = 0;
    int i;
    for (i = 0; i < 8; ++i) {
        v = (v << 8) | p[i];
    }
    /* Two's complement without an implementation-defined conversion. */
    return v <= (uint64_t)INT64_MAX ? (int64_t)v : -(int64_t)(~v) - 1;
}

/* The fingerprint is there and is @p fingerprint. */
static int has_fingerprint(const uint8_t *b, size_t size, int64_t fingerprint)
{
    return b != NULL && size >= LCM_WIRE_FINGERPRINT_BYTES && lcm_wire_be64(b) == fingerprint;
}

int lcm_wire_check_plan(const void *data, size_t size, int64_t fingerprint, uint32_t capacity,
                        int *count)
{
    const uint8_t *b = (const uint8_t *)data;
    unsigned raw;
    int n;
    if (!has_fingerprint(b, size, fingerprint)) {
        return ARMFW_E_MESSAGE; /* not a plan_t */
    }
    if (size < LCM_WIRE_PLAN_HEADER_BYTES) {
        return ARMFW_E_MESSAGE; /* truncated header */
    }
    raw = ((unsigned)b[LCM_WIRE_PLAN_COUNT_OFFSET] << 8) | b[LCM_WIRE_PLAN_COUNT_OFFSET + 1];
    n = raw >= 0x8000u ? (int)raw - 0x10000 : (int)raw; /* int16 on the wire */
    if (n < 0 ||
        size != (size_t)LCM_WIRE_PLAN_HEADER_BYTES + (size_t)LCM_WIRE_PLAN_WAYPOINT_BYTES * (size_t)n +
                     MSG_AUTH_TAIL_BYTES) {
        return ARMFW_E_MESSAGE; /* truncated, or bytes after the message */
    }
    if (count != NULL) {
        *count = n;
    }
    return (uint32_t)n > capacity ? ARMFW_E_PLAN_TOO_LONG : ARMFW_OK;
}

int lcm_wire_check_plan_reply(const void *data, size_t size, int64_t fingerprint)
{
    const uint8_t *b = (const uint8_t *)data;
    uint32_t len;
    if (!has_fingerprint(b, size, fingerprint) || size < LCM_WIRE_REPLY_STRING_OFFSET + 4) {
        return ARMFW_E_MESSAGE;
    }
    len = lcm_wire_be32(b + LCM_WIRE_REPLY_STRING_OFFSET); /* counts the NUL */
    if (len < 1u || len > size || size != LCM_WIRE_REPLY_FIXED_BYTES + (size_t)len) {
        return ARMFW_E_MESSAGE;
    }
    return ARMFW_OK;
}

int lcm_wire_status_clock(const void *data, size_t size, int64_t fingerprint, int64_t *utime,
                          int64_t *tick)
{
    const uint8_t *b = (const uint8_t *)data;
    if (size != LCM_WIRE_STATUS_BYTES || !has_fingerprint(b, size, fingerprint)) {
        return ARMFW_E_MESSAGE;
    }
    *utime = lcm_wire_be64(b + LCM_WIRE_STATUS_UTIME_OFFSET);
    *tick = lcm_wire_be64(b + LCM_WIRE_STATUS_TICK_OFFSET);
    return ARMFW_OK;
}
