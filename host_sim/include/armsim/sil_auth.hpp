/**
 * @file sil_auth.hpp
 * @brief Authenticated command channels on the host (docs/security.md): the
 *        per-run key, signing and checking the authentication tail that
 *        armfw/msg_auth.h defines, with libsodium's crypto_auth_hmacsha256.
 *
 * The layout (the last 40 bytes of the LCM encoding: auth_seq, then the
 * HMAC-SHA256 of everything before the tag) and the replay rule (a number
 * newer than the last one accepted on the channel) are those of
 * armfw/msg_auth.h; the firmware's own HMAC implements the same function and
 * tests/firmware/test_msg_auth.c checks the two agree.
 */
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

#include <sodium.h>

#include "armfw/msg_auth.h"

namespace armsim::sil {

/** The per-run key. */
using RunKey = std::array<uint8_t, MSG_AUTH_KEY_BYTES>;

/**
 * A fresh random key (libsodium randombytes_buf).
 * @throws std::runtime_error if libsodium cannot be initialised.
 */
RunKey make_run_key();

/**
 * The key arm_sil handed to this process (armfw/hal/run_key.h: read once
 * from the inherited descriptor, which is then closed).
 * @throws std::runtime_error naming the reason when there is none.
 */
RunKey take_run_key();

/**
 * The key of a planner service for outside clients (arm_planner --serve
 * --key-file, docs/security.md "Outside clients"): a file of 64 hexadecimal
 * digits (and at most a newline) that is a regular file (not a symbolic
 * link), owned by this user and neither readable nor writable by anyone
 * else (mode 0600 or 0400).
 * @throws std::runtime_error "PATH: reason" naming what is wrong (e.g. the mode).
 */
RunKey read_key_file(const std::string& path);

/**
 * A fresh random key written as read_key_file reads it, to a new file of
 * mode 0600 (never over an existing file).
 * @throws std::runtime_error "PATH: reason".
 */
void write_new_key_file(const std::string& path);

/** Write seq and the tag into the tail of an encoded message (@throws std::invalid_argument if size < MSG_AUTH_TAIL_BYTES). */
void sign_message(const RunKey& key, uint8_t* msg, size_t size, int64_t seq);

/** True if the tag at the end of the message is right under `key` (false if too short). */
bool message_tag_ok(const RunKey& key, const uint8_t* msg, size_t size);

/**
 * A run key made ready for many tags: libsodium's HMAC-SHA256 state after the
 * key's inner and outer pad blocks, computed once and copied for each message
 * (as the firmware's hmac_sha256_key_t does).  The tags are those of
 * sign_message() / message_tag_ok() under the same key, for two SHA-256
 * compressions fewer per message (of 4-6 for the SIL's messages).  A node that
 * signs or checks every tick holds one; the state is wiped on destruction.
 */
class MacKey {
public:
    /** @throws std::runtime_error if libsodium cannot be initialised. */
    explicit MacKey(const RunKey& key);
    MacKey(const MacKey&) = default;
    MacKey& operator=(const MacKey&) = default;
    ~MacKey();

    /** sign_message() under this key. */
    void sign(uint8_t* msg, size_t size, int64_t seq) const;
    /** message_tag_ok() under this key. */
    bool tag_ok(const uint8_t* msg, size_t size) const;

private:
    crypto_auth_hmacsha256_state keyed_;
};

/** The sender side of one channel: numbers its messages 1, 2, 3, ... */
class ChannelSigner {
public:
    /** Sign `bytes` (an encoded message) with the next number. */
    void sign(const RunKey& key, std::vector<uint8_t>& bytes) {
        sign_message(key, bytes.data(), bytes.size(), ++seq_);
    }
    /** The same, with the keyed state made once. */
    void sign(const MacKey& key, std::vector<uint8_t>& bytes) {
        key.sign(bytes.data(), bytes.size(), ++seq_);
    }
    int64_t last_seq() const { return seq_; }

private:
    int64_t seq_ = 0;
};

/** The receiver side of one channel: the replay window and the refusals. */
class ChannelGuard {
public:
    /** Accept a message with a right tag and a newer number; count anything else. */
    bool accept(const RunKey& key, const uint8_t* msg, size_t size);
    /** The same, with the keyed state made once. */
    bool accept(const MacKey& key, const uint8_t* msg, size_t size);
    int64_t last_seq() const { return last_seq_; }
    uint64_t forged() const { return forged_; }      ///< wrong tag, or too short for one
    uint64_t replayed() const { return replayed_; }  ///< right tag, number not newer
    uint64_t rejected() const { return forged_ + replayed_; }

private:
    bool admit(bool tag_ok, const uint8_t* msg, size_t size);

    int64_t last_seq_ = 0;
    uint64_t forged_ = 0, replayed_ = 0;
};

}  // namespace armsim::sil
