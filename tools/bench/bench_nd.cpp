// bench_nd: the thesis's Appendix-B experiment (Table B-3) with the n-D
// planner, 2..9 dimensions, seeded runs per dimension.
//
//   build/bench/bench_nd [--runs 10] [--min-dim 2] [--max-dim 9] [--step 1]
//                        [--json FILE] [--no-facets]
//
// Table B-3: 100 objects, each the hull of 100 random points spread 3 per
// axis, in a range of 100 per axis.  Start at the lower corner, goal at the
// upper corner, grid step `--step` (101 nodes per axis at 1), margin 0.
// Every plan runs in a child process so that its peak memory (max RSS of
// the child less the parent's resident size when it forked) and CPU time
// are its own.  Configurations, all on the same seeded scenarios:
//   astar     A*, occupancy "auto" (the main table);
//   dijkstra  Dijkstra, the thesis's search, until a run settles
//             --dijkstra-cap nodes (then the higher dimensions are skipped);
//   astar/halfspace vs astar/lp (2..5 D) and dijkstra/halfspace vs
//   dijkstra/lp (2..3 D): the two exact occupancy tests side by side.
// Then the n-D planner in 3-D against the 3-DoF grid search
// (graph_search.hpp) on the same occupancy (the 3-D Table B-3 scenes
// rasterised into a CSpaceMap), Dijkstra and A*, CPU time and costs.
// Then Qhull on single Table B-3 objects: facets of the hull of 100 points
// (2..9 D; fewer objects sampled in 8 and 9 D) and half-spaces of the grown
// hull (2..6 D).  Prints markdown tables (docs/ndof.md) and, with --json,
// writes every record for tools/bench/plot_nd.py.
#include <sys/resource.h>
#include <sys/wait.h>
#include <time.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <map>
#include <string>
#include <vector>

#include <CLI/CLI.hpp>
#include <nlohmann/json.hpp>

#include "armsim/cspace_map.hpp"
#include "armsim/graph_search.hpp"
#include "armsim/ndplan/hull.hpp"
#include "armsim/ndplan/plan.hpp"
#include "armsim/ndplan/scenario.hpp"

using namespace armsim;
using namespace armsim::nd;
using nlohmann::json;

