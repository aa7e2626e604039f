#include "armtune/tuned_table.hpp"

#include <cstdint>
#include <cstdio>
#include <limits>
#include <sstream>

#include "armsim/json_check.hpp"
#include "armtune/tune_settings.hpp"

namespace armsim {
namespace {

std::string fmt(const char* f, double v) {
    char b[64];
    std::snprintf(b, sizeof b, f, v);
    return b;
}

}  // namespace

std::string tuned_table_source(const GainSchedule& sched, const std::string& file) {
    namespace ck = jsonck;
    const nlohmann::json& m = sched.meta;
    const std::string where = file + ": meta";
    ck::require_object(m, where);
    const std::string command = ck::string(m, where, "command"), symbol = ck::string(m, where, "symbol");
    if (!ck::has(m, "settings")) ck::fail(ck::join(where, "settings"), "missing");
    const TuneSettings s = TuneSettings::from_json(m["settings"], where);
    const int n_cells = sched.n_sigma * sched.n_eta;
    const int first = int(ck::integer(m, where, "first_cell", 0, n_cells - 1, "a cell index"));
    const double inf = std::numeric_limits<double>::infinity();
    const double median = ck::number(m, where, "fitness_median", 0, inf, "a fitness >= 0");
    const double worst = ck::number(m, where, "fitness_worst", 0, inf, "a fitness >= 0");
    const long long evals = ck::integer(m, where, "evaluations", 0, INT64_MAX, "a count >= 0");
    // The breakpoints are the tuning cells' centres (gain_tuner.hpp).
    auto sigma_c = [&](int i) { return sched.sigma0_deg + i * sched.sigma_step_deg; };
    auto eta_c = [&](int i) { return sched.eta0_deg + i * sched.eta_step_deg; };

    std::ostringstream h;
    h << "Gain schedule tuned by arm_tune (tools/apps/arm_tune.cpp; method in docs/tuning.md).\n"
      << "Command: " << command << "\n"
      << "Seed: " << s.seed << ".  Optimiser: ";
    if (s.optimiser == "ga")
        h << "GA of thesis Table 5-1, population " << s.population
          << " (families of 2 parents + 8 chromosome combinations, parents kept),\n"
          << "  genes log10(Kp, Ki, Kd) per joint; first cell " << s.first_restarts << " runs x "
          << s.first_generations << " generations from the " << s.initial << " estimate,\n"
          << "  other cells warm-started from a tuned neighbour, <= " << s.max_generations
          << " generations, stop after " << s.stall_generations << " without "
          << fmt("%g", 100 * s.stall_rel_tol) << " % gain.\n";
    else
        h << "Nelder-Mead, <= " << s.nm_max_evaluations << " evaluations per cell, warm-started from a neighbour.\n";
    h << "Loop: firmware servo_step (fixed point, 1 kHz, gravity feed-forward on, servo_default_cfg)\n"
      << "  driving armsim::Plant (rigid model, friction on, RK4 0.1 ms substeps).\n"
      << "Manoeuvre per cell: raw step (TRACKER_SHAPING_STEP) from (alpha, sigma, eta) =\n"
      << "  (0, sigma_lo, eta_lo) to (" << fmt("%g", s.alpha_step_deg) << ", sigma_lo + " << fmt("%g", s.spacing_deg)
      << ", eta_lo + " << fmt("%g", s.spacing_deg) << ") deg across the cell"
      << (s.directions == "both" ? ", and back down" : "") << ";\n"
      << (s.alpha_light_step ? "  plus an alpha-only step at the cell's pose of least alpha inertia;\n" : "")
      << "  the fitness is the mean over these manoeuvres.\n"
      << "Fitness (eq. 5.1): mean over the joints of sum_ticks (q - q_ideal)^2 * 1 ms over "
      << fmt("%g", s.horizon_s) << " s,\n"
      << "  q_ideal = q0 + dq (1 - exp(-t / " << fmt("%g", s.tau_s) << " s)); unit rad^2 s.\n"
      << "Breakpoints: the cell centres, sigma " << fmt("%g", sigma_c(0)) << ".."
      << fmt("%g", sigma_c(sched.n_sigma - 1)) << " deg (" << sched.n_sigma << "), eta " << fmt("%g", eta_c(0))
      << ".." << fmt("%g", eta_c(sched.n_eta - 1)) << " deg (" << sched.n_eta << "), " << fmt("%g", s.spacing_deg)
      << " deg apart;\n"
      << "  the firmware interpolates between them and holds the edge values beyond.\n"
      << "First (cold) cell: sigma " << fmt("%g", sigma_c(first / sched.n_eta)) << ", eta "
      << fmt("%g", eta_c(first % sched.n_eta)) << " deg.\n";
    h << "Fitness per cell, x 1e-4 rad^2 s (rows: sigma centre; columns: eta centre, deg):\n";
    h << "  sigma\\eta";
    for (int j = 0; j < sched.n_eta; ++j) h << fmt("%7.0f", eta_c(j));
    h << "\n";
    for (int i = 0; i < sched.n_sigma; ++i) {
        h << fmt("  %8.0f ", sigma_c(i));
        for (int j = 0; j < sched.n_eta; ++j) h << fmt("%7.2f", 1e4 * sched.at(i, j).fitness);
        h << "\n";
    }
    h << "Median " << fmt("%.3e", median) << ", worst " << fmt("%.3e", worst) << " rad^2 s; " << evals
      << " evaluations in all.";
    return gain_schedule_to_c(sched, symbol, h.str());
}

}  // namespace armsim
