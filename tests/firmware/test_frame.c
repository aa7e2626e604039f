/* Tests of the serial framing (firmware/proto/frame.c, armfw/proto/frame.h). */
#include "armsil_test.h"

#include <stdlib.h>
#include <string.h>

#include "armfw/proto/frame.h"

/* ---- helpers ------------------------------------------------------------- */

/* Bit-by-bit CRC-16/CCITT-FALSE straight from its definition (poly 0x1021,
 * init 0xFFFF, MSB first, no reflection, no final XOR): the reference the
 * table-driven implementation is checked against. */
static uint16_t crc_bitwise(const uint8_t *p, size_t n)
{
    uint16_t c = 0xFFFFu;
    for (size_t i = 0; i < n; i++) {
        c ^= (uint16_t)(p[i] << 8);
        for (int b = 0; b < 8; b++)
            c = (c & 0x8000u) ? (uint16_t)((c << 1) ^ 0x1021u) : (uint16_t)(c << 1);
    }
    return c;
}

static uint64_t rng_state;
static uint64_t rng(void) /* splitmix64: seeded, deterministic */
{
    uint64_t z = (rng_state += 0x9E3779B97F4A7C15ull);
    z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
    z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
    return z ^ (z >> 31);
}
static uint32_t rnd(uint32_t n) { return (uint32_t)(rng() % n); }

/* Rules of a small test protocol: a fixed-length id, a variable one, an empty one. */
enum { ID_FIXED = 0x11, ID_VAR = 0x22, ID_EMPTY = 0x33, ID_UNKNOWN = 0x44 };
static const frame_rule_t rules[] = {
    {ID_FIXED, 28, 28, 0},
    {ID_VAR, 6, 246, 12},
    {ID_EMPTY, 0, 0, 0},
};

#define MAX_GOT 4096
typedef struct {
    size_t n;
    uint8_t id[MAX_GOT], seq[MAX_GOT], len[MAX_GOT];
    uint8_t payload[MAX_GOT][FRAME_MAX_PAYLOAD];
    int drops[FRAME_DROP_COUNT];
} sink_t;

static void on_frame(void *ctx, const frame_t *f)
{
    sink_t *s = (sink_t *)ctx;
    const size_t i = s->n % MAX_GOT; /* a ring: the fuzz test checks the latest */
    s->id[i] = f->id;
    s->seq[i] = f->seq;
    s->len[i] = f->len;
    memcpy(s->payload[i], f->payload, f->len);
    s->n++;
}

static void on_drop(void *ctx, int reason)
{
    sink_t *s = (sink_t *)ctx;
    s->drops[reason]++;
}

static sink_t *new_sink(void) { return (sink_t *)calloc(1, sizeof(sink_t)); }

static void init(frame_decoder_t *d, sink_t *s)
{
    assert_int_equal(frame_decoder_init(d, rules, sizeof rules / sizeof rules[0], on_frame, on_drop, s),
                     FRAME_OK);
}

static size_t make(uint8_t *out, uint8_t seq, uint8_t id, const uint8_t *payload, size_t len)
{
    const int n = frame_encode(out, FRAME_MAX_SIZE, seq, id, payload, len);
    assert_true(n > 0);
    return (size_t)n;
}

/* Random payload without the first sync byte anywhere, so that a test can
 * know exactly which frames a rescan may find. */
static void fill_no_sync(uint8_t *p, size_t n)
{
    for (size_t i = 0; i < n; i++) {
        do
            p[i] = (uint8_t)rng();
        while (p[i] == FRAME_SYNC0);
    }
}

/* ---- CRC and encoder ------------------------------------------------------ */

static void test_crc16_gives_the_ccitt_false_check_value(void **st)
{
    (void)st;
    /* The catalogue check value of CRC-16/CCITT-FALSE. */
    assert_int_equal(frame_crc16(0xFFFFu, (const uint8_t *)"123456789", 9), 0x29B1);
}

