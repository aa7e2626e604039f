/* Tests of the target's link layer (firmware/proto/pil_link.c): frames in,
 * the firmware node, frames out; and that no damage on the line reaches the
 * servo's output.  The link (libarmproto) and the firmware node
 * (libarmfw_app) are the libraries every host program links; the target
 * image compiles the same sources. */
#include "armsil_test.h"

#include <stdlib.h>
#include <string.h>

#include "armfw/proto/pil_link.h"

/* ---- a host "board": what the link writes is decoded back ---------------- */

#define MAX_OUT 64
typedef struct {
    pil_link_t link;
    frame_decoder_t rx; /* decodes what the target sent */
    uint8_t seq;        /* next request sequence number */
    /* Frames received since the last clear(), in order. */
    size_t n;
    uint8_t id[MAX_OUT];
    uint8_t len[MAX_OUT];
    uint8_t payload[MAX_OUT][FRAME_MAX_PAYLOAD];
    /* Every actuator the bridge would publish, as ACTUATOR payloads,
     * concatenated (for comparisons): the ACTUATOR frames, and in the
     * compact format the actuator of each TICK, decoded as the bridge
     * decodes it (pil_bridge.cpp) against the last two statuses. */
    uint8_t *act_log;
    size_t act_bytes, act_cap;
    pil_status_t newest, prev2; /* newest = the TICK base's prev */
    int have_base;
    uint8_t base_seq;
} board_t;

static void log_actuator(board_t *b, const pil_actuator_t *a)
{
    if (b->act_bytes + PIL_LEN_ACTUATOR > b->act_cap) {
        b->act_cap = 2 * (b->act_cap + PIL_LEN_ACTUATOR);
        b->act_log = realloc(b->act_log, b->act_cap);
    }
    b->act_bytes += pil_pack_actuator(b->act_log + b->act_bytes, a);
}

static void out_frame(void *ctx, const frame_t *f)
{
    board_t *b = (board_t *)ctx;
    if (f->id == PIL_MSG_ACTUATOR) {
        pil_actuator_t a;
        assert_int_equal(pil_unpack_actuator(f->payload, f->len, &a), 0);
        log_actuator(b, &a);
    } else if (f->id == PIL_MSG_STATUS || f->id == PIL_MSG_STATUS_BASE) {
        assert_int_equal(pil_unpack_status(f->payload, f->len, &b->newest), 0);
        b->prev2 = b->newest;
        b->have_base = 1;
        b->base_seq = f->seq;
    } else if (f->id == PIL_MSG_TICK) {
        pil_tick_t h;
        pil_status_t s;
        assert_true(b->have_base);
        assert_int_equal(pil_unpack_tick(f->payload, f->len, &h, &s, &b->newest, &b->prev2), 0);
        assert_int_equal(h.base_seq, b->base_seq);
        b->prev2 = b->newest;
        b->newest = s;
        b->base_seq = f->seq;
        pil_actuator_t a = {s.utime, s.tick, {s.voltage_q16[0], s.voltage_q16[1], s.voltage_q16[2]}, s.mode};
        log_actuator(b, &a);
    }
    if (b->n < MAX_OUT) {
        b->id[b->n] = f->id;
        b->len[b->n] = f->len;
        memcpy(b->payload[b->n], f->payload, f->len);
    }
    b->n++;
}

static void board_tx(void *ctx, const uint8_t *bytes, size_t n)
{
    board_t *b = (board_t *)ctx;
    frame_decoder_feed(&b->rx, bytes, n);
}

static board_t *board_new(int32_t heartbeat_timeout_ticks)
{
    board_t *b = calloc(1, sizeof *b);
    fw_node_cfg_t cfg;
    fw_node_default_cfg(&cfg);
    cfg.heartbeat_timeout_ticks = heartbeat_timeout_ticks;
    assert_int_equal(frame_decoder_init(&b->rx, pil_rules_to_host, pil_rules_to_host_count, out_frame,
                                        NULL, b),
                     FRAME_OK);
    assert_int_equal(pil_link_init(&b->link, &cfg, board_tx, b), ARMFW_OK);
    return b;
}

static void board_free(board_t *b)
{
    free(b->act_log);
    free(b);
}

static void clear(board_t *b) { b->n = 0; }

/* Send one request frame; returns the bytes sent into *out if given. */
static size_t request(board_t *b, uint8_t id, const uint8_t *payload, size_t len, uint8_t *out)
{
    uint8_t f[FRAME_MAX_SIZE];
    const int n = frame_encode(f, sizeof f, b->seq++, id, payload, len);
    assert_true(n > 0);
    pil_link_rx(&b->link, f, (size_t)n);
    if (out)
        memcpy(out, f, (size_t)n);
    return (size_t)n;
}

