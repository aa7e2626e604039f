// arm_inject: fault injection for SIL runs (used by tests/sil and arm_sil --inject).
//
//   arm_inject --lcm-url URL --at S KIND [--pid PID] [--count N]
//
// Waits until the firmware's status_t reports sim time >= S seconds, then:
//   plan-range        publishes a well-formed plan_t with sigma = 200 deg
//                     (outside [-40, 180]): the servo rejects it (rejected_plans)
//   plan-fingerprint  publishes a sensor_t's bytes on ARM_PLAN (wrong type hash)
//   plan-truncated    publishes a valid plan_t cut short by 5 bytes
//   plan-too-long     publishes a well-formed plan_t of 300 waypoints (queue: 256)
//   obstacles-forged  publishes an obstacles_t of revision INT32_MAX whose one sphere
//                     is (NaN, inf, 1e308) with radius -1: the planner refuses it
//   reply-empty-string publishes a plan_reply_t whose string length is 0 (the
//                     generated C++ decoder throws std::length_error on it)
//   reply-utime-max   publishes a well-formed plan_reply_t stamped INT64_MAX (a
//                     heartbeat from the future)
//   sensor-tick-max   publishes a sensor_t of tick INT64_MAX
//   sensor-tick-min   publishes a sensor_t of tick INT64_MIN
//   kill              sends SIGKILL to --pid (a planner or firmware process)
//   stall             stops --pid (SIGSTOP) for 200 ms of every 300 ms, --count
//                     times, then lets it run (SIGCONT): a process a loaded
//                     machine does not schedule, alive but late
// The plan-* messages are signed with the run key (a trusted but faulty
// sender, numbered after the last authentic plan seen), so they reach the
// firmware's own checks.  The forgeries (docs/security.md) are not:
//   forge-CH-wrong-key  a well-formed CH message signed with another key
//   forge-CH-flipped    one signed with the run key, then one payload byte flipped
//   forge-CH-replay     the last authentic CH message seen, published again
// where CH is plan, obstacles, actuator, sensor or status; each must be
// refused and counted by its receivers (result.json rejected_auth,
// rejected_messages).  The forged status claims the next tick with the goal
// held (taken, the plant would record it as the firmware's and could end the
// run on it) at a pose far from the arm's (the planner would re-plan from there).
// Then it exits 0.  Exits 1 if no authentic status_t reaches S within --wait
// seconds (default 120): only this run's status counts (another run on the
// same port, or a forger, does not start the injection).
#include <lcm/lcm.h>
#include <signal.h>
#include <sys/select.h>
#include <time.h>

#include <algorithm>
#include <cmath>
#include <iterator>
#include <limits>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <map>
#include <string>
#include <vector>

#include "armsil/obstacles_t.hpp"
#include "armsil/plan_reply_t.hpp"
#include "armsil/plan_t.hpp"
#include "armsil/sensor_t.hpp"
#include "armsil/status_t.hpp"
#include "armsim/cli.hpp"
#include "armsim/eigen_types.hpp"
#include "armsil/actuator_t.hpp"
#include "armsil/obstacles_t.hpp"
#include "armsim/sil_auth.hpp"
#include "armsim/sil_protocol.hpp"

