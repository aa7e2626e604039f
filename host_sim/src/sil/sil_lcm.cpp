#include "armsim/sil_lcm.hpp"

#include <lcm/eventlog.h>
#include <lcm/lcm.h>
#include <sys/select.h>
#include <time.h>

#include <algorithm>
#include <atomic>
#include <cerrno>
#include <cmath>
#include <csignal>
#include <cstring>
#include <stdexcept>

namespace armsim::sil {

namespace {
volatile std::sig_atomic_t g_stop = 0;

void stop_handler(int) { g_stop = 1; }

int64_t wall_utime() {
    timespec ts{};
    clock_gettime(CLOCK_REALTIME, &ts);
    return static_cast<int64_t>(ts.tv_sec) * 1000000 + ts.tv_nsec / 1000;
}
}  // namespace

void install_stop_signal_handlers() {
    struct sigaction sa {};
    sa.sa_handler = stop_handler;
    sigemptyset(&sa.sa_mask);
    sigaction(SIGINT, &sa, nullptr);
    sigaction(SIGTERM, &sa, nullptr);
}

void LcmTransport::request_stop() { g_stop = 1; }
bool LcmTransport::stop_requested() { return g_stop != 0; }

LcmTransport::LcmTransport(const std::string& url) {
    lcm_ = lcm_create(url.c_str());
    if (!lcm_) throw std::runtime_error("cannot open LCM bus " + url);
}

LcmTransport::~LcmTransport() {
    if (log_) lcm_eventlog_destroy(log_);
    if (lcm_) lcm_destroy(lcm_);
}

void LcmTransport::record_to(const std::string& path) {
    if (log_) lcm_eventlog_destroy(log_);
    log_ = lcm_eventlog_create(path.c_str(), "w");
    if (!log_) throw std::runtime_error(path + ": cannot create LCM log: " + std::strerror(errno));
}

namespace {
uint64_t fnv1a(const std::string& ch, const void* data, size_t size) {
    uint64_t h = 1469598103934665603ull;
    for (char c : ch) h = (h ^ static_cast<uint8_t>(c)) * 1099511628211ull;
    const auto* p = static_cast<const uint8_t*>(data);
    for (size_t i = 0; i < size; ++i) h = (h ^ p[i]) * 1099511628211ull;
    return h;
}
}  // namespace

void LcmTransport::write_log(int64_t utime, const char* channel, const void* data, size_t size) {
    lcm_eventlog_event_t ev{};
    ev.timestamp = utime;
    ev.channellen = static_cast<int32_t>(std::strlen(channel));
    ev.datalen = static_cast<int32_t>(size);
    ev.channel = const_cast<char*>(channel);
    ev.data = const_cast<void*>(data);
    lcm_eventlog_write_event(log_, &ev);
    ++logged_;
}

void LcmTransport::publish(const std::string& channel, const void* data, size_t size) {
    if (log_) {
        // Our own messages are logged as sent, not as the multicast loopback
        // delivers them: a loopback copy the kernel drops (it can, under load)
        // would otherwise be missing from the log.  The echo is skipped below.
        write_log(wall_utime(), channel.c_str(), data, size);
        echoes_.push_back(fnv1a(channel, data, size));
        if (echoes_.size() > 4096) echoes_.pop_front();
    }
    if (lcm_publish(lcm_, channel.c_str(), data, static_cast<unsigned>(size)) != 0) {
        throw std::runtime_error("LCM publish failed on " + channel);
    }
}

double LcmTransport::now() const {
    timespec ts{};
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return static_cast<double>(ts.tv_sec) + 1e-9 * static_cast<double>(ts.tv_nsec);
}

void LcmTransport::on_raw(const lcm_recv_buf_t* rbuf, const char* channel, void* user) {
    auto* self = static_cast<LcmTransport*>(user);
    if (self->log_) {
        const uint64_t h = fnv1a(channel, rbuf->data, rbuf->data_size);
        auto& e = self->echoes_;
        const auto it = std::find(e.begin(), e.end(), h);
        if (it != e.end()) {
            e.erase(e.begin(), it + 1);  // loopback is in order: older echoes were lost
        } else {
            self->write_log(rbuf->recv_utime > 0 ? rbuf->recv_utime : wall_utime(), channel,
                            rbuf->data, rbuf->data_size);
        }
    }
    if (!self->node_ || self->node_->finished()) return;
    // With a log every channel is subscribed; deliver only the node's own.
    const std::string ch(channel);
    if (std::find(self->chans_.begin(), self->chans_.end(), ch) == self->chans_.end()) return;
    self->node_->deliver(*self, ch, static_cast<const uint8_t*>(rbuf->data),
                            static_cast<size_t>(rbuf->data_size));
}

void LcmTransport::run(SilNode& node) {
    node_ = &node;
    chans_ = node.channels();
    std::vector<lcm_subscription_t*> subs;
    if (log_) {
        subs.push_back(lcm_subscribe(lcm_, ".*", &LcmTransport::on_raw, this));
    } else {
        for (const auto& ch : node.channels()) {
            subs.push_back(lcm_subscribe(lcm_, ch.c_str(), &LcmTransport::on_raw, this));
        }
    }
    // LCM drops a message when its subscription already queues 30 (the
    // library default): a node that falls behind for 30 messages (10 ticks)
    // would lose them.  Queue plenty; the lockstep bounds what is in flight.
    for (auto* s : subs) lcm_subscription_set_queue_capacity(s, 100000);
    node.start(*this);
    const int fd = lcm_get_fileno(lcm_);
    while (!node.finished() && !stop_requested()) {
        const double dl = node.next_deadline();
        double wait = std::isfinite(dl) ? dl - now() : 0.1;
        wait = std::clamp(wait, 0.0, 0.1);  // wake at least every 100 ms to see a stop request
        fd_set fds;
        FD_ZERO(&fds);
        FD_SET(fd, &fds);
        timeval tv{};
        tv.tv_sec = 0;
        tv.tv_usec = static_cast<suseconds_t>(wait * 1e6);
        const int r = select(fd + 1, &fds, nullptr, nullptr, &tv);
        if (r < 0 && errno != EINTR) throw std::runtime_error("select on the LCM bus failed");
        if (r > 0 && lcm_handle(lcm_) != 0) throw std::runtime_error("lcm_handle failed");
        if (!node.finished() && now() >= node.next_deadline()) node.on_deadline(*this);
    }
    for (auto* s : subs) lcm_unsubscribe(lcm_, s);
    if (log_) fflush(log_->f);
    node_ = nullptr;
}

}  // namespace armsim::sil