static size_t sensor(board_t *b, int64_t tick, const int32_t counts[3], uint8_t *out)
{
    pil_sensor_t m = {tick * 1000, tick, {counts[0], counts[1], counts[2]}};
    uint8_t p[PIL_LEN_SENSOR];
    return request(b, PIL_MSG_SENSOR, p, pil_pack_sensor(p, &m), out);
}

static pil_done_t last_done(const board_t *b)
{
    pil_done_t d = {0, 0};
    assert_true(b->n > 0 && b->n <= MAX_OUT);
    assert_int_equal(b->id[b->n - 1], PIL_MSG_DONE);
    assert_int_equal(pil_unpack_done(b->payload[b->n - 1], b->len[b->n - 1], &d), 0);
    return d;
}

static pil_status_t last_status(const board_t *b)
{
    pil_status_t s;
    memset(&s, 0, sizeof s);
    for (size_t i = b->n; i-- > 0;) {
        if (i < MAX_OUT && b->id[i] == PIL_MSG_STATUS) {
            assert_int_equal(pil_unpack_status(b->payload[i], b->len[i], &s), 0);
            return s;
        }
    }
    fail_msg("no STATUS frame");
    return s;
}

static int16_t deg_counts(int deg) { return (int16_t)(deg * 16384 / 360); }
static int32_t deg_q16(int deg) { return (int32_t)((int64_t)deg * 205887 / 180); }

/* A plan of n waypoints, sent as PLAN_BEGIN + PLAN_POINTS (20 per frame). */
static void send_plan(board_t *b, int32_t id, unsigned n, int bad_angle_at)
{
    pil_plan_begin_t h;
    memset(&h, 0, sizeof h);
    h.plan_id = id;
    h.shaping = 0; /* low-pass */
    h.tolerance_q16 = deg_q16(2);
    for (int j = 0; j < 3; j++) {
        h.tube_q16[j] = TRACKER_TOL_MAX; /* the toy plants here are no arm: no tube to keep */
        h.max_velocity_q16[j] = deg_q16(60);
        h.max_accel_q16[j] = deg_q16(120);
    }
    h.count = (uint16_t)n;
    uint8_t p[FRAME_MAX_PAYLOAD];
    request(b, PIL_MSG_PLAN_BEGIN, p, pil_pack_plan_begin(p, &h), NULL);
    for (unsigned first = 0; first < n; first += PIL_POINTS_PER_FRAME) {
        pil_plan_points_t pts;
        pts.plan_id = id;
        pts.first = (uint16_t)first;
        pts.count = (uint8_t)(n - first < PIL_POINTS_PER_FRAME ? n - first : PIL_POINTS_PER_FRAME);
        for (unsigned i = 0; i < pts.count; i++) {
            const int k = (int)(first + i);
            pts.waypoints_q16[i][0] = deg_q16(5 * (k % 30));
            pts.waypoints_q16[i][1] = deg_q16(10 + k % 40);
            pts.waypoints_q16[i][2] = deg_q16(k == bad_angle_at ? 170 : -20 - k % 30);
        }
        request(b, PIL_MSG_PLAN_POINTS, p, pil_pack_plan_points(p, &pts), NULL);
    }
}

/* ---- behaviour ----------------------------------------------------------- */

static void test_hello_announces_protocol_and_queue(void **st)
{
    (void)st;
    board_t *b = board_new(0);
    pil_link_hello(&b->link);
    assert_int_equal(b->n, 1);
    assert_int_equal(b->id[0], PIL_MSG_HELLO);
    pil_hello_t h;
    assert_int_equal(pil_unpack_hello(b->payload[0], b->len[0], &h), 0);
    assert_int_equal(h.protocol, PIL_PROTOCOL_VERSION);
    assert_int_equal(h.queue_capacity, TRACKER_CAPACITY);
    assert_int_equal(h.points_per_frame, PIL_POINTS_PER_FRAME);
    assert_int_equal(h.tick_us, 1000000 / ARM_TICK_HZ);
    board_free(b);
}

