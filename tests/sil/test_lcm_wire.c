/* The LCM wire layer (firmware/hal/lcm/lcm_wire.c) against the generated LCM
 * encoders: the raw plan_t / plan_reply_t checks accept exactly what the
 * encoder writes and refuse every truncation, trailing byte and foreign
 * fingerprint; the status_t clock is read where the encoder put it; and the
 * one status field list (armfw/status_fields.h) has the fields, widths and
 * order of status_t.lcm, so the copies it drives (SIL status_t, serial
 * STATUS) carry the same values. */
#include "armsil_test.h"

#include <stdlib.h>
#include <string.h>

#include "armfw/hal/hal_lcm.h"
#include "armfw/hal/lcm_wire.h"
#include "armfw/proto/pil_msg.h"
#include "armsil_plan_reply_t.h"
#include "armsil_plan_t.h"
#include "armsil_sensor_t.h"
#include "armsil_status_t.h"

/* An encoded plan_t of `count` waypoints; the caller frees it. */
static uint8_t *encode_plan(int count, int *size)
{
    armsil_plan_t m;
    int32_t rows[TRACKER_CAPACITY + 8][3];
    int32_t *ptrs[TRACKER_CAPACITY + 8];
    uint8_t *buf;
    memset(&m, 0, sizeof m);
    m.utime = 1234;
    m.plan_id = 7;
    m.tolerance_q16 = 1000;
    m.count = (int16_t)count;
    for (int i = 0; i < count; ++i) {
        rows[i][0] = i;
        rows[i][1] = -i;
        rows[i][2] = 3 * i;
        ptrs[i] = rows[i];
    }
    m.waypoints_q16 = ptrs;
    *size = armsil_plan_t_encoded_size(&m);
    buf = malloc((size_t)*size + 1);
    assert_int_equal(armsil_plan_t_encode(buf, 0, *size, &m), *size);
    return buf;
}

static uint8_t *encode_reply(const char *message, int *size)
{
    armsil_plan_reply_t m;
    uint8_t *buf;
    memset(&m, 0, sizeof m);
    m.utime = 5000;
    m.message = (char *)message;
    *size = armsil_plan_reply_t_encoded_size(&m);
    buf = malloc((size_t)*size + 1);
    assert_int_equal(armsil_plan_reply_t_encode(buf, 0, *size, &m), *size);
    return buf;
}

static void test_big_endian_readers_read_twos_complement(void **st)
{
    const uint8_t a[8] = {0x12, 0x34, 0x56, 0x78, 0x9a, 0xbc, 0xde, 0xf0};
    const uint8_t ones[8] = {0xff, 0xff, 0xff, 0xff, 0xff, 0xff, 0xff, 0xff};
    const uint8_t min[8] = {0x80, 0, 0, 0, 0, 0, 0, 0};
    (void)st;
    assert_int_equal(lcm_wire_be32(a), 0x12345678u);
    assert_true(lcm_wire_be64(a) == (int64_t)0x123456789abcdef0LL);
    assert_true(lcm_wire_be64(ones) == -1);
    assert_true(lcm_wire_be64(min) == INT64_MIN);
}

static void test_plan_check_accepts_what_the_encoder_writes(void **st)
{
    const int counts[] = {0, 1, 20, TRACKER_CAPACITY};
    (void)st;
    for (size_t k = 0; k < sizeof counts / sizeof counts[0]; ++k) {
        int size;
        int count = -1;
        uint8_t *b = encode_plan(counts[k], &size);
        assert_int_equal(size, LCM_WIRE_PLAN_HEADER_BYTES + LCM_WIRE_PLAN_WAYPOINT_BYTES * counts[k] +
                                   (int)MSG_AUTH_TAIL_BYTES);
        assert_int_equal(lcm_wire_check_plan(b, (size_t)size, __armsil_plan_t_get_hash(),
                                             TRACKER_CAPACITY, &count),
                         ARMFW_OK);
        assert_int_equal(count, counts[k]);
        free(b);
    }
}

