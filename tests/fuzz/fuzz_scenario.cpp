// Harness: the scenario loader (host_sim/src/planning/scenario.cpp, with the
// obstacle JSON of cspace/obstacle_io.cpp inside it) on arbitrary file bytes.
#include "armsim/scenario.hpp"
#include "fuzz/fuzz_loader.hpp"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
    armsil_fuzz::load_file(data, size, [](const std::string& p) { (void)armsim::load_scenario(p); });
    return 0;
}