namespace {

using armsim::kRadPerDeg;
namespace sil = armsim::sil;

struct Captured {
    std::vector<uint8_t> last;  // the newest authentic message
    int64_t seq = 0;            // its number
};

struct State {
    int64_t at_utime = 0;
    bool reached = false;
    int64_t seen_utime = -1;
    int64_t seen_tick = 0;
    int32_t seen_plan_id = 0;
    int16_t seen_waypoint_count = 0;
    sil::RunKey key{};
    std::map<std::string, Captured> captured;  // by channel
};

// Keeps the newest authentic message of the channel; false if it is not authentic.
bool capture(State* st, const char* channel, const lcm_recv_buf_t* rbuf) {
    const auto* b = static_cast<const uint8_t*>(rbuf->data);
    if (!sil::message_tag_ok(st->key, b, rbuf->data_size)) return false;
    Captured& c = st->captured[channel];
    const int64_t seq = msg_auth_seq(b, rbuf->data_size);
    if (seq > c.seq) {
        c.seq = seq;
        c.last.assign(b, b + rbuf->data_size);
    }
    return true;
}

void on_status(const lcm_recv_buf_t* rbuf, const char* channel, void* user) {
    auto* st = static_cast<State*>(user);
    armsil::status_t s;
    if (!capture(st, channel, rbuf) || !sil::decode(rbuf->data, rbuf->data_size, &s)) return;
    st->seen_utime = std::max(st->seen_utime, s.utime);
    if (s.tick >= st->seen_tick) {
        st->seen_tick = s.tick;
        st->seen_plan_id = s.plan_id;
        st->seen_waypoint_count = s.waypoint_count;
    }
    if (s.utime >= st->at_utime) st->reached = true;
}

void on_command(const lcm_recv_buf_t* rbuf, const char* channel, void* user) {
    (void)capture(static_cast<State*>(user), channel, rbuf);
}

armsil::plan_t make_plan(int32_t id, int count, double sigma_deg) {
    armsil::plan_t p;
    p.utime = 0;
    p.plan_id = id;
    p.shaping = armsil::plan_t::SHAPING_LOWPASS;
    p.tolerance_q16 = sil::to_q16(2.0 * kRadPerDeg);
    for (int j = 0; j < 3; ++j) {
        p.tube_q16[j] = sil::to_q16(2.0 * kRadPerDeg);
        p.max_velocity_q16[j] = sil::to_q16(1.0);
        p.max_accel_q16[j] = sil::to_q16(2.0);
    }
    p.count = static_cast<int16_t>(count);
    for (int i = 0; i < count; ++i) {
        p.waypoints_q16.push_back({0, sil::to_q16(sigma_deg * kRadPerDeg), 0});
    }
    return p;
}

// A well-formed message for a channel that, if accepted, would change the run.
std::vector<uint8_t> harmful_message(const std::string& ch, const State& st) {
    if (ch == sil::kChPlan) return sil::encode(make_plan(910000, 2, 10.0));
    if (ch == sil::kChObstacles) {
        armsil::obstacles_t o{};
        o.revision = 1000000;
        o.n_spheres = 1;
        o.spheres.push_back({0.3, 0.0, 0.3, 0.2});
        return sil::encode(o);
    }
    if (ch == sil::kChStatus) {
        // The next tick, the current plan's goal held, at a pose far from the arm's.
        armsil::status_t m{};
        m.tick = st.seen_tick + 1;
        m.utime = m.tick * 1000;
        m.mode = armsil::status_t::MODE_HOLDING;
        m.plan_id = st.seen_plan_id;
        m.waypoint_count = st.seen_waypoint_count;
        m.waypoint_index = st.seen_waypoint_count;
        for (int j = 0; j < 3; ++j) m.measured_q16[j] = sil::to_q16(1.0);
        m.speed_scale_q16 = 65536;
        return sil::encode(m);
    }
    if (ch == sil::kChActuator) {
        armsil::actuator_t a{};
        a.tick = st.seen_tick + 1;
        a.utime = a.tick * 1000;
        for (int j = 0; j < 3; ++j) a.voltage_q16[j] = sil::to_q16(55.0);
        a.mode = armsil::status_t::MODE_TRACKING;
        return sil::encode(a);
    }
    armsil::sensor_t s{};
    s.tick = st.seen_tick + 2;
    s.utime = s.tick * 1000;
    for (int j = 0; j < 3; ++j) s.encoder_counts[j] = 3000;
    return sil::encode(s);
}

const char* channel_of(const std::string& name) {
    if (name == "plan") return sil::kChPlan;
    if (name == "obstacles") return sil::kChObstacles;
    if (name == "actuator") return sil::kChActuator;
    if (name == "sensor") return sil::kChSensor;
    if (name == "status") return sil::kChStatus;
    return nullptr;
}

// "forge-CH-HOW": the channel and HOW, or false.
bool parse_forgery(const std::string& kind, const char** ch, std::string* how) {
    if (kind.rfind("forge-", 0) != 0) return false;
    for (const char* h : {"-wrong-key", "-flipped", "-replay"}) {
        const std::string hs(h);
        if (kind.size() > 6 + hs.size() && kind.compare(kind.size() - hs.size(), hs.size(), hs) == 0) {
            *ch = channel_of(kind.substr(6, kind.size() - 6 - hs.size()));
            *how = hs.substr(1);
            return *ch != nullptr;
        }
    }
    return false;
}

}  // namespace