static void test_crc16_table_matches_the_bitwise_definition(void **st)
{
    (void)st;
    uint8_t buf[300];
    rng_state = 1;
    for (int k = 0; k < 2000; k++) {
        const size_t n = rnd(sizeof buf);
        for (size_t i = 0; i < n; i++)
            buf[i] = (uint8_t)rng();
        assert_int_equal(frame_crc16(0xFFFFu, buf, n), crc_bitwise(buf, n));
    }
}

static void test_encoded_frame_has_the_documented_layout(void **st)
{
    (void)st;
    const uint8_t payload[3] = {0x01, 0xA5, 0xFF};
    uint8_t f[FRAME_MAX_SIZE];
    assert_int_equal(frame_encode(f, sizeof f, 7, ID_VAR, payload, 3), 3 + FRAME_OVERHEAD);
    assert_int_equal(f[0], 0xA5);
    assert_int_equal(f[1], 0x5A);
    assert_int_equal(f[2], 3);
    assert_int_equal(f[3], 7);
    assert_int_equal(f[4], ID_VAR);
    assert_memory_equal(f + 5, payload, 3);
    const uint16_t crc = crc_bitwise(f + 2, 3 + 3);
    assert_int_equal(f[8], crc & 0xFF);
    assert_int_equal(f[9], crc >> 8);
}

static void test_encoder_refuses_oversize_payload_and_small_buffer(void **st)
{
    (void)st;
    uint8_t payload[FRAME_MAX_PAYLOAD + 1] = {0};
    uint8_t f[FRAME_MAX_SIZE + 8];
    memset(f, 0xEE, sizeof f);
    assert_int_equal(frame_encode(f, sizeof f, 0, 1, payload, FRAME_MAX_PAYLOAD + 1), FRAME_E_TOO_LONG);
    assert_int_equal(frame_encode(f, 10, 0, 1, payload, 4), FRAME_E_NO_SPACE);
    assert_int_equal(f[0], 0xEE); /* nothing written */
    assert_int_equal(frame_encode(NULL, 10, 0, 1, payload, 1), FRAME_E_NULL);
    assert_int_equal(frame_encode(f, sizeof f, 0, 1, NULL, 1), FRAME_E_NULL);
    assert_int_equal(frame_encode(f, sizeof f, 0, 1, payload, FRAME_MAX_PAYLOAD),
                     FRAME_MAX_PAYLOAD + FRAME_OVERHEAD);
}

/* ---- decoder -------------------------------------------------------------- */

static void test_decoder_delivers_frames_whatever_the_chunking(void **st)
{
    (void)st;
    uint8_t stream[64 * FRAME_MAX_SIZE];
    uint8_t payloads[64][FRAME_MAX_PAYLOAD];
    size_t lens[64], n = 0;
    rng_state = 2;
    for (int i = 0; i < 64; i++) {
        /* Payloads here may contain sync bytes: a good frame is consumed
         * whole, so its contents never start a false frame. */
        lens[i] = (i % 3 == 0) ? 28 : (i % 3 == 1) ? 6 + 12 * rnd(21) : 0;
        for (size_t k = 0; k < lens[i]; k++)
            payloads[i][k] = (k % 7 == 0) ? FRAME_SYNC0 : (uint8_t)rng();
        n += make(stream + n, (uint8_t)i, i % 3 == 0 ? ID_FIXED : i % 3 == 1 ? ID_VAR : ID_EMPTY,
                  payloads[i], lens[i]);
    }
    for (int mode = 0; mode < 3; mode++) {
        frame_decoder_t d;
        sink_t *s = new_sink();
        init(&d, s);
        for (size_t pos = 0; pos < n;) {
            size_t k = mode == 0 ? 1 : mode == 1 ? n : 1 + rnd(300);
            if (k > n - pos)
                k = n - pos;
            frame_decoder_feed(&d, stream + pos, k);
            pos += k;
        }
        assert_int_equal(s->n, 64);
        for (int i = 0; i < 64; i++) {
            assert_int_equal(s->seq[i], i);
            assert_int_equal(s->len[i], lens[i]);
            assert_memory_equal(s->payload[i], payloads[i], lens[i]);
        }
        assert_int_equal(frame_decoder_stats(&d)->frames, 64);
        for (int r = 0; r < FRAME_DROP_COUNT; r++)
            assert_int_equal(frame_decoder_stats(&d)->dropped[r], 0);
        assert_int_equal(frame_decoder_stats(&d)->seq_gaps, 0);
        free(s);
    }
}

