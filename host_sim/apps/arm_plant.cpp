// arm_plant: the plant node of a three-process SIL run (normally started by arm_sil).
//
//   arm_plant SCENARIO.json --lcm-url URL --out DIR [--tolerance DEG] [--seed N]
//             [--timeout S] [--free-run SPEED] [--heartbeat-period K]
//             [--reply-timeout S] [--command TEXT] [--no-log]
//
// The time master (docs/runs.md): publishes ARM_SENSOR, steps the simulated
// arm on each ARM_ACTUATOR, publishes scenario events as ARM_OBSTACLES,
// records every channel to DIR/lcm.log and writes the run directory.
// Exit status: 0 goal reached without collision, 1 run failed, 2 bad input.
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <exception>
#include <string>

#include "armsim/sil_lcm.hpp"
#include "armsim/sil_plant_node.hpp"
#include "armsim/sil_record.hpp"
#include "armsim/sil_scenario.hpp"

namespace {

int usage() {
    std::fprintf(stderr,
                 "usage: arm_plant SCENARIO.json --lcm-url URL --out DIR [--tolerance DEG] "
                 "[--seed N] [--timeout S] [--plant-substep S] [--free-run SPEED] [--heartbeat-period K] "
                 "[--reply-timeout S] [--command TEXT] [--no-log]\n");
    return 2;
}

bool number(const std::string& flag, const char* v, double lo, double* out) {
    return armsim::sil::parse_cli_number("arm_plant", flag, v, lo, out);
}

}  // namespace

int main(int argc, char** argv) {
    using namespace armsim::sil;
    std::string scenario, url, out, command;
    SilOverrides ov;
    PlantNodeOptions popt;
    bool log = true;
    for (int i = 1; i < argc; ++i) {
        const std::string a = argv[i];
        const char* v = i + 1 < argc ? argv[i + 1] : nullptr;
        double x = 0;
        if (a == "--lcm-url" && v) {
            url = v, ++i;
        } else if (a == "--out" && v) {
            out = v, ++i;
        } else if (a == "--command" && v) {
            command = v, ++i;
        } else if (a == "--no-log") {
            log = false;
        } else if (a == "--tolerance") {
            if (!number(a.c_str(), v, 1e-9, &x)) return 2;
            ov.tolerance_deg = x, ++i;
        } else if (a == "--seed") {
            if (!number(a.c_str(), v, 0, &x)) return 2;
            ov.seed = static_cast<uint64_t>(x), ++i;
        } else if (a == "--timeout") {
            if (!number(a.c_str(), v, 1e-9, &x)) return 2;
            ov.timeout_s = x, ++i;
        } else if (a == "--plant-substep") {
            if (!number(a.c_str(), v, 1e-9, &x)) return 2;
            ov.plant_substep_s = x, ++i;
        } else if (a == "--free-run") {
            if (!number(a.c_str(), v, 1e-3, &x)) return 2;
            popt.lockstep = false, popt.speed = x, ++i;
        } else if (a == "--heartbeat-period") {
            if (!number(a.c_str(), v, 0, &x)) return 2;
            popt.heartbeat_period_ticks = static_cast<int>(x), ++i;
        } else if (a == "--reply-timeout") {
            if (!number(a.c_str(), v, 1e-3, &x)) return 2;
            popt.reply_timeout_s = x, ++i;
        } else if (a[0] != '-' && scenario.empty()) {
            scenario = a;
        } else {
            std::fprintf(stderr, "arm_plant: unknown or incomplete argument '%s'\n", a.c_str());
            return usage();
        }
    }
    if (scenario.empty() || url.empty() || out.empty()) return usage();

    SilSetup setup;
    try {
        const armsim::Scenario sc = armsim::sil::load_scenario_with_seed(scenario, ov.seed);
        setup = prepare_sil_run(sc, ov).setup;
    } catch (const std::exception& e) {
        std::fprintf(stderr, "arm_plant: %s\n", e.what());
        return 2;
    }
    try {
        make_dirs(out);
        install_stop_signal_handlers();
        PlantNode node(setup, make_arm_plant(setup), popt);
        {
            LcmTransport bus(url);
            if (log) bus.record_to(out + "/lcm.log");
            bus.run(node);
            if (!node.finished()) {
                node.abort("aborted", "stopped by a signal at tick " +
                                          std::to_string(node.record().ticks.size()));
            }
        }
        SilResult r = evaluate_run(setup, node.record());
        r.mode = popt.lockstep ? "three-process" : "three-process free-running";
        r.command = command;
        write_run_dir(out, setup, node.record(), r);
        std::printf("arm_plant: %s: %s (%lld ticks, %.2f s sim in %.2f s wall, %.1fx)%s%s\n",
                    setup.name.c_str(), r.status.c_str(), static_cast<long long>(r.ticks),
                    r.sim_time_s, r.wall_time_s, r.real_time_factor, r.error.empty() ? "" : ": ",
                    r.error.c_str());
        return r.reached_goal && !r.collision ? 0 : 1;
    } catch (const std::exception& e) {
        std::fprintf(stderr, "arm_plant: %s\n", e.what());
        return 1;
    }
}
