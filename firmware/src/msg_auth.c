#include "armfw/msg_auth.h"

static void store_be64(uint8_t *p, int64_t v)
{
    const uint64_t u = (uint64_t)v;
    unsigned i;
    for (i = 0; i < 8u; ++i) {
        p[i] = (uint8_t)(u >> (56u - 8u * i));
    }
}

int msg_auth_sign(const hmac_sha256_key_t *k, uint8_t *msg, size_t size, int64_t seq)
{
    if (k == NULL || msg == NULL || size < MSG_AUTH_TAIL_BYTES) {
        return ARMFW_E_MESSAGE;
    }
    store_be64(msg + size - MSG_AUTH_TAIL_BYTES, seq);
    hmac_sha256(k, msg, size - MSG_AUTH_MAC_BYTES, msg + size - MSG_AUTH_MAC_BYTES);
    return ARMFW_OK;
}

int64_t msg_auth_seq(const uint8_t *msg, size_t size)
{
    const uint8_t *p = msg + size - MSG_AUTH_TAIL_BYTES;
    uint64_t v = 0;
    unsigned i;
    for (i = 0; i < 8u; ++i) {
        v = (v << 8) | p[i];
    }
    /* Two's complement without an implementation-defined conversion. */
    return v <= (uint64_t)INT64_MAX ? (int64_t)v : -(int64_t)(~v) - 1;
}

int msg_auth_accept(const hmac_sha256_key_t *k, msg_auth_channel_t *ch, const uint8_t *msg,
                    size_t size)
{
    int64_t seq;
    if (k == NULL || ch == NULL || msg == NULL || size < MSG_AUTH_TAIL_BYTES ||
        !hmac_sha256_verify(k, msg, size - MSG_AUTH_MAC_BYTES, msg + size - MSG_AUTH_MAC_BYTES)) {
        if (ch != NULL) {
            ++ch->forged;
        }
        return ARMFW_E_AUTH;
    }
    seq = msg_auth_seq(msg, size);
    if (seq <= ch->last_seq) {
        ++ch->replayed;
        return ARMFW_E_AUTH;
    }
    ch->last_seq = seq;
    return ARMFW_OK;
}
