#include "armfw/proto/frame.h"

#include <string.h>

/* CRC-16/CCITT-FALSE, MSB first: entry i is the CRC register after shifting
 * the byte i through it from zero (poly 0x1021). */
static const uint16_t crc_table[256] = {
    0x0000u, 0x1021u, 0x2042u, 0x3063u, 0x4084u, 0x50A5u, 0x60C6u, 0x70E7u,
    0x8108u, 0x9129u, 0xA14Au, 0xB16Bu, 0xC18Cu, 0xD1ADu, 0xE1CEu, 0xF1EFu,
    0x1231u, 0x0210u, 0x3273u, 0x2252u, 0x52B5u, 0x4294u, 0x72F7u, 0x62D6u,
    0x9339u, 0x8318u, 0xB37Bu, 0xA35Au, 0xD3BDu, 0xC39Cu, 0xF3FFu, 0xE3DEu,
    0x2462u, 0x3443u, 0x0420u, 0x1401u, 0x64E6u, 0x74C7u, 0x44A4u, 0x5485u,
    0xA56Au, 0xB54Bu, 0x8528u, 0x9509u, 0xE5EEu, 0xF5CFu, 0xC5ACu, 0xD58Du,
    0x3653u, 0x2672u, 0x1611u, 0x0630u, 0x76D7u, 0x66F6u, 0x5695u, 0x46B4u,
    0xB75Bu, 0xA77Au, 0x9719u, 0x8738u, 0xF7DFu, 0xE7FEu, 0xD79Du, 0xC7BCu,
    0x48C4u, 0x58E5u, 0x6886u, 0x78A7u, 0x0840u, 0x1861u, 0x2802u, 0x3823u,
    0xC9CCu, 0xD9EDu, 0xE98Eu, 0xF9AFu, 0x8948u, 0x9969u, 0xA90Au, 0xB92Bu,
    0x5AF5u, 0x4AD4u, 0x7AB7u, 0x6A96u, 0x1A71u, 0x0A50u, 0x3A33u, 0x2A12u,
    0xDBFDu, 0xCBDCu, 0xFBBFu, 0xEB9Eu, 0x9B79u, 0x8B58u, 0xBB3Bu, 0xAB1Au,
    0x6CA6u, 0x7C87u, 0x4CE4u, 0x5CC5u, 0x2C22u, 0x3C03u, 0x0C60u, 0x1C41u,
    0xEDAEu, 0xFD8Fu, 0xCDECu, 0xDDCDu, 0xAD2Au, 0xBD0Bu, 0x8D68u, 0x9D49u,
    0x7E97u, 0x6EB6u, 0x5ED5u, 0x4EF4u, 0x3E13u, 0x2E32u, 0x1E51u, 0x0E70u,
    0xFF9Fu, 0xEFBEu, 0xDFDDu, 0xCFFCu, 0xBF1Bu, 0xAF3Au, 0x9F59u, 0x8F78u,
    0x9188u, 0x81A9u, 0xB1CAu, 0xA1EBu, 0xD10Cu, 0xC12Du, 0xF14Eu, 0xE16Fu,
    0x1080u, 0x00A1u, 0x30C2u, 0x20E3u, 0x5004u, 0x4025u, 0x7046u, 0x6067u,
    0x83B9u, 0x9398u, 0xA3FBu, 0xB3DAu, 0xC33Du, 0xD31Cu, 0xE37Fu, 0xF35Eu,
    0x02B1u, 0x1290u, 0x22F3u, 0x32D2u, 0x4235u, 0x5214u, 0x6277u, 0x7256u,
    0xB5EAu, 0xA5CBu, 0x95A8u, 0x8589u, 0xF56Eu, 0xE54Fu, 0xD52Cu, 0xC50Du,
    0x34E2u, 0x24C3u, 0x14A0u, 0x0481u, 0x7466u, 0x6447u, 0x5424u, 0x4405u,
    0xA7DBu, 0xB7FAu, 0x8799u, 0x97B8u, 0xE75Fu, 0xF77Eu, 0xC71Du, 0xD73Cu,
    0x26D3u, 0x36F2u, 0x0691u, 0x16B0u, 0x6657u, 0x7676u, 0x4615u, 0x5634u,
    0xD94Cu, 0xC96Du, 0xF90Eu, 0xE92Fu, 0x99C8u, 0x89E9u, 0xB98Au, 0xA9ABu,
    0x5844u, 0x4865u, 0x7806u, 0x6827u, 0x18C0u, 0x08E1u, 0x3882u, 0x28A3u,
    0xCB7Du, 0xDB5Cu, 0xEB3Fu, 0xFB1Eu, 0x8BF9u, 0x9BD8u, 0xABBBu, 0xBB9Au,
    0x4A75u, 0x5A54u, 0x6A37u, 0x7A16u, 0x0AF1u, 0x1AD0u, 0x2AB3u, 0x3A92u,
    0xFD2Eu, 0xED0Fu, 0xDD6Cu, 0xCD4Du, 0xBDAAu, 0xAD8Bu, 0x9DE8u, 0x8DC9u,
    0x7C26u, 0x6C07u, 0x5C64u, 0x4C45u, 0x3CA2u, 0x2C83u, 0x1CE0u, 0x0CC1u,
    0xEF1Fu, 0xFF3Eu, 0xCF5Du, 0xDF7Cu, 0xAF9Bu, 0xBFBAu, 0x8FD9u, 0x9FF8u,
    0x6E17u, 0x7E36u, 0x4E55u, 0x5E74u, 0x2E93u, 0x3EB2u, 0x0ED1u, 0x1EF0u,
};

