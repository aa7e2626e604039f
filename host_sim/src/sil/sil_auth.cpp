#include "armsim/sil_auth.hpp"

#include <sodium.h>

#include <stdexcept>
#include <string>

#include "armfw/hal/run_key.h"

namespace armsim::sil {

static_assert(crypto_auth_hmacsha256_KEYBYTES == MSG_AUTH_KEY_BYTES, "one key size");
static_assert(crypto_auth_hmacsha256_BYTES == MSG_AUTH_MAC_BYTES, "one tag size");

namespace {
void need_sodium() {
    if (sodium_init() < 0) throw std::runtime_error("libsodium: sodium_init failed");
}


}  // namespace

RunKey make_run_key() {
    need_sodium();
    RunKey k{};
    randombytes_buf(k.data(), k.size());
    return k;
}

RunKey take_run_key() {
    RunKey k{};
    char why[128] = {0};
    if (run_key_take(k.data(), why) != 0) throw std::runtime_error(std::string("no run key: ") + why);
    return k;
}

void sign_message(const RunKey& key, uint8_t* msg, size_t size, int64_t seq) {
    if (size < MSG_AUTH_TAIL_BYTES) throw std::invalid_argument("sign_message: message too short");
    need_sodium();
    uint8_t* p = msg + size - MSG_AUTH_TAIL_BYTES;
    const auto u = static_cast<uint64_t>(seq);
    for (int i = 0; i < 8; ++i) p[i] = static_cast<uint8_t>(u >> (56 - 8 * i));
    crypto_auth_hmacsha256(msg + size - MSG_AUTH_MAC_BYTES, msg, size - MSG_AUTH_MAC_BYTES,
                           key.data());
}

bool message_tag_ok(const RunKey& key, const uint8_t* msg, size_t size) {
    if (msg == nullptr || size < MSG_AUTH_TAIL_BYTES) return false;
    need_sodium();
    return crypto_auth_hmacsha256_verify(msg + size - MSG_AUTH_MAC_BYTES, msg,
                                         size - MSG_AUTH_MAC_BYTES, key.data()) == 0;
}

bool ChannelGuard::accept(const RunKey& key, const uint8_t* msg, size_t size) {
    if (!message_tag_ok(key, msg, size)) {
        ++forged_;
        return false;
    }
    const int64_t seq = msg_auth_seq(msg, size);
    if (seq <= last_seq_) {
        ++replayed_;
        return false;
    }
    last_seq_ = seq;
    return true;
}

}  // namespace armsim::sil
