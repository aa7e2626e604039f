// Harness: the plant node's message handlers (host_sim/src/sil/
// sil_plant_node.cpp: actuator_t, status_t, plan_t and plan_reply_t as raw
// LCM payloads, in any order, with deadlines between them), on the real
// plant model.  An exception escaping on_message() is a crash here as it is
// in arm_plant's LCM callback.
#include <memory>

#include "armsim/sil_plant_node.hpp"
#include "armsim/sil_scenario.hpp"
#include "fuzz/fuzz_node.hpp"

using namespace armsim::sil;

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
    static const SilSetup setup = [] {
        SilSetup s;
        s.name = "fuzz";
        s.timeout_s = 2.0;
        return s;
    }();
    PlantNodeOptions opt;
    opt.heartbeat_period_ticks = 5;  // reach the heartbeat gate within a short input
    opt.key = RunKey{1, 2, 3, 4, 5, 6, 7, 8};
    PlantNode node(setup, make_arm_plant(setup), opt);
    armsil_fuzz::NullTransport t;
    // The channels the plant authenticates (status_t is not signed).
    armsil_fuzz::feed_node(node, t, data, size, opt.key, {kChActuator, kChStatus, kChPlan, kChPlanReply});
    return 0;
}