uint16_t frame_crc16(uint16_t crc, const uint8_t *data, size_t n)
{
    for (size_t i = 0; i < n; i++)
        crc = (uint16_t)((uint16_t)(crc << 8) ^ crc_table[(uint8_t)((crc >> 8) ^ data[i])]);
    return crc;
}

int frame_encode(uint8_t *out, size_t cap, uint8_t seq, uint8_t id, const uint8_t *payload,
                 size_t len)
{
    if (out == NULL || (payload == NULL && len > 0u))
        return FRAME_E_NULL;
    if (len > FRAME_MAX_PAYLOAD)
        return FRAME_E_TOO_LONG;
    const size_t total = FRAME_OVERHEAD + len;
    if (cap < total)
        return FRAME_E_NO_SPACE;
    out[0] = FRAME_SYNC0;
    out[1] = FRAME_SYNC1;
    out[2] = (uint8_t)len;
    out[3] = seq;
    out[4] = id;
    if (len > 0u)
        memcpy(out + FRAME_HEADER_SIZE, payload, len);
    const uint16_t crc = frame_crc16(0xFFFFu, out + 2, 3u + len);
    out[FRAME_HEADER_SIZE + len] = (uint8_t)(crc & 0xFFu);
    out[FRAME_HEADER_SIZE + len + 1u] = (uint8_t)(crc >> 8);
    return (int)total;
}

static void sat_inc(uint32_t *c)
{
    if (*c != UINT32_MAX)
        (*c)++;
}

int frame_decoder_init(frame_decoder_t *d, const frame_rule_t *rules, size_t n_rules,
                       frame_handler_t on_frame, frame_drop_handler_t on_drop, void *ctx)
{
    if (d == NULL || rules == NULL || on_frame == NULL)
        return FRAME_E_NULL;
    memset(d, 0, sizeof *d);
    d->rules = rules;
    d->n_rules = n_rules;
    d->on_frame = on_frame;
    d->on_drop = on_drop;
    d->ctx = ctx;
    return FRAME_OK;
}

void frame_decoder_reset(frame_decoder_t *d)
{
    memset(&d->stats, 0, sizeof d->stats);
    d->have_seq = 0;
    d->next_seq = 0;
    d->start = 0;
    d->n = 0;
    d->need = 0;
    d->pend = 0;
}

static const frame_rule_t *find_rule(const frame_decoder_t *d, uint8_t id)
{
    for (size_t i = 0; i < d->n_rules; i++)
        if (d->rules[i].id == id)
            return &d->rules[i];
    return NULL;
}

static int length_ok(const frame_rule_t *r, uint8_t len)
{
    if (len < r->min_len || len > r->max_len)
        return 0;
    if (r->step == 0u)
        return len == r->min_len;
    return (uint8_t)(len - r->min_len) % r->step == 0u;
}

