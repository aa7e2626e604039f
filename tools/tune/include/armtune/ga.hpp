/**
 * @file ga.hpp
 * @brief The genetic algorithm of thesis Table 5-1 (ch. 5.1.1), real-coded.
 *
 * The genome is split into chromosomes (for the arm: one chromosome of three
 * genes Kp, Ki, Kd per joint).  One generation:
 *
 *  1. **Initialisation / mitosis** (first generation only): the initial
 *     estimate (given, e.g. a neighbouring cell's result, or drawn uniformly
 *     in the bounds) is duplicated into the whole population, every copy but
 *     the first with a small Gaussian mutation of each gene
 *     (std = init_spread x gene range).
 *  2. **Natural selection**: every individual is evaluated; the population is
 *     ranked by fitness (ties by index, so ranking is deterministic).
 *  3. **Meiosis**: the best `parents` individuals are paired at random; each
 *     pair produces all 2^k chromosome combinations (k chromosomes; for k = 3,
 *     eight children), and every gene of every child is mutated with
 *     probability mutation_rate.  The mutation is Gaussian with a standard
 *     deviation drawn log-uniformly between mutation_max and
 *     mutation_max x 10^-mutation_decades of the gene's range, so the same
 *     operator explores coarsely and refines finely.  Half of the children
 *     also get a step lambda (b - a) along their two parents' difference,
 *     lambda ~ N(0, pair_mutation^2): a correlated step that follows a curved
 *     valley (Rosenbrock) and shrinks by itself as the population converges.
 *     Both are our choices: the thesis says only "a small amount of random
 *     mutation".  Children are reflected back into the bounds; a child that
 *     drew no mutation at all gets one on a random gene.
 *  4. **Elitism**: the parents survive unchanged into the next generation
 *     (their fitness is not recomputed), so the best fitness never increases.
 *     A family is 2 parents + 2^k children; for the thesis's population of 50
 *     and k = 3 that is 5 families of 10, i.e. 10 parents.  The population is
 *     rounded down to whole families.
 *  5. **Iteration** until the target fitness, the generation budget (300 in
 *     the thesis), the evaluation budget, or a stall (best not improved by a
 *     relative stall_rel_tol over stall_generations generations).
 *
 * Random numbers come from one std::mt19937_64 seeded with @c seed and are all
 * drawn on the calling thread; only the fitness evaluations run in parallel.
 * The result therefore depends on the seed and the inputs, never on threads.
 */
#pragma once

#include <cstdint>
#include <functional>
#include <limits>
#include <vector>

#include "armtune/optimise.hpp"

namespace armsim {

/** Snapshot passed to the per-generation callback. */
struct GaProgress {
    int generation = 0;            ///< generations completed (1 after the first)
    long evaluations = 0;          ///< objective calls so far
    double best_fitness = 0.0;     ///< best fitness so far
    const Genome* best = nullptr;  ///< best genome so far (valid during the call)
};

/** GA settings (defaults: the thesis's population 50, 300 generations). */
struct GaOptions {
    int population = 50;             ///< individuals per generation (rounded down to whole families)
    std::vector<int> chromosomes;    ///< genes per chromosome, summing to the genome size; empty = one gene each
    int max_generations = 300;       ///< thesis: 300
    long max_evaluations = std::numeric_limits<long>::max();  ///< objective-call budget
    double target_fitness = -std::numeric_limits<double>::infinity();  ///< stop when best <= this
    int stall_generations = 40;      ///< stall window (generations); <= 0 disables
    double stall_rel_tol = 1e-9;     ///< improvement smaller than this x |best| (or absolute when best == 0) counts as none
    double init_spread = 0.3;        ///< mitosis mutation std, fraction of each gene's range
    double mutation_rate = 1.0;      ///< probability that a child's gene gets the Gaussian mutation
    double mutation_max = 0.1;       ///< largest Gaussian mutation std, fraction of the gene's range
    double mutation_decades = 5.0;   ///< smallest Gaussian std = mutation_max x 10^-decades
    double pair_mutation = 1.0;      ///< std of the pair-difference step lambda (0 disables)
    /// Further initial estimates (e.g. other neighbours' results), placed
    /// unmutated right after x0 in the first population (clamped; at most
    /// population - 1 of them are used).
    std::vector<Genome> extra_initial;
    std::uint64_t seed = 1;          ///< seeds the std::mt19937_64
    int threads = 1;                 ///< evaluation threads (result does not depend on it)
    /** Called after every generation; return false to stop (kInterrupted). */
    std::function<bool(const GaProgress&)> on_generation;
};

/** What the GA found. */
struct GaResult {
    Genome best;                     ///< best genome found
    double best_fitness = 0.0;       ///< its fitness
    int generations = 0;             ///< generations evaluated (the first counts as 1)
    long evaluations = 0;            ///< objective calls
    OptStop stop = OptStop::kMaxGenerations;  ///< why it stopped
    std::vector<double> history;     ///< best fitness after each generation
};

/**
 * Minimise @p f over the box @p bounds with the Table 5-1 GA.
 * @param x0 initial estimate (clamped into the bounds); empty = drawn uniformly.
 * @throws std::invalid_argument for bad bounds, a chromosome split that does
 *         not sum to the genome size, x0 of the wrong size, or a population
 *         too small for one family (2 + 2^k individuals).
 */
GaResult ga_minimise(const Objective& f, const Bounds& bounds, const Genome& x0,
                     const GaOptions& opt);

/**
 * As above, with an objective that may stop early: children are evaluated
 * with cutoff = the worst surviving parent's fitness.  A child worse than
 * every parent can never be selected, so this changes no selection and the
 * result is identical to the plain objective's (only faster); a child's
 * reported fitness is then only known to exceed the cutoff.
 */
GaResult ga_minimise(const CutoffObjective& f, const Bounds& bounds, const Genome& x0,
                     const GaOptions& opt);

}  // namespace armsim
