#include "armsim/sil_batch.hpp"

#include <lcm/eventlog.h>

#include <algorithm>
#include <cstring>
#include <stdexcept>

#include "armsim/sil_node.hpp"

namespace armsim::sil {

SilResult run_sil_batch(const SilSetup& setup, const PlanFn& plan, const SilOptions& opt,
                        RunRecord* record) {
    const RunKey key = opt.key ? *opt.key : make_run_key();
    PlantNodeOptions popt = opt.plant;
    popt.lockstep = true;
    popt.key = key;
    const PlantFactory factory = opt.plant_factory ? opt.plant_factory : PlantFactory(make_arm_plant);
    PlantNode plant(setup, factory(setup), popt);
    FirmwareNodeOptions fopt = opt.firmware;
    fopt.key = key;
    FirmwareNode firmware(fopt);
    PlannerNodeOptions plopt = opt.planner;
    plopt.key = key;
    plopt.queue_capacity = FirmwareNode::queue_capacity();
    PlannerNode planner(setup, plan, plopt);

    InProcBus bus;
    // Start order = the order the processes come up in arm_sil: plant
    // (publishes tick 0), firmware, planner (plans, then publishes the plan).
    bus.attach(&plant, true);
    bus.attach(&firmware, false);
    bus.attach(&planner, false);

    lcm_eventlog_t* log = nullptr;
    if (!opt.out_dir.empty()) {
        make_dirs(opt.out_dir);
        if (opt.write_lcm_log) {
            const std::string path = opt.out_dir + "/lcm.log";
            log = lcm_eventlog_create(path.c_str(), "w");
            if (!log) throw std::runtime_error(path + ": cannot create LCM log");
            bus.set_tap([&](double, const std::string& ch, const uint8_t* data, size_t size) {
                lcm_eventlog_event_t ev{};
                ev.timestamp = plant.sim_utime();
                ev.channellen = static_cast<int32_t>(ch.size());
                ev.datalen = static_cast<int32_t>(size);
                ev.channel = const_cast<char*>(ch.c_str());
                ev.data = const_cast<uint8_t*>(data);
                lcm_eventlog_write_event(log, &ev);
            });
        }
    }

    bus.set_stop_flag(opt.stop);
    try {
        bus.run();
    } catch (...) {
        if (log) lcm_eventlog_destroy(log);
        throw;
    }
    if (log) lcm_eventlog_destroy(log);

    if (!plant.finished()) plant.abort("aborted", "interrupted (SIGINT/SIGTERM)");
    RunRecord& rec = plant.record();
    rec.rejected_auth["arm_firmware"] = firmware.rejected_auth();
    rec.rejected_auth["arm_planner"] = planner.rejected_auth();
    rec.dropped_messages["arm_planner"] = planner.dropped_messages();
    // The firmware counts what it refuses in its status (rejected_messages).
    rec.dropped_messages["arm_firmware"] = static_cast<uint64_t>(std::max(0, rec.firmware_counters.rejected_messages));
    SilResult r = evaluate_run(setup, rec);
    r.mode = "single-process";
    r.command = opt.command;
    if (!opt.out_dir.empty()) write_run_dir(opt.out_dir, setup, rec, r);
    if (record) *record = std::move(rec);
    return r;
}

SilResult run_sil_batch(const Scenario& sc, const SilOptions& opt) {
    const PreparedRun run = prepare_sil_run(sc, opt.overrides);
    return run_sil_batch(run.setup, run.plan, opt, nullptr);
}

}  // namespace armsim::sil
