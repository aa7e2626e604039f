/**
 * @file nelder_mead.hpp
 * @brief Nelder-Mead downhill simplex, the thesis's comparison optimiser
 *        (ch. 5.1, Table 5-5: MATLAB fminsearch).
 *
 * Same algorithm and defaults as fminsearch (Lagarias et al., SIAM J. Optim.
 * 9(1), 1998): reflection 1, expansion 2, contraction 0.5, shrink 0.5; the
 * initial simplex is x0 plus 5 % of each coordinate (0.00025 where it is 0)
 * unless steps are given; it stops when the simplex is smaller than tol_x in
 * every coordinate AND its fitness spread is below tol_f.  Points are clamped
 * into the optional bounds before evaluation (a projection, so the method
 * stays derivative-free).  Deterministic: no random numbers.
 */
#pragma once

#include <functional>
#include <vector>

#include "armtune/optimise.hpp"

namespace armsim {

/** Nelder-Mead settings. */
struct NelderMeadOptions {
    long max_evaluations = 4000;     ///< objective-call budget
    int max_iterations = 4000;       ///< simplex-update budget
    double tol_x = 1e-8;             ///< simplex size (max |x_i - x_best|) for convergence
    double tol_f = 1e-12;            ///< fitness spread for convergence
    Genome initial_step;             ///< per-coordinate simplex offsets; empty = fminsearch's 5 %
    int threads = 1;                 ///< threads for the initial simplex and shrink steps
    /** Called after every iteration with (iteration, evaluations, best fitness);
     *  return false to stop (kInterrupted). */
    std::function<bool(int, long, double)> on_iteration;
};

/** What Nelder-Mead found. */
struct NelderMeadResult {
    Genome best;                 ///< best vertex
    double best_fitness = 0.0;   ///< its fitness
    int iterations = 0;          ///< simplex updates
    long evaluations = 0;        ///< objective calls
    OptStop stop = OptStop::kMaxEvaluations;  ///< kStalled = converged (tol_x and tol_f met)
};

/**
 * Minimise @p f from @p x0.
 * @param bounds box to clamp into; pass an empty Bounds for an unbounded search.
 * @throws std::invalid_argument for an empty x0, bad bounds, or initial_step
 *         of the wrong size.
 */
NelderMeadResult nelder_mead_minimise(const Objective& f, const Genome& x0, const Bounds& bounds,
                                      const NelderMeadOptions& opt);

}  // namespace armsim
