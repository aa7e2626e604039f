#include "armsim/ndplan/plan.hpp"

#include <time.h>

#include <chrono>

namespace armsim {
namespace nd {

namespace {
double since(std::chrono::steady_clock::time_point t0) {
    return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

double thread_cpu() {
    timespec t{};
    clock_gettime(CLOCK_THREAD_CPUTIME_ID, &t);
    return t.tv_sec + 1e-9 * t.tv_nsec;
}

bool same_point(const Values& a, const Values& b, int n) {
    for (int i = 0; i < n; ++i)
        if (a[i] != b[i]) return false;
    return true;
}
}  // namespace

NdPlanResult plan_nd(const NdScenario& sc) {
    NdPlanResult r;
    const auto t0 = std::chrono::steady_clock::now();
    const double c0 = thread_cpu();
    const NdGrid& g = sc.grid;
    HullOccupancy occ(g, sc.pieces, sc.margin.data(), sc.occupancy);
    r.method = occ.method();
    r.hull_s = since(t0);
    const double c1 = thread_cpu();
    r.hull_cpu_s = c1 - c0;
    Coords s{}, t{};
    if (!g.nearest(sc.start.data(), s.data())) {
        r.status = PlanStatus::kStartOutOfReach;
    } else if (!g.nearest(sc.goal.data(), t.data())) {
        r.status = PlanStatus::kGoalOutOfReach;
    } else {
        r.search = nd_search(g, occ, s.data(), t.data(), sc.search);
        r.status = r.search.status;
        r.search_cpu_s = thread_cpu() - c1;
    }
    r.occupancy = occ.stats();
    // Half-spaces are built on a piece's first query, inside the search:
    // that time moves from the search to the hull building.
    r.hull_s += r.occupancy.build_s;
    r.hull_cpu_s += r.occupancy.build_cpu_s;
    r.search_cpu_s -= r.occupancy.build_cpu_s;
    r.occupancy_s = r.occupancy.exact_s;
    r.search_s = r.search.search_s - r.occupancy_s - r.occupancy.build_s;
    if (r.status == PlanStatus::kSolved) {
        r.cost_units = r.search.cost_units;
        r.cost = r.search.cost;
        const int n = g.dim;
        for (const Coords& c : r.search.nodes) r.path.push_back(g.values(c.data()));
        if (!same_point(r.path.front(), sc.start, n)) r.path.insert(r.path.begin(), sc.start);
        if (!same_point(r.path.back(), sc.goal, n)) r.path.push_back(sc.goal);
    }
    r.total_s = since(t0);
    return r;
}

}  // namespace nd
}  // namespace armsim
