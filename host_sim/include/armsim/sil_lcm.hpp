/**
 * @file sil_lcm.hpp
 * @brief Run one SilNode on a real LCM bus (the three-process mode).
 */
#pragma once

#include <cstdint>
#include <deque>
#include <string>
#include <vector>

#include "armsim/sil_node.hpp"

struct _lcm_t;
struct _lcm_eventlog_t;
struct _lcm_recv_buf_t;

namespace armsim::sil {

/**
 * An LCM bus (udpm:// or memq://) as a Transport.  Messages are received as
 * raw bytes (no typed handler), so a node sees exactly what was sent,
 * including undecodable messages.  Optionally records every message on every
 * channel to an LCM event log (the lcm-logger format, replayable with
 * lcm-logplayer).
 */
class LcmTransport : public Transport {
public:
    /** @throws std::runtime_error if the URL cannot be opened. */
    explicit LcmTransport(const std::string& url);
    ~LcmTransport() override;
    LcmTransport(const LcmTransport&) = delete;
    LcmTransport& operator=(const LcmTransport&) = delete;

    /**
     * Record every message on the bus to `path`, truncating it: this node's
     * own as it publishes them, everyone else's as they arrive.
     * @throws std::runtime_error if the file cannot be created.
     */
    void record_to(const std::string& path);

    void publish(const std::string& channel, const void* data, size_t size) override;
    double now() const override;

    /**
     * Subscribe the node's channels, start it, and deliver messages and
     * deadlines until node.finished() or stop_requested() becomes true.
     */
    void run(SilNode& node);

    /** Ask run() to return (async-signal-safe; for SIGTERM/SIGINT handlers). */
    static void request_stop();
    static bool stop_requested();

    uint64_t messages_logged() const { return logged_; }

private:
    static void on_raw(const ::_lcm_recv_buf_t* rbuf, const char* channel, void* user);
    void write_log(int64_t utime, const char* channel, const void* data, size_t size);

    ::_lcm_t* lcm_ = nullptr;
    ::_lcm_eventlog_t* log_ = nullptr;
    SilNode* node_ = nullptr;
    std::vector<std::string> chans_;
    uint64_t logged_ = 0;
    std::deque<uint64_t> echoes_;  // hashes of our own messages whose loopback copy is due
};

/** Install SIGINT/SIGTERM handlers that call LcmTransport::request_stop(). */
void install_stop_signal_handlers();

}  // namespace armsim::sil