static void test_plan_check_refuses_truncation_trailing_bytes_and_other_types(void **st)
{
    int size;
    uint8_t *b = encode_plan(5, &size);
    const int64_t hash = __armsil_plan_t_get_hash();
    (void)st;
    for (int n = 0; n < size; ++n) {
        assert_int_equal(lcm_wire_check_plan(b, (size_t)n, hash, TRACKER_CAPACITY, NULL),
                         ARMFW_E_MESSAGE);
    }
    b[size] = 0;
    assert_int_equal(lcm_wire_check_plan(b, (size_t)size + 1, hash, TRACKER_CAPACITY, NULL),
                     ARMFW_E_MESSAGE);
    assert_int_equal(lcm_wire_check_plan(NULL, 0, hash, TRACKER_CAPACITY, NULL), ARMFW_E_MESSAGE);
    /* Another fingerprint: a sensor_t on the plan channel. */
    assert_int_equal(lcm_wire_check_plan(b, (size_t)size, __armsil_sensor_t_get_hash(),
                                         TRACKER_CAPACITY, NULL),
                     ARMFW_E_MESSAGE);
    b[3] ^= 0x01u;
    assert_int_equal(lcm_wire_check_plan(b, (size_t)size, hash, TRACKER_CAPACITY, NULL),
                     ARMFW_E_MESSAGE);
    b[3] ^= 0x01u;
    /* A count that disagrees with the length, and a negative count. */
    b[LCM_WIRE_PLAN_COUNT_OFFSET + 1] = 6;
    assert_int_equal(lcm_wire_check_plan(b, (size_t)size, hash, TRACKER_CAPACITY, NULL),
                     ARMFW_E_MESSAGE);
    b[LCM_WIRE_PLAN_COUNT_OFFSET] = 0xff;
    b[LCM_WIRE_PLAN_COUNT_OFFSET + 1] = 0xff;
    assert_int_equal(lcm_wire_check_plan(b, (size_t)size, hash, TRACKER_CAPACITY, NULL),
                     ARMFW_E_MESSAGE);
    free(b);
}

static void test_plan_longer_than_the_queue_is_refused_as_too_long(void **st)
{
    int size;
    int count = -1;
    uint8_t *b = encode_plan(TRACKER_CAPACITY + 1, &size);
    (void)st;
    assert_int_equal(lcm_wire_check_plan(b, (size_t)size, __armsil_plan_t_get_hash(),
                                         TRACKER_CAPACITY, &count),
                     ARMFW_E_PLAN_TOO_LONG);
    assert_int_equal(count, TRACKER_CAPACITY + 1);
    /* The capacity is the caller's (the PIL bridge passes the target's). */
    assert_int_equal(lcm_wire_check_plan(b, (size_t)size, __armsil_plan_t_get_hash(),
                                         TRACKER_CAPACITY + 1, NULL),
                     ARMFW_OK);
    free(b);
}

static void test_reply_check_accepts_the_encoder_and_refuses_bad_lengths(void **st)
{
    const char *messages[] = {"", "no path", "a somewhat longer reason for the planner's answer"};
    const int64_t hash = __armsil_plan_reply_t_get_hash();
    (void)st;
    for (size_t k = 0; k < sizeof messages / sizeof messages[0]; ++k) {
        int size;
        uint8_t *b = encode_reply(messages[k], &size);
        assert_int_equal(size, LCM_WIRE_REPLY_FIXED_BYTES + (int)strlen(messages[k]) + 1);
        assert_int_equal(lcm_wire_check_plan_reply(b, (size_t)size, hash), ARMFW_OK);
        for (int n = 0; n < size; ++n) {
            assert_int_equal(lcm_wire_check_plan_reply(b, (size_t)n, hash), ARMFW_E_MESSAGE);
        }
        b[size] = 0;
        assert_int_equal(lcm_wire_check_plan_reply(b, (size_t)size + 1, hash), ARMFW_E_MESSAGE);
        assert_int_equal(lcm_wire_check_plan_reply(b, (size_t)size, __armsil_plan_t_get_hash()),
                         ARMFW_E_MESSAGE);
        /* A string length of 0 (no NUL), one too long, and one past any buffer. */
        memset(b + LCM_WIRE_REPLY_STRING_OFFSET, 0, 4);
        assert_int_equal(lcm_wire_check_plan_reply(b, (size_t)size, hash), ARMFW_E_MESSAGE);
        b[LCM_WIRE_REPLY_STRING_OFFSET + 3] = (uint8_t)(strlen(messages[k]) + 2);
        assert_int_equal(lcm_wire_check_plan_reply(b, (size_t)size, hash), ARMFW_E_MESSAGE);
        memset(b + LCM_WIRE_REPLY_STRING_OFFSET, 0xff, 4);
        assert_int_equal(lcm_wire_check_plan_reply(b, (size_t)size, hash), ARMFW_E_MESSAGE);
        free(b);
    }
}

