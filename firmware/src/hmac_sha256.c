#include "armfw/hmac_sha256.h"

#include <string.h>

/* FIPS 180-4 section 4.2.2. */
static const uint32_t K256[64] = {
    0x428a2f98u, 0x71374491u, 0xb5c0fbcfu, 0xe9b5dba5u, 0x3956c25bu, 0x59f111f1u, 0x923f82a4u,
    0xab1c5ed5u, 0xd807aa98u, 0x12835b01u, 0x243185beu, 0x550c7dc3u, 0x72be5d74u, 0x80deb1feu,
    0x9bdc06a7u, 0xc19bf174u, 0xe49b69c1u, 0xefbe4786u, 0x0fc19dc6u, 0x240ca1ccu, 0x2de92c6fu,
    0x4a7484aau, 0x5cb0a9dcu, 0x76f988dau, 0x983e5152u, 0xa831c66du, 0xb00327c8u, 0xbf597fc7u,
    0xc6e00bf3u, 0xd5a79147u, 0x06ca6351u, 0x14292967u, 0x27b70a85u, 0x2e1b2138u, 0x4d2c6dfcu,
    0x53380d13u, 0x650a7354u, 0x766a0abbu, 0x81c2c92eu, 0x92722c85u, 0xa2bfe8a1u, 0xa81a664bu,
    0xc24b8b70u, 0xc76c51a3u, 0xd192e819u, 0xd6990624u, 0xf40e3585u, 0x106aa070u, 0x19a4c116u,
    0x1e376c08u, 0x2748774cu, 0x34b0bcb5u, 0x391c0cb3u, 0x4ed8aa4au, 0x5b9cca4fu, 0x682e6ff3u,
    0x748f82eeu, 0x78a5636fu, 0x84c87814u, 0x8cc70208u, 0x90befffau, 0xa4506cebu, 0xbef9a3f7u,
    0xc67178f2u};

/* FIPS 180-4 section 5.3.3. */
static const uint32_t H256[8] = {0x6a09e667u, 0xbb67ae85u, 0x3c6ef372u, 0xa54ff53au,
                                 0x510e527fu, 0x9b05688cu, 0x1f83d9abu, 0x5be0cd19u};

static uint32_t rotr(uint32_t x, unsigned n) { return (x >> n) | (x << (32u - n)); }

static uint32_t load_be32(const uint8_t *p)
{
    return ((uint32_t)p[0] << 24) | ((uint32_t)p[1] << 16) | ((uint32_t)p[2] << 8) | p[3];
}

static void store_be32(uint8_t *p, uint32_t v)
{
    p[0] = (uint8_t)(v >> 24);
    p[1] = (uint8_t)(v >> 16);
    p[2] = (uint8_t)(v >> 8);
    p[3] = (uint8_t)v;
}

/* One block into the state (FIPS 180-4 section 6.2.2), with a 16-word
 * rolling message schedule to keep the stack small. */
static void compress(uint32_t st[8], const uint8_t block[HMAC_SHA256_BLOCK_BYTES])
{
    uint32_t w[16];
    uint32_t a = st[0], b = st[1], c = st[2], d = st[3];
    uint32_t e = st[4], f = st[5], g = st[6], h = st[7];
    unsigned i;
    for (i = 0; i < 64u; ++i) {
        uint32_t t1;
        uint32_t t2;
        if (i < 16u) {
            w[i] = load_be32(block + 4u * i);
        } else {
            const uint32_t w15 = w[(i - 15u) & 15u];
            const uint32_t w2 = w[(i - 2u) & 15u];
            const uint32_t s0 = rotr(w15, 7) ^ rotr(w15, 18) ^ (w15 >> 3);
            const uint32_t s1 = rotr(w2, 17) ^ rotr(w2, 19) ^ (w2 >> 10);
            w[i & 15u] += s0 + w[(i - 7u) & 15u] + s1;
        }
        t1 = h + (rotr(e, 6) ^ rotr(e, 11) ^ rotr(e, 25)) + ((e & f) ^ (~e & g)) + K256[i] +
             w[i & 15u];
        t2 = (rotr(a, 2) ^ rotr(a, 13) ^ rotr(a, 22)) + ((a & b) ^ (a & c) ^ (b & c));
        h = g;
        g = f;
        f = e;
        e = d + t1;
        d = c;
        c = b;
        b = a;
        a = t1 + t2;
    }
    st[0] += a;
    st[1] += b;
    st[2] += c;
    st[3] += d;
    st[4] += e;
    st[5] += f;
    st[6] += g;
    st[7] += h;
}

