// Harness: the Wavefront OBJ loader (host_sim/src/cspace/obstacle_io.cpp,
// load_obj) on arbitrary file bytes.
#include "armsim/obstacle_io.hpp"
#include "fuzz/fuzz_loader.hpp"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
    armsil_fuzz::load_file(data, size, [](const std::string& p) { (void)armsim::load_obj(p); });
    return 0;
}
