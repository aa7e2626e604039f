// Re-plan benchmark (issue 12): the mid-run re-plan scene of
// tests/sil/test_sil_scenarios (tests/sil/data/replan_sphere.json: a sphere
// appears 0.3 s into the run, where the tip will pass), at 2 deg.  The
// re-plan goes from the pose the SIL run measured when the sphere appeared
// (its second plan's start) to the goal, through the new set:
//   lazy   a new Planner on the lazy certified map + plan: only what the
//          search reaches is certified
//   full   a new Planner on the full certified map + plan (how every
//          re-plan went before the lazy map)
// interleaved in one run, each timed from the constructor to the plan,
// for the scenario's algorithm (Dijkstra) and A*.  Both must give the same
// status and grid cost (the lazy map is exact).  Prints a markdown table
// (docs/benchmarks.md).
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <memory>
#include <string>
#include <vector>

#include "armsim/kinematics.hpp"
#include "armsim/lidar.hpp"
#include "armsim/planner.hpp"
#include "armsim/scenario.hpp"
#include "armsim/sil_batch.hpp"
#include "armsim/sil_protocol.hpp"
#include "armsim/sil_scenario.hpp"

using namespace armsim;

namespace {
double ms_since(std::chrono::steady_clock::time_point t0) {
    return std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
}
double median(std::vector<double> v) {
    std::sort(v.begin(), v.end());
    return v.size() % 2 ? v[v.size() / 2] : 0.5 * (v[v.size() / 2 - 1] + v[v.size() / 2]);
}
// Lazy vs full re-plan from start1 through `after`.
int compare(const Scenario& sc, const ObstacleSet& after, const JointVec& start1, PlannerKind kind, int reps,
            const char* label, const Endpoint* goal_in = nullptr) {
    const Endpoint goal = goal_in ? *goal_in : sc.goal;
    PlannerConfig lazy = sc.planner;
    lazy.planner = kind;
    lazy.lazy_map = true;
    PlannerConfig full = lazy;
    full.lazy_map = false;
    std::vector<double> tl, tf;
    double cost_l = 0, cost_f = 0;
    size_t ev_l = 0, ev_f = 0;
    int bad = 0;
    PlanStatus st = PlanStatus::kSolved;
    for (int r = 0; r < reps; ++r) {
        for (int which = 0; which < 2; ++which) {
            const auto t0 = std::chrono::steady_clock::now();
            const Planner p(sc.planning_arm, after, which == 0 ? lazy : full);
            const PlanResult pr = p.plan(Endpoint::joints(start1), goal);
            (which == 0 ? tl : tf).push_back(ms_since(t0));
            (which == 0 ? cost_l : cost_f) = pr.grid_cost_rad;
            (which == 0 ? ev_l : ev_f) = p.map_stats().link3_evaluations;
            if (which == 0) st = pr.status;
            else if (pr.status != st) ++bad;
        }
    }
    if (cost_l != cost_f) ++bad;
    const double ml = median(tl), mf = median(tf);
    std::printf("| %s | %.1f | %.1f | %.2fx | %s %.6f / %.6f | %zu / %zu |\n", label, ml, mf, mf / ml,
                st == PlanStatus::kSolved ? "" : to_string(st), cost_l, cost_f, ev_l, ev_f);
    return bad;
}

}  // namespace