static void test_sensor_frame_is_answered_by_status_actuator_done(void **st)
{
    (void)st;
    board_t *b = board_new(0);
    const int32_t c[3] = {10, deg_counts(30), deg_counts(-45)};
    sensor(b, 0, c, NULL);
    assert_int_equal(b->n, 3);
    assert_int_equal(b->id[0], PIL_MSG_STATUS);
    assert_int_equal(b->id[1], PIL_MSG_ACTUATOR);
    assert_int_equal(b->id[2], PIL_MSG_DONE);
    pil_actuator_t a;
    assert_int_equal(pil_unpack_actuator(b->payload[1], b->len[1], &a), 0);
    assert_int_equal(a.tick, 0);
    assert_int_equal(a.mode, TRACKER_MODE_IDLE);
    /* Holding the first pose against gravity takes a voltage on sigma. */
    assert_true(a.voltage_q16[1] != 0);
    assert_int_equal(last_done(b).seq, 0);
    assert_int_equal(last_done(b).result, FW_SENSOR_STEPPED);
    /* The same tick again: the cached answer, no new step. */
    clear(b);
    sensor(b, 0, c, NULL);
    assert_int_equal(b->n, 3);
    assert_int_equal(last_done(b).result, FW_SENSOR_REPEAT);
    /* An older tick after a newer one: nothing but DONE. */
    sensor(b, 1, c, NULL);
    clear(b);
    sensor(b, 0, c, NULL);
    assert_int_equal(b->n, 1);
    assert_int_equal(last_done(b).result, FW_SENSOR_STALE);
    board_free(b);
}

static void test_plan_in_frames_is_loaded_once_all_points_arrived(void **st)
{
    (void)st;
    board_t *b = board_new(0);
    const int32_t c[3] = {0, 0, 0};
    sensor(b, 0, c, NULL);
    clear(b);
    send_plan(b, 7, 45, -1); /* BEGIN + 3 POINTS frames */
    /* Only the last frame completes the plan: BEGIN and two POINTS answer
     * DONE(more), the last one STATUS then DONE(loaded). */
    assert_int_equal(b->n, 1 + 1 + 1 + 2);
    assert_int_equal(b->id[0], PIL_MSG_DONE);
    assert_int_equal(b->id[3], PIL_MSG_STATUS);
    assert_int_equal(last_done(b).result, FW_PLAN_LOADED);
    pil_status_t s = last_status(b);
    assert_int_equal(s.plan_id, 7);
    assert_int_equal(s.waypoint_count, 45);
    assert_int_equal(s.rejected_plans, 0);
    board_free(b);
}

static void test_plan_with_a_bad_angle_is_refused_whole(void **st)
{
    (void)st;
    board_t *b = board_new(0);
    const int32_t c[3] = {0, 0, 0};
    sensor(b, 0, c, NULL);
    send_plan(b, 3, 30, 25);
    assert_int_equal(last_done(b).result, ARMFW_E_ANGLE_RANGE);
    pil_status_t s = last_status(b);
    assert_int_equal(s.plan_id, 0);
    assert_int_equal(s.rejected_plans, 1);
    assert_int_equal(s.last_error, ARMFW_E_ANGLE_RANGE);
    board_free(b);
}

static void test_plan_whose_points_stop_coming_is_abandoned_and_counted(void **st)
{
    (void)st;
    board_t *b = board_new(0);
    const int32_t c[3] = {0, 0, 0};
    sensor(b, 0, c, NULL);
    pil_plan_begin_t h;
    memset(&h, 0, sizeof h);
    h.plan_id = 5;
    h.tolerance_q16 = deg_q16(2);
    for (int j = 0; j < 3; j++)
        h.tube_q16[j] = deg_q16(2);
    h.count = 30;
    uint8_t p[FRAME_MAX_PAYLOAD];
    request(b, PIL_MSG_PLAN_BEGIN, p, pil_pack_plan_begin(p, &h), NULL);
    assert_int_equal(last_done(b).result, PIL_LINK_MORE_POINTS);
    clear(b);
    sensor(b, 1, c, NULL); /* before the waypoints: the plan is given up */
    pil_status_t s = last_status(b);
    assert_int_equal(s.plan_id, 0);
    assert_int_equal(s.rejected_messages, 1);
    assert_int_equal(s.last_error, ARMFW_E_MESSAGE);
    pil_link_stats_t ls;
    pil_link_stats(&b->link, &ls);
    assert_int_equal(ls.plans_abandoned, 1);
    /* Points out of order are refused too. */
    request(b, PIL_MSG_PLAN_BEGIN, p, pil_pack_plan_begin(p, &h), NULL);
    pil_plan_points_t pts;
    memset(&pts, 0, sizeof pts);
    pts.plan_id = 5;
    pts.first = 20; /* expected 0 */
    pts.count = 10;
    request(b, PIL_MSG_PLAN_POINTS, p, pil_pack_plan_points(p, &pts), NULL);
    assert_int_equal(last_done(b).result, ARMFW_E_MESSAGE);
    pil_link_stats(&b->link, &ls);
    assert_int_equal(ls.plans_abandoned, 2);
    board_free(b);
}

