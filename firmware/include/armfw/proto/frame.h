/**
 * @file frame.h
 * @brief Framing of the serial link between the target and the host:
 *        CRC-16, frame encoder and a streaming decoder that resynchronises.
 *
 * Every message on the UART travels in one frame (multi-byte fields
 * little-endian):
 *
 * | offset    | size | field                                             |
 * |-----------|------|---------------------------------------------------|
 * | 0         | 1    | sync 0xA5                                         |
 * | 1         | 1    | sync 0x5A                                         |
 * | 2         | 1    | LEN: payload length, 0..::FRAME_MAX_PAYLOAD        |
 * | 3         | 1    | SEQ: sequence number, +1 per frame sent (wraps)   |
 * | 4         | 1    | ID: message id (pil_msg.h)                        |
 * | 5         | LEN  | payload                                           |
 * | 5 + LEN   | 2    | CRC-16/CCITT-FALSE of bytes 2 .. 4 + LEN, LE      |
 *
 * CRC-16/CCITT-FALSE: polynomial 0x1021, initial value 0xFFFF, no
 * reflection, no final XOR; check value 0x29B1 for the ASCII bytes
 * "123456789".  It covers LEN, SEQ, ID and the payload, not the sync bytes.
 *
 * The decoder is a byte-at-a-time state machine (hunt sync, header,
 * payload, CRC) with a whole-frame buffer.  A frame is dropped, and counted
 * by reason, when
 *  - its ID is not in the decoder's rule table (::FRAME_DROP_UNKNOWN_ID),
 *  - its LEN is not allowed for its ID (::FRAME_DROP_BAD_LENGTH),
 *  - its CRC does not match (::FRAME_DROP_BAD_CRC),
 *  - the line goes idle part-way through it (frame_decoder_idle(),
 *    ::FRAME_DROP_TRUNCATED).
 * After a drop the decoder rescans the bytes it had buffered, starting one
 * byte after the dropped frame's first sync byte, so a good frame that began
 * inside a bad one (a truncated frame followed by a complete one) is still
 * found.  A frame is delivered only with a correct CRC and a length allowed
 * for its ID.  No heap; the decoder holds one frame (sizeof 320 bytes on
 * the Cortex-M4).
 */
#ifndef ARMFW_FRAME_H
#define ARMFW_FRAME_H

#include <stddef.h>
#include <stdint.h>

