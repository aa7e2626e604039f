// arm_scenes: write seeded random sphere scenes as scenario files.
//
//   arm_scenes --out DIR [--first N] [--count N]
//
// Writes DIR/random_<seed>.json for seeds first .. first + count - 1
// (default 1 .. 20), armsim::random_scene(seed, 0) (random_scene.hpp;
// a seed whose start and goal cannot be drawn clear is skipped, with a note on stderr).  The
// files are plain scenarios: any build's arm_plan / arm_sil runs them
// (tools/bench/bench_tube.sh runs them with two builds side by side).
// Exit status 0, 2 on bad arguments, 1 if a file cannot be written.
#include <cstdio>
#include <exception>
#include <stdexcept>
#include <string>

#include "armsim/cli.hpp"
#include "armsim/random_scene.hpp"
#include "armsim/sil_record.hpp"

int main(int argc, char** argv) {
    std::string out;
    long long first = 1, count = 20;
    CLI::App app{"Write seeded random scenes (armsim::random_scene) as scenario files DIR/random_SEED.json.", "arm_scenes"};
    armsim::cli::setup(app);
    app.add_option("--out", out, "output directory")->type_name("DIR")->required();
    armsim::cli::integer(app, "--first", [&](long long x) { first = x; }, "first seed (default 1)", "N", 0);
    armsim::cli::integer(app, "--count", [&](long long x) { count = x; }, "number of seeds (default 20)", "N", 1,
                         1000000);
    armsim::cli::parse(app, argc, argv);
    try {
        armsim::sil::make_dirs(out);
        for (uint64_t s = static_cast<uint64_t>(first); s < static_cast<uint64_t>(first + count); ++s) {
            nlohmann::json doc;
            try {
                doc = armsim::random_scene(s, 0);
            } catch (const std::runtime_error& e) {
                std::fprintf(stderr, "arm_scenes: seed %llu skipped: %s\n", static_cast<unsigned long long>(s),
                             e.what());
                continue;
            }
            armsim::sil::write_file_atomic(out + "/random_" + std::to_string(s) + ".json", doc.dump(2) + "\n");
        }
    } catch (const std::exception& e) {
        std::fprintf(stderr, "arm_scenes: %s\n", e.what());
        return 1;
    }
    return 0;
}