/* Hash @p len bytes into @p st, which has already absorbed @p prefix_blocks
 * whole blocks; write the digest. */
static void finish(uint32_t st[8], uint32_t prefix_blocks, const uint8_t *msg, size_t len,
                   uint8_t out[HMAC_SHA256_BYTES])
{
    uint8_t block[HMAC_SHA256_BLOCK_BYTES];
    const uint64_t bits = ((uint64_t)prefix_blocks * HMAC_SHA256_BLOCK_BYTES + (uint64_t)len) * 8u;
    size_t rest = len;
    unsigned i;
    while (rest >= HMAC_SHA256_BLOCK_BYTES) {
        compress(st, msg);
        msg += HMAC_SHA256_BLOCK_BYTES;
        rest -= HMAC_SHA256_BLOCK_BYTES;
    }
    memset(block, 0, sizeof block);
    if (rest > 0u) {
        memcpy(block, msg, rest);
    }
    block[rest] = 0x80u;
    if (rest >= HMAC_SHA256_BLOCK_BYTES - 8u) {
        compress(st, block);
        memset(block, 0, sizeof block);
    }
    for (i = 0; i < 8u; ++i) {
        block[HMAC_SHA256_BLOCK_BYTES - 1u - i] = (uint8_t)(bits >> (8u * i));
    }
    compress(st, block);
    for (i = 0; i < 8u; ++i) {
        store_be32(out + 4u * i, st[i]);
    }
}

static void pad_state(uint32_t st[8], const uint8_t key_block[HMAC_SHA256_BLOCK_BYTES],
                      uint8_t pad)
{
    uint8_t block[HMAC_SHA256_BLOCK_BYTES];
    unsigned i;
    for (i = 0; i < HMAC_SHA256_BLOCK_BYTES; ++i) {
        block[i] = (uint8_t)(key_block[i] ^ pad);
    }
    memcpy(st, H256, sizeof H256);
    compress(st, block);
}

void hmac_sha256_init(hmac_sha256_key_t *k, const uint8_t *key, size_t key_len)
{
    uint8_t kb[HMAC_SHA256_BLOCK_BYTES];
    memset(kb, 0, sizeof kb);
    if (key_len > HMAC_SHA256_BLOCK_BYTES) {
        uint32_t st[8];
        memcpy(st, H256, sizeof H256);
        finish(st, 0u, key, key_len, kb); /* K' = SHA-256(K), zero-padded */
    } else if (key_len > 0u) {
        memcpy(kb, key, key_len);
    }
    pad_state(k->inner, kb, 0x36u);
    pad_state(k->outer, kb, 0x5cu);
}

void hmac_sha256(const hmac_sha256_key_t *k, const uint8_t *msg, size_t len,
                 uint8_t out[HMAC_SHA256_BYTES])
{
    uint32_t st[8];
    uint8_t inner[HMAC_SHA256_BYTES];
    memcpy(st, k->inner, sizeof st);
    finish(st, 1u, msg, len, inner);
    memcpy(st, k->outer, sizeof st);
    finish(st, 1u, inner, sizeof inner, out);
}

int hmac_sha256_verify(const hmac_sha256_key_t *k, const uint8_t *msg, size_t len,
                       const uint8_t tag[HMAC_SHA256_BYTES])
{
    uint8_t mine[HMAC_SHA256_BYTES];
    uint8_t diff = 0;
    unsigned i;
    hmac_sha256(k, msg, len, mine);
    for (i = 0; i < HMAC_SHA256_BYTES; ++i) {
        diff = (uint8_t)(diff | (mine[i] ^ tag[i]));
    }
    return diff == 0u;
}
