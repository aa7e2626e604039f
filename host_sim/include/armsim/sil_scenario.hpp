/**
 * @file sil_scenario.hpp
 * @brief From a scenario file to a SIL run: the SilSetup, the planning
 *        function (the real planner) and the plant (the real armsim::Plant).
 */
#pragma once

#include <cstdint>
#include <memory>
#include <optional>
#include <string>

#include "armsim/scenario.hpp"
#include "armsim/sil_setup.hpp"

namespace armsim::sil {

/** Command-line overrides of a scenario's "sil" block. */
struct SilOverrides {
    std::optional<double> tolerance_deg;  ///< --tolerance DEG (> 0)
    std::optional<double> timeout_s;      ///< --timeout S (sim time, > 0)
    std::optional<uint64_t> seed;         ///< --seed N (applied when loading, see load_scenario_with_seed)
    std::optional<double> plant_substep_s;  ///< --plant-substep S (in (0, tick])
    std::optional<Integrator> plant_integrator;  ///< --plant-integrator fixed|long
};

/**
 * Load a scenario; with a seed, the file's "seed" is replaced before
 * validation (so LIDAR sampling and every other seeded choice follow it).
 * @throws std::runtime_error "FILE: FIELD: reason" (see load_scenario).
 */
Scenario load_scenario_with_seed(const std::string& path, std::optional<uint64_t> seed);

/**
 * The SIL view of a scenario.  A start given as an end-effector position is
 * resolved to the joint configuration the planner would start from (the
 * planner is run once for that); the plant starts there.
 * @throws std::runtime_error "FILE: sil.FIELD: reason" for settings the SIL
 *         runner cannot honour (an override out of range, a low-pass pole
 *         other than the firmware's, an event kind it does not support), and
 *         for an unreadable file.
 */
SilSetup sil_setup_from_scenario(const Scenario& sc, const SilOverrides& ov = {});

/**
 * The planner as a PlanFn: each call makes the C-space map of the given
 * obstacles (timed as map_time_ms; with the lazy map, from the previous
 * call's map by incremental re-certification, exact) and plans from the
 * given joints to the given goal (plan_time_ms).  Copies share that state:
 * call from one thread.
 */
PlanFn scenario_plan_fn(const Scenario& sc);

/** A setup and the planner for it, sharing the work of the first plan. */
struct PreparedRun {
    SilSetup setup;
    PlanFn plan;
};

/**
 * sil_setup_from_scenario() and scenario_plan_fn() in one, without planning
 * twice: when the start is a position, the plan made to resolve it is
 * returned by every call of `plan` with the setup's start and obstacles,
 * instead of being made again.  Every SIL process uses this, so the
 * initial plan is the same in every mode.
 * @throws as sil_setup_from_scenario().
 */
PreparedRun prepare_sil_run(const Scenario& sc, const SilOverrides& ov = {});

/** The default plant: armsim::Plant (rigid model, friction on) reset to setup.start. */
std::unique_ptr<PlantModel> make_arm_plant(const SilSetup& setup);

}  // namespace armsim::sil
