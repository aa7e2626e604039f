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
//   kill              sends SIGKILL to --pid (a planner or firmware process)
// and exits 0.  Exits 1 if no status_t reaches S within --wait seconds (default 120).
#include <lcm/lcm.h>
#include <signal.h>
#include <sys/select.h>

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <string>
#include <vector>

#include "armsil/plan_t.hpp"
#include "armsil/sensor_t.hpp"
#include "armsil/status_t.hpp"
#include "armsim/eigen_types.hpp"
#include "armsim/sil_protocol.hpp"

namespace {

using armsim::kRadPerDeg;
namespace sil = armsim::sil;

struct State {
    int64_t at_utime = 0;
    bool reached = false;
    int64_t seen_utime = -1;
};

void on_status(const lcm_recv_buf_t* rbuf, const char*, void* user) {
    auto* st = static_cast<State*>(user);
    armsil::status_t s;
    if (!sil::decode(rbuf->data, rbuf->data_size, &s)) return;
    st->seen_utime = std::max(st->seen_utime, s.utime);
    if (s.utime >= st->at_utime) st->reached = true;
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

int usage() {
    std::fprintf(stderr,
                 "usage: arm_inject --lcm-url URL --at S "
                 "(plan-range|plan-fingerprint|plan-truncated|plan-too-long|kill) [--pid PID] "
                 "[--count N] [--wait S]\n");
    return 2;
}

}  // namespace

int main(int argc, char** argv) {
    std::string url, kind;
    double at = -1, wait_s = 120;
    long pid = 0;
    int count = 1;
    for (int i = 1; i < argc; ++i) {
        const std::string a = argv[i];
        auto next = [&]() -> const char* { return i + 1 < argc ? argv[++i] : nullptr; };
        if (a == "--lcm-url") {
            const char* v = next();
            if (!v) return usage();
            url = v;
        } else if (a == "--at" || a == "--wait" || a == "--pid" || a == "--count") {
            const char* v = next();
            char* end = nullptr;
            if (!v) return usage();
            const double x = std::strtod(v, &end);
            if (end == v || *end != '\0' || !std::isfinite(x) || x < 0) {
                std::fprintf(stderr, "arm_inject: %s: expected a number >= 0, got '%s'\n", a.c_str(), v);
                return 2;
            }
            if (a == "--at") at = x;
            if (a == "--wait") wait_s = x;
            if (a == "--pid") pid = static_cast<long>(x);
            if (a == "--count") count = std::max(1, static_cast<int>(x));
        } else if (kind.empty() && a[0] != '-') {
            kind = a;
        } else {
            std::fprintf(stderr, "arm_inject: unknown argument '%s'\n", a.c_str());
            return usage();
        }
    }
    if (url.empty() || kind.empty() || at < 0) return usage();
    if (kind == "kill" && pid <= 0) {
        std::fprintf(stderr, "arm_inject: kill needs --pid\n");
        return 2;
    }
    if (kind != "kill" && kind != "plan-range" && kind != "plan-fingerprint" &&
        kind != "plan-truncated" && kind != "plan-too-long") {
        std::fprintf(stderr, "arm_inject: unknown fault '%s'\n", kind.c_str());
        return usage();
    }

    lcm_t* lcm = lcm_create(url.c_str());
    if (!lcm) {
        std::fprintf(stderr, "arm_inject: cannot open %s\n", url.c_str());
        return 1;
    }
    State st;
    st.at_utime = static_cast<int64_t>(std::llround(at * 1e6));
    lcm_subscribe(lcm, sil::kChStatus, on_status, &st);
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

    for (int n = 0; n < count; ++n) {
        std::vector<uint8_t> bytes;
        const int32_t id = 900000 + n;
        if (kind == "kill") {
            kill(static_cast<pid_t>(pid), SIGKILL);
            std::fprintf(stderr, "arm_inject: t >= %.3f s: SIGKILL to pid %ld\n", at, pid);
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
        }
        lcm_publish(lcm, sil::kChPlan, bytes.data(), static_cast<unsigned>(bytes.size()));
        std::fprintf(stderr, "arm_inject: t >= %.3f s: published %s (%zu bytes) on %s\n", at,
                     kind.c_str(), bytes.size(), sil::kChPlan);
    }
    lcm_destroy(lcm);
    return 0;
}
