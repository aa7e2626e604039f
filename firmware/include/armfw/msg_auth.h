/**
 * @file msg_auth.h
 * @brief The one definition of how a command message is authenticated
 *        (docs/security.md): a sequence number and an HMAC-SHA256 tag as
 *        the last 40 bytes of the LCM encoding.
 *
 * Every authenticated type in lcm_types/ ends with
 *     int64_t auth_seq;      // big-endian on the wire
 *     int8_t  auth_mac[32];
 * so an encoded message of n bytes is
 *     [0, n-40)    the fingerprint and the payload fields
 *     [n-40, n-32) auth_seq
 *     [n-32, n)    auth_mac = HMAC-SHA256(run key, bytes [0, n-32))
 * The tag covers the fingerprint (so it names the type) and the sequence
 * number.  A receiver keeps, per channel, the last sequence number it
 * accepted and takes only a correct tag with a larger one; a sender numbers
 * its messages on each channel from 1 upwards, one number per publish
 * (a resend is a new message with a new number).
 *
 * The firmware (hal_lcm.c) uses this module; the host uses
 * armsim/sil_auth.hpp, libsodium's crypto_auth_hmacsha256 on the same
 * layout; tests/firmware/test_msg_auth.c checks the two against each other.
 * Pure C11: no heap, no floating point, no OS.
 */
#ifndef ARMFW_MSG_AUTH_H
#define ARMFW_MSG_AUTH_H

#include <stddef.h>
#include <stdint.h>

#include "armfw/hmac_sha256.h"
#include "armfw/status.h"

#ifdef __cplusplus
extern "C" {
#endif

#define MSG_AUTH_KEY_BYTES 32u                                    /**< the per-run key */
#define MSG_AUTH_SEQ_BYTES 8u                                     /**< auth_seq */
#define MSG_AUTH_MAC_BYTES HMAC_SHA256_BYTES                      /**< auth_mac */
#define MSG_AUTH_TAIL_BYTES (MSG_AUTH_SEQ_BYTES + MSG_AUTH_MAC_BYTES) /**< both, at the end */

/**
 * Environment variable through which arm_sil hands a child the number of an
 * inherited file descriptor holding the key (MSG_AUTH_KEY_BYTES bytes, read
 * once, then closed).  Never the key itself.
 */
#define MSG_AUTH_KEY_FD_ENV "ARMSIL_KEY_FD"

/** What a receiver remembers about one channel. */
typedef struct {
    int64_t last_seq; /**< last accepted sequence number (0: none yet) */
    uint32_t forged;  /**< refused: too short, or the tag is wrong */
    uint32_t replayed;/**< refused: correct tag, sequence number not newer */
} msg_auth_channel_t;

/**
 * Write @p seq and the tag into the last MSG_AUTH_TAIL_BYTES of the
 * @p size encoded bytes at @p msg (whatever the encoder put there).
 * @retval ARMFW_OK        signed
 * @retval ARMFW_E_MESSAGE @p size is shorter than the tail (nothing written)
 */
int msg_auth_sign(const hmac_sha256_key_t *k, uint8_t *msg, size_t size, int64_t seq);

/** The auth_seq of an encoded message (@p size >= MSG_AUTH_TAIL_BYTES). */
int64_t msg_auth_seq(const uint8_t *msg, size_t size);

/**
 * Accept or refuse one received message on channel @p ch.  On acceptance
 * ch->last_seq becomes its sequence number; on refusal the matching
 * counter of @p ch goes up and nothing else changes.
 * @retval ARMFW_OK     the tag is right and the number newer than ch->last_seq
 * @retval ARMFW_E_AUTH anything else
 */
int msg_auth_accept(const hmac_sha256_key_t *k, msg_auth_channel_t *ch, const uint8_t *msg,
                    size_t size);

#ifdef __cplusplus
}
#endif

#endif /* ARMFW_MSG_AUTH_H */
