// The file loader harnesses' driver: the fuzz input written to a file, the
// loader called on its path as a program would call it.  The loaders'
// contract (scenario.hpp, plant_scenario.hpp, obstacle_io.hpp): every bad
// file is a std::runtime_error whose message starts with the file's path;
// any other exception, or a message that does not name the file, aborts.
#pragma once

#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <exception>
#include <stdexcept>
#include <string>

#include <unistd.h>

namespace armsil_fuzz {

// A private directory for the input file, made once per process.
inline const std::string& scratch_dir() {
    static const std::string dir = [] {
        char tmpl[] = "/tmp/armsil-fuzz-XXXXXX";
        if (mkdtemp(tmpl) == nullptr) {
            std::perror("mkdtemp");
            std::abort();
        }
        // Removed at exit, with the input file (plain C strings: the
        // handler runs after the static strings are destroyed).
        static char made[sizeof tmpl];
        std::memcpy(made, tmpl, sizeof tmpl);
        std::atexit([] {
            char file[sizeof made + sizeof "/input"];
            std::snprintf(file, sizeof file, "%s/input", made);
            std::remove(file);
            rmdir(made);
        });
        return std::string(tmpl);
    }();
    return dir;
}

template <class Load>
void load_file(const uint8_t* data, size_t size, Load load) {
    const std::string path = scratch_dir() + "/input";
    std::FILE* f = std::fopen(path.c_str(), "wb");
    if (f == nullptr || std::fwrite(data, 1, size, f) != size || std::fclose(f) != 0) {
        std::perror(path.c_str());
        std::abort();
    }
    // ARMSIL_FUZZ_VERBOSE=1: say what each input did (for writing seeds).
    static const bool verbose = std::getenv("ARMSIL_FUZZ_VERBOSE") != nullptr;
    try {
        load(path);
        if (verbose) std::fprintf(stderr, "fuzz: loaded\n");
    } catch (const std::runtime_error& e) {
        if (verbose) std::fprintf(stderr, "fuzz: refused: %s\n", e.what());
        if (std::strncmp(e.what(), path.c_str(), path.size()) != 0) {
            std::fprintf(stderr, "fuzz: the error does not name the file %s: %s\n", path.c_str(),
                         e.what());
            std::abort();
        }
    } catch (const std::exception& e) {
        std::fprintf(stderr, "fuzz: %s: not a std::runtime_error: %s\n", path.c_str(), e.what());
        std::abort();
    }
}

}  // namespace armsil_fuzz