static void test_config_is_taken_before_the_first_tick_only(void **st)
{
    (void)st;
    board_t *b = board_new(1000);
    pil_config_t cfg = {500, 0, PIL_TICK_LOCKSTEP, PIL_FORMAT_FULL};
    uint8_t p[PIL_LEN_CONFIG];
    request(b, PIL_MSG_CONFIG, p, pil_pack_config(p, &cfg), NULL);
    assert_int_equal(last_done(b).result, ARMFW_OK);
    cfg.tick_us = 1; /* outside the servo's range: refused, old one kept */
    request(b, PIL_MSG_CONFIG, p, pil_pack_config(p, &cfg), NULL);
    assert_int_equal(last_done(b).result, ARMFW_E_CONFIG);
    pil_link_hello(&b->link);
    pil_hello_t h;
    assert_int_equal(pil_unpack_hello(b->payload[b->n - 1], b->len[b->n - 1], &h), 0);
    assert_int_equal(h.tick_us, 500);
    assert_int_equal(h.heartbeat_timeout_ticks, 0);
    const int32_t c[3] = {0, 0, 0};
    sensor(b, 0, c, NULL);
    cfg.tick_us = 1000;
    request(b, PIL_MSG_CONFIG, p, pil_pack_config(p, &cfg), NULL);
    assert_int_equal(last_done(b).result, PIL_LINK_REFUSED);
    board_free(b);
}

static void test_systick_source_steps_on_the_latest_sample_at_each_tick(void **st)
{
    (void)st;
    board_t *b = board_new(0);
    pil_config_t cfg = {1000000u / ARM_TICK_HZ, 0, PIL_TICK_SYSTICK, PIL_FORMAT_FULL};
    uint8_t p[PIL_LEN_CONFIG];
    request(b, PIL_MSG_CONFIG, p, pil_pack_config(p, &cfg), NULL);
    assert_int_equal(last_done(b).result, ARMFW_OK);
    assert_int_equal(pil_link_tick(&b->link, 1), 0); /* no sample yet: nothing to step on */
    const int32_t c1[3] = {100, deg_counts(30), deg_counts(-40)};
    clear(b);
    sensor(b, 77, c1, NULL);
    assert_int_equal(b->n, 1); /* only DONE: the sample waits for the tick */
    assert_int_equal(last_done(b).result, PIL_LINK_SAMPLED);
    clear(b);
    assert_int_equal(pil_link_tick(&b->link, 1), 1);
    assert_int_equal(b->n, 2);
    assert_int_equal(b->id[0], PIL_MSG_STATUS);
    assert_int_equal(b->id[1], PIL_MSG_ACTUATOR);
    pil_status_t s = last_status(b);
    assert_int_equal(s.tick, 0); /* the target numbers its own ticks */
    assert_int_equal(s.utime, 0);
    const int32_t meas_30deg = s.measured_q16[1];
    assert_true(abs(meas_30deg - deg_q16(30)) < 100);
    clear(b);
    assert_int_equal(pil_link_tick(&b->link, 1), 1);
    assert_int_equal(last_status(b).tick, 1);
    clear(b);
    assert_int_equal(pil_link_tick(&b->link, 3), 1); /* the loop fell 2 ticks behind */
    s = last_status(b);
    assert_int_equal(s.tick, 4);
    assert_int_equal(s.utime, 4 * (int64_t)cfg.tick_us);
    assert_int_equal(s.missed_ticks, 2);
    const int32_t c2[3] = {100, deg_counts(45), deg_counts(-40)};
    sensor(b, 78, c2, NULL);
    clear(b);
    assert_int_equal(pil_link_tick(&b->link, 1), 1);
    assert_true(abs(last_status(b).measured_q16[1] - deg_q16(45)) < 100);
    /* SysTick ticks mean nothing in lockstep mode. */
    board_t *l = board_new(0);
    const int32_t c0[3] = {0, 0, 0};
    sensor(l, 0, c0, NULL);
    clear(l);
    assert_int_equal(pil_link_tick(&l->link, 1), 0);
    assert_int_equal(l->n, 0);
    /* A SysTick tick source needs the board's SysTick period. */
    board_t *w = board_new(0);
    pil_config_t bad = {500, 0, PIL_TICK_SYSTICK, PIL_FORMAT_FULL};
    request(w, PIL_MSG_CONFIG, p, pil_pack_config(p, &bad), NULL);
    assert_int_equal(last_done(w).result, PIL_LINK_REFUSED);
    board_free(b);
    board_free(l);
    board_free(w);
}

