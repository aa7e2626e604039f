/**
 * @file fuzz_input.h
 * @brief The input format shared by the message harnesses of tests/fuzz/:
 *        one fuzz input is a sequence of records, each one message on one
 *        channel, so that the fuzzer explores orders of messages as well as
 *        their bytes.
 *
 * A record is: channel byte (taken modulo the harness's channel count), a
 * little-endian uint16 length, then that many payload bytes (fewer if the
 * input ends first).  Each payload is copied into a heap block of exactly
 * its size before it is handed on, so that AddressSanitizer sees a read one
 * byte past the message (the raw input buffer would hide it).
 * tests/fuzz/make_corpus.py writes records of real messages in this format.
 */
#ifndef ARMSIL_FUZZ_INPUT_H
#define ARMSIL_FUZZ_INPUT_H

#include <stddef.h>
#include <stdint.h>

/** The unread rest of one fuzz input. */
typedef struct {
    const uint8_t *p;
    size_t n;
} fuzz_input_t;

/**
 * The next record of @p in.
 * @return 1 and *channel (< n_channels), *payload, *len set; 0 at the end.
 */
static inline int fuzz_next_record(fuzz_input_t *in, unsigned n_channels, unsigned *channel,
                                   const uint8_t **payload, size_t *len)
{
    size_t want;
    if (in->n < 3u || n_channels == 0u) {
        return 0;
    }
    *channel = in->p[0] % n_channels;
    want = (size_t)in->p[1] | ((size_t)in->p[2] << 8);
    in->p += 3;
    in->n -= 3;
    *len = want < in->n ? want : in->n;
    *payload = in->p;
    in->p += *len;
    in->n -= *len;
    return 1;
}

#endif /* ARMSIL_FUZZ_INPUT_H */