static void test_decoder_drops_a_bad_crc_and_keeps_the_next_frame(void **st)
{
    (void)st;
    uint8_t p[28], a[FRAME_MAX_SIZE], b[FRAME_MAX_SIZE];
    frame_decoder_t d;
    sink_t *s = new_sink();
    rng_state = 3;
    fill_no_sync(p, sizeof p);
    const size_t na = make(a, 0, ID_FIXED, p, sizeof p);
    const size_t nb = make(b, 1, ID_FIXED, p, sizeof p);
    a[10] ^= 0x01;
    init(&d, s);
    frame_decoder_feed(&d, a, na);
    frame_decoder_feed(&d, b, nb);
    assert_int_equal(s->n, 1);
    assert_int_equal(s->seq[0], 1);
    assert_int_equal(s->drops[FRAME_DROP_BAD_CRC], 1);
    assert_int_equal(frame_decoder_stats(&d)->dropped[FRAME_DROP_BAD_CRC], 1);
    free(s);
}

static void test_decoder_drops_a_length_not_allowed_for_the_id(void **st)
{
    (void)st;
    uint8_t p[30], a[FRAME_MAX_SIZE], b[FRAME_MAX_SIZE], c[FRAME_MAX_SIZE];
    frame_decoder_t d;
    sink_t *s = new_sink();
    rng_state = 4;
    fill_no_sync(p, sizeof p);
    /* 29 bytes for a 28-byte id, and 7 = 6 + 1 for a 6 + 12k id. */
    const size_t na = make(a, 0, ID_FIXED, p, 29);
    const size_t nc = make(c, 1, ID_VAR, p, 7);
    const size_t nb = make(b, 2, ID_FIXED, p, 28);
    init(&d, s);
    frame_decoder_feed(&d, a, na);
    frame_decoder_feed(&d, c, nc);
    frame_decoder_feed(&d, b, nb);
    assert_int_equal(s->n, 1);
    assert_int_equal(s->seq[0], 2);
    assert_int_equal(s->drops[FRAME_DROP_BAD_LENGTH], 2);
    assert_int_equal(s->drops[FRAME_DROP_BAD_CRC], 0);
    free(s);
}

static void test_decoder_drops_an_unknown_id(void **st)
{
    (void)st;
    uint8_t p[28], a[FRAME_MAX_SIZE], b[FRAME_MAX_SIZE];
    frame_decoder_t d;
    sink_t *s = new_sink();
    rng_state = 5;
    fill_no_sync(p, sizeof p);
    const size_t na = make(a, 0, ID_UNKNOWN, p, 28);
    const size_t nb = make(b, 1, ID_FIXED, p, 28);
    init(&d, s);
    frame_decoder_feed(&d, a, na);
    frame_decoder_feed(&d, b, nb);
    assert_int_equal(s->n, 1);
    assert_int_equal(s->id[0], ID_FIXED);
    assert_int_equal(s->drops[FRAME_DROP_UNKNOWN_ID], 1);
    free(s);
}

