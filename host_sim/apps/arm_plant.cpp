// arm_plant: the plant node of a three-process SIL run (normally started by arm_sil).
//
//   arm_plant SCENARIO.json --lcm-url URL --out DIR [--tolerance DEG] [--seed N]
//             [--timeout S] [--free-run SPEED [--firmware-own-clock]] [--heartbeat-period K]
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
#include "armsim/sil_cli.hpp"
#include "armsim/sil_scenario.hpp"

int main(int argc, char** argv) {
    using namespace armsim::sil;
    namespace cli = armsim::cli;
    std::string scenario, url, out, command;
    SilOverrides ov;
    PlantNodeOptions popt;
    bool no_log = false;
    CLI::App app{"The plant node of a three-process SIL run (normally started by arm_sil), the time "
                 "master (docs/runs.md): publishes ARM_SENSOR, steps the simulated arm on each "
                 "ARM_ACTUATOR, publishes scenario events as ARM_OBSTACLES, records every channel to "
                 "DIR/lcm.log and writes the run directory.  Exit 0 goal reached without collision, "
                 "1 run failed, 2 bad input.",
                 "arm_plant"};
    cli::setup(app);
    app.add_option("SCENARIO", scenario, "scenario file (JSON)")->required();
    app.add_option("--lcm-url", url, "the run's LCM bus")->type_name("URL")->required();
    app.add_option("--out", out, "run directory to write")->type_name("DIR")->required();
    app.add_option("--command", command, "the command recorded in result.json")->type_name("TEXT");
    app.add_flag("--no-log", no_log, "do not record DIR/lcm.log");
    add_override_options(app, &ov, true);
    cli::number(
        app, "--free-run",
        [&](double x) {
            popt.lockstep = false;
            popt.speed = x;
        },
        "free-running at SPEED x real time instead of lockstep", "SPEED", cli::at_least(1e-3));
    app.add_flag("--firmware-own-clock", popt.firmware_own_clock,
                 "with --free-run: the firmware steps on its own clock (a target on its SysTick, arm_pil or "
                 "arm_hil --tick-source systick) and numbers its ticks itself");
    cli::number(app, "--heartbeat-period", [&](double x) { popt.heartbeat_period_ticks = static_cast<int>(x); },
                "heartbeat period (ticks)", "K", cli::at_least(0));
    cli::number(app, "--reply-timeout", [&](double x) { popt.reply_timeout_s = x; },
                "re-send a sensor message after S without a reply", "S", cli::at_least(1e-3));
    cli::parse(app, argc, argv);
    if (popt.firmware_own_clock && popt.lockstep) {
        std::fprintf(stderr, "arm_plant: --firmware-own-clock needs --free-run\n");
        return 2;
    }
    const bool log = !no_log;
    try {
        popt.key = take_run_key();
    } catch (const std::exception& e) {
        std::fprintf(stderr, "arm_plant: %s\n", e.what());
        return 2;
    }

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
