// The tuner's search (armtune/gain_tuner.hpp): genomes, the search box, one
// cell's GA or Nelder-Mead run, the visiting order and the first estimate.
#include "armtune/gain_tuner.hpp"

#include <cmath>
#include <deque>
#include <limits>
#include <random>
#include <stdexcept>

#include "armtune/ga.hpp"
#include "armtune/nelder_mead.hpp"

namespace armsim {
namespace {

std::uint64_t splitmix64(std::uint64_t x) {
    x += 0x9E3779B97F4A7C15ull;
    x = (x ^ (x >> 30)) * 0xBF58476D1CE4E5B9ull;
    x = (x ^ (x >> 27)) * 0x94D049BB133111EBull;
    return x ^ (x >> 31);
}

// Per-cell seed: independent streams for every (seed, cell).
std::uint64_t cell_seed(std::uint64_t seed, int cell) {
    return splitmix64(splitmix64(seed) ^ (0xD1B54A32D192ED03ull * std::uint64_t(cell + 1)));
}

}  // namespace

// ---- genome ---------------------------------------------------------------

GainSetQ16 genome_to_gains(const Genome& x) {
    if (x.size() != 9) throw std::invalid_argument("genome_to_gains: expected 9 genes, got " + std::to_string(x.size()));
    std::array<std::array<double, 3>, 3> g{};
    for (int j = 0; j < 3; ++j)
        for (int k = 0; k < 3; ++k) g[j][k] = std::pow(10.0, x[std::size_t(3 * j + k)]);
    return gains_to_q16(g);
}

Genome gains_to_genome(const GainSetQ16& g) {
    Genome x(9);
    for (int j = 0; j < 3; ++j) {
        const std::int32_t v[3] = {g[j].kp, g[j].ki, g[j].kd};
        for (int k = 0; k < 3; ++k) x[std::size_t(3 * j + k)] = v[k] > 0 ? std::log10(from_q16(v[k])) : -6.0;
    }
    return x;
}

Bounds gain_search_box(const TuneSettings& s) {
    Bounds b;
    for (int j = 0; j < 3; ++j) {
        b.lo.insert(b.lo.end(), {s.log_kp_min, s.log_ki_min, s.log_kd_min});
        b.hi.insert(b.hi.end(), {s.log_kp_max, s.log_ki_max, s.log_kd_max});
    }
    return b;
}

// ---- tuning ---------------------------------------------------------------

CellResult tune_cell(const ArmModel& arm, const TuneSettings& s, const CellGrid& g, int cell, const Genome& x0,
                     int warm_from, const std::vector<Genome>& extra, int threads, const CellProgress& progress) {
    const int is = cell / g.n_eta, ie = cell % g.n_eta;
    const std::vector<Manoeuvre> ms = cell_manoeuvres(arm, s, g, is, ie);
    const Bounds box = gain_search_box(s);
    const Genome start = x0.empty() ? initial_estimate(s, g, cell) : x0;
    // The objective sees the quantised gains the firmware will really use.
    CutoffObjective f = [&arm, &s, ms](const Genome& x, double cutoff) {
        return cell_fitness(arm, s, ms, genome_to_gains(x), cutoff);
    };
    CellResult r;
    r.cell = cell;
    r.warm_from = warm_from;
    if (s.optimiser == "ga") {
        const bool warm = warm_from >= 0;
        // The cold cell's landscape has several basins (e.g. high-Ki and
        // low-Ki solutions); independent restarts from the same estimate
        // make the result far less dependent on luck.  Warm cells start next
        // to a good solution and need one run.
        const int runs = warm ? 1 : s.first_restarts;
        int gen_offset = 0;
        r.fitness = std::numeric_limits<double>::infinity();
        for (int run = 0; run < runs; ++run) {
            GaOptions o;
            o.population = s.population;
            o.chromosomes = {3, 3, 3};  // one chromosome (Kp, Ki, Kd) per joint, Table 5-1
            o.max_generations = warm ? s.max_generations : s.first_generations;
            o.stall_generations = s.stall_generations;
            o.stall_rel_tol = s.stall_rel_tol;
            o.init_spread = warm ? s.warm_spread : s.first_spread;
            o.extra_initial = extra;
            o.seed = splitmix64(cell_seed(s.seed, cell) + std::uint64_t(run));
            o.threads = threads;
            if (progress)
                o.on_generation = [&](const GaProgress& p) {
                    return progress(gen_offset + p.generation, r.evaluations + p.evaluations,
                                    std::min(r.fitness, p.best_fitness));
                };
            const GaResult ga = ga_minimise(f, box, start, o);
            r.generations += ga.generations;
            r.evaluations += ga.evaluations;
            gen_offset += ga.generations;
            if (ga.best_fitness < r.fitness) {
                r.genome = ga.best;
                r.fitness = ga.best_fitness;
                r.stop = ga.stop;
            }
            if (ga.stop == OptStop::kInterrupted) {
                r.stop = OptStop::kInterrupted;
                break;
            }
        }
    } else {
        NelderMeadOptions o;
        o.max_evaluations = s.nm_max_evaluations;
        o.tol_x = 1e-3;  // log10 units: 0.2 % of a gain
        o.tol_f = 1e-7;  // rad^2 s
        o.threads = threads;
        o.initial_step.assign(9, 0.1);  // +0.1 in log10: +26 % on each gain
        if (progress) o.on_iteration = [&](int it, long ev, double best) { return progress(it, ev, best); };
        Objective fp = [&f](const Genome& x) { return f(x, std::numeric_limits<double>::infinity()); };
        const NelderMeadResult nm = nelder_mead_minimise(fp, start, box, o);
        r.genome = nm.best;
        r.fitness = nm.best_fitness;
        r.generations = nm.iterations;
        r.evaluations = nm.evaluations;
        r.stop = nm.stop;
    }
    r.gains = genome_to_gains(r.genome);
    return r;
}

std::vector<std::pair<int, int>> tuning_order(const CellGrid& g, int start) {
    std::vector<std::pair<int, int>> order;
    std::vector<char> seen(std::size_t(g.count()), 0);
    std::deque<int> q;
    q.push_back(start);
    seen[std::size_t(start)] = 1;
    order.push_back({start, -1});
    while (!q.empty()) {
        const int c = q.front();
        q.pop_front();
        const int is = c / g.n_eta, ie = c % g.n_eta;
        const int nb[4][2] = {{is, ie - 1}, {is, ie + 1}, {is - 1, ie}, {is + 1, ie}};
        for (const auto& p : nb) {
            if (p[0] < 0 || p[0] >= g.n_sigma || p[1] < 0 || p[1] >= g.n_eta) continue;
            const int k = g.index(p[0], p[1]);
            if (seen[std::size_t(k)]) continue;
            seen[std::size_t(k)] = 1;
            order.push_back({k, c});
            q.push_back(k);
        }
    }
    return order;
}

int first_cell(const CellGrid& g) {
    int best = 0;
    double bd = 1e300;
    for (int i = 0; i < g.n_sigma; ++i)
        for (int j = 0; j < g.n_eta; ++j) {
            const double d = std::hypot(g.sigma_centre_deg(i), g.eta_centre_deg(j));
            if (d < bd - 1e-9) {
                bd = d;
                best = g.index(i, j);
            }
        }
    return best;
}

Genome initial_estimate(const TuneSettings& s, const CellGrid& g, int cell) {
    const Bounds box = gain_search_box(s);
    if (s.initial == "random") {
        std::mt19937_64 rng(cell_seed(s.seed, -2));
        Genome x(9);
        for (std::size_t i = 0; i < 9; ++i) x[i] = box.lo[i] + double(rng() >> 11) * 0x1.0p-53 * (box.hi[i] - box.lo[i]);
        return x;
    }
    gain_schedule_t gs;
    if (gain_schedule_init(&gs, &gain_table_default) != ARMFW_OK)
        throw std::runtime_error("initial_estimate: gain_table_default is invalid");
    pid_gains_t out[3];
    gain_schedule_lookup(&gs, to_q16(g.sigma_centre_deg(cell / g.n_eta) * kRadPerDeg),
                         to_q16(g.eta_centre_deg(cell % g.n_eta) * kRadPerDeg), out);
    GainSetQ16 gq;
    for (int j = 0; j < 3; ++j) gq[j] = GainQ16{out[j].kp, out[j].ki, out[j].kd};
    return box.clamp(gains_to_genome(gq));
}

}  // namespace armsim