namespace {

// One plan's numbers, passed from the child through a pipe.
struct Record {
    int dim = 0, run = 0, status = 0, method = 0, planner = 0;
    double hull_s = 0, occupancy_s = 0, search_s = 0, total_s = 0, hull_cpu_s = 0, search_cpu_s = 0;
    double cost = 0, straight = 0;
    uint64_t settled = 0, generated = 0, reached = 0, blocked = 0, candidates = 0, lp_solves = 0, halfspaces = 0,
             qhull_calls = 0, state_bytes = 0;
    // Filled in by the parent.
    double peak_mb = 0, child_cpu_s = 0;
};

// A facet measurement, likewise.
struct FacetRecord {
    int dim = 0, hulls = 0;
    double seconds = 0;
    uint64_t facets = 0, facets_max = 0;
    double peak_mb = 0;
};

double resident_mb() {
    long pages = 0, res = 0;
    FILE* f = std::fopen("/proc/self/statm", "r");
    if (f) {
        if (std::fscanf(f, "%ld %ld", &pages, &res) != 2) res = 0;
        std::fclose(f);
    }
    return res * static_cast<double>(sysconf(_SC_PAGESIZE)) / 1048576.0;
}

// Run fn(&out) in a child; the parent gets out, the child's peak resident
// memory above what it had when it started (its copy of the parent's pages
// and the libraries), and its CPU time.
template <class T, class F>
bool in_child(F fn, T* out, double* peak_mb, double* cpu_s) {
    struct Reply {
        T value;
        double peak_mb;
    };
    int fd[2];
    if (pipe(fd) != 0) return false;
    std::fflush(stdout);
    const pid_t pid = fork();
    if (pid < 0) return false;
    if (pid == 0) {
        close(fd[0]);
        const double base = resident_mb();
        Reply r{};
        fn(&r.value);
        rusage ru{};
        getrusage(RUSAGE_SELF, &ru);
        r.peak_mb = ru.ru_maxrss / 1024.0 - base;
        const ssize_t w = write(fd[1], &r, sizeof r);
        _exit(w == static_cast<ssize_t>(sizeof r) ? 0 : 1);
    }
    close(fd[1]);
    Reply r{};
    const ssize_t got = read(fd[0], &r, sizeof r);
    close(fd[0]);
    int st = 0;
    rusage ru{};
    wait4(pid, &st, 0, &ru);
    *out = r.value;
    *peak_mb = r.peak_mb;
    *cpu_s = ru.ru_utime.tv_sec + ru.ru_stime.tv_sec + 1e-6 * (ru.ru_utime.tv_usec + ru.ru_stime.tv_usec);
    return got == static_cast<ssize_t>(sizeof r) && WIFEXITED(st) && WEXITSTATUS(st) == 0;
}

NdScenario table_b3(int dim, double step, uint64_t seed, PlannerKind planner, OccupancyMethod occ, uint64_t cap) {
    json j = {{"dimension", dim},
              {"lo", 0},
              {"hi", 100},
              {"step", step},
              {"start", std::vector<double>(dim, 0.0)},
              {"goal", std::vector<double>(dim, 100.0)},
              {"generator", {{"objects", 100}, {"points", 100}, {"spread", 3}, {"seed", seed}}}};
    NdScenario sc = nd_scenario_from_json(j, "table_b3");
    sc.search.planner = planner;
    sc.occupancy = occ;
    sc.search.limits.max_expansions = cap;
    return sc;
}

Record plan_record(const NdScenario& sc, int run) {
    const NdPlanResult r = plan_nd(sc);
    Record x;
    x.dim = sc.grid.dim;
    x.run = run;
    x.status = static_cast<int>(r.status);
    x.method = static_cast<int>(r.method);
    x.planner = static_cast<int>(sc.search.planner);
    x.hull_s = r.hull_s;
    x.occupancy_s = r.occupancy_s;
    x.search_s = r.search_s;
    x.total_s = r.total_s;
    x.hull_cpu_s = r.hull_cpu_s;
    x.search_cpu_s = r.search_cpu_s;
    x.cost = r.cost;
    x.straight = 100 * std::sqrt(static_cast<double>(sc.grid.dim));
    x.settled = r.search.settled;
    x.generated = r.search.generated;
    x.reached = r.search.reached;
    x.blocked = r.search.blocked_nodes;
    x.candidates = r.occupancy.candidates;
    x.lp_solves = r.occupancy.lp_solves;
    x.halfspaces = r.occupancy.halfspaces;
    x.qhull_calls = r.occupancy.qhull.hulls;
    x.state_bytes = r.search.state_bytes;
    return x;
}

double thread_cpu_s() {
    timespec t{};
    clock_gettime(CLOCK_THREAD_CPUTIME_ID, &t);
    return t.tv_sec + 1e-9 * t.tv_nsec;
}

// The 3-D map as an occupancy for the n-D search.
class MapOccupancy : public NdOccupancy {
public:
    explicit MapOccupancy(const CSpaceMap& m) : m_(m) {}
    bool blocked(const int* c) override { return !m_.free(c[0], c[1], c[2]); }

private:
    const CSpaceMap& m_;
};

struct Stat {
    double sum = 0, max = 0;
    int n = 0;
    void add(double v) {
        sum += v;
        max = n ? std::max(max, v) : v;
        ++n;
    }
    double mean() const { return n ? sum / n : 0; }
};

json record_json(const std::string& config, const Record& r) {
    return {{"config", config},
            {"dim", r.dim},
            {"run", r.run},
            {"seed", r.run + 1},
            {"status", to_string(static_cast<PlanStatus>(r.status))},
            {"occupancy", to_string(static_cast<OccupancyMethod>(r.method))},
            {"hull_s", r.hull_s},
            {"occupancy_s", r.occupancy_s},
            {"search_s", r.search_s},
            {"total_s", r.total_s},
            {"hull_cpu_s", r.hull_cpu_s},
            {"search_cpu_s", r.search_cpu_s},
            {"child_cpu_s", r.child_cpu_s},
            {"peak_mb", r.peak_mb},
            {"cost", r.cost},
            {"straight", r.straight},
            {"settled", r.settled},
            {"generated", r.generated},
            {"occupancy_tests", r.reached},
            {"blocked", r.blocked},
            {"prefilter_passed", r.candidates},
            {"lp_solves", r.lp_solves},
            {"halfspaces", r.halfspaces},
            {"qhull_calls", r.qhull_calls},
            {"state_bytes", r.state_bytes}};
}

}  // namespace

