// arm_scenes: write seeded random sphere scenes as scenario files.
//
//   arm_scenes --out DIR [--first N] [--count N]
//
// Writes DIR/random_<seed>.json for seeds first .. first + count - 1
// (default 1 .. 20), armsim::random_sphere_scene (random_scene.hpp).  The
// files are plain scenarios: any build's arm_plan / arm_sil runs them
// (tools/bench/bench_tube.sh runs them with two builds side by side).
// Exit status 0, 2 on bad arguments, 1 if a file cannot be written.
#include <cstdio>
#include <cstdlib>
#include <exception>
#include <string>

#include "armsim/random_scene.hpp"
#include "armsim/sil_record.hpp"
#include "armsim/sil_scenario.hpp"

int main(int argc, char** argv) {
    std::string out;
    double first = 1, count = 20;
    for (int i = 1; i < argc; ++i) {
        const std::string a = argv[i];
        const char* v = i + 1 < argc ? argv[i + 1] : nullptr;
        if (a == "--out" && v) {
            out = v, ++i;
        } else if (a == "--first") {
            if (!armsim::sil::parse_cli_number("arm_scenes", a, v, 0, &first)) return 2;
            ++i;
        } else if (a == "--count") {
            if (!armsim::sil::parse_cli_number("arm_scenes", a, v, 1, &count)) return 2;
            ++i;
        } else {
            std::fprintf(stderr, "usage: arm_scenes --out DIR [--first N] [--count N]\n");
            return 2;
        }
    }
    if (out.empty()) {
        std::fprintf(stderr, "arm_scenes: --out is required\n");
        return 2;
    }
    try {
        armsim::sil::make_dirs(out);
        for (uint64_t s = static_cast<uint64_t>(first); s < static_cast<uint64_t>(first + count); ++s) {
            armsim::sil::write_file_atomic(out + "/random_" + std::to_string(s) + ".json",
                                           armsim::random_sphere_scene(s).dump(2) + "\n");
        }
    } catch (const std::exception& e) {
        std::fprintf(stderr, "arm_scenes: %s\n", e.what());
        return 1;
    }
    return 0;
}