int main(int argc, char** argv) {
    const std::string file = argc > 1 ? argv[1] : "tests/sil/data/replan_sphere.json";
    const int reps = argc > 2 ? std::max(1, std::atoi(argv[2])) : 11;
    const Scenario sc = load_scenario(file);
    // The pose of the re-plan: what the SIL run measured when the sphere appeared.
    const sil::PreparedRun run = sil::prepare_sil_run(sc);
    sil::RunRecord rec;
    const sil::SilResult res = sil::run_sil_batch(run.setup, run.plan, sil::SilOptions{}, &rec);
    if (rec.plans.size() < 2 || run.setup.events.empty()) {
        std::fprintf(stderr, "bench_replan: %s: the SIL run made no re-plan (%s)\n", file.c_str(), res.status.c_str());
        return 1;
    }
    const JointVec start1 = rec.plans[1].start;
    ObstacleSet after = sc.obstacles;
    sil::append_obstacles(after, run.setup.events[0].add);

    std::printf("Re-plan after a new obstacle, %s at %g deg, from the pose measured at the event "
                "(%.1f, %.1f, %.1f) deg; median of %d, interleaved\n\n",
                sc.name.c_str(), sc.planner.spacing_deg, start1[0] * kDegPerRad, start1[1] * kDegPerRad,
                start1[2] * kDegPerRad, reps);
    std::printf("| algorithm | lazy (ms) | full map (ms) | full / lazy | grid cost rad lazy / full | "
                "link-3 tests lazy / full |\n|---|---|---|---|---|---|\n");
    int bad = 0;
    for (PlannerKind kind : {sc.planner.planner, PlannerKind::kAStar})
        bad += compare(sc, after, start1, kind, reps, to_string(kind));

    // Scenes where the first map has something to carry over: each ch8
    // scenario, a sphere (r 0.06 m) appearing on the first path's tip, at
    // one third of the way, re-planned (A*) from the pose a third of the way.
    std::printf("\nThe same on the ch8 scenes (%g deg, A*): a sphere r 0.06 m appears where the tip of the "
                "first path is one third of the way; re-plan from the first path's pose one sixth of the way\n\n",
                2.0);
    std::printf("| scene | lazy (ms) | full map (ms) | full / lazy | grid cost rad lazy / full | "
                "link-3 tests lazy / full |\n|---|---|---|---|---|---|\n");
    for (const char* n : {"ch8_1_one_sphere", "ch8_2_two_spheres", "ch8_3_four_spheres", "ch8_4_four_spheres_b",
                          "ch8_6_narrow_passage"}) {  // ch8_5 needs its own 0.25 deg margin, not 2 deg
        Scenario s8 = load_scenario(std::string("host_sim/scenarios/") + n + ".json");
        s8.planner.spacing_deg = 2.0;
        PlannerConfig c0 = s8.planner;
        c0.lazy_map = true;
        c0.planner = PlannerKind::kAStar;
        const Planner p0(s8.planning_arm, s8.obstacles, c0);
        const PlanResult r0 = p0.plan(s8.start, s8.goal);
        if (r0.status != PlanStatus::kSolved || r0.grid_path.size() < 6) continue;
        const JointVec q3 = r0.grid_path[r0.grid_path.size() / 3], q6 = r0.grid_path[r0.grid_path.size() / 6];
        const auto fk = forward_kinematics(s8.planning_arm, q3);
        ObstacleSet after8 = s8.obstacles;
        after8.spheres.push_back(Sphere{fk.pf, 0.06});
        bad += compare(s8, after8, q6, PlannerKind::kAStar, std::max(3, reps / 2), n,
                       &s8.goal);
    }
    // A LIDAR view: ch8_2's spheres as a point cloud (3 mm spacing), where a
    // certificate costs more per test.
    {
        Scenario s8 = load_scenario("host_sim/scenarios/ch8_2_two_spheres.json");
        s8.planner.spacing_deg = 2.0;
        ObstacleSet cloud;
        cloud.points = lidar_sample(s8.obstacles, 0.003, 1);
        PlannerConfig c0 = s8.planner;
        c0.lazy_map = true;
        c0.planner = PlannerKind::kAStar;
        const Planner p0(s8.planning_arm, cloud, c0);
        const PlanResult r0 = p0.plan(s8.start, s8.goal);
        if (r0.status == PlanStatus::kSolved && r0.grid_path.size() >= 6) {
            const JointVec q3 = r0.grid_path[r0.grid_path.size() / 3], q6 = r0.grid_path[r0.grid_path.size() / 6];
            ObstacleSet after8 = cloud;
            after8.spheres.push_back(Sphere{forward_kinematics(s8.planning_arm, q3).pf, 0.06});
            const std::string label = "ch8_2 as " + std::to_string(cloud.points.size()) + " LIDAR points";
            bad += compare(s8, after8, q6, PlannerKind::kAStar, std::max(3, reps / 2),
                           label.c_str(), &s8.goal);
        }
    }
    if (bad) std::fprintf(stderr, "bench_replan: %d run(s) unsolved or with different costs (lazy vs full)\n", bad);
    return bad ? 1 : 0;
}
