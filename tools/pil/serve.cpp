// The serve loop of arm_pil and arm_hil (armpil/serve.hpp): one
// implementation, whatever carries the bytes to the target.
#include "armpil/serve.hpp"

#include <errno.h>
#include <lcm/lcm.h>
#include <poll.h>

#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <stdexcept>

#include "armsim/sil_lcm.hpp"

namespace armsim::pil {

namespace {

uint8_t tick_source_of(const std::string& v, const std::string& where) {
    if (v == "lockstep") return PIL_TICK_LOCKSTEP;
    if (v == "systick") return PIL_TICK_SYSTICK;
    throw std::invalid_argument(where + ": expected lockstep or systick, got '" + v + "'");
}

struct Ctx {
    PilBridge* bridge = nullptr;
    lcm_t* lcm = nullptr;
    std::string error;
};

void on_message(const lcm_recv_buf_t* rbuf, const char* channel, void* user) {
    auto* c = static_cast<Ctx*>(user);
    if (!c->error.empty()) return;
    try {
        c->bridge->on_lcm(channel, static_cast<const uint8_t*>(rbuf->data), rbuf->data_size);
    } catch (const std::exception& e) {
        c->error = e.what();
    }
}

void print_counters(const char* prog, PilBridge& bridge) {
    const BridgeCounters& c = bridge.counters();
    std::fprintf(stderr,
                 "%s: %llu LCM messages (%llu refused on the host), %llu requests, %llu timeouts "
                 "(%llu answered late, %llu heartbeats sent again), "
                 "%llu frames in, %llu published; sensor round trip mean %.0f us, max %.0f us\n",
                 prog, (unsigned long long)c.lcm_messages, (unsigned long long)c.host_rejects,
                 (unsigned long long)c.requests, (unsigned long long)c.timeouts,
                 (unsigned long long)c.late_replies, (unsigned long long)c.heartbeat_resends,
                 (unsigned long long)c.frames_in, (unsigned long long)c.published,
                 c.sensor_requests ? 1e6 * c.sensor_time_s / double(c.sensor_requests) : 0.0,
                 1e6 * c.sensor_max_s);
    // Every byte of the run (plans, heartbeats, acknowledgements too) over
    // the ticks: what a real UART must carry at the tick rate.  The ticks
    // are the SENSOR round trips in lockstep, the target's own on SysTick.
    const uint64_t n = c.own_ticks > 0 ? c.own_ticks : c.sensor_requests;
    const double ticks = n ? double(n) : 1.0;
    std::fprintf(stderr,
                 "%s: link bytes per tick over %llu ticks: to target %.2f, from target %.2f "
                 "(%llu and %llu bytes); TICK frames lost with their base %llu\n",
                 prog, (unsigned long long)n, double(c.bytes_out) / ticks,
                 double(c.bytes_in) / ticks, (unsigned long long)c.bytes_out,
                 (unsigned long long)c.bytes_in, (unsigned long long)c.tick_gaps);
    if (c.own_ticks > 0) {
        // Free-running: the target's own ticks, and the samples the line or
        // the target could not take in time (late frames, to the target).
        std::fprintf(stderr, "%s: target's own ticks %llu; samples_late %llu of %llu; sample to DONE mean %.0f us, "
                     "max %.0f us\n", prog,
                     (unsigned long long)c.own_ticks, (unsigned long long)c.samples_late,
                     (unsigned long long)(c.samples_late + c.sensor_requests),
                     c.samples_taken ? 1e6 * c.sample_latency_s / double(c.samples_taken) : 0.0,
                     1e6 * c.sample_latency_max_s);
    }
    // One line in the form arm_sil reads into result.json's rejected_auth.
    std::fprintf(stderr, "%s: rejected_auth %llu\n", prog, (unsigned long long)c.auth_rejects);
    const frame_stats_t& hs = bridge.decoder_stats();
    std::fprintf(stderr,
                 "%s: host decoder: %u frames, dropped crc %u length %u truncated %u id %u, seq gaps %u\n",
                 prog, hs.frames, hs.dropped[0], hs.dropped[1], hs.dropped[2], hs.dropped[3], hs.seq_gaps);
}

}  // namespace

ServeOptions default_serve_options(const std::string& program) {
    ServeOptions o;
    o.program = program;
    fw_node_default_cfg(&o.cfg);
    const char* v = std::getenv("ARMSIL_PIL_TICK_SOURCE");
    if (v && *v) o.tick_source = tick_source_of(v, "ARMSIL_PIL_TICK_SOURCE");
    return o;
}

void add_serve_options(CLI::App& app, ServeOptions& o) {
    app.add_option("--lcm-url", o.lcm_url, "the run's LCM bus")->type_name("URL")->required();
    cli::integer(app, "--heartbeat-timeout-ticks",
                 [&o](long long x) { o.cfg.heartbeat_timeout_ticks = static_cast<int32_t>(x); },
                 "firmware heartbeat timeout", "N", 0, 100000000LL);
    cli::integer(app, "--tick-us", [&o](long long x) { o.cfg.servo.tick_us = static_cast<uint32_t>(x); },
                 "servo tick", "N", 1, 1000000LL);
    cli::number(app, "--reply-timeout", &o.reply_timeout_s, "wait for the target's reply (default 0.2)", "S",
                cli::above(0, "seconds > 0"));
    app.add_option_function<std::string>(
           "--tick-source", [&o](const std::string& v) { o.tick_source = tick_source_of(v, "--tick-source"); },
           "lockstep (default: one control tick per ARM_SENSOR, byte-identical to SIL) or systick (the "
           "target steps on its own 1 kHz SysTick on the latest sample; with arm_sil --free-run)")
        ->type_name("lockstep|systick")
        ->check(CLI::IsMember({"lockstep", "systick"}));
}

bool serve_start(const ServeOptions& o, sil::RunKey* key) {
    try {
        *key = sil::take_run_key();
    } catch (const std::exception& e) {
        std::fprintf(stderr, "%s: %s\n", o.program.c_str(), e.what());
        return false;
    }
    sil::install_stop_signal_handlers();
    return true;
}

int serve(TargetPort& port, int port_fd, const ServeOptions& o, const sil::RunKey& key) {
    const char* prog = o.program.c_str();
    lcm_t* lcm = nullptr;
    int rc = 0;
    try {
        Ctx ctx;
        PilBridge bridge(port, [&ctx, prog](const char* ch, const void* d, size_t n) {
            if (lcm_publish(ctx.lcm, ch, d, static_cast<unsigned>(n)) != 0) {
                std::fprintf(stderr, "%s: publish on %s failed\n", prog, ch);
            }
        }, key);
        bridge.set_reply_timeout(o.reply_timeout_s);
        bridge.set_stream_sensors(o.tick_source == PIL_TICK_SYSTICK);
        const pil_config_t pc{o.cfg.servo.tick_us, o.cfg.heartbeat_timeout_ticks, o.tick_source,
                              PIL_FORMAT_COMPACT};
        const double t0 = monotonic_s();
        const pil_hello_t h = bridge.connect(pc, o.hello_timeout_s);
        std::fprintf(stderr,
                     "%s: target up after %.3f s: protocol %u, queue %u waypoints, %u per frame, "
                     "tick %u us, heartbeat timeout %d ticks, tick source %s (CONFIG re-sent %llu times)\n",
                     prog, monotonic_s() - t0, h.protocol, h.queue_capacity, h.points_per_frame, h.tick_us,
                     h.heartbeat_timeout_ticks, o.tick_source == PIL_TICK_SYSTICK ? "systick" : "lockstep",
                     (unsigned long long)bridge.counters().config_resends);

        lcm = lcm_create(o.lcm_url.c_str());
        if (!lcm) throw std::runtime_error("cannot open LCM bus " + o.lcm_url);
        ctx.bridge = &bridge;
        ctx.lcm = lcm;
        for (const char* ch : {"ARM_SENSOR", "ARM_PLAN", "ARM_PLAN_REPLY"}) lcm_subscribe(lcm, ch, on_message, &ctx);
        const int lcm_fd = lcm_get_fileno(lcm);
        while (!sil::LcmTransport::stop_requested() && ctx.error.empty()) {
            if (bridge.counters().unanswered_in_a_row >= static_cast<uint64_t>(o.max_unanswered)) {
                throw std::runtime_error("the target stopped answering: " +
                                         std::to_string(bridge.counters().unanswered_in_a_row) +
                                         " requests in a row got no reply within " +
                                         std::to_string(o.reply_timeout_s) + " s");
            }
            pollfd p[2] = {{lcm_fd, POLLIN, 0}, {port_fd, POLLIN, 0}};
            const int r = ::poll(p, port_fd >= 0 ? 2 : 1, 100);
            if (r < 0 && errno != EINTR) throw std::runtime_error(std::string("poll: ") + std::strerror(errno));
            if (r > 0 && (p[0].revents & POLLIN)) {
                if (lcm_handle(lcm) != 0) throw std::runtime_error("lcm_handle failed");
            }
            // Frames the target sends on its own (its SysTick ticks), and a
            // hang-up, which the port's read reports.
            if (port_fd >= 0 && r > 0 && (p[1].revents & (POLLIN | POLLHUP | POLLERR))) bridge.poll(0.0);
        }
        if (!ctx.error.empty()) throw std::runtime_error(ctx.error);

        print_counters(prog, bridge);
        try {
            const pil_link_stats_t s = bridge.link_stats();
            std::fprintf(stderr,
                         "%s: target link: %u frames, dropped crc %u length %u truncated %u id %u, "
                         "seq gaps %u, skipped bytes %u, UART overruns %u, plans abandoned %u, "
                         "stack used %u bytes\n",
                         prog, s.frames, s.dropped[0], s.dropped[1], s.dropped[2], s.dropped[3], s.seq_gaps,
                         s.skipped_bytes, s.uart_overruns, s.plans_abandoned, s.stack_used);
        } catch (const std::exception& e) {
            std::fprintf(stderr, "%s: %s\n", prog, e.what());
        }
    } catch (const std::exception& e) {
        std::fprintf(stderr, "%s: %s\n", prog, e.what());
        rc = 1;
    }
    if (lcm) lcm_destroy(lcm);
    return rc;
}

}  // namespace armsim::pil
