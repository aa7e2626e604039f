/**
 * @file sil_batch.hpp
 * @brief The single-process SIL run, as a library call for batch work
 *        (gain tuning, Monte-Carlo campaigns, tests).
 *
 * The plant node, the firmware (its unchanged core behind the same LCM HAL
 * as arm_firmware) and the planner node run in one thread on a deterministic
 * in-process bus (sil_node.hpp), exchanging the same LCM-encoded messages as
 * the three-process run, so the trajectory bytes are the same.
 *
 * @code
 *   armsim::Scenario sc = armsim::load_scenario("host_sim/scenarios/ch8_5_hole.json");
 *   armsim::sil::SilOptions opt;
 *   opt.overrides.tolerance_deg = 0.5;
 *   armsim::sil::SilResult r = armsim::sil::run_sil_batch(sc, opt);
 *   if (r.reached_goal && !r.collision) ...
 * @endcode
 */
#pragma once

#include <optional>
#include <csignal>
#include <string>

#include "armsim/scenario.hpp"
#include "armsim/sil_firmware.hpp"
#include "armsim/sil_planner_node.hpp"
#include "armsim/sil_plant_node.hpp"
#include "armsim/sil_record.hpp"
#include "armsim/sil_scenario.hpp"
#include "armsim/sil_setup.hpp"

namespace armsim::sil {

/** How to run a batch SIL run. */
struct SilOptions {
    std::string out_dir;          ///< write the run directory here ("" = write nothing)
    bool write_lcm_log = true;    ///< also lcm.log (stamped with sim time) when out_dir is set
    std::string command;          ///< recorded as result.json "command"
    SilOverrides overrides;       ///< tolerance / timeout / seed
    PlantNodeOptions plant;       ///< protocol limits (lockstep is forced on)
    PlannerNodeOptions planner;
    FirmwareNodeOptions firmware;
    PlantFactory plant_factory;   ///< empty: make_arm_plant
    /// The run key all three nodes share; empty: a fresh random one
    /// (make_run_key(), as arm_sil makes one for its processes).  The keys
    /// in plant/planner/firmware are replaced by it.
    std::optional<RunKey> key;
    /// When set, the run stops (status "aborted") as soon as *stop is non-zero
    /// (a signal handler's flag: SIGINT/SIGTERM end a single-process run).
    const volatile std::sig_atomic_t* stop = nullptr;
};

/**
 * Run a scenario end to end in this process.
 * @throws std::runtime_error for a scenario the SIL cannot run (see
 *         sil_setup_from_scenario) or an output directory that cannot be written.
 */
SilResult run_sil_batch(const Scenario& sc, const SilOptions& opt);

/**
 * The same with an explicit setup and planning function (tests, tools that
 * build scenes in code).  `record`, if given, receives everything recorded.
 */
SilResult run_sil_batch(const SilSetup& setup, const PlanFn& plan, const SilOptions& opt,
                        RunRecord* record = nullptr);

}  // namespace armsim::sil
