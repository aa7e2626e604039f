// arm_plan: plan one scenario and write its waypoints.
//
//   build/bin/arm_plan SCENARIO.json [--out DIR] [--spacing DEG] [--planner P]
//                      [--method certified|thesis_method2] [--progress]
//
// Prints status, map and plan times, expanded nodes, path length and the
// waypoint count; on success writes DIR/waypoints.csv and DIR/waypoints.json
// (degrees; default DIR = runs/plan/<scenario name>).  Exit 0 only when
// solved: 1 = no path / collision / reach / timeout, 2 = bad input.
#include <sys/stat.h>

#include <cerrno>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <stdexcept>
#include <string>

#include "armsim/cli.hpp"
#include "armsim/planner.hpp"
#include "armsim/scenario.hpp"

namespace {
void mkdirs(const std::string& dir) {
    std::string cur;
    for (size_t i = 0; i <= dir.size(); ++i) {
        if (i == dir.size() || dir[i] == '/') {
            if (!cur.empty() && ::mkdir(cur.c_str(), 0755) != 0 && errno != EEXIST)
                throw std::runtime_error(cur + ": cannot create directory: " + std::strerror(errno));
        }
        if (i < dir.size()) cur += dir[i];
    }
}
}  // namespace

int main(int argc, char** argv) {
    namespace cli = armsim::cli;
    std::string file, out, planner, method, map_mode;
    double spacing = 0;
    bool progress = false;
    CLI::App app{"Plan one scenario and write its waypoints (degrees) to DIR/waypoints.csv and "
                 "DIR/waypoints.json.  Exit 0 only when solved: 1 = no path / collision / reach / "
                 "timeout, 2 = bad input.",
                 "arm_plan"};
    cli::setup(app);
    app.add_option("SCENARIO", file, "scenario file (JSON)")->required();
    app.add_option("--out", out, "output directory (default runs/plan/NAME)")->type_name("DIR");
    cli::number(app, "--spacing", &spacing, "map spacing (default: the scenario's)", "DEG",
                cli::within(0.1, 30, "a number in [0.1, 30] deg"));
    app.add_option("--planner", planner, "dijkstra, astar, bfs or bellman_ford (default: the scenario's)")
        ->type_name("P");
    app.add_option("--method", method, "certified or thesis_method2 (default: the scenario's)")->type_name("M");
    app.add_option("--map", map_mode, "lazy (certify the nodes the search reaches) or full (build the whole map first)")
        ->type_name("MODE");
    app.add_flag("--progress", progress, "print the map build's progress");
    cli::parse(app, argc, argv);
    try {
        armsim::Scenario sc = armsim::load_scenario(file);
        armsim::PlannerConfig cfg = armsim::planner_config(sc);
        if (spacing > 0) cfg.spacing_deg = spacing;
        if (!planner.empty() && !armsim::planner_from_string(planner, &cfg.planner)) {
            std::fprintf(stderr, "arm_plan: --planner: must be dijkstra, astar, bfs or bellman_ford, got \"%s\"\n",
                         planner.c_str());
            return 2;
        }
        if (method == "certified") cfg.method = armsim::MapMethod::kCertified;
        else if (method == "thesis_method2") cfg.method = armsim::MapMethod::kThesisMethod2;
        else if (!method.empty()) {
            std::fprintf(stderr, "arm_plan: --method: must be certified or thesis_method2, got \"%s\"\n", method.c_str());
            return 2;
        }
        if (map_mode == "lazy") cfg.lazy_map = true;
        else if (map_mode == "full") cfg.lazy_map = false;
        else if (!map_mode.empty()) {
            std::fprintf(stderr, "arm_plan: --map: must be lazy or full, got \"%s\"\n", map_mode.c_str());
            return 2;
        }
        cfg.progress = cfg.progress || progress;
        const armsim::Planner p(sc.planning_arm, sc.obstacles, cfg);
        const armsim::PlanResult r = p.plan(sc.start, sc.goal);
        const armsim::MapStats& ms = p.map_stats();
        std::printf("scenario:     %s\n", sc.name.c_str());
        std::printf("status:       %s%s%s\n", armsim::to_string(r.status), r.detail.empty() ? "" : " -- ", r.detail.c_str());
        if (cfg.lazy_map && cfg.method == armsim::MapMethod::kCertified)
            std::printf("map:          certified, lazy, %.3g deg, %zu nodes, %zu certified (%zu free) within the plan's %.1f ms\n",
                        cfg.spacing_deg, ms.nodes, r.certified_nodes, ms.free_nodes, r.plan_s * 1e3);
        else
            std::printf("map:          %s, %.3g deg, %zu nodes, %zu free, %.1f ms\n",
                        cfg.method == armsim::MapMethod::kCertified ? "certified" : "thesis_method2",
                        cfg.spacing_deg, ms.nodes, ms.free_nodes, ms.build_s * 1e3);
        std::printf("plan:         %s, %.1f ms, %llu expanded nodes\n", armsim::to_string(cfg.planner), r.plan_s * 1e3,
                    static_cast<unsigned long long>(r.expanded));
        if (r.status != armsim::PlanStatus::kSolved) return 1;
        std::printf("path length:  %.4f rad (grid path %.4f rad)\n", r.path_length_rad, r.grid_cost_rad);
        std::printf("waypoints:    %zu\n", r.waypoints.size());
        if (out.empty()) out = "runs/plan/" + sc.name;
        mkdirs(out);
        armsim::write_waypoints_csv(out + "/waypoints.csv", r.waypoints);
        armsim::write_waypoints_json(out + "/waypoints.json", sc.name, cfg, r);
        std::printf("written:      %s/waypoints.csv, %s/waypoints.json\n", out.c_str(), out.c_str());
        return 0;
    } catch (const std::exception& e) {
        std::fprintf(stderr, "arm_plan: %s\n", e.what());
        return 2;
    }
}