int main(int argc, char** argv) {
    CLI::App app{"Thesis Appendix B (Table B-3) with the n-D planner", "bench_nd"};
    int runs = 10, min_dim = 2, max_dim = 9;
    double step = 1;
    uint64_t dijkstra_cap = 1200000;  // above 101^3: a 3-D run always finishes
    std::string json_out;
    bool no_facets = false;
    app.add_option("--runs", runs, "seeded runs per dimension (seeds 1..runs)")->check(CLI::Range(1, 1000));
    app.add_option("--min-dim", min_dim)->check(CLI::Range(kMinDim, kMaxDim));
    app.add_option("--max-dim", max_dim)->check(CLI::Range(kMinDim, kMaxDim));
    app.add_option("--step", step, "grid step (m)")->check(CLI::Range(0.1, 50.0));
    app.add_option("--dijkstra-cap", dijkstra_cap, "settled nodes after which a Dijkstra run stops (timeout)");
    app.add_option("--json", json_out, "write every record to this file");
    app.add_flag("--no-facets", no_facets, "skip the Qhull facet measurement");
    CLI11_PARSE(app, argc, argv);

    json doc;
    doc["parameters"] = {{"objects", 100}, {"points", 100}, {"spread", 3}, {"range", 100}, {"step", step},
                         {"nodes_per_axis", static_cast<int>(std::floor(100 / step + 1e-9)) + 1},
                         {"runs", runs}, {"dijkstra_cap", dijkstra_cap}, {"margin", 0}};
    json records = json::array();
    std::map<std::string, std::map<int, std::vector<Record>>> all;
    const auto t_start = std::chrono::steady_clock::now();

    auto run_config = [&](const std::string& name, int dim, PlannerKind pk, OccupancyMethod om, uint64_t cap) {
        bool capped = false;
        for (int i = 0; i < runs; ++i) {
            const NdScenario sc = table_b3(dim, step, static_cast<uint64_t>(i + 1), pk, om, cap);
            Record r;
            double peak = 0, cpu = 0;
            if (!in_child([&](Record* out) { *out = plan_record(sc, i); }, &r, &peak, &cpu)) {
                std::fprintf(stderr, "bench_nd: %s %d-D run %d: child failed\n", name.c_str(), dim, i);
                std::exit(1);
            }
            r.peak_mb = peak;
            r.child_cpu_s = cpu;
            all[name][dim].push_back(r);
            records.push_back(record_json(name, r));
            if (r.status == static_cast<int>(PlanStatus::kTimeout)) {
                capped = true;
                break;  // the cap is deterministic: the other seeds would hit it too
            }
        }
        return capped;
    };

    bool dijkstra_on = true;
    for (int dim = min_dim; dim <= max_dim; ++dim) {
        std::fprintf(stderr, "bench_nd: %d-D ...\n", dim);
        run_config("astar", dim, PlannerKind::kAStar, OccupancyMethod::kAuto, 0);
        if (dijkstra_on && run_config("dijkstra", dim, PlannerKind::kDijkstra, OccupancyMethod::kAuto, dijkstra_cap))
            dijkstra_on = false;
        if (dim <= 5) {
            run_config("astar/halfspace", dim, PlannerKind::kAStar, OccupancyMethod::kHalfspace, 0);
            run_config("astar/lp", dim, PlannerKind::kAStar, OccupancyMethod::kLp, 0);
        }
        if (dim <= 3) {
            run_config("dijkstra/halfspace", dim, PlannerKind::kDijkstra, OccupancyMethod::kHalfspace, dijkstra_cap);
            run_config("dijkstra/lp", dim, PlannerKind::kDijkstra, OccupancyMethod::kLp, dijkstra_cap);
        }
    }

    const int nodes = static_cast<int>(std::floor(100 / step + 1e-9)) + 1;
    std::printf("Table B-3, %d seeded runs per dimension, step %g (%d nodes per axis), corner to corner, margin 0.\n",
                runs, step, nodes);
    std::printf("Wall times in ms (machine shared: the CPU column is the plan process's own time).\n\n");
    const auto summary = [&](const std::string& name) {
        std::printf("### %s\n\n", name.c_str());
        std::printf("| D | runs | status | occupancy | hull mean / max | occupancy mean / max | search mean / max | "
                    "total mean / max | CPU mean / max | settled mean / max | tested mean | blocked mean | "
                    "peak MB mean / max | cost / straight |\n");
        std::printf("|---|---|---|---|---|---|---|---|---|---|---|---|---|---|\n");
        for (auto& [dim, rs] : all[name]) {
            Stat hull, occ, search, total, cpu, settled, tested, blocked, peak, ratio;
            std::map<std::string, int> statuses;
            for (const Record& r : rs) {
                hull.add(r.hull_s * 1e3);
                occ.add(r.occupancy_s * 1e3);
                search.add(r.search_s * 1e3);
                total.add(r.total_s * 1e3);
                cpu.add(r.child_cpu_s * 1e3);
                settled.add(static_cast<double>(r.settled));
                tested.add(static_cast<double>(r.reached));
                blocked.add(static_cast<double>(r.blocked));
                peak.add(r.peak_mb);
                if (r.status == static_cast<int>(PlanStatus::kSolved)) ratio.add(r.cost / r.straight);
                ++statuses[to_string(static_cast<PlanStatus>(r.status))];
            }
            std::string st;
            for (auto& [s, c] : statuses) st += (st.empty() ? "" : ", ") + std::to_string(c) + " " + s;
            char detour[64] = "-";
            if (ratio.n) std::snprintf(detour, sizeof detour, "%.4f (max %.4f)", ratio.mean(), ratio.max);
            std::printf("| %d | %zu | %s | %s | %.2f / %.2f | %.2f / %.2f | %.2f / %.2f | %.2f / %.2f | %.1f / %.1f | "
                        "%.0f / %.0f | %.0f | %.1f | %.1f / %.1f | %s |\n",
                        dim, rs.size(), st.c_str(), to_string(static_cast<OccupancyMethod>(rs[0].method)), hull.mean(),
                        hull.max, occ.mean(), occ.max, search.mean(), search.max, total.mean(), total.max, cpu.mean(),
                        cpu.max, settled.mean(), settled.max, tested.mean(), blocked.mean(), peak.mean(), peak.max,
                        detour);
        }
        std::printf("\n");
    };
    summary("astar");
    summary("dijkstra");
    if (dijkstra_on == false)
        std::printf("Dijkstra stopped at the first dimension where a run settled %llu nodes; higher ones not run.\n\n",
                    static_cast<unsigned long long>(dijkstra_cap));

    std::printf("### Exact occupancy test: half-spaces against LP, same scenarios (mean total ms, CPU ms)\n\n");
    std::printf("| search | D | halfspace total | halfspace CPU | lp total | lp CPU | CPU ratio hs / lp | same costs |\n");
    std::printf("|---|---|---|---|---|---|---|---|\n");
    for (const char* search : {"astar", "dijkstra"})
        for (int dim = min_dim; dim <= std::min(max_dim, 5); ++dim) {
            const auto& hs = all[std::string(search) + "/halfspace"][dim];
            const auto& lp = all[std::string(search) + "/lp"][dim];
            if (hs.empty() || lp.empty()) continue;
            Stat ht, hc, lt, lc;
            bool same = hs.size() == lp.size();
            for (size_t i = 0; i < hs.size() && same; ++i) {
                same = hs[i].status == lp[i].status && hs[i].cost == lp[i].cost && hs[i].settled == lp[i].settled;
            }
            for (const Record& r : hs) ht.add(r.total_s * 1e3), hc.add(r.child_cpu_s * 1e3);
            for (const Record& r : lp) lt.add(r.total_s * 1e3), lc.add(r.child_cpu_s * 1e3);
            std::printf("| %s | %d | %.2f | %.1f | %.2f | %.1f | %.2f | %s |\n", search, dim, ht.mean(), hc.mean(),
                        lt.mean(), lc.mean(), hc.mean() / lc.mean(), same ? "yes" : "NO");
            if (!same) {
                std::fprintf(stderr, "bench_nd: %s %d-D: half-space and LP occupancy gave different plans\n", search, dim);
                return 1;
            }
        }
    std::printf("\n");

    if (min_dim <= 3 && max_dim >= 3) {
        std::printf("### 3-D: this planner against the 3-DoF grid search, same occupancy (CPU ms)\n\n");
        std::printf("| seed | blocked nodes | search | 3-DoF search_grid | n-D nd_search | ratio n-D / 3-DoF | same cost |\n");
        std::printf("|---|---|---|---|---|---|---|\n");
        json cmp = json::array();
        for (int i = 0; i < std::min(runs, 3); ++i) {
            const NdScenario sc = table_b3(3, step, static_cast<uint64_t>(i + 1), PlannerKind::kDijkstra,
                                           OccupancyMethod::kHalfspace, 0);
            JointGrid jg;
            jg.spacing = step;
            jg.lo = JointVec(0, 0, 0);
            jg.n = {sc.grid.count[0], sc.grid.count[1], sc.grid.count[2]};
            jg.wrap_alpha = false;
            CSpaceMap map(jg, MapMethod::kCertified);
            HullOccupancy occ(sc.grid, sc.pieces, sc.margin.data(), OccupancyMethod::kHalfspace);
            size_t blocked = 0;
            for (int a = 0; a < jg.n[0]; ++a)
                for (int b = 0; b < jg.n[1]; ++b)
                    for (int c = 0; c < jg.n[2]; ++c) {
                        const int x[3] = {a, b, c};
                        const bool bl = occ.blocked(x);
                        map.set_free(a, b, c, !bl);
                        blocked += bl;
                    }
            const int s3[3] = {0, 0, 0}, t3[3] = {jg.n[0] - 1, jg.n[1] - 1, jg.n[2] - 1};
            for (PlannerKind k : {PlannerKind::kDijkstra, PlannerKind::kAStar}) {
                double c0 = thread_cpu_s();
                const SearchResult ref = search_grid(map, jg.index(0, 0, 0), jg.index(t3[0], t3[1], t3[2]), k,
                                                     JointVec(1, 1, 1), {});
                const double t_ref = thread_cpu_s() - c0;
                MapOccupancy mo(map);
                NdSearchOptions opt;
                opt.planner = k;
                c0 = thread_cpu_s();
                const NdSearchResult r = nd_search(sc.grid, mo, s3, t3, opt);
                const double t_nd = thread_cpu_s() - c0;
                const bool same = r.status == ref.status && r.cost_units == ref.cost_units;
                std::printf("| %d | %zu | %s | %.1f | %.1f | %.2f | %s |\n", i + 1, blocked, to_string(k), t_ref * 1e3,
                            t_nd * 1e3, t_nd / t_ref, same ? "yes" : "NO");
                cmp.push_back({{"seed", i + 1}, {"search", to_string(k)}, {"blocked", blocked},
                               {"cpu_s_3dof", t_ref}, {"cpu_s_nd", t_nd}, {"same_cost", same}});
                if (!same) {
                    std::fprintf(stderr, "bench_nd: 3-D cross-check: costs differ\n");
                    return 1;
                }
            }
        }
        doc["vs_3dof"] = cmp;
        std::printf("\n");
    }

    if (!no_facets) {
        std::printf("### Qhull on one Table B-3 object (100 points, spread 3)\n\n");
        std::printf("| D | objects | facets of the hull mean / max | s per hull | peak MB | grown half-spaces | s per grown hull |\n");
        std::printf("|---|---|---|---|---|---|---|\n");
        json facets = json::array();
        for (int dim = min_dim; dim <= max_dim; ++dim) {
            const int objects = dim <= 7 ? 10 : dim == 8 ? 4 : 2;
            const NdScenario sc = table_b3(dim, step, 1, PlannerKind::kAStar, OccupancyMethod::kLp, 0);
            FacetRecord plain, grown;
            double peak = 0, cpu = 0, gpeak = 0;
            in_child(
                [&](FacetRecord* out) {
                    out->dim = dim;
                    for (int o = 0; o < objects; ++o) {
                        QhullStats st;
                        hull_halfspaces(sc.pieces[o].points.data(), 100, dim, &st);
                        out->seconds += st.seconds;
                        out->facets += st.facets;
                        out->facets_max = std::max<uint64_t>(out->facets_max, st.facets);
                        ++out->hulls;
                    }
                },
                &plain, &peak, &cpu);
            if (dim <= 6)
                in_child(
                    [&](FacetRecord* out) {
                        const Values r = scenario_growth(sc);
                        for (int o = 0; o < objects; ++o) {
                            QhullStats st;
                            const auto t0 = std::chrono::steady_clock::now();
                            const HalfSpaces hs = grown_halfspaces(sc.pieces[o].points.data(), 100, dim, r.data(), &st);
                            out->seconds += std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
                            out->facets += hs.size();
                            ++out->hulls;
                        }
                    },
                    &grown, &gpeak, &cpu);
            const double mean = plain.hulls ? static_cast<double>(plain.facets) / plain.hulls : 0;
            char gh[32] = "-", gs[32] = "-";
            if (grown.hulls) {
                std::snprintf(gh, sizeof gh, "%.0f", static_cast<double>(grown.facets) / grown.hulls);
                std::snprintf(gs, sizeof gs, "%.4f", grown.seconds / grown.hulls);
            }
            std::printf("| %d | %d | %.0f / %llu | %.4f | %.1f | %s | %s |\n", dim, plain.hulls, mean,
                        static_cast<unsigned long long>(plain.facets_max), plain.hulls ? plain.seconds / plain.hulls : 0,
                        peak, gh, gs);
            facets.push_back({{"dim", dim},
                              {"objects", plain.hulls},
                              {"facets_mean", mean},
                              {"facets_max", plain.facets_max},
                              {"s_per_hull", plain.hulls ? plain.seconds / plain.hulls : 0},
                              {"peak_mb", peak},
                              {"grown_halfspaces_mean", grown.hulls ? static_cast<double>(grown.facets) / grown.hulls : 0},
                              {"s_per_grown_hull", grown.hulls ? grown.seconds / grown.hulls : 0}});
        }
        doc["facets"] = facets;
        std::printf("\n");
    }
    const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - t_start).count();
    std::printf("bench_nd: %.0f s wall in all\n", wall);
    doc["records"] = records;
    doc["wall_s"] = wall;
    if (!json_out.empty()) {
        std::ofstream f(json_out);
        f << doc.dump(1) << "\n";
        if (!f) {
            std::fprintf(stderr, "bench_nd: %s: write failed\n", json_out.c_str());
            return 1;
        }
        std::printf("written %s\n", json_out.c_str());
    }
    return 0;
}