#ifdef __cplusplus
extern "C" {
#endif

/** First and second sync byte. */
#define FRAME_SYNC0 0xA5u
#define FRAME_SYNC1 0x5Au
/** Bytes before the payload (sync, sync, LEN, SEQ, ID). */
#define FRAME_HEADER_SIZE 5u
/** Bytes after the payload (CRC). */
#define FRAME_TRAILER_SIZE 2u
/** Framing overhead per frame. */
#define FRAME_OVERHEAD (FRAME_HEADER_SIZE + FRAME_TRAILER_SIZE)
/** Largest payload (LEN is one byte). */
#define FRAME_MAX_PAYLOAD 255u
/** Largest frame on the wire. */
#define FRAME_MAX_SIZE (FRAME_OVERHEAD + FRAME_MAX_PAYLOAD)

/** Errors of frame_encode(). */
enum frame_status {
    FRAME_OK = 0,
    FRAME_E_NULL = -1,      /**< a required pointer is NULL */
    FRAME_E_TOO_LONG = -2,  /**< payload longer than FRAME_MAX_PAYLOAD */
    FRAME_E_NO_SPACE = -3   /**< output buffer smaller than the frame */
};

/** Reasons a frame is dropped (index into frame_stats_t::dropped). */
enum frame_drop {
    FRAME_DROP_BAD_CRC = 0,     /**< CRC mismatch */
    FRAME_DROP_BAD_LENGTH = 1,  /**< LEN not allowed for the ID */
    FRAME_DROP_TRUNCATED = 2,   /**< line idle before the frame was complete */
    FRAME_DROP_UNKNOWN_ID = 3,  /**< ID not in the rule table */
    FRAME_DROP_COUNT = 4
};

/**
 * CRC-16/CCITT-FALSE of @p n bytes, continuing from @p crc (pass 0xFFFF to
 * start).  Table-driven (512-byte const table in flash).
 */
uint16_t frame_crc16(uint16_t crc, const uint8_t *data, size_t n);

/**
 * Write one frame into @p out.
 * @param out      output buffer
 * @param cap      its size; FRAME_OVERHEAD + len bytes are needed
 * @param seq      sequence number
 * @param id       message id
 * @param payload  @p len bytes (may be NULL if @p len is 0)
 * @param len      payload length
 * @return the frame length in bytes (> 0), or
 * @retval FRAME_E_NULL     @p out NULL, or @p payload NULL with len > 0
 * @retval FRAME_E_TOO_LONG @p len > FRAME_MAX_PAYLOAD
 * @retval FRAME_E_NO_SPACE @p cap too small (nothing written)
 */
int frame_encode(uint8_t *out, size_t cap, uint8_t seq, uint8_t id, const uint8_t *payload,
                 size_t len);

/** The payload lengths a message id may have: min_len + k * step, k >= 0,
 *  at most max_len (step 0: fixed length min_len). */
typedef struct {
    uint8_t id;
    uint8_t min_len;
    uint8_t max_len;
    uint8_t step;
} frame_rule_t;

/** A decoded frame; payload points into the decoder and is valid only
 *  during the handler call. */
typedef struct {
    uint8_t seq;
    uint8_t id;
    uint8_t len;
    const uint8_t *payload;
} frame_t;

/** Called for every good frame, in arrival order. */
typedef void (*frame_handler_t)(void *ctx, const frame_t *frame);

/** Called for every dropped frame with its enum frame_drop reason (may be NULL). */
typedef void (*frame_drop_handler_t)(void *ctx, int reason);

/** Decoder counters (all saturate at UINT32_MAX). */
typedef struct {
    uint32_t frames;                     /**< good frames delivered */
    uint32_t dropped[FRAME_DROP_COUNT];  /**< dropped frames per enum frame_drop */
    uint32_t seq_gaps;                   /**< frames missing between two good frames
                                              (sequence numbers skipped) */
    uint32_t skipped_bytes;              /**< bytes discarded while hunting for sync */
} frame_stats_t;

/** Decoder state.  Fields are private: use the functions. */
typedef struct {
    const frame_rule_t *rules;
    size_t n_rules;
    frame_handler_t on_frame;
    frame_drop_handler_t on_drop;
    void *ctx;
    frame_stats_t stats;
    uint8_t have_seq;
    uint8_t next_seq;
    uint16_t start; /* offset in buf of the current candidate frame */
    uint16_t n;     /* bytes of the current candidate frame */
    uint16_t need;  /* its total size once the header is in, else 0 */
    uint16_t pend;  /* bytes after the candidate still to be (re)scanned */
    uint8_t buf[FRAME_MAX_SIZE];
} frame_decoder_t;

/**
 * Initialise @p d.  @p rules (kept by pointer, must outlive the decoder)
 * lists the ids accepted and their lengths; @p on_frame is required,
 * @p on_drop optional.
 * @retval FRAME_OK      done
 * @retval FRAME_E_NULL  @p d, @p rules or @p on_frame is NULL
 */
int frame_decoder_init(frame_decoder_t *d, const frame_rule_t *rules, size_t n_rules,
                       frame_handler_t on_frame, frame_drop_handler_t on_drop, void *ctx);

/** Forget any partial frame and zero the counters (the rules stay). */
void frame_decoder_reset(frame_decoder_t *d);

/**
 * Feed @p n received bytes.  Calls the handlers synchronously for every
 * frame completed or dropped; never fails, whatever the bytes.
 */
void frame_decoder_feed(frame_decoder_t *d, const uint8_t *bytes, size_t n);

/**
 * The line has been idle longer than a frame takes to arrive: a frame
 * still incomplete is dropped as ::FRAME_DROP_TRUNCATED, and the bytes
 * after its first sync byte are rescanned (a complete frame among them is
 * delivered; a partial one stays and is dropped at the next idle).
 */
void frame_decoder_idle(frame_decoder_t *d);

/** 1 if part of a frame is buffered (a sync byte has been seen), else 0. */
int frame_decoder_busy(const frame_decoder_t *d);

/** Counters so far. */
static inline const frame_stats_t *frame_decoder_stats(const frame_decoder_t *d)
{
    return &d->stats;
}

#ifdef __cplusplus
}
#endif

#endif /* ARMFW_FRAME_H */
