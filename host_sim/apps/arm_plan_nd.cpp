// arm_plan_nd: plan one n-D scenario (2..9 dimensions, convex-hull obstacles).
//
//   build/bin/arm_plan_nd SCENARIO.json [--out FILE] [--planner astar|dijkstra]
//                         [--occupancy auto|halfspace|lp] [--seed N] [--max-axes K]
//                         [--timeout S] [--times]
//
// Prints the status, grid, times and node counts.  --out writes the result
// as JSON: status, cost, path and counts (the same bytes for the same
// scenario and seed; --times adds the wall times, which are not).  Exit 0
// only when solved: 1 = no path / collision / out of reach / timeout, 2 =
// bad input ("FILE: FIELD: reason").  The --out file is written whatever
// the status (an unsolved plan has an empty path).  Format: docs/ndof.md.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <stdexcept>
#include <string>

#include <CLI/CLI.hpp>
#include <nlohmann/json.hpp>

#include "armsim/ndplan/plan.hpp"
#include "armsim/ndplan/scenario.hpp"

using namespace armsim;
using namespace armsim::nd;
using nlohmann::json;

namespace {

json values_json(const Values& v, int n) { return json(std::vector<double>(v.begin(), v.begin() + n)); }

json result_json(const NdScenario& sc, const NdPlanResult& r, bool times) {
    const int n = sc.grid.dim;
    json j;
    j["scenario"] = sc.name;
    j["status"] = to_string(r.status);
    j["dimension"] = n;
    j["planner"] = to_string(sc.search.planner);
    j["occupancy"] = to_string(r.method);
    j["nodes_per_axis"] = std::vector<int>(sc.grid.count.begin(), sc.grid.count.begin() + n);
    j["grid_nodes"] = sc.grid.total;
    j["directions"] = r.search.directions;
    j["growth"] = values_json(scenario_growth(sc), n);
    if (sc.generated) j["seed"] = sc.generator.seed;
    j["objects"] = sc.objects;
    j["pieces"] = sc.pieces.size();
    j["cost"] = r.cost;
    j["cost_units"] = r.cost_units;
    json path = json::array();
    for (const Values& p : r.path) path.push_back(values_json(p, n));
    j["path"] = path;
    j["counts"] = {{"settled", r.search.settled},
                   {"generated", r.search.generated},
                   {"occupancy_tests", r.search.reached},
                   {"blocked", r.search.blocked_nodes},
                   {"prefilter_passed", r.occupancy.candidates},
                   {"lp_solves", r.occupancy.lp_solves},
                   {"lp_failures", r.occupancy.lp_failures},
                   {"halfspaces", r.occupancy.halfspaces},
                   {"qhull_calls", r.occupancy.qhull.hulls},
                   {"peak_open", r.search.peak_open}};
    if (times)
        j["times_s"] = {{"hull", r.hull_s}, {"occupancy", r.occupancy_s}, {"search", r.search_s}, {"total", r.total_s}};
    return j;
}

}  // namespace

int main(int argc, char** argv) {
    CLI::App app{"Plan one n-D scenario (2..9 dimensions, convex-hull obstacles)", "arm_plan_nd"};
    std::string file, out, planner, occupancy;
    uint64_t seed = 0;
    int max_axes = 0;
    double timeout = 0;
    bool times = false;
    app.add_option("scenario", file, "scenario JSON file (docs/ndof.md)")->required();
    app.add_option("--out", out, "write the result as JSON to this file");
    app.add_option("--planner", planner, "search (default: the scenario's)")->check(CLI::IsMember({"astar", "dijkstra"}));
    app.add_option("--occupancy", occupancy, "exact occupancy test (default: the scenario's)")
        ->check(CLI::IsMember({"auto", "halfspace", "lp"}));
    CLI::Option* seed_opt = app.add_option("--seed", seed, "seed of the Table B-3 generator (replaces the scenario's)");
    app.add_option("--max-axes", max_axes, "steps change at most this many axes (1..dimension)")->check(CLI::Range(1, kMaxDim));
    app.add_option("--timeout", timeout, "search time limit, s (0 = none)")->check(CLI::Range(0.0, 1e9));
    app.add_flag("--times", times, "include the wall times in the --out JSON");
    try {
        app.parse(argc, argv);
    } catch (const CLI::CallForHelp& e) {
        return app.exit(e);
    } catch (const CLI::ParseError& e) {
        std::fprintf(stderr, "arm_plan_nd: %s\n", e.what());
        return 2;
    }
    try {
        NdScenario sc = load_nd_scenario(file, seed_opt->count() ? &seed : nullptr);
        if (!planner.empty()) planner_from_string(planner, &sc.search.planner);
        if (!occupancy.empty()) occupancy_from_string(occupancy, &sc.occupancy);
        if (max_axes > sc.grid.dim)
            throw std::runtime_error("--max-axes: must be in [1, " + std::to_string(sc.grid.dim) +
                                     "] (the scenario's dimension), got " + std::to_string(max_axes));
        if (max_axes > 0) sc.search.max_axes = max_axes;
        if (timeout > 0) sc.search.limits.timeout_s = timeout;
        const NdPlanResult r = plan_nd(sc);
        const int n = sc.grid.dim;
        std::printf("scenario:    %s\n", sc.name.c_str());
        std::printf("status:      %s\n", to_string(r.status));
        std::printf("grid:        %d-D, %d", n, sc.grid.count[0]);
        for (int a = 1; a < n; ++a) std::printf(" x %d", sc.grid.count[a]);
        std::printf(" nodes (%.3g), %zu steps per node\n", static_cast<double>(sc.grid.total), r.search.directions);
        std::printf("obstacles:   %d objects, %zu convex pieces, occupancy %s\n", sc.objects, sc.pieces.size(),
                    to_string(r.method));
        std::printf("times:       hull %.1f ms, occupancy %.1f ms, search %.1f ms, total %.1f ms\n", r.hull_s * 1e3,
                    r.occupancy_s * 1e3, r.search_s * 1e3, r.total_s * 1e3);
        std::printf("nodes:       %llu settled, %llu tested, %llu blocked\n",
                    static_cast<unsigned long long>(r.search.settled), static_cast<unsigned long long>(r.search.reached),
                    static_cast<unsigned long long>(r.search.blocked_nodes));
        if (r.status == PlanStatus::kSolved) {
            double straight = 0;
            for (int a = 0; a < n; ++a) {
                double d = std::fabs(sc.goal[a] - sc.start[a]);
                if (sc.grid.wrap[a]) d = std::min(d, sc.grid.count[a] * sc.grid.step[a] - d);  // the short way
                d *= sc.search.weights[a];
                straight += d * d;
            }
            std::printf("cost:        %.6f (straight line %.6f)\n", r.cost, std::sqrt(straight));
            std::printf("path:        %zu points\n", r.path.size());
        }
        if (!out.empty()) {
            std::ofstream f(out);
            if (!f) throw std::runtime_error(out + ": cannot write");
            f << result_json(sc, r, times).dump() << "\n";
            if (!f) throw std::runtime_error(out + ": write failed");
            std::printf("written:     %s\n", out.c_str());
        }
        return r.status == PlanStatus::kSolved ? 0 : 1;
    } catch (const std::exception& e) {
        std::fprintf(stderr, "arm_plan_nd: %s\n", e.what());
        return 2;
    }
}
