#include "armtune/ga.hpp"

#include <algorithm>
#include <cmath>
#include <numeric>
#include <random>
#include <stdexcept>
#include <string>

namespace armsim {
namespace {

// Our own uniform/normal/index draws on top of mt19937_64: the standard
// distributions are implementation-defined, so using them would make the
// "same seed -> same bytes" promise depend on the C++ library.
struct Rng {
    std::mt19937_64 eng;
    explicit Rng(std::uint64_t seed) : eng(seed) {}
    double uniform() { return double(eng() >> 11) * 0x1.0p-53; }  // [0, 1)
    double normal() {
        // Box-Muller; one value per call keeps the stream easy to reason about.
        double u1 = uniform();
        if (u1 < 1e-300) u1 = 1e-300;
        const double u2 = uniform();
        return std::sqrt(-2.0 * std::log(u1)) * std::cos(6.283185307179586 * u2);
    }
    std::size_t index(std::size_t n) {  // uniform in [0, n), n > 0, unbiased
        const std::uint64_t lim = ~std::uint64_t(0) - (~std::uint64_t(0) % n);
        std::uint64_t r;
        do r = eng(); while (r >= lim);
        return std::size_t(r % n);
    }
};

double reflect(double x, double lo, double hi) {
    if (x < lo) x = lo + (lo - x);
    if (x > hi) x = hi - (x - hi);
    return std::clamp(x, lo, hi);
}

double sanitize(double v) { return std::isnan(v) ? std::numeric_limits<double>::infinity() : v; }

}  // namespace

GaResult ga_minimise(const Objective& f, const Bounds& bounds, const Genome& x0, const GaOptions& opt) {
    return ga_minimise([&f](const Genome& x, double) { return f(x); }, bounds, x0, opt);
}

GaResult ga_minimise(const CutoffObjective& f, const Bounds& bounds, const Genome& x0, const GaOptions& opt) {
    bounds.validate("ga_minimise");
    const std::size_t n = bounds.size();
    std::vector<int> chrom = opt.chromosomes;
    if (chrom.empty()) chrom.assign(n, 1);
    long total = 0;
    for (int c : chrom) {
        if (c <= 0) throw std::invalid_argument("ga_minimise: chromosomes: every size must be > 0");
        total += c;
    }
    if (std::size_t(total) != n)
        throw std::invalid_argument("ga_minimise: chromosomes: sizes sum to " + std::to_string(total) +
                                    ", expected the genome size " + std::to_string(n));
    const std::size_t k = chrom.size();
    if (k > 12) throw std::invalid_argument("ga_minimise: chromosomes: at most 12, got " + std::to_string(k));
    const std::size_t combos = std::size_t(1) << k;
    const std::size_t family = 2 + combos;
    const std::size_t pairs = opt.population > 0 ? std::size_t(opt.population) / family : 0;
    if (pairs == 0)
        throw std::invalid_argument("ga_minimise: population: need at least one family of " +
                                    std::to_string(family) + " (2 parents + 2^" + std::to_string(k) +
                                    " children), got " + std::to_string(opt.population));
    if (!x0.empty() && x0.size() != n)
        throw std::invalid_argument("ga_minimise: x0: expected " + std::to_string(n) + " values, got " +
                                    std::to_string(x0.size()));
    const std::size_t popsize = pairs * family;
    const std::size_t nparents = 2 * pairs;

    // First gene index of each chromosome.
    std::vector<std::size_t> cstart(k + 1, 0);
    for (std::size_t c = 0; c < k; ++c) cstart[c + 1] = cstart[c] + std::size_t(chrom[c]);

    Rng rng(opt.seed);
    Genome range(n);
    for (std::size_t i = 0; i < n; ++i) range[i] = bounds.hi[i] - bounds.lo[i];

    Genome init(n);
    if (x0.empty()) {
        for (std::size_t i = 0; i < n; ++i) init[i] = bounds.lo[i] + rng.uniform() * range[i];
    } else {
        init = bounds.clamp(x0);
    }

    // Mitosis: the initial estimate and popsize-1 slightly mutated copies.
    std::vector<Genome> pop(popsize, init);
    std::size_t first_mutant = 1;
    for (const Genome& e : opt.extra_initial) {
        if (first_mutant >= popsize) break;
        if (e.size() != n)
            throw std::invalid_argument("ga_minimise: extra_initial: expected " + std::to_string(n) +
                                        " values, got " + std::to_string(e.size()));
        pop[first_mutant++] = bounds.clamp(e);
    }
    for (std::size_t j = first_mutant; j < popsize; ++j)
        for (std::size_t i = 0; i < n; ++i)
            pop[j][i] = reflect(init[i] + opt.init_spread * range[i] * rng.normal(), bounds.lo[i], bounds.hi[i]);
    std::vector<double> fit = evaluate_batch(f, pop, std::numeric_limits<double>::infinity(), opt.threads);
    for (double& v : fit) v = sanitize(v);

    GaResult res;
    res.evaluations = long(popsize);
    res.best = pop[0];
    res.best_fitness = std::numeric_limits<double>::infinity();
    double stall_ref = std::numeric_limits<double>::infinity();
    int stall_gen = 0;

    const double log_min = -opt.mutation_decades;
    std::vector<std::size_t> order(popsize);
    for (int gen = 1;; ++gen) {
        // Natural selection: rank, ties broken by index (deterministic).
        std::iota(order.begin(), order.end(), std::size_t(0));
        std::stable_sort(order.begin(), order.end(),
                         [&](std::size_t a, std::size_t b) { return fit[a] < fit[b]; });
        if (fit[order[0]] < res.best_fitness) {
            res.best_fitness = fit[order[0]];
            res.best = pop[order[0]];
        }
        res.generations = gen;
        res.history.push_back(res.best_fitness);
        const bool significant =
            std::isinf(stall_ref) ? std::isfinite(res.best_fitness)
                                  : res.best_fitness < stall_ref - opt.stall_rel_tol * std::fabs(stall_ref);
        if (significant) {
            stall_ref = res.best_fitness;
            stall_gen = gen;
        }

        if (opt.on_generation) {
            GaProgress p;
            p.generation = gen;
            p.evaluations = res.evaluations;
            p.best_fitness = res.best_fitness;
            p.best = &res.best;
            if (!opt.on_generation(p)) {
                res.stop = OptStop::kInterrupted;
                return res;
            }
        }
        if (res.best_fitness <= opt.target_fitness) {
            res.stop = OptStop::kTargetReached;
            return res;
        }
        if (gen >= opt.max_generations) {
            res.stop = OptStop::kMaxGenerations;
            return res;
        }
        if (opt.stall_generations > 0 && gen - stall_gen >= opt.stall_generations) {
            res.stop = OptStop::kStalled;
            return res;
        }
        if (res.evaluations + long(popsize - nparents) > opt.max_evaluations) {
            res.stop = OptStop::kMaxEvaluations;
            return res;
        }

        // Meiosis: the best nparents, paired at random (Fisher-Yates).
        std::vector<std::size_t> par(order.begin(), order.begin() + long(nparents));
        for (std::size_t i = nparents - 1; i > 0; --i) std::swap(par[i], par[rng.index(i + 1)]);

        std::vector<Genome> next;
        std::vector<double> next_fit;
        next.reserve(popsize);
        double worst_parent = -std::numeric_limits<double>::infinity();
        for (std::size_t i : par) {  // elitism: parents survive as they are
            next.push_back(pop[i]);
            next_fit.push_back(fit[i]);
            worst_parent = std::max(worst_parent, fit[i]);
        }
        std::vector<Genome> children;
        children.reserve(popsize - nparents);
        for (std::size_t p = 0; p < pairs; ++p) {
            const Genome& a = pop[par[2 * p]];
            const Genome& b = pop[par[2 * p + 1]];
            for (std::size_t mask = 0; mask < combos; ++mask) {
                Genome c(n);
                for (std::size_t ch = 0; ch < k; ++ch) {
                    const Genome& src = (mask >> ch) & 1u ? b : a;
                    for (std::size_t g = cstart[ch]; g < cstart[ch + 1]; ++g) c[g] = src[g];
                }
                bool mutated = false;
                if (opt.pair_mutation > 0 && rng.uniform() < 0.5) {
                    const double lam = opt.pair_mutation * rng.normal();
                    for (std::size_t g = 0; g < n; ++g)
                        c[g] = reflect(c[g] + lam * (b[g] - a[g]), bounds.lo[g], bounds.hi[g]);
                }
                for (std::size_t g = 0; g < n; ++g) {
                    if (rng.uniform() < opt.mutation_rate) {
                        const double sd = opt.mutation_max * std::pow(10.0, log_min * rng.uniform()) * range[g];
                        c[g] = reflect(c[g] + sd * rng.normal(), bounds.lo[g], bounds.hi[g]);
                        mutated = true;
                    }
                }
                if (!mutated) {  // never waste an evaluation on an exact copy
                    const std::size_t g = rng.index(n);
                    const double sd = opt.mutation_max * std::pow(10.0, log_min * rng.uniform()) * range[g];
                    c[g] = reflect(c[g] + sd * rng.normal(), bounds.lo[g], bounds.hi[g]);
                }
                children.push_back(std::move(c));
            }
        }
        // A child worse than the worst parent ranks below all nparents parents
        // (ties go to the parents, which come first), so it cannot be selected:
        // its evaluation may stop there without changing the run.
        std::vector<double> cf = evaluate_batch(f, children, worst_parent, opt.threads);
        res.evaluations += long(children.size());
        for (std::size_t i = 0; i < children.size(); ++i) {
            next.push_back(std::move(children[i]));
            next_fit.push_back(sanitize(cf[i]));
        }
        pop = std::move(next);
        fit = std::move(next_fit);
    }
}

}  // namespace armsim