static void test_truncated_frame_then_idle_is_counted_as_truncated(void **st)
{
    (void)st;
    uint8_t p[28], a[FRAME_MAX_SIZE], b[FRAME_MAX_SIZE];
    frame_decoder_t d;
    sink_t *s = new_sink();
    rng_state = 6;
    fill_no_sync(p, sizeof p);
    (void)make(a, 0, ID_FIXED, p, 28);
    const size_t nb = make(b, 1, ID_FIXED, p, 28);
    init(&d, s);
    frame_decoder_feed(&d, a, 20);
    assert_true(frame_decoder_busy(&d));
    frame_decoder_idle(&d);
    assert_false(frame_decoder_busy(&d));
    frame_decoder_feed(&d, b, nb);
    assert_int_equal(s->n, 1);
    assert_int_equal(s->seq[0], 1);
    assert_int_equal(s->drops[FRAME_DROP_TRUNCATED], 1);
    assert_int_equal(s->drops[FRAME_DROP_BAD_CRC], 0);
    free(s);
}

static void test_truncated_frame_without_a_pause_does_not_hide_the_next_frame(void **st)
{
    (void)st;
    uint8_t p[28], a[FRAME_MAX_SIZE], stream[4 * FRAME_MAX_SIZE];
    frame_decoder_t d;
    sink_t *s = new_sink();
    rng_state = 7;
    fill_no_sync(p, sizeof p);
    (void)make(a, 0, ID_FIXED, p, 28);
    /* 12 bytes of a frame, then two whole frames: the cut frame swallows
     * the start of the next one, fails its CRC, and the rescan finds both. */
    size_t n = 0;
    memcpy(stream, a, 12);
    n = 12;
    n += make(stream + n, 1, ID_FIXED, p, 28);
    n += make(stream + n, 2, ID_EMPTY, NULL, 0);
    init(&d, s);
    frame_decoder_feed(&d, stream, n);
    assert_int_equal(s->n, 2);
    assert_int_equal(s->seq[0], 1);
    assert_int_equal(s->seq[1], 2);
    assert_int_equal(s->drops[FRAME_DROP_BAD_CRC], 1);
    free(s);
}

static void test_sequence_gaps_count_the_frames_missing(void **st)
{
    (void)st;
    uint8_t f[FRAME_MAX_SIZE];
    frame_decoder_t d;
    sink_t *s = new_sink();
    init(&d, s);
    const uint8_t seqs[] = {250, 251, 254, 255, 0, 3};
    for (size_t i = 0; i < sizeof seqs; i++) {
        const size_t n = make(f, seqs[i], ID_EMPTY, NULL, 0);
        frame_decoder_feed(&d, f, n);
    }
    assert_int_equal(s->n, 6);
    assert_int_equal(frame_decoder_stats(&d)->seq_gaps, 2 + 2); /* 252, 253 and 1, 2 */
    free(s);
}

/* Encode a frame that will be damaged: payload and sequence number are
 * re-drawn until no byte after the first is a sync byte (the CRC included),
 * so that a rescan of its bytes can never find a false frame and exactly one
 * drop per damaged frame is expected. */
static size_t make_clean(uint8_t *out, uint8_t id, uint8_t *p, size_t len)
{
    for (;;) {
        uint8_t seq = (uint8_t)rng();
        fill_no_sync(p, len);
        const size_t n = make(out, seq, id, p, len);
        if (memchr(out + 1, FRAME_SYNC0, n - 1) == NULL)
            return n;
    }
}

static const frame_rule_t *rule_of(uint8_t id)
{
    for (size_t i = 0; i < sizeof rules / sizeof rules[0]; i++)
        if (rules[i].id == id)
            return &rules[i];
    return NULL;
}

static int length_allowed(const frame_rule_t *r, uint8_t l)
{
    if (l < r->min_len || l > r->max_len)
        return 0;
    return r->step ? (l - r->min_len) % r->step == 0 : l == r->min_len;
}

/* The fuzz loop: 100,000 frames, each either good or damaged in one of the
 * ways a serial line damages frames (a flipped bit anywhere after the sync
 * pair, a length the id does not allow, an unknown id, a frame cut short
 * followed by a pause, a frame cut short followed at once by the next
 * frame), with runs of noise in between, fed in random chunks.  Every good
 * frame must come out intact and in order, nothing else may come out, and
 * each damaged frame must be counted once under the reason it was given. */