/* Encode a damaged frame whose bytes after the first hold no sync byte (so
 * a rescan finds no false frame inside it and it is dropped exactly once). */
static uint64_t rng_state;
static uint64_t rng(void)
{
    uint64_t z = (rng_state += 0x9E3779B97F4A7C15ull);
    z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
    z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
    return z ^ (z >> 31);
}
static uint32_t rnd(uint32_t n) { return (uint32_t)(rng() % n); }

static size_t damaged(uint8_t *f, int kind)
{
    for (;;) {
        uint8_t p[FRAME_MAX_PAYLOAD];
        for (size_t i = 0; i < sizeof p; i++)
            p[i] = (uint8_t)rng();
        const uint8_t ids[3] = {PIL_MSG_SENSOR, PIL_MSG_HEARTBEAT, PIL_MSG_PLAN_BEGIN};
        const uint8_t lens[3] = {PIL_LEN_SENSOR, PIL_LEN_HEARTBEAT, PIL_LEN_PLAN_BEGIN};
        const int w = (int)rnd(3);
        uint8_t id = ids[w];
        size_t len = lens[w];
        if (kind == 1)
            len += 1 + rnd(3);      /* a length the id does not allow */
        if (kind == 2)
            id = (uint8_t)(0x40 + rnd(16)); /* an id no one sends */
        int n = frame_encode(f, FRAME_MAX_SIZE, (uint8_t)rng(), id, p, len);
        if (kind == 0)
            f[5 + rnd((uint32_t)len)] ^= (uint8_t)(1u << rnd(8)); /* bad CRC */
        if (kind == 3)
            n = 2 + (int)rnd((uint32_t)(n - 2)); /* cut short, then a pause */
        if (memchr(f + 1, FRAME_SYNC0, (size_t)n - 1) == NULL)
            return (size_t)n;
    }
}

/* 100,000 damaged frames (bad CRC, wrong length, unknown id, truncated) and
 * bursts of random bytes, between the frames of a lockstep run, on one link;
 * the same run without them on another, both in link format @p format.  The
 * servo's output must be the same tick for tick (the damage never reaches
 * it), every damaged frame must be counted once, and the firmware must count
 * each one as a refused message.  The encoder counts come from a crude plant
 * driven by the clean link's voltages, so both links see exactly the same
 * good input.  In the compact format the refusals' STATUS frames restart the
 * noisy link's TICK differences at other ticks than the clean link's, so
 * its TICK frames differ while the actuators they carry must not. */