/* A status whose every field has a different value in every byte. */
static void distinct_status(fw_status_msg_t *s)
{
    uint64_t k = 0;
#define FILL(name, bits) s->name = (int##bits##_t)(0x8899aabbccddeeffULL - 0x0102030405060708ULL * ++k);
#define FILL_ARRAY(name, bits)                                                              \
    for (int j = 0; j < ARM_NUM_JOINTS; ++j) {                                              \
        s->name[j] = (int##bits##_t)(0x8899aabbccddeeffULL - 0x0102030405060708ULL * ++k); \
    }
    ARMFW_STATUS_MSG_FIELDS(FILL, FILL_ARRAY)
#undef FILL
#undef FILL_ARRAY
}

static void test_status_field_list_has_the_lcm_fields_widths_and_order(void **st)
{
    fw_status_msg_t want;
    armsil_status_t lcm;
    armsil_status_t back;
    pil_status_t pil;
    uint8_t lcm_bytes[HAL_LCM_MAX_FIXED_MSG];
    uint8_t pil_bytes[PIL_LEN_STATUS];
    size_t off = 0;
    (void)st;
    distinct_status(&want);
    {
        const fw_status_msg_t *src = &want;
        armsil_status_t *dst = &lcm;
        memset(&lcm, 0, sizeof lcm);
        ARMFW_STATUS_COPY_FIELDS(ARMFW_STATUS_MSG_FIELDS);
    }
    lcm.auth_seq = 0x0102030405060708;
    for (int i = 0; i < (int)MSG_AUTH_MAC_BYTES; ++i) {
        lcm.auth_mac[i] = (int8_t)(0x40 + i);
    }
    {
        const fw_status_msg_t *src = &want;
        pil_status_t *dst = &pil;
        ARMFW_STATUS_COPY_FIELDS(ARMFW_STATUS_MSG_FIELDS);
    }
    assert_int_equal(armsil_status_t_encoded_size(&lcm), LCM_WIRE_STATUS_BYTES);
    assert_int_equal(armsil_status_t_encode(lcm_bytes, 0, (int)sizeof lcm_bytes, &lcm),
                     LCM_WIRE_STATUS_BYTES);
    assert_int_equal(pil_pack_status(pil_bytes, &pil), ARMFW_STATUS_MSG_WIRE_BYTES);
    /* Field by field in list order: LCM writes it big-endian after the
     * fingerprint, the serial link little-endian; the values are the same. */
#define SAME_BYTES(name, bits)                                                                 \
    for (size_t i = 0; i < (bits) / 8u; ++i) {                                                 \
        if (lcm_bytes[LCM_WIRE_FINGERPRINT_BYTES + off + i] != pil_bytes[off + (bits) / 8u - 1u - i]) \
            fail_msg("status field %s: LCM and serial bytes differ at byte %zu", #name, i);    \
    }                                                                                          \
    off += (bits) / 8u;
#define SAME_BYTES_ARRAY(name, bits)             \
    for (int j = 0; j < ARM_NUM_JOINTS; ++j) {   \
        SAME_BYTES(name, bits)                   \
    }
    ARMFW_STATUS_MSG_FIELDS(SAME_BYTES, SAME_BYTES_ARRAY)
    assert_int_equal(off, ARMFW_STATUS_MSG_WIRE_BYTES);
    /* Right after the list, and last: the authentication tail (msg_auth.h). */
    assert_int_equal(LCM_WIRE_FINGERPRINT_BYTES + off + MSG_AUTH_TAIL_BYTES, LCM_WIRE_STATUS_BYTES);
    assert_true(msg_auth_seq(lcm_bytes, LCM_WIRE_STATUS_BYTES) == lcm.auth_seq);
    for (size_t i = 0; i < MSG_AUTH_MAC_BYTES; ++i) {
        assert_int_equal(lcm_bytes[LCM_WIRE_STATUS_BYTES - MSG_AUTH_MAC_BYTES + i], 0x40 + i);
    }
    /* And the generated decoder gives back every value of the list. */
    assert_int_equal(armsil_status_t_decode(lcm_bytes, 0, LCM_WIRE_STATUS_BYTES, &back),
                     LCM_WIRE_STATUS_BYTES);
#define SAME_VALUE(name, bits) assert_true(back.name == want.name);
#define SAME_VALUE_ARRAY(name, bits) assert_memory_equal(back.name, want.name, sizeof want.name);
    ARMFW_STATUS_MSG_FIELDS(SAME_VALUE, SAME_VALUE_ARRAY)
}

static void test_status_clock_reads_utime_and_tick_where_the_encoder_put_them(void **st)
{
    armsil_status_t m;
    uint8_t buf[HAL_LCM_MAX_FIXED_MSG];
    const int64_t hash = __armsil_status_t_get_hash();
    int64_t utime = 0;
    int64_t tick = 0;
    int n;
    (void)st;
    memset(&m, 0, sizeof m);
    m.utime = INT64_MIN + 5;
    m.tick = -2;
    m.plan_id = 9;
    n = armsil_status_t_encode(buf, 0, (int)sizeof buf, &m);
    assert_int_equal(n, LCM_WIRE_STATUS_BYTES);
    assert_int_equal(lcm_wire_status_clock(buf, (size_t)n, hash, &utime, &tick), ARMFW_OK);
    assert_true(utime == INT64_MIN + 5);
    assert_true(tick == -2);
    m.utime = 123456789;
    m.tick = 123456;
    (void)armsil_status_t_encode(buf, 0, (int)sizeof buf, &m);
    assert_int_equal(lcm_wire_status_clock(buf, (size_t)n, hash, &utime, &tick), ARMFW_OK);
    assert_true(utime == 123456789 && tick == 123456);
    /* Wrong length or fingerprint: refused, nothing written. */
    utime = tick = 77;
    assert_int_equal(lcm_wire_status_clock(buf, (size_t)n - 1, hash, &utime, &tick), ARMFW_E_MESSAGE);
    assert_int_equal(lcm_wire_status_clock(buf, (size_t)n + 1, hash, &utime, &tick), ARMFW_E_MESSAGE);
    assert_int_equal(lcm_wire_status_clock(buf, (size_t)n, __armsil_plan_t_get_hash(), &utime, &tick),
                     ARMFW_E_MESSAGE);
    assert_true(utime == 77 && tick == 77);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_big_endian_readers_read_twos_complement),
        cmocka_unit_test(test_plan_check_accepts_what_the_encoder_writes),
        cmocka_unit_test(test_plan_check_refuses_truncation_trailing_bytes_and_other_types),
        cmocka_unit_test(test_plan_longer_than_the_queue_is_refused_as_too_long),
        cmocka_unit_test(test_reply_check_accepts_the_encoder_and_refuses_bad_lengths),
        cmocka_unit_test(test_status_field_list_has_the_lcm_fields_widths_and_order),
        cmocka_unit_test(test_status_clock_reads_utime_and_tick_where_the_encoder_put_them),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
