// arm_planner: the planner node of a three-process SIL run (normally started by arm_sil),
// or the planner as a service for any LCM client (--serve).
//
//   arm_planner SCENARIO.json --lcm-url URL [--tolerance DEG] [--seed N] [--heartbeat-period K]
//               [--stats FILE]
//   arm_planner SCENARIO.json --serve --key-file KEY --lcm-url URL
//   arm_planner --make-key KEY
//
// --serve: answer every authentic plan_request_t on URL with a plan_t and a
// plan_reply_t (armsim/plan_service.hpp, docs/planner.md), planning with the
// scenario's arm and planner settings (its obstacles, start and goal are not
// used: each request carries its own).  The key comes from KEY (64 hex
// digits, mode 0600, owned by this user; docs/security.md "Outside
// clients"); --make-key KEY writes a new one.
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

#include "armsim/plan_service.hpp"
#include "armsim/sil_firmware.hpp"
#include "armsim/sil_lcm.hpp"
#include "armsim/sil_planner_node.hpp"
#include "armsim/sil_record.hpp"
#include "armsim/sil_cli.hpp"
#include "armsim/sil_scenario.hpp"

int main(int argc, char** argv) {
    using namespace armsim::sil;
    namespace cli = armsim::cli;
    std::string scenario, url, stats, key_file, make_key;
    bool serve = false;
    SilOverrides ov;
    PlannerNodeOptions opt;
    opt.queue_capacity = FirmwareNode::queue_capacity();
    CLI::App app{"The planner node of a three-process SIL run (normally started by arm_sil): builds the "
                 "C-space map, plans, streams plan_t to the firmware until it is acknowledged, answers "
                 "with plan_reply_t, re-plans on every new obstacles_t revision or plan_request_t and "
                 "heartbeats (docs/runs.md).  With --serve, the planner as a service: answers every "
                 "plan_request_t signed with the key in --key-file (docs/planner.md).  Runs until "
                 "SIGINT/SIGTERM; exit 0 when stopped, 2 bad input, 1 bus failure.",
                 "arm_planner"};
    cli::setup(app);
    app.add_option("SCENARIO", scenario, "scenario file (JSON); with --serve only its arm, planner and sil settings");
    app.add_option("--lcm-url", url, "the run's LCM bus")->type_name("URL");
    app.add_option("--stats", stats, "on exit, write {\"dropped_messages\": N} to FILE (arm_sil reads it)")
        ->type_name("FILE");
    app.add_flag("--serve", serve, "serve plan_request_t from any client holding the key of --key-file");
    app.add_option("--key-file", key_file, "the service key (64 hex digits, mode 0600; with --serve)")
        ->type_name("KEY");
    app.add_option("--make-key", make_key, "write a new service key to KEY (mode 0600) and exit")->type_name("KEY");
    add_override_options(app, &ov, false);
    cli::number(app, "--heartbeat-period", [&](double x) { opt.heartbeat_period_ticks = static_cast<int>(x); },
                "heartbeat period (ticks)", "K", cli::at_least(0));
    cli::parse(app, argc, argv);
    if (!make_key.empty()) {
        try {
            write_new_key_file(make_key);
            return 0;
        } catch (const std::exception& e) {
            std::fprintf(stderr, "arm_planner: %s\n", e.what());
            return 2;
        }
    }
    if (scenario.empty() || url.empty()) {
        std::fprintf(stderr, "arm_planner: SCENARIO and --lcm-url are required (or --make-key KEY)\n");
        return 2;
    }
    if (serve != !key_file.empty()) {
        // The in-run key is the run's alone: a key file never replaces it.
        std::fprintf(stderr, "arm_planner: --serve needs --key-file KEY, and --key-file only goes with --serve\n");
        return 2;
    }
    if (serve) {
        try {
            const armsim::sil::RunKey key = read_key_file(key_file);
            const armsim::Scenario sc = load_scenario_with_seed(scenario, ov.seed);
            const PreparedRun run = prepare_sil_run(sc, ov);
            install_stop_signal_handlers();
            LcmTransport bus(url);
            PlanServiceNode node(run.setup, run.plan, key, [&] {
                std::fprintf(stderr, "arm_planner: serving plan_request_t on %s\n", url.c_str());
            });
            bus.run(node);
            std::fprintf(stderr, "arm_planner: stopped after %ld answer(s); rejected_auth %llu; %llu message(s) dropped\n",
                         node.answered(), static_cast<unsigned long long>(node.rejected_auth()),
                         static_cast<unsigned long long>(node.dropped_messages()));
            return 0;
        } catch (const std::exception& e) {
            std::fprintf(stderr, "arm_planner: %s\n", e.what());
            return 2;
        }
    }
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