/* Give up the current candidate and look for the next frame from the byte
 * after its first sync byte: everything it had buffered goes back to be
 * scanned again, so a frame hidden inside a bad one is not lost. */
static void drop(frame_decoder_t *d, int reason)
{
    sat_inc(&d->stats.dropped[reason]);
    d->pend = (uint16_t)(d->pend + d->n - 1u);
    d->start++;
    d->n = 0;
    d->need = 0;
    if (d->on_drop != NULL)
        d->on_drop(d->ctx, reason);
}

static void deliver(frame_decoder_t *d)
{
    const uint8_t *f = d->buf + d->start;
    frame_t fr;
    fr.len = f[2];
    fr.seq = f[3];
    fr.id = f[4];
    fr.payload = f + FRAME_HEADER_SIZE;
    if (d->have_seq && fr.seq != d->next_seq) {
        const uint32_t gap = (uint8_t)(fr.seq - d->next_seq);
        d->stats.seq_gaps = d->stats.seq_gaps > UINT32_MAX - gap ? UINT32_MAX : d->stats.seq_gaps + gap;
    }
    d->have_seq = 1u;
    d->next_seq = (uint8_t)(fr.seq + 1u);
    sat_inc(&d->stats.frames);
    /* Consume before the call: the handler may look at the counters. */
    d->start = (uint16_t)(d->start + d->n);
    d->n = 0;
    d->need = 0;
    d->on_frame(d->ctx, &fr);
}

/* Run the state machine over the pending bytes (already in buf, right after
 * the candidate).  The state is implied by n: 0 hunting SYNC0, 1 expecting
 * SYNC1, < FRAME_HEADER_SIZE in the header, then payload and CRC until need. */
static void scan(frame_decoder_t *d)
{
    while (d->pend > 0u) {
        const uint8_t b = d->buf[d->start + d->n];
        d->pend--;
        if (d->n == 0u) {
            if (b == FRAME_SYNC0)
                d->n = 1;
            else {
                d->start++;
                sat_inc(&d->stats.skipped_bytes);
            }
            continue;
        }
        if (d->n == 1u && b != FRAME_SYNC1) {
            /* A lone SYNC0 was noise; the byte after it may start a frame. */
            sat_inc(&d->stats.skipped_bytes);
            d->start++;
            d->n = 0;
            d->pend++;
            continue;
        }
        d->n++;
        if (d->n == FRAME_HEADER_SIZE) {
            const uint8_t *f = d->buf + d->start;
            const frame_rule_t *r = find_rule(d, f[4]);
            if (r == NULL)
                drop(d, FRAME_DROP_UNKNOWN_ID);
            else if (!length_ok(r, f[2]))
                drop(d, FRAME_DROP_BAD_LENGTH);
            else
                d->need = (uint16_t)(FRAME_OVERHEAD + f[2]);
        } else if (d->need != 0u && d->n == d->need) {
            const uint8_t *f = d->buf + d->start;
            const uint16_t crc = frame_crc16(0xFFFFu, f + 2, 3u + f[2]);
            const uint16_t got = (uint16_t)(f[d->n - 2u] | (f[d->n - 1u] << 8));
            if (crc == got)
                deliver(d);
            else
                drop(d, FRAME_DROP_BAD_CRC);
        }
    }
}

void frame_decoder_feed(frame_decoder_t *d, const uint8_t *bytes, size_t n)
{
    while (n > 0u) {
        /* scan() always consumes every pending byte, so only the candidate
         * has to move to the front to make room. */
        size_t used = (size_t)d->start + d->n;
        if (used == sizeof d->buf) {
            memmove(d->buf, d->buf + d->start, d->n);
            d->start = 0;
            used = d->n;
        }
        size_t k = sizeof d->buf - used;
        if (k > n)
            k = n;
        memcpy(d->buf + used, bytes, k);
        d->pend = (uint16_t)k;
        bytes += k;
        n -= k;
        scan(d);
    }
}

void frame_decoder_idle(frame_decoder_t *d)
{
    if (d->n >= 2u) {
        drop(d, FRAME_DROP_TRUNCATED);
        scan(d);
    } else if (d->n == 1u) {
        sat_inc(&d->stats.skipped_bytes);
        d->start++;
        d->n = 0;
    }
}

int frame_decoder_busy(const frame_decoder_t *d) { return d->n > 0u; }
