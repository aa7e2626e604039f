#include "armsim/sil_auth.hpp"

#include <fcntl.h>
#include <sodium.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <cstdio>
#include <cstring>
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

namespace {
constexpr size_t kKeyHexDigits = 2 * MSG_AUTH_KEY_BYTES;

std::string errno_text() { return std::strerror(errno); }
}  // namespace

RunKey read_key_file(const std::string& path) {
    // O_NOFOLLOW: the checks below are of the file itself, not of a link to it.
    const int fd = ::open(path.c_str(), O_RDONLY | O_NOFOLLOW | O_CLOEXEC);
    if (fd < 0) throw std::runtime_error(path + ": cannot open the key file: " + errno_text());
    struct stat st {};
    char buf[kKeyHexDigits + 2];
    ssize_t n = -1;
    std::string why;
    if (::fstat(fd, &st) != 0) {
        why = "cannot stat: " + errno_text();
    } else if (!S_ISREG(st.st_mode)) {
        why = "not a regular file";
    } else if (st.st_uid != ::geteuid()) {
        why = "owned by uid " + std::to_string(st.st_uid) + ", not by this user (uid " +
              std::to_string(::geteuid()) + ")";
    } else if ((st.st_mode & 077) != 0) {
        char m[8];
        std::snprintf(m, sizeof m, "%04o", static_cast<unsigned>(st.st_mode & 07777));
        why = std::string("mode ") + m + " lets other users read or change the key (chmod 600 " + path + ")";
    } else {
        n = ::read(fd, buf, sizeof buf);
        if (n < 0) why = "cannot read: " + errno_text();
    }
    ::close(fd);
    if (!why.empty()) throw std::runtime_error(path + ": " + why);
    size_t len = static_cast<size_t>(n);
    if (len == kKeyHexDigits + 1 && buf[kKeyHexDigits] == '\n') --len;
    RunKey k{};
    size_t got = 0;
    const char* end = nullptr;
    if (len != kKeyHexDigits ||
        sodium_hex2bin(k.data(), k.size(), buf, len, nullptr, &got, &end) != 0 || got != k.size() ||
        end != buf + len) {
        throw std::runtime_error(path + ": expected " + std::to_string(kKeyHexDigits) +
                                 " hexadecimal digits (a 32-byte key) and at most a newline");
    }
    return k;
}

void write_new_key_file(const std::string& path) {
    const RunKey k = make_run_key();
    char hex[kKeyHexDigits + 1];
    sodium_bin2hex(hex, sizeof hex, k.data(), k.size());
    const std::string text = std::string(hex) + "\n";
    const int fd = ::open(path.c_str(), O_WRONLY | O_CREAT | O_EXCL | O_NOFOLLOW | O_CLOEXEC, 0600);
    if (fd < 0) throw std::runtime_error(path + ": cannot create the key file: " + errno_text());
    const bool ok = ::fchmod(fd, 0600) == 0 &&  // whatever the umask
                    ::write(fd, text.data(), text.size()) == static_cast<ssize_t>(text.size());
    const std::string why = ok ? "" : errno_text();
    if (::close(fd) != 0 || !ok) {
        ::unlink(path.c_str());
        throw std::runtime_error(path + ": cannot write the key file: " + why);
    }
    sodium_memzero(hex, sizeof hex);
}

namespace {
void write_seq(uint8_t* msg, size_t size, int64_t seq) {
    uint8_t* p = msg + size - MSG_AUTH_TAIL_BYTES;
    const auto u = static_cast<uint64_t>(seq);
    for (int i = 0; i < 8; ++i) p[i] = static_cast<uint8_t>(u >> (56 - 8 * i));
}
}  // namespace

// The one-shot forms make the keyed state and use it once: one tag
// computation (MacKey's) for every caller.
void sign_message(const RunKey& key, uint8_t* msg, size_t size, int64_t seq) {
    MacKey(key).sign(msg, size, seq);
}

bool message_tag_ok(const RunKey& key, const uint8_t* msg, size_t size) {
    return MacKey(key).tag_ok(msg, size);
}

MacKey::MacKey(const RunKey& key) {
    need_sodium();
    crypto_auth_hmacsha256_init(&keyed_, key.data(), key.size());
}

MacKey::~MacKey() { sodium_memzero(&keyed_, sizeof keyed_); }

void MacKey::sign(uint8_t* msg, size_t size, int64_t seq) const {
    if (size < MSG_AUTH_TAIL_BYTES) throw std::invalid_argument("cannot sign a message of " + std::to_string(size) +
                                    " bytes: shorter than its authentication tail (" +
                                    std::to_string(MSG_AUTH_TAIL_BYTES) + ")");
    write_seq(msg, size, seq);
    crypto_auth_hmacsha256_state st = keyed_;
    crypto_auth_hmacsha256_update(&st, msg, size - MSG_AUTH_MAC_BYTES);
    crypto_auth_hmacsha256_final(&st, msg + size - MSG_AUTH_MAC_BYTES);
}

bool MacKey::tag_ok(const uint8_t* msg, size_t size) const {
    if (msg == nullptr || size < MSG_AUTH_TAIL_BYTES) return false;
    uint8_t mine[MSG_AUTH_MAC_BYTES];
    crypto_auth_hmacsha256_state st = keyed_;
    crypto_auth_hmacsha256_update(&st, msg, size - MSG_AUTH_MAC_BYTES);
    crypto_auth_hmacsha256_final(&st, mine);
    // Constant time, as crypto_auth_hmacsha256_verify compares.
    return crypto_verify_32(mine, msg + size - MSG_AUTH_MAC_BYTES) == 0;
}

bool ChannelGuard::admit(bool tag_ok, const uint8_t* msg, size_t size) {
    if (!tag_ok) {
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

bool ChannelGuard::accept(const RunKey& key, const uint8_t* msg, size_t size) {
    return admit(message_tag_ok(key, msg, size), msg, size);
}

bool ChannelGuard::accept(const MacKey& key, const uint8_t* msg, size_t size) {
    return admit(key.tag_ok(msg, size), msg, size);
}

}  // namespace armsim::sil
