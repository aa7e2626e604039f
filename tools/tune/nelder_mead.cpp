#include "armtune/nelder_mead.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numeric>
#include <stdexcept>
#include <string>

namespace armsim {

NelderMeadResult nelder_mead_minimise(const Objective& f, const Genome& x0, const Bounds& bounds,
                                      const NelderMeadOptions& opt) {
    const std::size_t n = x0.size();
    if (n == 0) throw std::invalid_argument("nelder_mead_minimise: x0: must not be empty");
    const bool bounded = !bounds.lo.empty() || !bounds.hi.empty();
    if (bounded) {
        bounds.validate("nelder_mead_minimise");
        if (bounds.size() != n)
            throw std::invalid_argument("nelder_mead_minimise: bounds: expected " + std::to_string(n) +
                                        " variables, got " + std::to_string(bounds.size()));
    }
    if (!opt.initial_step.empty() && opt.initial_step.size() != n)
        throw std::invalid_argument("nelder_mead_minimise: initial_step: expected " + std::to_string(n) +
                                    " values, got " + std::to_string(opt.initial_step.size()));

    constexpr double kRho = 1.0, kChi = 2.0, kPsi = 0.5, kSigma = 0.5;  // Lagarias et al. (1998)
    auto project = [&](Genome x) { return bounded ? bounds.clamp(std::move(x)) : x; };
    auto eval = [&](const Genome& x) {
        const double v = f(x);
        return std::isnan(v) ? std::numeric_limits<double>::infinity() : v;
    };

    NelderMeadResult res;
    std::vector<Genome> v(n + 1, project(x0));
    for (std::size_t i = 0; i < n; ++i) {
        double step;
        if (!opt.initial_step.empty()) step = opt.initial_step[i];
        else step = x0[i] != 0.0 ? 0.05 * x0[i] : 0.00025;  // fminsearch's start
        v[i + 1][i] += step;
        v[i + 1] = project(v[i + 1]);
    }
    std::vector<double> fv = evaluate_batch(f, v, opt.threads);
    for (double& x : fv)
        if (std::isnan(x)) x = std::numeric_limits<double>::infinity();
    res.evaluations = long(n + 1);

    std::vector<std::size_t> idx(n + 1);
    auto sort_simplex = [&] {
        std::iota(idx.begin(), idx.end(), std::size_t(0));
        std::stable_sort(idx.begin(), idx.end(), [&](std::size_t a, std::size_t b) { return fv[a] < fv[b]; });
        std::vector<Genome> v2(n + 1);
        std::vector<double> f2(n + 1);
        for (std::size_t i = 0; i <= n; ++i) {
            v2[i] = std::move(v[idx[i]]);
            f2[i] = fv[idx[i]];
        }
        v = std::move(v2);
        fv = std::move(f2);
    };
    sort_simplex();

    for (;;) {
        double fspread = 0.0, xspread = 0.0;
        for (std::size_t i = 1; i <= n; ++i) {
            fspread = std::max(fspread, std::fabs(fv[i] - fv[0]));
            for (std::size_t j = 0; j < n; ++j) xspread = std::max(xspread, std::fabs(v[i][j] - v[0][j]));
        }
        if (fspread <= opt.tol_f && xspread <= opt.tol_x) {
            res.stop = OptStop::kStalled;
            break;
        }
        if (res.iterations >= opt.max_iterations) {
            res.stop = OptStop::kMaxGenerations;
            break;
        }
        if (res.evaluations + long(n) + 2 > opt.max_evaluations) {
            res.stop = OptStop::kMaxEvaluations;
            break;
        }
        ++res.iterations;

        Genome xbar(n, 0.0);
        for (std::size_t i = 0; i < n; ++i)
            for (std::size_t j = 0; j < n; ++j) xbar[j] += v[i][j] / double(n);
        auto along = [&](double t) {  // xbar + t (xbar - worst)
            Genome x(n);
            for (std::size_t j = 0; j < n; ++j) x[j] = xbar[j] + t * (xbar[j] - v[n][j]);
            return project(std::move(x));
        };
        const Genome xr = along(kRho);
        const double fr = eval(xr);
        ++res.evaluations;
        bool shrink = false;
        if (fr < fv[0]) {
            const Genome xe = along(kRho * kChi);
            const double fe = eval(xe);
            ++res.evaluations;
            if (fe < fr) { v[n] = xe; fv[n] = fe; }
            else { v[n] = xr; fv[n] = fr; }
        } else if (fr < fv[n - 1]) {
            v[n] = xr;
            fv[n] = fr;
        } else if (fr < fv[n]) {
            const Genome xc = along(kPsi * kRho);  // outside contraction
            const double fc = eval(xc);
            ++res.evaluations;
            if (fc <= fr) { v[n] = xc; fv[n] = fc; }
            else shrink = true;
        } else {
            const Genome xcc = along(-kPsi);  // inside contraction
            const double fcc = eval(xcc);
            ++res.evaluations;
            if (fcc < fv[n]) { v[n] = xcc; fv[n] = fcc; }
            else shrink = true;
        }
        if (shrink) {
            std::vector<Genome> pts;
            for (std::size_t i = 1; i <= n; ++i) {
                for (std::size_t j = 0; j < n; ++j) v[i][j] = v[0][j] + kSigma * (v[i][j] - v[0][j]);
                v[i] = project(v[i]);
                pts.push_back(v[i]);
            }
            std::vector<double> fs = evaluate_batch(f, pts, opt.threads);
            for (std::size_t i = 1; i <= n; ++i)
                fv[i] = std::isnan(fs[i - 1]) ? std::numeric_limits<double>::infinity() : fs[i - 1];
            res.evaluations += long(n);
        }
        sort_simplex();
        if (opt.on_iteration && !opt.on_iteration(res.iterations, res.evaluations, fv[0])) {
            res.stop = OptStop::kInterrupted;
            break;
        }
    }
    res.best = v[0];
    res.best_fitness = fv[0];
    return res;
}

}  // namespace armsim
