/**
 * @file hmac_sha256.h
 * @brief HMAC-SHA256 (FIPS 180-4, RFC 2104) for the firmware: integer-only,
 *        no heap, no OS; the same function as libsodium's
 *        crypto_auth_hmacsha256 (tests/firmware/test_hmac_sha256.c checks
 *        them against each other and against RFC 4231).
 *
 * The key is taken once (hmac_sha256_init()), which stores the SHA-256
 * states after the inner and outer pad blocks; every MAC then costs the
 * compressions of the message plus two (the inner state's last block and
 * the outer hash), i.e. ceil((len + 9) / 64) + 1 for a message of len bytes.
 * Stack use is about 400 bytes; the key object is 72 bytes.
 */
#ifndef ARMFW_HMAC_SHA256_H
#define ARMFW_HMAC_SHA256_H

#include <stddef.h>
#include <stdint.h>

#ifdef __cplusplus
extern "C" {
#endif

/** Bytes of a SHA-256 digest and of an HMAC-SHA256 tag. */
#define HMAC_SHA256_BYTES 32u
/** Bytes of one SHA-256 block. */
#define HMAC_SHA256_BLOCK_BYTES 64u

/** A key made ready for many MACs: the hash states after each pad block. */
typedef struct {
    uint32_t inner[8]; /**< SHA-256 state after (key ^ ipad) */
    uint32_t outer[8]; /**< SHA-256 state after (key ^ opad) */
} hmac_sha256_key_t;

/**
 * Prepare @p key_len bytes of @p key (any length; a key longer than one
 * block is hashed first, as RFC 2104 says).  @p key may be NULL if
 * @p key_len is 0.
 */
void hmac_sha256_init(hmac_sha256_key_t *k, const uint8_t *key, size_t key_len);

/** The tag of @p len bytes of @p msg under @p k, into @p out (32 bytes). */
void hmac_sha256(const hmac_sha256_key_t *k, const uint8_t *msg, size_t len,
                 uint8_t out[HMAC_SHA256_BYTES]);

/**
 * 1 if the tag of @p msg equals the 32 bytes at @p tag, else 0.  The
 * comparison takes the same time wherever the first difference is.
 */
int hmac_sha256_verify(const hmac_sha256_key_t *k, const uint8_t *msg, size_t len,
                       const uint8_t tag[HMAC_SHA256_BYTES]);

#ifdef __cplusplus
}
#endif

#endif /* ARMFW_HMAC_SHA256_H */
