// arm_plant_sim: run an open-loop plant scenario (JSON) and write its CSV.
// Usage: arm_plant_sim SCENARIO.json [--out FILE.csv]
// Formats: docs/plant.md.  Exit status 0 ok, 1 bad input or diverged run
// (message on stderr, nothing written), 2 bad command line.
#include <cerrno>
#include <cstdio>
#include <cstring>
#include <exception>
#include <string>

#include <unistd.h>

#include "armsim/cli.hpp"
#include "armsim/plant_scenario.hpp"

namespace {

// All-or-nothing: write a temporary file beside the target and rename it
// over the target, so a failure never leaves a partial CSV behind.
bool write_atomically(const std::string& path, const std::string& data, std::string* err) {
    const std::string tmp = path + ".tmp." + std::to_string(getpid());
    std::FILE* f = std::fopen(tmp.c_str(), "wb");
    if (!f) {
        *err = path + ": cannot create " + tmp + ": " + std::strerror(errno);
        return false;
    }
    const bool ok = std::fwrite(data.data(), 1, data.size(), f) == data.size();
    const bool closed = std::fclose(f) == 0;
    if (!ok || !closed || std::rename(tmp.c_str(), path.c_str()) != 0) {
        *err = path + ": cannot write: " + std::strerror(errno);
        std::remove(tmp.c_str());
        return false;
    }
    return true;
}

}  // namespace

int main(int argc, char** argv) {
    namespace cli = armsim::cli;
    std::string in, out;
    CLI::App app{"Run an open-loop plant scenario (JSON) and write its CSV (formats: docs/plant.md).  "
                 "Exit 0 ok, 1 bad input or diverged run (message on stderr, nothing written), "
                 "2 bad command line.",
                 "arm_plant_sim"};
    cli::setup(app);
    app.add_option("SCENARIO", in, "plant scenario file (JSON)")->required();
    app.add_option("--out", out, "CSV to write (default: stdout)")->type_name("FILE.csv");
    cli::parse(app, argc, argv);
    std::string csv;
    try {
        const armsim::PlantScenario s = armsim::load_plant_scenario(in);
        armsim::run_plant_scenario(s, in, &csv);
    } catch (const std::exception& e) {
        std::fprintf(stderr, "arm_plant_sim: %s\n", e.what());
        return 1;
    }
    if (out.empty()) {
        if (std::fwrite(csv.data(), 1, csv.size(), stdout) != csv.size() || std::fflush(stdout) != 0) {
            std::fprintf(stderr, "arm_plant_sim: writing stdout: %s\n", std::strerror(errno));
            return 1;
        }
        return 0;
    }
    std::string err;
    if (!write_atomically(out, csv, &err)) {
        std::fprintf(stderr, "arm_plant_sim: %s\n", err.c_str());
        return 1;
    }
    return 0;
}
