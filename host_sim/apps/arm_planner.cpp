// arm_planner: the planner node of a three-process SIL run (normally started by arm_sil).
//
//   arm_planner SCENARIO.json --lcm-url URL [--tolerance DEG] [--seed N] [--heartbeat-period K]
//
// Builds the C-space map, plans, streams plan_t to the firmware until it is
// acknowledged, answers with plan_reply_t, re-plans on every new obstacles_t
// revision from the arm's measured pose, and heartbeats (docs/runs.md).
// Runs until SIGINT/SIGTERM.  Exit status: 0 when stopped, 2 bad input, 1 bus failure.
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <exception>
#include <string>

#include "armsim/sil_firmware.hpp"
#include "armsim/sil_lcm.hpp"
#include "armsim/sil_planner_node.hpp"
#include "armsim/sil_scenario.hpp"

namespace {
int usage() {
    std::fprintf(stderr,
                 "usage: arm_planner SCENARIO.json --lcm-url URL [--tolerance DEG] [--seed N] "
                 "[--heartbeat-period K]\n");
    return 2;
}
bool number(const std::string& flag, const char* v, double lo, double* out) {
    return armsim::sil::parse_cli_number("arm_planner", flag, v, lo, out);
}
}  // namespace

int main(int argc, char** argv) {
    using namespace armsim::sil;
    std::string scenario, url;
    SilOverrides ov;
    PlannerNodeOptions opt;
    opt.queue_capacity = FirmwareNode::queue_capacity();
    for (int i = 1; i < argc; ++i) {
        const std::string a = argv[i];
        const char* v = i + 1 < argc ? argv[i + 1] : nullptr;
        double x = 0;
        if (a == "--lcm-url" && v) {
            url = v, ++i;
        } else if (a == "--tolerance") {
            if (!number(a.c_str(), v, 1e-9, &x)) return 2;
            ov.tolerance_deg = x, ++i;
        } else if (a == "--seed") {
            if (!number(a.c_str(), v, 0, &x)) return 2;
            ov.seed = static_cast<uint64_t>(x), ++i;
        } else if (a == "--heartbeat-period") {
            if (!number(a.c_str(), v, 0, &x)) return 2;
            opt.heartbeat_period_ticks = static_cast<int>(x), ++i;
        } else if (a[0] != '-' && scenario.empty()) {
            scenario = a;
        } else {
            std::fprintf(stderr, "arm_planner: unknown or incomplete argument '%s'\n", a.c_str());
            return usage();
        }
    }
    if (scenario.empty() || url.empty()) return usage();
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
        return 0;
    } catch (const std::exception& e) {
        std::fprintf(stderr, "arm_planner: %s\n", e.what());
        return 2;
    }
}