int main(int argc, char** argv) {
    namespace cli = armsim::cli;
    std::string url, kind;
    double at = -1, wait_s = 120;
    long pid = 0;
    int count = 1;
    CLI::App app{"Fault injection for SIL runs (tests/sil, arm_sil --inject): waits until the firmware's "
                 "status_t reports sim time >= S, then applies KIND and exits 0; exits 1 if no status_t "
                 "reaches S within --wait.",
                 "arm_inject"};
    cli::setup(app);
    app.add_option("KIND", kind,
                   "plan-range (a plan_t with sigma = 200 deg), plan-fingerprint (a sensor_t on ARM_PLAN), "
                   "plan-truncated (a plan_t cut short by 5 bytes), plan-too-long (300 waypoints), kill "
                   "(SIGKILL to --pid) or stall (--pid stopped 200 ms of every 300 ms, --count times), or forge-CH-wrong-key, forge-CH-flipped, forge-CH-replay with CH "
                   "plan, obstacles, actuator, sensor or status")
        ->required();
    app.add_option("--lcm-url", url, "the run's LCM bus")->type_name("URL")->required();
    cli::number(app, "--at", &at, "sim time to act at", "S", cli::at_least(0))->required();
    cli::number(app, "--wait", &wait_s, "give up after S without reaching --at (default 120)", "S", cli::at_least(0));
    cli::number(app, "--pid", [&](double x) { pid = static_cast<long>(x); }, "process to kill", "PID",
                cli::at_least(0));
    cli::number(app, "--count", [&](double x) { count = std::max(1, static_cast<int>(x)); },
                "messages to publish (default 1)", "N", cli::at_least(0));
    cli::parse(app, argc, argv);
    if ((kind == "kill" || kind == "stall") && pid <= 0) {
        std::fprintf(stderr, "arm_inject: %s needs --pid\n", kind.c_str());
        return 2;
    }
    const char* forge_ch = nullptr;
    std::string forge_how;
    const bool forgery = parse_forgery(kind, &forge_ch, &forge_how);
    const char* const kinds[] = {"kill", "stall", "plan-range", "plan-fingerprint", "plan-truncated", "plan-too-long",
                                 "obstacles-forged", "reply-empty-string", "reply-utime-max",
                                 "sensor-tick-max", "sensor-tick-min"};
    if (!forgery && std::none_of(std::begin(kinds), std::end(kinds), [&](const char* k) { return kind == k; })) {
        cli::usage_error(app, "unknown fault '" + kind + "'");
    }
    State st;
    // Every kind needs the key: the run's own status (authentic) says when to act.
    try {
        st.key = sil::take_run_key();
    } catch (const std::exception& e) {
        std::fprintf(stderr, "arm_inject: %s\n", e.what());
        return 2;
    }

    lcm_t* lcm = lcm_create(url.c_str());
    if (!lcm) {
        std::fprintf(stderr, "arm_inject: cannot open %s\n", url.c_str());
        return 1;
    }
    st.at_utime = static_cast<int64_t>(std::llround(at * 1e6));
    lcm_subscribe(lcm, sil::kChStatus, on_status, &st);
    for (const char* ch : {sil::kChPlan, sil::kChObstacles, sil::kChActuator, sil::kChSensor, sil::kChPlanReply})
        lcm_subscription_set_queue_capacity(lcm_subscribe(lcm, ch, on_command, &st), 100000);
    const int fd = lcm_get_fileno(lcm);
    double waited = 0;
    while (!st.reached && waited < wait_s) {
        fd_set fds;
        FD_ZERO(&fds);
        FD_SET(fd, &fds);
        timeval tv{0, 100000};
        const int r = select(fd + 1, &fds, nullptr, nullptr, &tv);
        if (r > 0) {
            lcm_handle(lcm);
        } else {
            waited += 0.1;
        }
    }
    if (!st.reached) {
        std::fprintf(stderr, "arm_inject: sim time never reached %.3f s (newest status %.3f s)\n", at,
                     static_cast<double>(st.seen_utime) * 1e-6);
        lcm_destroy(lcm);
        return 1;
    }

    for (int n = 0; n < count && forgery; ++n) {
        // The newest number first, so that only the tag (or the replay) is wrong.
        while (lcm_handle_timeout(lcm, 0) > 0) {
        }
        const Captured& c = st.captured[forge_ch];
        std::vector<uint8_t> bytes;
        if (forge_how == "replay") {
            if (c.last.empty()) {
                std::fprintf(stderr, "arm_inject: nothing seen on %s to replay\n", forge_ch);
                lcm_destroy(lcm);
                return 1;
            }
            bytes = c.last;
        } else {
            bytes = harmful_message(forge_ch, st);
            if (forge_how == "wrong-key") {
                sil::sign_message(sil::make_run_key(), bytes.data(), bytes.size(), c.seq + 1);
            } else {
                sil::sign_message(st.key, bytes.data(), bytes.size(), c.seq + 1);
                bytes[12] ^= 0x01;  // inside the fields, before the tail
            }
        }
        lcm_publish(lcm, forge_ch, bytes.data(), static_cast<unsigned>(bytes.size()));
        std::fprintf(stderr, "arm_inject: t >= %.3f s: published %s (%zu bytes, seq %lld) on %s\n", at,
                     kind.c_str(), bytes.size(), static_cast<long long>(msg_auth_seq(bytes.data(), bytes.size())),
                     forge_ch);
    }
    for (int n = 0; n < count && !forgery; ++n) {
        std::vector<uint8_t> bytes;
        const char* channel = sil::kChPlan;
        const int32_t id = 900000 + n;
        if (kind == "kill") {
            kill(static_cast<pid_t>(pid), SIGKILL);
            std::fprintf(stderr, "arm_inject: t >= %.3f s: SIGKILL to pid %ld\n", at, pid);
            break;
        } else if (kind == "stall") {
            const timespec stopped{0, 200000000}, running{0, 100000000};
            for (int k = 0; k < count; ++k) {
                kill(static_cast<pid_t>(pid), SIGSTOP);
                nanosleep(&stopped, nullptr);
                kill(static_cast<pid_t>(pid), SIGCONT);
                nanosleep(&running, nullptr);
            }
            std::fprintf(stderr, "arm_inject: t >= %.3f s: pid %ld stopped 200 ms of every 300 ms, %d times\n",
                         at, pid, count);
            break;
        } else if (kind == "plan-range") {
            bytes = sil::encode(make_plan(id, 2, 200.0));
        } else if (kind == "plan-too-long") {
            bytes = sil::encode(make_plan(id, 300, 10.0));
        } else if (kind == "plan-truncated") {
            bytes = sil::encode(make_plan(id, 3, 10.0));
            bytes.resize(bytes.size() - 5);
        } else if (kind == "plan-fingerprint") {
            armsil::sensor_t s;
            s.utime = 0;
            s.tick = 0;
            s.encoder_counts[0] = s.encoder_counts[1] = s.encoder_counts[2] = 0;
            bytes = sil::encode(s);
        } else if (kind == "obstacles-forged") {
            armsil::obstacles_t o{};
            o.utime = 0;
            o.revision = std::numeric_limits<int32_t>::max();
            o.n_spheres = 1;
            o.spheres = {{std::nan(""), std::numeric_limits<double>::infinity(), 1e308, -1.0}};
            bytes = sil::encode(o);
            channel = sil::kChObstacles;
        } else if (kind == "reply-empty-string" || kind == "reply-utime-max") {
            armsil::plan_reply_t r{};
            r.utime = kind == "reply-utime-max" ? std::numeric_limits<int64_t>::max() : 0;
            r.request_id = 0;
            r.plan_id = 1;
            r.status = armsil::plan_reply_t::STATUS_SOLVED;
            r.message = "forged";
            bytes = sil::encode(r);
            if (kind == "reply-empty-string") {
                for (int k = 0; k < 4; ++k) bytes[LCM_WIRE_REPLY_STRING_OFFSET + k] = 0;
            }
            channel = sil::kChPlanReply;
        } else if (kind == "sensor-tick-max" || kind == "sensor-tick-min") {
            armsil::sensor_t s{};
            s.tick = kind == "sensor-tick-max" ? std::numeric_limits<int64_t>::max()
                                               : std::numeric_limits<int64_t>::min();
            s.utime = 0;
            bytes = sil::encode(s);
            channel = sil::kChSensor;
        }
        // A bad plan is a trusted sender's mistake: signed with the run key
        // and numbered after the planner's last plan, so it reaches the
        // firmware's plan checks.  The other malformed messages are sent as
        // an outsider would, unsigned: authentication refuses them before any
        // value check (those checks are tested in-process, test_sil_faults).
        while (lcm_handle_timeout(lcm, 0) > 0) {
        }
        if (channel == sil::kChPlan && bytes.size() >= MSG_AUTH_TAIL_BYTES)
            sil::sign_message(st.key, bytes.data(), bytes.size(), st.captured[sil::kChPlan].seq + 1 + n);
        lcm_publish(lcm, channel, bytes.data(), static_cast<unsigned>(bytes.size()));
        std::fprintf(stderr, "arm_inject: t >= %.3f s: published %s (%zu bytes) on %s\n", at,
                     kind.c_str(), bytes.size(), channel);
    }
    lcm_destroy(lcm);
    return 0;
}
