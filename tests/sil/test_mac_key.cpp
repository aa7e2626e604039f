// MacKey (armsim/sil_auth.hpp): the keyed HMAC state made once gives the
// same tags as libsodium's one-shot crypto_auth_hmacsha256 and
// sign_message(), and refuses what message_tag_ok() refuses.
#include <sodium.h>

#include <cstdint>
#include <cstring>
#include <stdexcept>
#include <vector>

#include "armsim/sil_auth.hpp"
#include "armsil_test.h"  // last: CMocka's fail() macro clashes with <ios>

using namespace armsim::sil;

namespace {

std::vector<uint8_t> random_message(size_t n) {
    std::vector<uint8_t> m(n);
    randombytes_buf(m.data(), m.size());
    return m;
}

// Every length from the shortest message (the bare tail) across the first
// three block and padding edges, under several random keys.
void test_mac_key_tags_equal_libsodium_one_shot_and_sign_message(void** state) {
    (void)state;
    for (int trial = 0; trial < 4; ++trial) {
        const RunKey key = make_run_key();
        const MacKey mac(key);
        for (size_t n = MSG_AUTH_TAIL_BYTES; n <= 3 * 64 + MSG_AUTH_TAIL_BYTES + 9; ++n) {
            std::vector<uint8_t> a = random_message(n), b = a;
            mac.sign(a.data(), a.size(), 1000 + static_cast<int64_t>(n));
            sign_message(key, b.data(), b.size(), 1000 + static_cast<int64_t>(n));
            assert_memory_equal(a.data(), b.data(), n);
            uint8_t tag[crypto_auth_hmacsha256_BYTES];
            crypto_auth_hmacsha256(tag, a.data(), n - MSG_AUTH_MAC_BYTES, key.data());
            assert_memory_equal(tag, a.data() + n - MSG_AUTH_MAC_BYTES, sizeof tag);
            assert_true(mac.tag_ok(a.data(), a.size()));
            assert_true(message_tag_ok(key, a.data(), a.size()));
        }
    }
}

void test_mac_key_refuses_any_flipped_byte_another_key_and_short_messages(void** state) {
    (void)state;
    const RunKey key = make_run_key();
    const MacKey mac(key), other(make_run_key());
    std::vector<uint8_t> m = random_message(185);  // a status_t's size
    mac.sign(m.data(), m.size(), 7);
    assert_true(mac.tag_ok(m.data(), m.size()));
    assert_false(other.tag_ok(m.data(), m.size()));
    for (size_t i = 0; i < m.size(); ++i) {
        m[i] ^= 0x01;
        assert_false(mac.tag_ok(m.data(), m.size()));
        m[i] ^= 0x01;
    }
    assert_false(mac.tag_ok(m.data(), MSG_AUTH_TAIL_BYTES - 1));
    assert_false(mac.tag_ok(nullptr, m.size()));
    bool threw = false;
    try {
        mac.sign(m.data(), MSG_AUTH_TAIL_BYTES - 1, 8);
    } catch (const std::invalid_argument&) {
        threw = true;
    }
    assert_true(threw);
}

void test_guard_with_mac_key_counts_forgeries_and_replays_as_with_the_raw_key(void** state) {
    (void)state;
    const RunKey key = make_run_key();
    const MacKey mac(key);
    ChannelSigner signer;
    ChannelGuard with_mac, with_key;
    std::vector<uint8_t> first = random_message(76), second = random_message(76);
    signer.sign(mac, first);
    signer.sign(mac, second);
    std::vector<uint8_t> forged = second;
    forged[3] ^= 0x80;
    for (ChannelGuard* g : {&with_mac, &with_key}) {
        auto accept = [&](const std::vector<uint8_t>& b) {
            return g == &with_mac ? g->accept(mac, b.data(), b.size()) : g->accept(key, b.data(), b.size());
        };
        assert_true(accept(first));
        assert_false(accept(forged));
        assert_true(accept(second));
        assert_false(accept(first));  // an older number: a replay
        assert_int_equal(g->last_seq(), 2);
        assert_int_equal(g->forged(), 1);
        assert_int_equal(g->replayed(), 1);
    }
}

}  // namespace

int main(void) {
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_mac_key_tags_equal_libsodium_one_shot_and_sign_message),
        cmocka_unit_test(test_mac_key_refuses_any_flipped_byte_another_key_and_short_messages),
        cmocka_unit_test(test_guard_with_mac_key_counts_forgeries_and_replays_as_with_the_raw_key),
    };
    return cmocka_run_group_tests(tests, nullptr, nullptr);
}
