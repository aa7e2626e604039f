// Planner benchmark: for each chapter-8 scenario at 5, 2 and 1 deg, the
// certified map build, Dijkstra and A* on that map, expanded nodes and
// memory; then thesis method 2 on a 16,000-point obstacle for the thesis's
// own figure.  Prints a markdown table (docs/benchmarks.md, docs/planner.md).
//
// Wall times are the best of several runs (one at 1 deg); the machine is
// shared, so CPU time of the map build (both threads) is printed as well.
#include <sys/resource.h>
#include <time.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <string>
#include <vector>

#include "armsim/lidar.hpp"
#include "armsim/planner.hpp"
#include "armsim/scenario.hpp"

using namespace armsim;

namespace {
double cpu_s() {
    rusage u{};
    getrusage(RUSAGE_SELF, &u);
    return u.ru_utime.tv_sec + u.ru_stime.tv_sec + 1e-6 * (u.ru_utime.tv_usec + u.ru_stime.tv_usec);
}
double thread_cpu_s() {
    timespec t{};
    clock_gettime(CLOCK_THREAD_CPUTIME_ID, &t);
    return t.tv_sec + 1e-9 * t.tv_nsec;
}
double maxrss_mb() {
    rusage u{};
    getrusage(RUSAGE_SELF, &u);
    return u.ru_maxrss / 1024.0;
}
}  // namespace

int main() {
    const char* names[] = {"ch8_1_one_sphere",     "ch8_2_two_spheres", "ch8_3_four_spheres",
                           "ch8_4_four_spheres_b", "ch8_5_hole",        "ch8_6_narrow_passage"};
    std::printf("| scenario | grid | nodes | free | map ms (cpu) | Dijkstra ms (cpu) | Dijkstra expanded | A* ms (cpu) | "
                "A* expanded | status | waypoints | map + search MB | max RSS MB |\n");
    std::printf("|---|---|---|---|---|---|---|---|---|---|---|---|---|\n");
    for (const char* n : names) {
        const Scenario sc = load_scenario(std::string("host_sim/scenarios/") + n + ".json");
        for (double deg : {5.0, 2.0, 1.0}) {
            PlannerConfig cfg = planner_config(sc);
            cfg.spacing_deg = deg;
            const int reps = deg >= 5 ? 5 : (deg >= 2 ? 3 : 1);
            double best_map = 1e9, best_cpu = 1e9, best_d = 1e9, best_a = 1e9, cpu_d = 1e9, cpu_a = 1e9;
            size_t free_nodes = 0;
            PlanResult rd, ra;
            size_t nodes = 0, map_bytes = 0;
            for (int k = 0; k < reps; ++k) {
                const double c0 = cpu_s();
                const Planner p(sc.planning_arm, sc.obstacles, cfg);
                best_cpu = std::min(best_cpu, cpu_s() - c0);
                best_map = std::min(best_map, p.map_stats().build_s);
                nodes = p.map_stats().nodes;
                map_bytes = p.map_stats().bytes;
                free_nodes = p.map_stats().free_nodes;
                double t0 = thread_cpu_s();
                rd = p.plan(sc.start, sc.goal, PlannerKind::kDijkstra);
                cpu_d = std::min(cpu_d, thread_cpu_s() - t0);
                t0 = thread_cpu_s();
                ra = p.plan(sc.start, sc.goal, PlannerKind::kAStar);
                cpu_a = std::min(cpu_a, thread_cpu_s() - t0);
                best_d = std::min(best_d, rd.plan_s);
                best_a = std::min(best_a, ra.plan_s);
            }
            std::printf("| %s | %g deg | %zu | %zu | %.1f (%.1f) | %.1f (%.1f) | %llu | %.1f (%.1f) | %llu | %s | %zu | %.1f | %.0f |\n",
                        n, deg, nodes, free_nodes, best_map * 1e3, best_cpu * 1e3, best_d * 1e3, cpu_d * 1e3,
                        static_cast<unsigned long long>(rd.expanded), best_a * 1e3, cpu_a * 1e3,
                        static_cast<unsigned long long>(ra.expanded), to_string(rd.status), rd.waypoints.size(),
                        (map_bytes + rd.search_bytes) / 1048576.0, maxrss_mb());
            std::fflush(stdout);
        }
    }
    // Thesis ch. 6.1.2: method 2 took about 3 s for an obstacle of about
    // 16,000 points.  A sphere of r 0.3 m sampled at 9 mm has about that many.
    const Scenario sc = load_scenario("host_sim/scenarios/ch8_1_one_sphere.json");
    const std::vector<Vec3> pts = lidar_sample(sc.obstacles, 0.009, 1);
    for (double deg : {5.0, 2.0}) {
        MapOptions mo;
        mo.spacing_deg = deg;
        mo.clearance = sc.planner.clearance;
        MapStats st;
        (void)build_cspace_map_method2(sc.planning_arm, pts, mo, &st);
        std::printf("\nmethod 2 (thesis), %zu obstacle points, %g deg grid: %.1f ms (thesis: about 3 s in MATLAB)\n",
                    pts.size(), deg, st.build_s * 1e3);
    }
    return 0;
}
