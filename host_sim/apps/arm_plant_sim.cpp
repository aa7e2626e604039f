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

#include "armsim/plant_scenario.hpp"

namespace {

int usage(const char* argv0) {
    std::fprintf(stderr, "usage: %s SCENARIO.json [--out FILE.csv]\n", argv0);
    return 2;
}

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
    std::string in, out;
    for (int i = 1; i < argc; ++i) {
        const std::string a = argv[i];
        if (a == "--out" && i + 1 < argc) {
            out = argv[++i];
        } else if (a == "-h" || a == "--help") {
            usage(argv[0]);
            return 0;
        } else if (!a.empty() && a[0] == '-') {
            return usage(argv[0]);
        } else if (in.empty()) {
            in = a;
        } else {
            return usage(argv[0]);
        }
    }
    if (in.empty()) return usage(argv[0]);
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