static void line_damage_run(uint8_t format)
{
    enum { N = 100000 };
    board_t *clean = board_new(1000);
    board_t *noisy = board_new(1000);
    {
        uint8_t p[PIL_LEN_CONFIG];
        const pil_config_t cfg = {1000000u / ARM_TICK_HZ, 1000, PIL_TICK_LOCKSTEP, format};
        request(clean, PIL_MSG_CONFIG, p, pil_pack_config(p, &cfg), NULL);
        request(noisy, PIL_MSG_CONFIG, p, pil_pack_config(p, &cfg), NULL);
        assert_int_equal(last_done(clean).result, ARMFW_OK);
        assert_int_equal(last_done(noisy).result, ARMFW_OK);
        clear(clean);
        clear(noisy);
    }
    size_t ticks_compact = 0;
    uint32_t expect[FRAME_DROP_COUNT] = {0};
    int32_t counts[3] = {0, deg_counts(20), deg_counts(-30)};
    int64_t vel[3] = {0, 0, 0};
    uint8_t f[FRAME_MAX_SIZE];
    rng_state = 11;
    for (int64_t tick = 0; tick < N; tick++) {
        /* Good traffic, to both. */
        if (tick % 100 == 0) {
            uint8_t p[PIL_LEN_HEARTBEAT];
            const size_t len = pil_pack_heartbeat(p, tick * 1000);
            const size_t n = request(clean, PIL_MSG_HEARTBEAT, p, len, f);
            noisy->seq++;
            pil_link_rx(&noisy->link, f, n);
        }
        if (tick == 5 || tick == 50000) {
            send_plan(clean, (int32_t)(1 + tick), 40, -1);
            send_plan(noisy, (int32_t)(1 + tick), 40, -1);
        }
        const size_t n = sensor(clean, tick, counts, f);
        noisy->seq++;
        pil_link_rx(&noisy->link, f, n);
        /* Damage, to the noisy link only. */
        const int kind = (int)rnd(5);
        if (kind == 4) {
            uint8_t junk[48];
            const size_t k = 1 + rnd(sizeof junk);
            for (size_t i = 0; i < k; i++)
                do
                    junk[i] = (uint8_t)rng();
                while (junk[i] == FRAME_SYNC0);
            pil_link_rx(&noisy->link, junk, k);
        } else {
            const size_t k = damaged(f, kind);
            pil_link_rx(&noisy->link, f, k);
            if (kind == 3)
                pil_link_idle(&noisy->link);
            expect[kind == 0 ? FRAME_DROP_BAD_CRC
                   : kind == 1 ? FRAME_DROP_BAD_LENGTH
                   : kind == 2 ? FRAME_DROP_UNKNOWN_ID
                               : FRAME_DROP_TRUNCATED]++;
        }
        /* Plant: each joint accelerates with its voltage (1 count/tick^2 per
         * 8 V), with damping; kept inside the joint ranges. */
        pil_actuator_t a;
        assert_true(clean->n <= MAX_OUT);
        ticks_compact += clean->id[clean->n - 1] == PIL_MSG_TICK;
        assert_int_equal(pil_unpack_actuator(clean->act_log + clean->act_bytes - PIL_LEN_ACTUATOR,
                                             PIL_LEN_ACTUATOR, &a), 0);
        for (int j = 0; j < 3; j++) {
            vel[j] = vel[j] - vel[j] / 16 + a.voltage_q16[j] / 8;
            counts[j] += (int32_t)(vel[j] >> 16);
            if (counts[j] > 4000)
                counts[j] = 4000, vel[j] = 0;
            if (counts[j] < -1500)
                counts[j] = -1500, vel[j] = 0;
        }
        clear(clean);
        clear(noisy);
    }
    /* The servo never saw the damage. */
    assert_int_equal(noisy->act_bytes, clean->act_bytes);
    assert_int_equal(clean->act_bytes, (size_t)N * PIL_LEN_ACTUATOR);
    assert_memory_equal(noisy->act_log, clean->act_log, clean->act_bytes);
    /* Each damaged frame was dropped once, for its reason, and refused. */
    pil_link_stats_t ls;
    pil_link_stats(&noisy->link, &ls);
    uint32_t drops = 0;
    for (int r = 0; r < FRAME_DROP_COUNT; r++) {
        assert_int_equal(ls.dropped[r], expect[r]);
        drops += expect[r];
    }
    assert_true(drops >= N * 3 / 4);
    /* The format asked for is the one used: all but a few ticks (those
     * acknowledging a plan) answered by TICK, or none. */
    if (format == PIL_FORMAT_COMPACT)
        assert_true(ticks_compact >= N - 10);
    else
        assert_int_equal(ticks_compact, 0);
    const int32_t c0[3] = {0, 0, 0};
    sensor(clean, N, c0, NULL);
    sensor(noisy, N, c0, NULL);
    const pil_status_t sc = clean->newest, sn = noisy->newest;
    assert_int_equal(sc.tick, N);
    assert_int_equal(sn.tick, N);
    assert_int_equal(sc.rejected_messages, 0);
    assert_int_equal(sn.rejected_messages, (int32_t)drops);
    assert_int_equal(sn.last_error, ARMFW_E_MESSAGE);
    assert_int_equal(sn.fault_flags, 0);
    assert_int_equal(sn.plan_id, 50001);
    assert_true(sn.mode == TRACKER_MODE_TRACKING || sn.mode == TRACKER_MODE_HOLDING);
    board_free(clean);
    board_free(noisy);
}

static void test_line_damage_never_changes_the_servo_output(void **st)
{
    (void)st;
    line_damage_run(PIL_FORMAT_FULL);
}

static void test_line_damage_never_changes_the_servo_output_over_the_compact_link(void **st)
{
    (void)st;
    line_damage_run(PIL_FORMAT_COMPACT);
}

/* ---- the compact format (TICK) ---------------------------------------------- */

static void random_status(pil_status_t *s)
{
    uint8_t p[PIL_LEN_STATUS];
    for (size_t i = 0; i < sizeof p; i++)
        p[i] = (uint8_t)rng();
    assert_int_equal(pil_unpack_status(p, sizeof p, s), 0);
}

static void assert_same_status(const pil_status_t *a, const pil_status_t *b)
{
    uint8_t pa[PIL_LEN_STATUS], pb[PIL_LEN_STATUS];
    pil_pack_status(pa, a);
    pil_pack_status(pb, b);
    assert_memory_equal(pa, pb, PIL_LEN_STATUS);
}

