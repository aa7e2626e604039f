/**
 * @file optimise.hpp
 * @brief Common types of the derivative-free optimisers (GA, Nelder-Mead):
 *        the objective, box bounds, and a deterministic parallel map.
 *
 * Every optimiser here minimises.  The objective is called from worker
 * threads, so it must be a pure function of its argument (no shared mutable
 * state).  The optimisers draw every random number on the calling thread
 * before a batch is evaluated, so the result is bit-identical whatever the
 * thread count.
 */
#pragma once

#include <cstddef>
#include <functional>
#include <string>
#include <vector>

namespace armsim {

/** A candidate solution: one value per decision variable ("gene"). */
using Genome = std::vector<double>;

/** Objective to minimise.  Must be thread-safe (pure). */
using Objective = std::function<double(const Genome&)>;

/**
 * Objective with an early-exit hint: it may stop as soon as it knows its
 * value will exceed @p cutoff, and then return any value > cutoff (for a sum
 * of non-negative terms: the partial sum once it passes the cutoff).  Values
 * <= cutoff must be exact.  Must be thread-safe (pure).
 */
using CutoffObjective = std::function<double(const Genome&, double cutoff)>;

/** Box bounds lo[i] <= x[i] <= hi[i]; both vectors have the problem size. */
struct Bounds {
    Genome lo;  ///< lower bound per variable
    Genome hi;  ///< upper bound per variable (> lo)

    /** Number of variables. */
    std::size_t size() const { return lo.size(); }
    /** Throws std::invalid_argument naming @p what unless lo, hi have equal
     *  size n > 0 and lo[i] < hi[i] with both finite. */
    void validate(const std::string& what) const;
    /** x clamped into the box. */
    Genome clamp(Genome x) const;
};

/** Why an optimiser stopped. */
enum class OptStop {
    kMaxGenerations,   ///< generation (or iteration) budget used up
    kMaxEvaluations,   ///< evaluation budget used up
    kTargetReached,    ///< best fitness <= the requested target
    kStalled,          ///< no improvement over the stall window / simplex collapsed
    kInterrupted,      ///< the progress callback asked to stop
};

/** Human-readable name of a stop reason ("stalled", ...). */
const char* opt_stop_name(OptStop s);

/**
 * Evaluate f on every genome of @p batch, using up to @p threads threads
 * (<= 1: the calling thread only).  Results are written by index, so the
 * output does not depend on the thread count.  An exception thrown by f in
 * any thread is rethrown on the calling thread after all workers joined.
 */
std::vector<double> evaluate_batch(const Objective& f, const std::vector<Genome>& batch,
                                   int threads);

/** As above, passing the same @p cutoff to every call. */
std::vector<double> evaluate_batch(const CutoffObjective& f, const std::vector<Genome>& batch,
                                   double cutoff, int threads);

}  // namespace armsim
