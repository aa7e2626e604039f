/* The firmware's HMAC-SHA256 and message tail (armfw/hmac_sha256.h,
 * armfw/msg_auth.h) against RFC 4231 and against libsodium, the host's
 * implementation of the same function. */
#include "armsil_test.h"

#include <sodium.h>
#include <stdio.h>
#include <string.h>

#include "armfw/hmac_sha256.h"
#include "armfw/msg_auth.h"
#include "fw_test_util.h"

static void hex_to(const char *hex, uint8_t *out, size_t n)
{
    for (size_t i = 0; i < n; ++i) {
        unsigned v;
        assert_int_equal(sscanf(hex + 2 * i, "%2x", &v), 1);
        out[i] = (uint8_t)v;
    }
}

static void sodium_hmac(const uint8_t *key, size_t klen, const uint8_t *msg, size_t len,
                        uint8_t out[32])
{
    crypto_auth_hmacsha256_state st;
    crypto_auth_hmacsha256_init(&st, key, klen);
    crypto_auth_hmacsha256_update(&st, msg, len);
    crypto_auth_hmacsha256_final(&st, out);
}

/* RFC 4231 section 4, test cases 1-4, 6 and 7 (5 is a truncated tag). */
static void test_hmac_matches_rfc4231(void **state)
{
    (void)state;
    uint8_t key[131], msg[160], want[32], got[32], sod[32];
    hmac_sha256_key_t k;
    struct {
        int key_len;
        uint8_t key_byte; /* 0 = the 1..n pattern of case 3/4 */
        const char *msg;  /* NULL: msg_len bytes of msg_byte */
        int msg_len;
        uint8_t msg_byte;
        const char *mac;
    } cases[] = {
        {20, 0x0b, "Hi There", 8, 0,
         "b0344c61d8db38535ca8afceaf0bf12b881dc200c9833da726e9376c2e32cff7"},
        {4, 0, "what do ya want for nothing?", 28, 0,
         "5bdcc146bf60754e6a042426089575c75a003f089d2739839dec58b964ec3843"},
        {20, 0xaa, NULL, 50, 0xdd,
         "773ea91e36800e46854db8ebd09181a72959098b3ef8c122d9635514ced565fe"},
        {25, 1, NULL, 50, 0xcd,
         "82558a389a443c0ea4cc819899f2083a85f0faa3e578f8077a2e3ff46729665b"},
        {131, 0xaa, "Test Using Larger Than Block-Size Key - Hash Key First", 54, 0,
         "60e431591ee0b67f0d8a26aacbf5b77f8e0bc6213728c5140546040f0ee37f54"},
        {131, 0xaa,
         "This is a test using a larger than block-size key and a larger than block-size data. "
         "The key needs to be hashed before being used by the HMAC algorithm.",
         152, 0, "9b09ffa71b942fcb27635fbcd5b0e944bfdc63644f0713938a7f51535c3a35e2"},
    };
    for (size_t c = 0; c < sizeof cases / sizeof cases[0]; ++c) {
        const size_t kl = (size_t)cases[c].key_len, ml = (size_t)cases[c].msg_len;
        if (c == 1) {
            memcpy(key, "Jefe", 4);
        } else {
            for (size_t i = 0; i < kl; ++i) {
                key[i] = cases[c].key_byte == 1 ? (uint8_t)(i + 1) : cases[c].key_byte;
            }
        }
        if (cases[c].msg) {
            assert_int_equal(strlen(cases[c].msg), ml);
            memcpy(msg, cases[c].msg, ml);
        } else {
            memset(msg, cases[c].msg_byte, ml);
        }
        hex_to(cases[c].mac, want, 32);
        hmac_sha256_init(&k, key, kl);
        hmac_sha256(&k, msg, ml, got);
        sodium_hmac(key, kl, msg, ml, sod);
        assert_memory_equal(got, want, 32);
        assert_memory_equal(sod, want, 32);
        assert_true(hmac_sha256_verify(&k, msg, ml, want));
        want[31] ^= 0x80;
        assert_false(hmac_sha256_verify(&k, msg, ml, want));
    }
}

/* Every message length around the block and padding edges, random keys of
 * every length up to three blocks: the same tag as libsodium. */
static void test_hmac_matches_libsodium_on_random_keys_and_messages(void **state)
{
    (void)state;
    uint64_t rng = 0x5eed;
    uint8_t key[200], msg[600], a[32], b[32];
    hmac_sha256_key_t k;
    for (int it = 0; it < 3000; ++it) {
        const size_t kl = (size_t)(rng_next(&rng) % sizeof key);
        const size_t ml = it < 600 ? (size_t)it : (size_t)(rng_next(&rng) % sizeof msg);
        for (size_t i = 0; i < kl; ++i) key[i] = (uint8_t)rng_next(&rng);
        for (size_t i = 0; i < ml; ++i) msg[i] = (uint8_t)rng_next(&rng);
        hmac_sha256_init(&k, key, kl);
        hmac_sha256(&k, msg, ml, a);
        sodium_hmac(key, kl, msg, ml, b);
        if (memcmp(a, b, 32) != 0) fail_msg("key %zu bytes, message %zu bytes: tags differ", kl, ml);
    }
}