/* Any status, after any two (extremes and wrap-arounds included), comes
 * back bit for bit; a status that goes on changing as it did costs only
 * the header; a cut-short or padded TICK is refused. */
static void test_tick_frame_carries_every_status_exactly(void **st)
{
    (void)st;
    rng_state = 5;
    pil_status_t prev2, prev, s, got;
    pil_tick_t h = {7, -3, 0, 42}, hg;
    uint8_t p[FRAME_MAX_PAYLOAD];
    for (int round = 0; round < 20000; round++) {
        random_status(&prev2);
        random_status(&prev);
        random_status(&s);
        if (round % 3 == 0) { /* extremes */
            s.utime = INT64_MIN, prev.utime = INT64_MAX, prev2.utime = INT64_MIN + 1;
            s.mode = INT8_MIN, prev.mode = INT8_MAX;
            s.measured_q16[2] = INT32_MIN, prev.measured_q16[2] = INT32_MAX;
        }
        const size_t len = pil_pack_tick(p, &h, &s, &prev, &prev2);
        assert_true(len >= PIL_LEN_TICK_HEADER && len <= FRAME_MAX_PAYLOAD);
        memset(&got, 0, sizeof got);
        assert_int_equal(pil_unpack_tick(p, len, &hg, &got, &prev, &prev2), 0);
        assert_same_status(&got, &s);
        assert_int_equal(hg.seq, 7);
        assert_int_equal(hg.result, -3);
        assert_int_equal(hg.base_seq, 42);
        if (len > PIL_LEN_TICK_HEADER) {
            assert_int_equal(pil_unpack_tick(p, len - 1, &hg, &got, &prev, &prev2), -1);
        }
        p[len] = 0;
        assert_int_equal(pil_unpack_tick(p, len + 1, &hg, &got, &prev, &prev2), -1);
    }
    /* Linear in every field (utime +1000, tick +1, a ramp): the header alone. */
    random_status(&prev2);
    prev = prev2;
    s = prev2;
    prev.utime += 1000, prev.tick += 1, prev.reference_q16[1] += 77;
    s.utime += 2000, s.tick += 2, s.reference_q16[1] += 154;
    assert_int_equal(pil_pack_tick(p, &h, &s, &prev, &prev2), PIL_LEN_TICK_HEADER);
}

/* A compact link and a full one, fed the same run (a crude plant, two plans,
 * a heartbeat every 100 ticks), publish the same statuses and actuators, and
 * the compact one needs at most 73.73 bytes a tick from the target on
 * average (a 921,600-baud 8N1 line carries 92.16 bytes in a 1 ms tick; 20 %
 * headroom), and a tick that only steps fits its 1 ms; to the target a tick
 * is one SENSOR frame plus a heartbeat every 100th. */
