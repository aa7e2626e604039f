// arm_planner: the planner node of a three-process SIL run (normally started by arm_sil).
//
//   arm_planner SCENARIO.json --lcm-url URL [--tolerance DEG] [--seed N] [--heartbeat-period K]
//               [--stats FILE]
//
// Builds the C-space map, plans, streams plan_t to the firmware until it is
// acknowledged, answers with plan_reply_t, re-plans on every new obstacles_t
// revision from the arm's measured pose, and heartbeats (docs/runs.md).
// --stats FILE: on exit, {"dropped_messages": N} (messages refused) for arm_sil.
// Runs until SIGINT/SIGTERM.  Exit status: 0 when stopped, 2 bad input, 1 bus failure.
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <exception>
#include <string>

#include "armsim/sil_firmware.hpp"
#include "armsim/sil_lcm.hpp"
#include "armsim/sil_planner_node.hpp"
#include "armsim/sil_record.hpp"
#include "armsim/sil_cli.hpp"
#include "armsim/sil_scenario.hpp"

int main(int argc, char** argv) {
    using namespace armsim::sil;
    namespace cli = armsim::cli;
    std::string scenario, url, stats;
    SilOverrides ov;
    PlannerNodeOptions opt;
    opt.queue_capacity = FirmwareNode::queue_capacity();
    CLI::App app{"The planner node of a three-process SIL run (normally started by arm_sil): builds the "
                 "C-space map, plans, streams plan_t to the firmware until it is acknowledged, answers "
                 "with plan_reply_t, re-plans on every new obstacles_t revision and heartbeats "
                 "(docs/runs.md).  Runs until SIGINT/SIGTERM; exit 0 when stopped, 2 bad input, "
                 "1 bus failure.",
                 "arm_planner"};
    cli::setup(app);
    app.add_option("SCENARIO", scenario, "scenario file (JSON)")->required();
    app.add_option("--lcm-url", url, "the run's LCM bus")->type_name("URL")->required();
    app.add_option("--stats", stats, "on exit, write {\"dropped_messages\": N} to FILE (arm_sil reads it)")
        ->type_name("FILE");
    add_override_options(app, &ov, false);
    cli::number(app, "--heartbeat-period", [&](double x) { opt.heartbeat_period_ticks = static_cast<int>(x); },
                "heartbeat period (ticks)", "K", cli::at_least(0));
    cli::parse(app, argc, argv);
    try {
        opt.key = take_run_key();
    } catch (const std::exception& e) {
        std::fprintf(stderr, "arm_planner: %s\n", e.what());
        return 2;
    }
    try {
        const armsim::Scenario sc = load_scenario_with_seed(scenario, ov.seed);
        const PreparedRun run = prepare_sil_run(sc, ov);
        install_stop_signal_handlers();
        LcmTransport bus(url);
        PlannerNode node(run.setup, run.plan, opt);
        bus.run(node);
        std::fprintf(stderr,
                     "arm_planner: stopped after %d plan(s); %ld status messages in, %ld "
                     "heartbeats and %ld repeats out\n",
                     node.plans_made(), node.statuses(), node.heartbeats(), node.repeats());
        // One line in the form arm_sil reads into result.json's rejected_auth.
        std::fprintf(stderr, "arm_planner: rejected_auth %llu\n",
                     static_cast<unsigned long long>(node.rejected_auth()));
        std::fprintf(stderr, "arm_planner: %llu message(s) dropped\n",
                     static_cast<unsigned long long>(node.dropped_messages()));
        if (!stats.empty()) {
            write_file_atomic(stats, "{\"dropped_messages\": " + std::to_string(node.dropped_messages()) + "}\n");
        }
        return 0;
    } catch (const std::exception& e) {
        std::fprintf(stderr, "arm_planner: %s\n", e.what());
        return 2;
    }
}
