/**
 * @file tune_settings.hpp
 * @brief Everything that determines a tuned gain schedule (method:
 *        gain_tuner.hpp), with its JSON form, which arm_tune records in the
 *        checkpoint and in the schedule's provenance (meta.settings).
 */
#pragma once

#include <cstdint>
#include <string>

#include <nlohmann/json.hpp>

#include "armsim/plant.hpp"

namespace armsim {

/** Everything that determines a tuned schedule (serialised to JSON). */
struct TuneSettings {
    double spacing_deg = 20.0;       ///< cell size in sigma and eta (deg)
    double alpha_step_deg = 20.0;    ///< alpha's step in every manoeuvre (deg), thesis: 20
    double tau_s = 1.0;              ///< time constant of the ideal response 1/(tau s + 1)
    double horizon_s = 5.0;          ///< simulated time per manoeuvre (s)
    std::string directions = "both"; ///< "up": the thesis's one step per cell; "both": up and back down
    bool alpha_light_step = true;    ///< also step alpha alone at the cell's pose of least alpha inertia
    std::string optimiser = "ga";    ///< "ga" (thesis Table 5-1) or "nm" (Nelder-Mead)
    std::string initial = "default"; ///< first cell's estimate: "default" (gain_table_default) or "random"
    std::uint64_t seed = 1;          ///< master seed; each cell derives its own
    int population = 50;             ///< GA population (thesis: 50)
    int first_generations = 60;      ///< GA generation budget of each run on the first (cold) cell
    int first_restarts = 4;          ///< independent GA runs on the cold cell (best kept)
    int max_generations = 60;        ///< GA generation budget of a warm-started cell
    int stall_generations = 12;      ///< GA: stop after this many generations without
    double stall_rel_tol = 1e-3;     ///<     a relative improvement of stall_rel_tol
    double first_spread = 0.15;      ///< mitosis spread of the cold cell (fraction of the log range)
    double warm_spread = 0.03;       ///< mitosis spread of a warm-started cell
    long nm_max_evaluations = 2000;  ///< Nelder-Mead budget per cell
    /// Search box, log10 of the gains (within the firmware's PID_*_MAX).
    double log_kp_min = -1.0, log_kp_max = 3.0;  ///< Kp 0.1 .. 1000 V/rad
    double log_ki_min = -2.0, log_ki_max = 3.0;  ///< Ki 0.01 .. 1000 V/(rad s)
    double log_kd_min = -2.0, log_kd_max = 2.3;  ///< Kd 0.01 .. 200 V s/rad
    /// How the tuner's plant integrates (plant.hpp).  In the JSON only when
    /// not the default kFixed, so schedules tuned before the option keep
    /// their provenance bytes.
    Integrator plant_integrator = Integrator::kFixed;

    /** JSON object of every field. */
    nlohmann::json to_json() const;
    /** Parse to_json()'s output; unknown keys are refused.
     *  @throws std::runtime_error "FILE: settings.tau_s: expected a number > 0, got -1" */
    static TuneSettings from_json(const nlohmann::json& j, const std::string& file);
    /** @throws std::invalid_argument naming the field if a value is out of range. */
    void validate() const;
};

}  // namespace armsim
