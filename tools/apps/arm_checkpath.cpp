// arm_checkpath: the project's independent collision check (armsim/collision_check.hpp)
// of a joint-space path against a scenario's real obstacles.
//
//   arm_checkpath SCENARIO.json PATH.json
//
// PATH.json: {"waypoints_deg": [[alpha, sigma, eta], ...]} (what
// docs/examples/plan_client.py writes, or arm_plan --json); the path is the
// scenario's start (joints) followed by those waypoints, straight joint-space
// segments between them (alpha the short way), checked at 0.1 deg steps with
// the scenario's link radius, self-collision and base column, against its
// ground truth (every shape, not the LIDAR view).  Prints one JSON line
// {"collision", "min_clearance_m", "waypoints"}.  Exit 0 when the path is
// clear, 1 when it collides, 2 on bad input (the message names the file and
// field).
#include <cstdio>
#include <exception>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "armsim/cli.hpp"
#include "armsim/collision_check.hpp"
#include "armsim/json_check.hpp"
#include "armsim/sil_scenario.hpp"

int main(int argc, char** argv) {
    namespace cli = armsim::cli;
    std::string scenario, path_file;
    CLI::App app{"The independent collision check of a joint-space path (PATH.json: {\"waypoints_deg\": "
                 "[[a, s, e], ...]}) from the scenario's start against its real obstacles.  Exit 0 clear, "
                 "1 collision, 2 bad input.",
                 "arm_checkpath"};
    cli::setup(app);
    app.add_option("SCENARIO", scenario, "scenario file (JSON)")->required();
    app.add_option("PATH", path_file, "path file (JSON)")->required();
    cli::parse(app, argc, argv);
    try {
        const armsim::Scenario sc = armsim::load_scenario(scenario);
        const armsim::sil::SilSetup setup = armsim::sil::sil_setup_from_scenario(sc);
        const nlohmann::json doc = armsim::jsonck::parse_file(path_file);
        if (!doc.is_object() || !doc.contains("waypoints_deg") || !doc["waypoints_deg"].is_array())
            throw std::runtime_error(path_file + ": waypoints_deg: expected an array of [a, s, e] in degrees");
        std::vector<armsim::JointVec> path = {setup.start};
        const auto& w = doc["waypoints_deg"];
        for (size_t i = 0; i < w.size(); ++i) {
            const std::string where = path_file + ": waypoints_deg[" + std::to_string(i) + "]";
            if (!w[i].is_array() || w[i].size() != 3) throw std::runtime_error(where + ": expected [a, s, e]");
            armsim::JointVec q;
            for (int j = 0; j < 3; ++j) {
                if (!w[i][static_cast<size_t>(j)].is_number())
                    throw std::runtime_error(where + "[" + std::to_string(j) + "]: expected a number");
                q[j] = w[i][static_cast<size_t>(j)].get<double>() * armsim::kRadPerDeg;
            }
            if (!q.allFinite()) throw std::runtime_error(where + ": not finite");
            path.push_back(q);
        }
        const armsim::PathCheck pc = armsim::check_joint_path(setup.arm, setup.truth_obstacles, path,
                                                              0.1 * armsim::kRadPerDeg, setup.check);
        std::printf("{\"collision\": %s, \"min_clearance_m\": %.6f, \"waypoints\": %zu}\n",
                    pc.collision ? "true" : "false", pc.min_clearance_m, path.size() - 1);
        return pc.collision ? 1 : 0;
    } catch (const std::exception& e) {
        std::fprintf(stderr, "arm_checkpath: %s\n", e.what());
        return 2;
    }
}