static void test_fuzz_100000_frames_drops_exactly_the_damaged_ones(void **st)
{
    (void)st;
    enum { N = 100000 };
    enum { GOOD, BIT_FLIP, BAD_LEN, UNKNOWN, CUT_IDLE, CUT_NOPAUSE, NOISE, KINDS };
    static uint8_t stream[FRAME_MAX_SIZE];
    static uint8_t good_payload[FRAME_MAX_PAYLOAD];
    uint32_t expect[FRAME_DROP_COUNT] = {0};
    uint32_t good = 0, damaged = 0;
    uint8_t next_seq = 0;
    int owed = 0; /* a damaged frame is still swallowing the good ones after it */
    frame_decoder_t d;
    sink_t *s = new_sink();
    uint8_t p[FRAME_MAX_PAYLOAD];
    rng_state = 8;
    init(&d, s);
    /* A frame that swallowed good ones is found out within 262 bytes: bounded. */
    for (uint32_t i = 0; i < N || (owed && i < N + 1000); i++) {
        const int kind = (owed || (int)rnd(100) < 40) ? GOOD : 1 + (int)rnd(KINDS - 1);
        const int which = (int)rnd(3);
        uint8_t id = which == 0 ? ID_FIXED : which == 1 ? ID_VAR : ID_EMPTY;
        size_t len = id == ID_FIXED ? 28 : id == ID_VAR ? 6 + 12 * rnd(21) : 0;
        size_t n = 0;
        switch (kind) {
        case GOOD:
            for (size_t k = 0; k < len; k++)
                good_payload[k] = (uint8_t)rng(); /* sync bytes allowed */
            n = make(stream, next_seq++, id, good_payload, len);
            good++;
            break;
        case BIT_FLIP: {
            n = make_clean(stream, id, p, len);
            const size_t at = 2 + rnd((uint32_t)(n - 2));
            uint8_t flip = (uint8_t)(1u << rnd(8));
            if ((stream[at] ^ flip) == FRAME_SYNC0) /* only one flip makes a sync byte */
                flip = (uint8_t)(flip == 0x80u ? 0x01u : (unsigned)flip << 1);
            stream[at] ^= flip;
            const frame_rule_t *r = rule_of(stream[4]);
            const uint8_t l = stream[2];
            if (r == NULL)
                expect[FRAME_DROP_UNKNOWN_ID]++;
            else if (!length_allowed(r, l))
                expect[FRAME_DROP_BAD_LENGTH]++;
            else {
                expect[FRAME_DROP_BAD_CRC]++;
                if (l > len)
                    owed = 1; /* claims more bytes than it has */
            }
            break;
        }
        case BAD_LEN:
            len = id == ID_FIXED ? 27 + 2 * rnd(2) : id == ID_VAR ? 7 + rnd(5) : 1 + rnd(4);
            n = make_clean(stream, id, p, len);
            expect[FRAME_DROP_BAD_LENGTH]++;
            break;
        case UNKNOWN:
            n = make_clean(stream, (uint8_t)(ID_UNKNOWN + rnd(8)), p, len);
            expect[FRAME_DROP_UNKNOWN_ID]++;
            break;
        case CUT_IDLE:
            n = make_clean(stream, id, p, len);
            n = 2 + rnd((uint32_t)(n - 2)); /* the sync pair and part of the rest */
            expect[FRAME_DROP_TRUNCATED]++;
            break;
        case CUT_NOPAUSE:
            n = make_clean(stream, id, p, len);
            /* Cut after the header: it then claims bytes of the next frame. */
            n = FRAME_HEADER_SIZE + rnd((uint32_t)(n - FRAME_HEADER_SIZE));
            expect[FRAME_DROP_BAD_CRC]++;
            owed = 1;
            break;
        case NOISE:
        default:
            n = 1 + rnd(40);
            fill_no_sync(stream, n);
            break;
        }
        if (kind != GOOD && kind != NOISE)
            damaged++;
        for (size_t pos = 0; pos < n;) {
            size_t k = 1 + rnd(64);
            if (k > n - pos)
                k = n - pos;
            frame_decoder_feed(&d, stream + pos, k);
            pos += k;
        }
        if (kind == CUT_IDLE)
            frame_decoder_idle(&d);
        if (kind == GOOD && s->n == good) {
            owed = 0;
            const size_t last = (good - 1) % MAX_GOT;
            assert_int_equal(s->seq[last], (uint8_t)(next_seq - 1));
            assert_int_equal(s->len[last], len);
            assert_memory_equal(s->payload[last], good_payload, len);
        }
        if (!owed)
            assert_int_equal(s->n, good);
    }
    const frame_stats_t *fs = frame_decoder_stats(&d);
    assert_int_equal(fs->frames, good);
    assert_int_equal(s->n, good);
    for (int r = 0; r < FRAME_DROP_COUNT; r++) {
        assert_int_equal(fs->dropped[r], expect[r]);
        assert_int_equal(s->drops[r], (int)expect[r]);
        assert_true(expect[r] > 1000); /* every kind really exercised */
    }
    assert_true(good + damaged >= N * 9 / 10);
    assert_int_equal(fs->seq_gaps, 0);
    assert_false(frame_decoder_busy(&d));
    free(s);
}

