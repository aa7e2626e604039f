// Harness: the planner node's message handlers (host_sim/src/sil/
// sil_planner_node.cpp: status_t and obstacles_t as raw LCM payloads, in any
// order, with deadlines between them).  The planning function is a stand-in
// that answers at once with a two-waypoint path (the message handling is
// under test, not the planner); it also checks what the node hands it.
#include <cmath>
#include <cstdio>
#include <cstdlib>

#include "armsim/sil_planner_node.hpp"
#include "fuzz/fuzz_node.hpp"

using namespace armsim;
using namespace armsim::sil;

namespace {

PlanOutcome straight_plan(const ObstacleSet&, const JointVec& start, const Endpoint&) {
    if (!start.allFinite()) {
        std::fprintf(stderr, "fuzz_planner_node: planner asked to start from a non-finite pose\n");
        std::abort();
    }
    PlanOutcome out;
    out.status = 0;  // STATUS_SOLVED
    out.waypoints = {start, JointVec(0.1, 0.2, 0.3)};
    return out;
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
    static const SilSetup setup = [] {
        SilSetup s;
        s.name = "fuzz";
        return s;
    }();
    PlannerNodeOptions opt;
    opt.heartbeat_period_ticks = 5;
    opt.key = RunKey{1, 2, 3, 4, 5, 6, 7, 8};
    PlannerNode node(setup, straight_plan, opt);
    armsil_fuzz::NullTransport t;
    // The channel the planner authenticates (status_t is not signed).
    armsil_fuzz::feed_node(node, t, data, size, opt.key, {kChObstacles, kChPlanRequest, kChStatus});
    return 0;
}
