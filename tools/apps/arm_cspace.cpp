// arm_cspace: rebuild the planner's C-space map for a run (or a scenario) and
// export it with the planned and executed joint-space paths, for the 3-D view
// (arm_render --cspace) and the projections (tools/report/plots.py).  The
// export format is documented in tools/render/cspace_scene.hpp.
//
// The map is the planner's own (armsim::Planner with the scenario's
// configuration), so the picture shows exactly what the path was planned on.
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "../render/run_data.hpp"
#include "armsim/cli.hpp"
#include "armsim/planner.hpp"
#include "armsim/scenario.hpp"

namespace fs = std::filesystem;
using armsim::JointVec;
using armsim::kDegPerRad;

namespace {

nlohmann::json deg3(const JointVec& q) {
    return {q[0] * kDegPerRad, q[1] * kDegPerRad, q[2] * kDegPerRad};
}

/** Write `bytes` to path atomically. */
void write_file(const std::string& path, const char* data, size_t n) {
    const std::string tmp = path + ".tmp";
    {
        std::ofstream f(tmp, std::ios::binary);
        if (!f) throw std::runtime_error(tmp + ": cannot open for writing");
        f.write(data, static_cast<std::streamsize>(n));
        if (!f) throw std::runtime_error(tmp + ": write failed");
    }
    fs::rename(tmp, path);
}

int run(const std::string& input, const std::string& out_dir, double spacing) {
    std::error_code ec;
    const bool is_run = fs::is_directory(input, ec);
    const std::string scen_path = is_run ? (fs::path(input) / "scenario.json").string() : input;
    if (!fs::exists(scen_path))
        throw std::runtime_error(scen_path + (is_run ? ": missing from the run directory" : ": no such file"));
    armsim::Scenario sc = armsim::load_scenario(scen_path);
    armsim::PlannerConfig cfg = armsim::planner_config(sc);
    if (spacing > 0) cfg.spacing_deg = spacing;

    std::vector<std::vector<JointVec>> plans;
    std::vector<JointVec> executed;
    if (is_run) {
        const fs::path d(input);
        if (fs::exists(d / "waypoints.csv")) plans = render::read_waypoints((d / "waypoints.csv").string());
        if (fs::exists(d / "trajectory.csv")) executed = render::read_trajectory((d / "trajectory.csv").string()).meas;
    }

    const auto t0 = std::chrono::steady_clock::now();
    const armsim::Planner planner(sc.planning_arm, sc.obstacles, cfg);
    const double build_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    std::optional<JointVec> start, goal;
    if (!is_run) {
        const armsim::PlanResult r = planner.plan(sc.start, sc.goal);
        if (r.status == armsim::PlanStatus::kSolved) plans.push_back(r.waypoints);
        start = r.start_q;
        goal = r.goal_q;
    } else {
        if (!plans.empty() && !plans.front().empty()) start = plans.front().front();
        if (!plans.empty() && !plans.back().empty()) goal = plans.back().back();
        // Nothing planned (no_path): mark the scenario's own endpoints if given as joints.
        if (!start && !sc.start.is_position) start = sc.start.q;
        if (!goal && !sc.goal.is_position) goal = sc.goal.q;
    }

    const armsim::CSpaceMap& map = planner.map();
    const armsim::JointGrid& g = map.grid();
    std::vector<uint8_t> occ(g.size());
    size_t blocked = 0;
    for (int ia = 0; ia < g.n[0]; ++ia)
        for (int is = 0; is < g.n[1]; ++is)
            for (int ie = 0; ie < g.n[2]; ++ie) {
                const bool b = !map.free(ia, is, ie);
                occ[g.index(ia, is, ie)] = b ? 1 : 0;
                blocked += b;
            }

    nlohmann::json j;
    j["scenario"] = sc.name;
    j["method"] = map.method() == armsim::MapMethod::kCertified ? "certified" : "thesis_method2";
    j["spacing_deg"] = g.spacing * kDegPerRad;
    j["lo_deg"] = deg3(g.lo);
    j["n"] = {g.n[0], g.n[1], g.n[2]};
    j["wrap_alpha"] = g.wrap_alpha;
    j["occupancy"] = "cspace_blocked.u8";
    j["blocked_cells"] = blocked;
    j["build_s"] = build_s;
    j["plans_deg"] = nlohmann::json::array();
    for (const auto& p : plans) {
        nlohmann::json a = nlohmann::json::array();
        for (const auto& q : p) a.push_back(deg3(q));
        j["plans_deg"].push_back(a);
    }
    // The executed path thinned to at most 4000 samples (enough for a line).
    j["executed_deg"] = nlohmann::json::array();
    const size_t step = std::max<size_t>(1, executed.size() / 4000);
    for (size_t i = 0; i < executed.size(); i += step) j["executed_deg"].push_back(deg3(executed[i]));
    if (!executed.empty() && (executed.size() - 1) % step) j["executed_deg"].push_back(deg3(executed.back()));
    j["start_deg"] = start ? deg3(*start) : nlohmann::json(nullptr);
    j["goal_deg"] = goal ? deg3(*goal) : nlohmann::json(nullptr);

    fs::create_directories(out_dir);
    write_file((fs::path(out_dir) / "cspace_blocked.u8").string(), reinterpret_cast<const char*>(occ.data()),
               occ.size());
    const std::string text = j.dump() + "\n";
    write_file((fs::path(out_dir) / "cspace.json").string(), text.data(), text.size());
    std::printf("%s map, %g deg cells, %d x %d x %d, %.1f %% blocked, built in %.2f s\n",
                j["method"].get<std::string>().c_str(), g.spacing * kDegPerRad, g.n[0], g.n[1], g.n[2],
                100.0 * static_cast<double>(blocked) / static_cast<double>(g.size()), build_s);
    return 0;
}

}  // namespace

int main(int argc, char** argv) {
    namespace cli = armsim::cli;
    std::string input, out;
    double spacing = 0;
    CLI::App app{"Rebuild the planner's C-space map for a run or a scenario and export it with the planned "
                 "and executed paths: writes DIR/cspace.json and DIR/cspace_blocked.u8 (see "
                 "tools/render/cspace_scene.hpp) and prints one line describing the map.",
                 "arm_cspace"};
    cli::setup(app);
    app.add_option("INPUT", input,
                   "a run directory (scenario.json, and waypoints.csv / trajectory.csv for the paths) or a "
                   "scenario .json file (then the path is planned here)")
        ->required();
    app.add_option("-o,--out", out, "output directory")->type_name("DIR")->required();
    cli::number(app, "--spacing", &spacing, "build the map at this spacing instead of the scenario's", "DEG",
                cli::above(0, "degrees > 0"));
    cli::parse(app, argc, argv);
    try {
        return run(input, out, spacing);
    } catch (const std::exception& e) {
        std::cerr << "arm_cspace: " << e.what() << "\n";
        return 1;
    }
}
