// bench_sil_cpu: the single-process SIL's speed in simulated seconds per CPU
// second, with the reference plant and the long-step plant, on every shipped
// scenario with a plan (or the scenario files given).  One figure per run is
// the thread CPU time of the whole run_sil_batch call (tick loop and the
// independent checks, no files written; every plan is made in the first run
// and handed back to the later ones, so planning is not in the figure),
// best of --reps runs, the two integrators alternating.  The issue 13 target
// is >= 500x real time.  CPU time, not wall time: the machine is shared.
//
// Output: one line per scenario, then "total" (all scenarios' simulated time
// over their summed best CPU times), and a checksum of the runs' trajectories
// (the sum of every tick's true joint angles), so that two builds compared
// side by side (docs/benchmarks.md) can be seen to compute the same runs.
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <exception>
#include <string>
#include <vector>

#include "armsim/sil_batch.hpp"
#include "bench_util.hpp"

using namespace armsim;
using namespace armsim::sil;

namespace {

struct Best {
    double cpu_s = 1e30;
    double sim_s = 0.0;
    double checksum = 0.0;
};

// The plans of the first run, in the order asked for; a later run asking the
// same (start, obstacles) as the k-th query gets the k-th answer, anything
// else is planned afresh.
struct PlanMemo {
    struct Entry {
        ObstacleSet obs;
        JointVec q;
        PlanOutcome out;
    };
    PlanFn fresh;
    std::vector<Entry> seen;
    size_t next = 0;

    PlanFn fn() {
        return [this](const ObstacleSet& obs, const JointVec& q, const Endpoint& goal) {
            const size_t k = next++;
            if (k < seen.size() && seen[k].q == q && seen[k].obs == obs) return seen[k].out;
            PlanOutcome out = fresh(obs, q, goal);
            if (k == seen.size()) seen.push_back(Entry{obs, q, out});
            return out;
        };
    }
};

SilResult run_once(const PreparedRun& prep, PlanMemo* memo, Integrator in, Best* best) {
    SilSetup setup = prep.setup;
    setup.plant_integrator = in;
    RunRecord rec;
    memo->next = 0;
    const double c0 = bench::thread_cpu_seconds();
    const SilResult r = run_sil_batch(setup, memo->fn(), SilOptions{}, &rec);
    const double cpu = bench::thread_cpu_seconds() - c0;
    double sum = 0.0;
    for (const auto& t : rec.ticks) sum += t.q_true.sum();
    best->cpu_s = std::min(best->cpu_s, cpu);
    best->sim_s = r.sim_time_s;
    best->checksum = sum;
    return r;
}

}  // namespace

int main(int argc, char** argv) {
    int reps = 3;
    std::vector<std::string> files;
    for (int i = 1; i < argc; ++i) {
        if (std::strcmp(argv[i], "--reps") == 0 && i + 1 < argc) {
            reps = std::atoi(argv[++i]);
        } else {
            files.push_back(argv[i]);
        }
    }
    if (reps < 1) {
        std::fprintf(stderr, "bench_sil_cpu: --reps must be at least 1\n");
        return 2;
    }
    if (files.empty()) files = bench::shipped_scenarios();
    double load[3] = {0, 0, 0};
    if (getloadavg(load, 3) < 0) load[0] = -1;
    std::printf("bench_sil_cpu: single-process SIL, sim s per CPU s, best of %d (load average %.2f)\n", reps,
                load[0]);
    std::printf("%-22s %7s | %8s %8s | %s\n", "scenario", "sim_s", "fixed", "long", "checksum fixed / long");
    double sim = 0.0, cpu_fixed = 0.0, cpu_long = 0.0;
    for (const std::string& file : files) {
        Scenario sc;
        try {
            sc = load_scenario(file);
        } catch (const std::exception& e) {
            std::printf("%s: %s\n", file.c_str(), e.what());
            return 1;
        }
        const PreparedRun prep = prepare_sil_run(sc);
        PlanMemo memo_fixed{prep.plan, {}, 0}, memo_long{prep.plan, {}, 0};
        Best fixed, lng, warm;
        if (run_once(prep, &memo_fixed, Integrator::kFixed, &warm).status == "no_path") {
            std::printf("%-22s no path\n", sc.name.c_str());
            continue;
        }
        run_once(prep, &memo_long, Integrator::kLongStep, &warm);
        for (int rep = 0; rep < reps; ++rep) {
            run_once(prep, &memo_fixed, Integrator::kFixed, &fixed);
            run_once(prep, &memo_long, Integrator::kLongStep, &lng);
        }
        std::printf("%-22s %7.2f | %7.0fx %7.0fx | %.17g / %.17g\n", sc.name.c_str(), fixed.sim_s,
                    fixed.sim_s / fixed.cpu_s, lng.sim_s / lng.cpu_s, fixed.checksum, lng.checksum);
        std::fflush(stdout);
        sim += fixed.sim_s;
        cpu_fixed += fixed.cpu_s;
        cpu_long += lng.cpu_s;
    }
    std::printf("%-22s %7.2f | %7.0fx %7.0fx |\n", "total", sim, sim / cpu_fixed, sim / cpu_long);
    return 0;
}
