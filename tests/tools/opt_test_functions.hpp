/* Standard optimisation test problems (thesis Table 5-3 and common ones) with
 * their search domains and known global minima, shared by the optimiser
 * tests and the optimiser benchmark. */
#pragma once

#include <cmath>
#include <string>
#include <vector>

#include "armtune/optimise.hpp"

namespace opttest {

struct Problem {
    std::string name;
    armsim::Objective f;
    armsim::Bounds box;
    std::vector<armsim::Genome> minima;  // every global minimiser
    double f_min;                         // the global minimum value
};

inline std::vector<Problem> problems() {
    using armsim::Genome;
    const double pi = 3.14159265358979323846;
    std::vector<Problem> p;
    p.push_back({"rosenbrock",
                 [](const Genome& x) {
                     return 100.0 * std::pow(x[1] - x[0] * x[0], 2) + std::pow(x[0] - 1.0, 2);
                 },
                 {{-5, -5}, {5, 5}}, {{1, 1}}, 0.0});
    p.push_back({"beale",
                 [](const Genome& v) {
                     const double x = v[0], y = v[1];
                     return std::pow(1.5 - x + x * y, 2) + std::pow(2.25 - x + x * y * y, 2) +
                            std::pow(2.625 - x + x * y * y * y, 2);
                 },
                 {{-4.5, -4.5}, {4.5, 4.5}}, {{3, 0.5}}, 0.0});
    p.push_back({"booth",
                 [](const Genome& v) {
                     return std::pow(v[0] + 2 * v[1] - 7, 2) + std::pow(2 * v[0] + v[1] - 5, 2);
                 },
                 {{-10, -10}, {10, 10}}, {{1, 3}}, 0.0});
    p.push_back({"matyas",
                 [](const Genome& v) { return 0.26 * (v[0] * v[0] + v[1] * v[1]) - 0.48 * v[0] * v[1]; },
                 {{-10, -10}, {10, 10}}, {{0, 0}}, 0.0});
    p.push_back({"three_hump_camel",
                 [](const Genome& v) {
                     const double x = v[0], y = v[1];
                     return 2 * x * x - 1.05 * std::pow(x, 4) + std::pow(x, 6) / 6 + x * y + y * y;
                 },
                 {{-5, -5}, {5, 5}}, {{0, 0}}, 0.0});
    p.push_back({"himmelblau",
                 [](const Genome& v) {
                     return std::pow(v[0] * v[0] + v[1] - 11, 2) + std::pow(v[0] + v[1] * v[1] - 7, 2);
                 },
                 {{-5, -5}, {5, 5}},
                 {{3, 2}, {-2.805118, 3.131312}, {-3.779310, -3.283186}, {3.584428, -1.848126}}, 0.0});
    p.push_back({"easom",
                 [pi](const Genome& v) {
                     return -std::cos(v[0]) * std::cos(v[1]) *
                            std::exp(-(std::pow(v[0] - pi, 2) + std::pow(v[1] - pi, 2)));
                 },
                 {{-100, -100}, {100, 100}}, {{pi, pi}}, -1.0});
    p.push_back({"cross_in_tray",
                 [pi](const Genome& v) {
                     const double e = std::fabs(100 - std::sqrt(v[0] * v[0] + v[1] * v[1]) / pi);
                     return -0.0001 * std::pow(std::fabs(std::sin(v[0]) * std::sin(v[1]) * std::exp(e)) + 1, 0.1);
                 },
                 {{-10, -10}, {10, 10}},
                 {{1.34941, 1.34941}, {-1.34941, 1.34941}, {1.34941, -1.34941}, {-1.34941, -1.34941}},
                 -2.06261187});
    p.push_back({"holder_table",
                 [pi](const Genome& v) {
                     const double e = std::fabs(1 - std::sqrt(v[0] * v[0] + v[1] * v[1]) / pi);
                     return -std::fabs(std::sin(v[0]) * std::cos(v[1]) * std::exp(e));
                 },
                 {{-10, -10}, {10, 10}},
                 {{8.05502, 9.66459}, {-8.05502, 9.66459}, {8.05502, -9.66459}, {-8.05502, -9.66459}},
                 -19.2085026});
    p.push_back({"eggholder",
                 [](const Genome& v) {
                     const double x = v[0], y = v[1];
                     return -(y + 47) * std::sin(std::sqrt(std::fabs(x / 2 + (y + 47)))) -
                            x * std::sin(std::sqrt(std::fabs(x - (y + 47))));
                 },
                 {{-512, -512}, {512, 512}}, {{512, 404.2319}}, -959.6407});
    p.push_back({"rosenbrock4",
                 [](const Genome& x) {
                     double s = 0;
                     for (std::size_t i = 0; i + 1 < x.size(); ++i)
                         s += 100.0 * std::pow(x[i + 1] - x[i] * x[i], 2) + std::pow(x[i] - 1.0, 2);
                     return s;
                 },
                 {{-5, -5, -5, -5}, {5, 5, 5, 5}}, {{1, 1, 1, 1}}, 0.0});
    return p;
}

/* Distance from x to the nearest known minimiser. */
inline double distance_to_minimum(const Problem& p, const armsim::Genome& x) {
    double best = 1e300;
    for (const auto& m : p.minima) {
        double d = 0;
        for (std::size_t i = 0; i < x.size(); ++i) d += (x[i] - m[i]) * (x[i] - m[i]);
        best = std::min(best, std::sqrt(d));
    }
    return best;
}

}  // namespace opttest
