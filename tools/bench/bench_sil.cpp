// bench_sil: speed of the software-in-the-loop runs, per shipped scenario.
//
//   build/bench/bench_sil [SCENARIO.json ...]   (default: host_sim/scenarios/*.json)
//
// For each scenario, at its own tolerance:
//  - three-process lockstep over udpm (arm_sil, three real processes): wall
//    time of the tick loop, real-time factor (target >= 10x at 1 kHz), mean
//    LCM round trip per tick (sensor_t out, actuator_t + status_t back);
//  - single-process (run_sil_batch, same nodes and bytes, no sockets): the
//    real-time factor of the tick loop (target >= 500x) and of the whole run
//    including the independent check and the files written;
// and the maximum tracking error at 2 deg and 0.5 deg tolerance beside the
// thesis's chapter-8 figures (2.2-4.8 deg at 2 deg, about 1-2.2 deg at 0.5 deg).
// Wall-clock figures depend on the machine's load; the table says what ran.
#include <time.h>
#include <unistd.h>

#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>
#include <vector>

#include "armsim/process.hpp"
#include "armsim/sil_batch.hpp"
#include "bench_util.hpp"

using namespace armsim;
using namespace armsim::sil;

namespace {

double now_s() {
    timespec ts{};
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return static_cast<double>(ts.tv_sec) + 1e-9 * static_cast<double>(ts.tv_nsec);
}

// arm_sil three-process run; returns result.json (empty object on failure).
nlohmann::json three_process(const std::string& scenario, const std::string& out) {
    const char* b = getenv("ARMSIL_BUILD");
    const std::string bin = std::string(b && *b ? b : "build") + "/bin/arm_sil";
    ProcessGroup pg;
    const pid_t pid = pg.spawn("arm_sil", {bin, scenario, "--out", out, "--quiet"}, out + ".log");
    const double t0 = now_s();
    while (now_s() - t0 < 600) {
        bool done = false;
        for (const auto& e : pg.poll()) done = done || e.pid == pid;
        if (done) break;
        usleep(20000);
    }
    pg.stop_all(1.0);
    std::ifstream f(out + "/result.json");
    if (!f) return nlohmann::json::object();
    std::stringstream ss;
    ss << f.rdbuf();
    try {
        return nlohmann::json::parse(ss.str());
    } catch (...) {
        return nlohmann::json::object();
    }
}

}  // namespace

int main(int argc, char** argv) {
    std::vector<std::string> scenarios;
    for (int i = 1; i < argc; ++i) scenarios.push_back(argv[i]);
    if (scenarios.empty()) scenarios = bench::shipped_scenarios();
    char tmpl[] = "/tmp/armsil_bench_sil_XXXXXX";
    const char* tmp = mkdtemp(tmpl);
    if (!tmp) {
        std::perror("mkdtemp");
        return 1;
    }
    double load[3] = {0, 0, 0};
    if (getloadavg(load, 3) < 0) load[0] = -1;
    std::printf("bench_sil: SIL speed per scenario (1 kHz tick; load average %.2f at start; %ld cores)\n",
                load[0], sysconf(_SC_NPROCESSORS_ONLN));
    std::printf("%-22s %6s %8s | %8s %7s %8s %9s | %7s %7s %7s | %7s %7s\n", "scenario", "tol", "sim_s",
                "3p_wall", "3p_rtf", "rtt_us", "status", "1p_rtf", "1p_rtf2", "1p_all", "trk@2", "trk@0.5");
    int failures = 0;
    for (const auto& file : scenarios) {
        Scenario sc;
        try {
            sc = load_scenario(file);
        } catch (const std::exception& e) {
            std::printf("%s: %s\n", file.c_str(), e.what());
            ++failures;
            continue;
        }
        const nlohmann::json r3 = three_process(file, std::string(tmp) + "/" + sc.name);

        // Single process, the scenario's own tolerance: loop RTF from the plant's
        // own clock (best of 3: the machine is shared), at the plant's 0.1 ms
        // substep and at 0.2 ms, and the whole call (planning, check, no
        // files) for comparison.
        const PreparedRun prep = prepare_sil_run(sc);
        const SilSetup& setup = prep.setup;
        SilSetup setup2 = setup;
        setup2.plant_substep_s = 2e-4;
        SilResult r1;
        double best1 = 0, best2 = 0, all = 0;
        for (int rep = 0; rep < 3; ++rep) {
            const double t0 = now_s();
            r1 = run_sil_batch(setup, prep.plan, SilOptions{});
            const double a = now_s() - t0;
            if (rep == 0 || a < all) all = a;
            best1 = std::max(best1, r1.real_time_factor);
            best2 = std::max(best2, run_sil_batch(setup2, prep.plan, SilOptions{}).real_time_factor);
        }

        double trk[2] = {-1, -1};
        const double tols[2] = {2.0, 0.5};
        for (int k = 0; k < 2; ++k) {
            SilOverrides ov;
            ov.tolerance_deg = tols[k];
            const PreparedRun p = prepare_sil_run(sc, ov);
            const SilResult r = run_sil_batch(p.setup, p.plan, SilOptions{});
            if (r.reached_goal) trk[k] = r.max_tracking_error_deg;
        }
        std::printf("%-22s %6.2f %8.2f | %8.2f %7.1f %8.1f %9s | %7.0f %7.0f %7.0f | %7.2f %7.2f\n",
                    sc.name.c_str(), r1.tolerance_deg, r1.sim_time_s, r3.value("wall_time_s", -1.0),
                    r3.value("real_time_factor", -1.0), r3.value("round_trip_us", -1.0),
                    r3.value("status", std::string("?")).substr(0, 9).c_str(), best1, best2,
                    all > 0 ? r1.sim_time_s / all : 0.0, trk[0], trk[1]);
        std::fflush(stdout);
    }
    std::printf("3p = three processes over udpm (arm_sil), rtt = mean sensor->actuator+status round trip;\n"
                "1p = single process (run_sil_batch), best of 3: loop only at the 0.1 ms plant substep (1p_rtf)\n"
                "     and at 0.2 ms (1p_rtf2), and the whole call incl. map, plan and check (1p_all);\n"
                "trk = max |reference - measured| over the run (deg), -1 = goal not reached.\n"
                "Thesis ch. 8 max tracking errors: 2.2-4.8 deg at 2 deg tolerance, about 1-2.2 deg at 0.5 deg.\n"
                "Targets: 3p >= 10x real time, 1p >= 500x.\n");
    return failures ? 1 : 0;
}
