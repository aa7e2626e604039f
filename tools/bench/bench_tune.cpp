// bench_tune: the gain tuner's figures (docs/benchmarks.md, Gain tuning).
//
//  1. The committed schedule (docs/data/gain_table_tuned.json + .stats.json,
//     written by `make tune`): cells, fitness median / worst next to the
//     thesis's 0.0227, and the wall/CPU time of that full run.  The full
//     tuning takes minutes, so `make bench` does not repeat it; instead:
//  2. a live partial tuning with the committed schedule's settings: the
//     cold first cell plus the next 8 cells of the tuning order on 2 threads,
//     extrapolated to the whole grid;
//  3. GA vs Nelder-Mead on the first cell from the same random initial
//     estimate (the analogue of thesis Table 5-5);
//  4. cold vs warm start of one cell (thesis ch. 9.1);
//  5. the ch. 5.5 step-sequence table at 2 and 0.5 deg: tuned schedule vs a
//     single fixed gain set vs the default table.
#include <sys/resource.h>
#include <time.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "armtune/gain_tuner.hpp"
#include "armtune/step_sequence.hpp"

#include "armfw/gain_table_tuned.h"

using namespace armsim;

namespace {

double cpu_now() {
    struct rusage ru;
    getrusage(RUSAGE_SELF, &ru);
    return double(ru.ru_utime.tv_sec + ru.ru_stime.tv_sec) + 1e-6 * double(ru.ru_utime.tv_usec + ru.ru_stime.tv_usec);
}
double wall_now() {
    return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count();
}

double median(std::vector<double> v) {
    std::sort(v.begin(), v.end());
    const std::size_t n = v.size();
    return n % 2 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
}

nlohmann::json read_json(const std::string& path) {
    std::ifstream in(path);
    if (!in) return nullptr;
    nlohmann::json j;
    in >> j;
    return j;
}

void stepseq_row(const char* name, const gain_table_t* table, double tol, int shaping) {
    const ArmModel arm;
    StepSeqOptions o;
    o.tolerance_deg = tol;
    o.shaping = shaping;
    const double w0 = wall_now();
    const auto res = run_step_sequence(arm, table, o);
    const double wall = wall_now() - w0;
    int full = 0, reached = 0, total = 0;
    double worst = 0, sum = 0, os = 0, sim = 0;
    for (const auto& r : res) {
        full += r.reached == int(r.waypoints.size());
        reached += r.reached;
        total += int(r.waypoints.size());
        for (const auto& w : r.waypoints)
            if (w.reached) {
                worst = std::max(worst, w.time_s);
                sum += w.time_s;
            }
        os = std::max(os, r.max_overshoot_deg);
        sim += r.total_time_s;
    }
    std::printf("| %-28s | %4.1f | %-7s | %5d/20 | %7d/%d | %6.2f | %6.2f | %7.2f | %6.0f s in %5.1f s |\n", name, tol,
                shaping == TRACKER_SHAPING_STEP ? "step" : shaping == TRACKER_SHAPING_LINEAR ? "linear" : "lowpass",
                full, reached, total, reached ? sum / reached : 0.0, worst, os, sim, wall);
}

}  // namespace

