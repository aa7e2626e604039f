#include "armtune/optimise.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>

#include "armsim/parallel_for.hpp"

namespace armsim {

void Bounds::validate(const std::string& what) const {
    if (lo.empty() || lo.size() != hi.size())
        throw std::invalid_argument(what + ": bounds: lo and hi must have the same non-zero size, got " +
                                    std::to_string(lo.size()) + " and " + std::to_string(hi.size()));
    for (std::size_t i = 0; i < lo.size(); ++i) {
        if (!std::isfinite(lo[i]) || !std::isfinite(hi[i]) || !(lo[i] < hi[i]))
            throw std::invalid_argument(what + ": bounds[" + std::to_string(i) +
                                        "]: expected finite lo < hi, got lo=" + std::to_string(lo[i]) +
                                        " hi=" + std::to_string(hi[i]));
    }
}

Genome Bounds::clamp(Genome x) const {
    for (std::size_t i = 0; i < x.size() && i < lo.size(); ++i) x[i] = std::clamp(x[i], lo[i], hi[i]);
    return x;
}

const char* opt_stop_name(OptStop s) {
    switch (s) {
        case OptStop::kMaxGenerations: return "max_generations";
        case OptStop::kMaxEvaluations: return "max_evaluations";
        case OptStop::kTargetReached: return "target_reached";
        case OptStop::kStalled: return "stalled";
        case OptStop::kInterrupted: return "interrupted";
    }
    return "unknown";
}

std::vector<double> evaluate_batch(const Objective& f, const std::vector<Genome>& batch, int threads) {
    return evaluate_batch([&f](const Genome& x, double) { return f(x); }, batch,
                          std::numeric_limits<double>::infinity(), threads);
}

std::vector<double> evaluate_batch(const CutoffObjective& f, const std::vector<Genome>& batch, double cutoff,
                                   int threads) {
    std::vector<double> out(batch.size());
    // Results land by index, so the thread count never changes them.
    parallel_for(batch.size(), threads, [&](std::size_t i) { out[i] = f(batch[i], cutoff); });
    return out;
}

}  // namespace armsim
