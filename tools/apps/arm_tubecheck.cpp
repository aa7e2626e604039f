// arm_tubecheck: the tube check of a run directory from its CSV files, for
// runs of any build (e.g. a build without tube-following, to compare).
//
//   arm_tubecheck RUN_DIR --tube DEG
//
// Reads RUN_DIR/trajectory.csv (the measured angles) and waypoints.csv (one
// plan; the first waypoint is the pose it was planned from) and prints one
// JSON line: {"ticks", "tube_deg", "max_path_deviation_deg": [a, s, e],
// "tube_max_ratio", "tube_breaches"}, with armsim::sil::nearest_in_tube_norm
// (the check arm_sil runs on the true angles).  The measured angles differ
// from the true ones by the encoder's half count.  Exit 0, 2 on bad input
// (the message names the file and line).
#include <cstdio>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>
#include <vector>

#include "armsim/cli.hpp"
#include "armsim/sil_check.hpp"
#include "armsim/sil_scenario.hpp"

namespace {

using armsim::JointVec;

// The numeric columns `names` of a CSV file, one row each.
std::vector<JointVec> read_columns(const std::string& path, const char* const names[3]) {
    std::ifstream f(path);
    if (!f) throw std::runtime_error(path + ": cannot open");
    std::string line;
    if (!std::getline(f, line)) throw std::runtime_error(path + ": empty");
    std::vector<std::string> header;
    std::stringstream hs(line);
    for (std::string c; std::getline(hs, c, ',');) header.push_back(c);
    int col[3] = {-1, -1, -1};
    for (int j = 0; j < 3; ++j) {
        for (size_t i = 0; i < header.size(); ++i)
            if (header[i] == names[j]) col[j] = static_cast<int>(i);
        if (col[j] < 0) throw std::runtime_error(path + ": no column " + names[j]);
        if (header[0] == "plan_id") throw std::runtime_error(path + ": a re-planned run (one plan only)");
    }
    std::vector<JointVec> rows;
    for (int n = 2; std::getline(f, line); ++n) {
        std::vector<std::string> cells;
        std::stringstream ss(line);
        for (std::string c; std::getline(ss, c, ',');) cells.push_back(c);
        JointVec q;
        for (int j = 0; j < 3; ++j) {
            char* end = nullptr;
            const std::string& c = cells.at(static_cast<size_t>(col[j]));
            q[j] = std::strtod(c.c_str(), &end) * armsim::kRadPerDeg;
            if (end == c.c_str()) throw std::runtime_error(path + ":" + std::to_string(n) + ": not a number: " + c);
        }
        rows.push_back(q);
    }
    return rows;
}

}  // namespace

int main(int argc, char** argv) {
    double tube_deg = 0;
    std::string dir;
    CLI::App app{"The tube check of a run directory from its CSV files (trajectory.csv, waypoints.csv); "
                 "prints one JSON line.  Exit 0, 2 on bad input.",
                 "arm_tubecheck"};
    armsim::cli::setup(app);
    app.add_option("RUN_DIR", dir, "run directory")->required();
    armsim::cli::number(app, "--tube", &tube_deg, "tube half-width (deg)", "DEG", armsim::cli::above(0, "degrees > 0"))
        ->required();
    armsim::cli::parse(app, argc, argv);
    try {
        static const char* const kMeas[3] = {"meas_alpha_deg", "meas_sigma_deg", "meas_eta_deg"};
        static const char* const kWp[3] = {"alpha_deg", "sigma_deg", "eta_deg"};
        const std::vector<JointVec> q = read_columns(dir + "/trajectory.csv", kMeas);
        const std::vector<JointVec> poly = read_columns(dir + "/waypoints.csv", kWp);
        if (poly.empty()) throw std::runtime_error(dir + "/waypoints.csv: no waypoint");
        const JointVec tube = JointVec::Constant(tube_deg * armsim::kRadPerDeg);
        JointVec max_dev = JointVec::Zero();
        double max_ratio = 0;
        long breaches = 0;
        for (const JointVec& p : q) {
            const armsim::sil::TubePoint tp = armsim::sil::nearest_in_tube_norm(p, poly, tube);
            max_dev = max_dev.cwiseMax(tp.dev.cwiseAbs());
            max_ratio = std::max(max_ratio, tp.ratio);
            breaches += tp.ratio > 1.0;
        }
        nlohmann::ordered_json j;
        j["ticks"] = q.size();
        j["tube_deg"] = tube_deg;
        j["max_path_deviation_deg"] = {max_dev[0] * armsim::kDegPerRad, max_dev[1] * armsim::kDegPerRad,
                                       max_dev[2] * armsim::kDegPerRad};
        j["tube_max_ratio"] = max_ratio;
        j["tube_breaches"] = breaches;
        std::printf("%s\n", j.dump().c_str());
    } catch (const std::exception& e) {
        std::fprintf(stderr, "arm_tubecheck: %s\n", e.what());
        return 2;
    }
    return 0;
}
