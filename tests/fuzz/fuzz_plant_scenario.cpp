// Harness: the open-loop plant scenario loader (host_sim/src/plant/
// plant_scenario.cpp, arm_plant_sim's input) on arbitrary file bytes.
#include "armsim/plant_scenario.hpp"
#include "fuzz/fuzz_loader.hpp"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
    armsil_fuzz::load_file(data, size, [](const std::string& p) { (void)armsim::load_plant_scenario(p); });
    return 0;
}
