/**
 * @file sil_cli.hpp
 * @brief The command-line options the SIL programs share (arm_sil, arm_plant,
 *        arm_planner; conventions: armsim/cli.hpp).
 *
 * arm_sil passes the same options on to the nodes it starts, at full
 * precision, so that every process runs the same overrides.
 */
#pragma once

#include <cstdint>
#include <functional>
#include <string>

#include "armsim/cli.hpp"
#include "armsim/sil_scenario.hpp"

namespace armsim::sil {

/** --plant-integrator fixed|long (plant.hpp, Integrator) into @p set. */
inline CLI::Option* add_plant_integrator_option(CLI::App& app, std::function<void(Integrator)> set) {
    CLI::Validator check(
        [](std::string& v) -> std::string {
            Integrator in;
            return parse_integrator(v, &in) ? "" : "expected 'fixed' or 'long', got '" + v + "'";
        },
        "");
    return app
        .add_option("--plant-integrator", "plant integrator: fixed (the 0.1 ms reference, default) or long "
                                          "(long RK4 steps, error-controlled, docs/arm_model.md)")
        ->type_name("fixed|long")
        ->check(check)
        ->each([set](const std::string& v) {
            Integrator in = Integrator::kFixed;
            parse_integrator(v, &in);
            set(in);
        });
}

/** --tolerance DEG (> 0) and --seed N (an integer in [0, 2^63 - 1]) into @p ov;
 *  with @p timing also --timeout S (> 0), --plant-substep S (>=
 *  SilSetup::kMinPlantSubstepS) and --plant-integrator, which only the programs
 *  that simulate take. */
inline void add_override_options(CLI::App& app, SilOverrides* ov, bool timing) {
    cli::number(app, "--tolerance", [ov](double x) { ov->tolerance_deg = x; },
                "tube tolerance (default: the scenario's)", "DEG", cli::at_least(1e-9));
    // An integer, exactly: 1e300, 1.9 or 2^64 - 1 used to become 0 or 1 silently.
    cli::integer(app, "--seed", [ov](long long x) { ov->seed = static_cast<uint64_t>(x); },
                 "scenario seed (default: the scenario's)", "N", 0);
    if (!timing) return;
    cli::number(app, "--timeout", [ov](double x) { ov->timeout_s = x; },
                "simulated time limit (default: the scenario's sil.timeout_s)", "S", cli::at_least(1e-9));
    cli::number(app, "--plant-substep", [ov](double x) { ov->plant_substep_s = x; }, "plant integration substep",
                "S", cli::at_least(SilSetup::kMinPlantSubstepS));
    add_plant_integrator_option(app, [ov](Integrator in) { ov->plant_integrator = in; });
}

}  // namespace armsim::sil