static void test_random_bytes_never_make_a_frame_and_the_next_frame_gets_through(void **st)
{
    (void)st;
    enum { BYTES = 4 * 1024 * 1024 };
    uint8_t *noise = malloc(BYTES);
    uint8_t f[FRAME_MAX_SIZE];
    frame_decoder_t d;
    sink_t *s = new_sink();
    rng_state = 9;
    for (size_t i = 0; i < BYTES; i++)
        noise[i] = (uint8_t)rng();
    init(&d, s);
    for (size_t pos = 0; pos < BYTES;) {
        size_t k = 1 + rnd(512);
        if (k > BYTES - pos)
            k = BYTES - pos;
        frame_decoder_feed(&d, noise + pos, k);
        pos += k;
    }
    /* A false frame needs a sync pair, a known id, an allowed length and a
     * matching CRC: about 1 in 10^12 per byte here. */
    assert_int_equal(s->n, 0);
    frame_decoder_idle(&d);
    frame_decoder_idle(&d);
    const size_t n = make(f, 0, ID_FIXED, noise, 28);
    frame_decoder_feed(&d, f, n);
    assert_int_equal(s->n, 1);
    assert_memory_equal(s->payload[0], noise, 28);
    assert_true(frame_decoder_stats(&d)->skipped_bytes > BYTES / 2);
    free(noise);
    free(s);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_crc16_gives_the_ccitt_false_check_value),
        cmocka_unit_test(test_crc16_table_matches_the_bitwise_definition),
        cmocka_unit_test(test_encoded_frame_has_the_documented_layout),
        cmocka_unit_test(test_encoder_refuses_oversize_payload_and_small_buffer),
        cmocka_unit_test(test_decoder_delivers_frames_whatever_the_chunking),
        cmocka_unit_test(test_decoder_drops_a_bad_crc_and_keeps_the_next_frame),
        cmocka_unit_test(test_decoder_drops_a_length_not_allowed_for_the_id),
        cmocka_unit_test(test_decoder_drops_an_unknown_id),
        cmocka_unit_test(test_truncated_frame_then_idle_is_counted_as_truncated),
        cmocka_unit_test(test_truncated_frame_without_a_pause_does_not_hide_the_next_frame),
        cmocka_unit_test(test_sequence_gaps_count_the_frames_missing),
        cmocka_unit_test(test_fuzz_100000_frames_drops_exactly_the_damaged_ones),
        cmocka_unit_test(test_random_bytes_never_make_a_frame_and_the_next_frame_gets_through),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
