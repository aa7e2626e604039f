#include "armsim/ndplan/cluster.hpp"

#include <cmath>
#include <stdexcept>
#include <string>

namespace armsim {
namespace nd {

namespace {
double dist2(const double* a, const double* b, int dim) {
    double s = 0;
    for (int i = 0; i < dim; ++i) s += (a[i] - b[i]) * (a[i] - b[i]);
    return s;
}
}  // namespace

std::vector<std::vector<double>> split_into_clusters(const double* pts, size_t k, int dim, int clusters) {
    if (clusters < 1 || static_cast<size_t>(clusters) > k)
        throw std::invalid_argument("clusters must be in [1, " + std::to_string(k) + "] (the number of points), got " +
                                    std::to_string(clusters));
    const size_t m = static_cast<size_t>(clusters);
    std::vector<double> centre(pts, pts + dim);
    std::vector<double> nearest(k);
    for (size_t j = 0; j < k; ++j) nearest[j] = dist2(pts + j * dim, pts, dim);
    while (centre.size() < m * dim) {
        size_t far = 0;
        for (size_t j = 1; j < k; ++j)
            if (nearest[j] > nearest[far]) far = j;
        centre.insert(centre.end(), pts + far * dim, pts + far * dim + dim);
        for (size_t j = 0; j < k; ++j) nearest[j] = std::min(nearest[j], dist2(pts + j * dim, pts + far * dim, dim));
    }
    std::vector<size_t> label(k, m);
    for (int round = 0; round < 100; ++round) {
        bool changed = false;
        for (size_t j = 0; j < k; ++j) {
            size_t best = 0;
            double bd = dist2(pts + j * dim, &centre[0], dim);
            for (size_t c = 1; c < m; ++c) {
                const double d = dist2(pts + j * dim, &centre[c * dim], dim);
                if (d < bd) {
                    bd = d;
                    best = c;
                }
            }
            changed = changed || label[j] != best;
            label[j] = best;
        }
        if (!changed) break;
        std::vector<double> sum(m * dim, 0.0);
        std::vector<size_t> n(m, 0);
        for (size_t j = 0; j < k; ++j) {
            ++n[label[j]];
            for (int i = 0; i < dim; ++i) sum[label[j] * dim + i] += pts[j * dim + i];
        }
        for (size_t c = 0; c < m; ++c)
            if (n[c])  // an emptied cluster keeps its centre
                for (int i = 0; i < dim; ++i) centre[c * dim + i] = sum[c * dim + i] / static_cast<double>(n[c]);
    }
    std::vector<std::vector<double>> out(m);
    for (size_t j = 0; j < k; ++j) out[label[j]].insert(out[label[j]].end(), pts + j * dim, pts + j * dim + dim);
    std::vector<std::vector<double>> nonempty;
    for (auto& c : out)
        if (!c.empty()) nonempty.push_back(std::move(c));
    return nonempty;
}

}  // namespace nd
}  // namespace armsim