/* The firmware signs, libsodium (the host, 32-byte key) verifies, and back. */
static void test_tail_signed_by_firmware_verifies_with_libsodium_and_back(void **state)
{
    (void)state;
    uint64_t rng = 7;
    uint8_t key[MSG_AUTH_KEY_BYTES], msg[300];
    hmac_sha256_key_t k;
    msg_auth_channel_t ch;
    for (int it = 0; it < 500; ++it) {
        const size_t n = MSG_AUTH_TAIL_BYTES + (size_t)(rng_next(&rng) % 250);
        for (size_t i = 0; i < sizeof key; ++i) key[i] = (uint8_t)rng_next(&rng);
        for (size_t i = 0; i < n; ++i) msg[i] = (uint8_t)rng_next(&rng);
        hmac_sha256_init(&k, key, sizeof key);
        assert_int_equal(msg_auth_sign(&k, msg, n, it + 1), ARMFW_OK);
        assert_int_equal(msg_auth_seq(msg, n), it + 1);
        assert_int_equal(crypto_auth_hmacsha256_verify(msg + n - 32, msg, n - 32, key), 0);
        /* libsodium signs, the firmware accepts */
        crypto_auth_hmacsha256(msg + n - 32, msg, n - 32, key);
        memset(&ch, 0, sizeof ch);
        assert_int_equal(msg_auth_accept(&k, &ch, msg, n), ARMFW_OK);
        assert_int_equal(ch.last_seq, it + 1);
    }
}

static void test_forged_short_and_replayed_messages_are_refused_and_counted(void **state)
{
    (void)state;
    uint8_t key[MSG_AUTH_KEY_BYTES], other[MSG_AUTH_KEY_BYTES], msg[100];
    hmac_sha256_key_t k, wrong;
    msg_auth_channel_t ch;
    memset(&ch, 0, sizeof ch);
    for (size_t i = 0; i < sizeof key; ++i) {
        key[i] = (uint8_t)(3 * i + 1);
        other[i] = (uint8_t)(3 * i + 2);
    }
    for (size_t i = 0; i < sizeof msg; ++i) msg[i] = (uint8_t)i;
    hmac_sha256_init(&k, key, sizeof key);
    hmac_sha256_init(&wrong, other, sizeof other);

    assert_int_equal(msg_auth_sign(&k, msg, sizeof msg, 5), ARMFW_OK);
    assert_int_equal(msg_auth_accept(&k, &ch, msg, sizeof msg), ARMFW_OK);
    assert_int_equal(ch.last_seq, 5);
    /* the same message again, and an older number: replays */
    assert_int_equal(msg_auth_accept(&k, &ch, msg, sizeof msg), ARMFW_E_AUTH);
    msg_auth_sign(&k, msg, sizeof msg, 4);
    assert_int_equal(msg_auth_accept(&k, &ch, msg, sizeof msg), ARMFW_E_AUTH);
    assert_int_equal(ch.replayed, 2);
    /* another key; a flipped byte (payload, number, tag); too short */
    msg_auth_sign(&wrong, msg, sizeof msg, 6);
    assert_int_equal(msg_auth_accept(&k, &ch, msg, sizeof msg), ARMFW_E_AUTH);
    for (size_t at = 0; at < sizeof msg; at += 9) {
        msg_auth_sign(&k, msg, sizeof msg, 6);
        msg[at] ^= 0x10;
        assert_int_equal(msg_auth_accept(&k, &ch, msg, sizeof msg), ARMFW_E_AUTH);
    }
    assert_int_equal(msg_auth_accept(&k, &ch, msg, MSG_AUTH_TAIL_BYTES - 1), ARMFW_E_AUTH);
    assert_int_equal(msg_auth_sign(&k, msg, MSG_AUTH_TAIL_BYTES - 1, 6), ARMFW_E_MESSAGE);
    assert_int_equal(ch.forged, 1 + (sizeof msg + 8) / 9 + 1);
    assert_int_equal(ch.last_seq, 5); /* nothing refused moved the window */
    /* a correct, newer one still goes through */
    msg_auth_sign(&k, msg, sizeof msg, 6);
    assert_int_equal(msg_auth_accept(&k, &ch, msg, sizeof msg), ARMFW_OK);
}

int main(void)
{
    if (sodium_init() < 0) return 1;
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_hmac_matches_rfc4231),
        cmocka_unit_test(test_hmac_matches_libsodium_on_random_keys_and_messages),
        cmocka_unit_test(test_tail_signed_by_firmware_verifies_with_libsodium_and_back),
        cmocka_unit_test(test_forged_short_and_replayed_messages_are_refused_and_counted),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
