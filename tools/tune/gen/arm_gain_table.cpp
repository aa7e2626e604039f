// arm_gain_table: the firmware's C gain table from a JSON schedule.
//
//   arm_gain_table SCHEDULE.json OUT.c
//
// The build runs it on docs/data/gain_table_tuned.json (the one committed
// source of the tuned table) to generate the C that libarmfw and the
// Cortex-M image compile; the writer is armtune/tuned_table.hpp, the same
// function arm_tune writes its --out file with.  Links no firmware code (the
// firmware library is built from its output).  Writes OUT.c atomically.
// Exit status: 0 written, 1 bad schedule or write error, 2 bad command line.
#include <cstdio>
#include <fstream>
#include <stdexcept>
#include <string>

#include "armsim/cli.hpp"
#include "armtune/tuned_table.hpp"

int main(int argc, char** argv) {
    std::string in, out;
    CLI::App app{"Write the firmware's C gain table (with its provenance header) from a JSON schedule "
                 "written by arm_tune.",
                 "arm_gain_table"};
    armsim::cli::setup(app);
    app.add_option("SCHEDULE", in, "the schedule (JSON)")->required();
    app.add_option("OUT", out, "the C source to write")->required();
    armsim::cli::parse(app, argc, argv);
    const std::string tmp = out + ".tmp";
    try {
        const std::string src = armsim::tuned_table_source(armsim::load_gain_schedule(in), in);
        {
            std::ofstream o(tmp, std::ios::trunc | std::ios::binary);
            if (!o) throw std::runtime_error(tmp + ": cannot open for writing");
            o << src;
            if (!o) throw std::runtime_error(tmp + ": write failed");
        }
        if (std::rename(tmp.c_str(), out.c_str()) != 0) throw std::runtime_error(out + ": cannot write");
    } catch (const std::exception& e) {
        std::remove(tmp.c_str());
        std::fprintf(stderr, "arm_gain_table: %s\n", e.what());
        return 1;
    }
    return 0;
}