static void test_compact_link_says_what_the_full_one_says_within_the_uart_budget(void **st)
{
    (void)st;
    enum { N = 20000 };
    const double budget = 921600.0 / 10.0 / ARM_TICK_HZ * 0.8;
    board_t *full = board_new(1000);
    board_t *compact = board_new(1000);
    uint8_t p[PIL_LEN_CONFIG];
    pil_config_t cfg = {1000000u / ARM_TICK_HZ, 1000, PIL_TICK_LOCKSTEP, PIL_FORMAT_COMPACT};
    request(compact, PIL_MSG_CONFIG, p, pil_pack_config(p, &cfg), NULL);
    assert_int_equal(last_done(compact).result, 0);
    clear(compact);
    pil_status_t prev, prev2;
    int have_base = 0;
    uint8_t base_seq = 0;
    size_t out_bytes = 0, in_bytes = 0, max_tick_bytes = 0, max_plain_tick = 0;
    int32_t counts[3] = {0, deg_counts(20), deg_counts(-30)};
    int64_t vel[3] = {0, 0, 0};
    for (int64_t tick = 0; tick < N; tick++) {
        uint8_t f[FRAME_MAX_SIZE];
        if (tick % 100 == 0) {
            uint8_t hb[PIL_LEN_HEARTBEAT];
            const size_t len = pil_pack_heartbeat(hb, tick * 1000);
            request(full, PIL_MSG_HEARTBEAT, hb, len, NULL);
            in_bytes += request(compact, PIL_MSG_HEARTBEAT, hb, len, NULL);
            for (size_t i = 0; i < compact->n; i++)
                out_bytes += FRAME_OVERHEAD + compact->len[i];
            clear(full);
            clear(compact);
        }
        if (tick == 5 || tick == 10000) {
            send_plan(full, (int32_t)(1 + tick), 40, -1);
            send_plan(compact, (int32_t)(1 + tick), 40, -1);
        }
        sensor(full, tick, counts, NULL);
        in_bytes += sensor(compact, tick, counts, f);
        /* What the bridge publishes from the compact frames: their status
         * and actuator, in order, against the full link's. */
        size_t tick_bytes = 0, k = 0;
        for (size_t i = 0; i < compact->n; i++) {
            tick_bytes += FRAME_OVERHEAD + compact->len[i];
            while (k < full->n && full->id[k] == PIL_MSG_DONE)
                k++;
            pil_status_t s, fs;
            if (compact->id[i] == PIL_MSG_STATUS) {
                assert_int_equal(pil_unpack_status(compact->payload[i], compact->len[i], &s), 0);
                prev = prev2 = s;
                have_base = 1;
            } else if (compact->id[i] == PIL_MSG_TICK) {
                pil_tick_t h;
                assert_true(have_base);
                assert_int_equal(pil_unpack_tick(compact->payload[i], compact->len[i], &h, &s, &prev, &prev2), 0);
                assert_int_equal(h.base_seq, base_seq);
                prev2 = prev;
                prev = s;
            } else {
                continue;
            }
            base_seq = (uint8_t)(compact->link.tx_seq - compact->n + i);
            assert_true(k < full->n && full->id[k] == PIL_MSG_STATUS);
            assert_int_equal(pil_unpack_status(full->payload[k], full->len[k], &fs), 0);
            assert_same_status(&s, &fs);
            k++;
            if (compact->id[i] == PIL_MSG_TICK) {
                pil_actuator_t a;
                assert_true(k < full->n && full->id[k] == PIL_MSG_ACTUATOR);
                assert_int_equal(pil_unpack_actuator(full->payload[k], full->len[k], &a), 0);
                assert_int_equal(a.utime, s.utime);
                assert_int_equal(a.tick, s.tick);
                assert_int_equal(a.mode, s.mode);
                assert_memory_equal(a.voltage_q16, s.voltage_q16, sizeof a.voltage_q16);
                k++;
            }
        }
        out_bytes += tick_bytes;
        if (tick_bytes > max_tick_bytes)
            max_tick_bytes = tick_bytes;
        if (compact->n == 1 && tick_bytes > max_plain_tick)
            max_plain_tick = tick_bytes; /* a tick without plan or acknowledgement */
        pil_actuator_t a;
        assert_int_equal(pil_unpack_actuator(full->payload[full->n - 2], PIL_LEN_ACTUATOR, &a), 0);
        for (int j = 0; j < 3; j++) {
            vel[j] = vel[j] - vel[j] / 16 + a.voltage_q16[j] / 8;
            counts[j] += (int32_t)(vel[j] >> 16);
            if (counts[j] > 4000)
                counts[j] = 4000, vel[j] = 0;
            if (counts[j] < -1500)
                counts[j] = -1500, vel[j] = 0;
        }
        clear(full);
        clear(compact);
    }
    const double out_per_tick = (double)out_bytes / N, in_per_tick = (double)in_bytes / N;
    print_message("compact link: %.2f bytes/tick from the target (largest plain tick %zu, largest with a "
                  "plan acknowledgement %zu), %.2f to it; budget %.2f\n",
                  out_per_tick, max_plain_tick, max_tick_bytes, in_per_tick, budget);
    assert_true(out_per_tick <= budget);
    assert_true(in_per_tick <= budget);
    /* Every tick that only steps fits its own 1 ms of line. */
    assert_true((double)max_plain_tick <= budget / 0.8);
    board_free(full);
    board_free(compact);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_hello_announces_protocol_and_queue),
        cmocka_unit_test(test_sensor_frame_is_answered_by_status_actuator_done),
        cmocka_unit_test(test_plan_in_frames_is_loaded_once_all_points_arrived),
        cmocka_unit_test(test_plan_with_a_bad_angle_is_refused_whole),
        cmocka_unit_test(test_plan_whose_points_stop_coming_is_abandoned_and_counted),
        cmocka_unit_test(test_config_is_taken_before_the_first_tick_only),
        cmocka_unit_test(test_systick_source_steps_on_the_latest_sample_at_each_tick),
        cmocka_unit_test(test_line_damage_never_changes_the_servo_output),
        cmocka_unit_test(test_line_damage_never_changes_the_servo_output_over_the_compact_link),
        cmocka_unit_test(test_tick_frame_carries_every_status_exactly),
        cmocka_unit_test(test_compact_link_says_what_the_full_one_says_within_the_uart_budget),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