int main() {
    const ArmModel arm;
    std::printf("# Gain tuning\n\n");

    // ---- 1. the committed schedule --------------------------------------
    const nlohmann::json sched = read_json("docs/data/gain_table_tuned.json");
    const nlohmann::json stats = read_json("docs/data/gain_table_tuned.stats.json");
    TuneSettings s;
    if (sched.is_object()) {
        s = TuneSettings::from_json(sched["meta"]["settings"], "docs/data/gain_table_tuned.json");
        std::vector<double> f;
        for (const auto& p : sched["points"]) f.push_back(p["fitness"].get<double>());
        std::printf("committed schedule (docs/data/gain_table_tuned.json): %zu cells, command: %s\n", f.size(),
                    sched["meta"]["command"].get<std::string>().c_str());
        std::printf("  fitness per cell (eq. 5.1, rad^2 s): median %.3e, worst %.3e, best %.3e  (thesis GA, one cell: 0.0227)\n",
                    median(f), *std::max_element(f.begin(), f.end()), *std::min_element(f.begin(), f.end()));
        std::printf("  evaluations: %lld\n", sched["meta"]["evaluations"].get<long long>());
    } else {
        std::printf("docs/data/gain_table_tuned.json missing: run `make tune`\n");
    }
    if (stats.is_object())
        std::printf("  full run (recorded by make tune): %.0f s wall, %.0f s CPU on %d threads (target < 900 s wall; thesis 3.8 h per cell)\n",
                    stats["wall_s"].get<double>(), stats["cpu_s"].get<double>(), stats["threads"].get<int>());

    // ---- 2. partial tuning, extrapolated ----------------------------------
    {
        const CellGrid g = make_cell_grid(arm, s);
        const auto order = tuning_order(g, first_cell(g));
        std::vector<CellResult> done(std::size_t(g.count()));
        const int n = 9;
        double cold_wall = 0, cold_cpu = 0, warm_wall = 0, warm_cpu = 0;
        std::vector<double> fit;
        for (int k = 0; k < n; ++k) {
            const int c = order[std::size_t(k)].first, parent = order[std::size_t(k)].second;
            const Genome x0 = parent >= 0 ? done[std::size_t(parent)].genome : initial_estimate(s, g, c);
            const double w0 = wall_now(), c0 = cpu_now();
            done[std::size_t(c)] = tune_cell(arm, s, g, c, x0, parent, {}, 2);
            const double dw = wall_now() - w0, dc = cpu_now() - c0;
            (k == 0 ? cold_wall : warm_wall) += dw;
            (k == 0 ? cold_cpu : warm_cpu) += dc;
            fit.push_back(done[std::size_t(c)].fitness);
        }
        const double per_w = warm_wall / (n - 1), per_c = warm_cpu / (n - 1);
        std::printf("\npartial tuning now (first cell cold + %d warm cells, 2 threads; other neighbours not injected):\n", n - 1);
        std::printf("  cold cell %.1f s wall / %.1f s CPU; warm cells %.2f s wall / %.2f s CPU each; fitness median %.3e\n",
                    cold_wall, cold_cpu, per_w, per_c, median(fit));
        std::printf("  extrapolated full schedule (%d cells): %.0f s wall, %.0f s CPU (CPU / 2 = %.0f s on 2 idle cores)\n",
                    g.count(), cold_wall + per_w * (g.count() - 1), cold_cpu + per_c * (g.count() - 1),
                    (cold_cpu + per_c * (g.count() - 1)) / 2);
    }

    // ---- 3. GA vs Nelder-Mead (thesis Table 5-5 analogue) -----------------
    {
        TuneSettings r = s;
        r.initial = "random";
        const CellGrid g = make_cell_grid(arm, r);
        const int c = first_cell(g);
        const Genome x0 = initial_estimate(r, g, c);
        const double f0 = cell_fitness(arm, r, cell_manoeuvres(arm, r, g, c / g.n_eta, c % g.n_eta), genome_to_gains(x0));
        std::printf("\nGA vs Nelder-Mead on the first cell from the same random estimate (fitness %.3e), 2 threads:\n", f0);
        std::printf("| method | fitness | evaluations | wall s | CPU s |\n|---|---|---|---|---|\n");
        for (const char* opt : {"ga", "nm"}) {
            TuneSettings t = r;
            t.optimiser = opt;
            t.first_restarts = 1;
            t.first_generations = 150;
            const double w0 = wall_now(), c0 = cpu_now();
            const CellResult res = tune_cell(arm, t, g, c, x0, -1, {}, 2);
            std::printf("| %s | %.3e | %ld | %.1f | %.1f |\n", std::string(opt) == "ga" ? "GA (Table 5-1), 1 run <= 150 gen" : "Nelder-Mead <= 2000 evals",
                        res.fitness, res.evaluations, wall_now() - w0, cpu_now() - c0);
        }
        std::printf("(thesis Table 5-5: implemented GA 0.0227 in 13723 s; MATLAB GA 0.0152; Nelder-Mead 1.478 in 529 s)\n");
    }

    // ---- 4. cold vs warm (thesis ch. 9.1) -----------------------------------
    {
        const CellGrid g = make_cell_grid(arm, s);
        const int c0 = first_cell(g);
        const int c1 = c0 + 1;  // its eta neighbour
        TuneSettings t = s;
        t.first_restarts = 1;
        t.first_generations = t.max_generations;
        const CellResult first = tune_cell(arm, s, g, c0, initial_estimate(s, g, c0), -1, {}, 2);
        const CellResult cold = tune_cell(arm, t, g, c1, initial_estimate(t, g, c1), -1, {}, 2);
        const CellResult warm = tune_cell(arm, t, g, c1, first.genome, c0, {}, 2);
        std::printf("\ncold vs warm start of cell (sigma %g, eta %g), same budget (<= %d generations, stall %d):\n",
                    g.sigma_centre_deg(c1 / g.n_eta), g.eta_centre_deg(c1 % g.n_eta), t.max_generations,
                    t.stall_generations);
        std::printf("  cold (default-table estimate): fitness %.3e after %d generations (%ld evaluations)\n", cold.fitness,
                    cold.generations, cold.evaluations);
        std::printf("  warm (neighbour's result):     fitness %.3e after %d generations (%ld evaluations)\n", warm.fitness,
                    warm.generations, warm.evaluations);
    }

    // ---- 5. step-sequence table --------------------------------------------
    {
        gain_schedule_t gs;
        gain_schedule_init(&gs, &gain_table_tuned);
        pid_gains_t pg[3];
        gain_schedule_lookup(&gs, to_q16(-10 * kRadPerDeg), to_q16(-10 * kRadPerDeg), pg);
        GainSetQ16 fixed;
        for (int j = 0; j < 3; ++j) fixed[j] = GainQ16{pg[j].kp, pg[j].ki, pg[j].kd};
        const FwGainTable ft = FwGainTable::uniform(fixed);
        std::printf("\nstep sequence (thesis ch. 5.5): 20 paths x 20 random waypoints, seed 1, timeout 30 s per waypoint, 2 threads\n");
        std::printf("fixed = the tuned gains of cell (-10, -10) everywhere: %.1f/%.2f/%.1f, %.1f/%.2f/%.1f, %.1f/%.2f/%.1f\n",
                    from_q16(fixed[0].kp), from_q16(fixed[0].ki), from_q16(fixed[0].kd), from_q16(fixed[1].kp),
                    from_q16(fixed[1].ki), from_q16(fixed[1].kd), from_q16(fixed[2].kp), from_q16(fixed[2].ki),
                    from_q16(fixed[2].kd));
        std::printf("| gains | tol deg | shaping | paths complete | waypoints | mean s/wp | max s/wp | max overshoot deg | simulated |\n");
        std::printf("|---|---|---|---|---|---|---|---|---|\n");
        for (double tol : {2.0, 0.5}) {
            stepseq_row("tuned schedule", &gain_table_tuned, tol, TRACKER_SHAPING_LOWPASS);
            stepseq_row("fixed (one tuned cell)", ft.table(), tol, TRACKER_SHAPING_LOWPASS);
            stepseq_row("gain_table_default (uniform)", &gain_table_default, tol, TRACKER_SHAPING_LOWPASS);
            stepseq_row("tuned schedule", &gain_table_tuned, tol, TRACKER_SHAPING_STEP);
        }
        std::printf("(thesis Fig. 5-26: one path reached 13 of 20 waypoints at 2 deg)\n");
    }
    return 0;
}
