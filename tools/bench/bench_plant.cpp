// Real-time factor of armsim::Plant: simulated seconds per wall-clock second
// at a 0.1 ms RK4 substep, voltage-driven through the motor model, one core.
// Target (issue 3): >= 2000x real time for the default (rigid) model.
//
// The command changes every 1 ms tick (as from the firmware) and keeps all
// three joints moving, so the stick/slip bookkeeping and the motors are all
// exercised; a resting arm would be cheaper.
#include <chrono>
#include <cmath>
#include <cstdio>
#include <ctime>

#include "armsim/plant.hpp"

using namespace armsim;

namespace {

struct Result {
    double rtf_cpu;   // simulated s per s of this thread's CPU time
    double rtf_wall;  // simulated s per s of wall-clock time
    double ns_per_substep;  // CPU time
    double checksum;
};

double thread_cpu_seconds() {
    timespec ts;
    clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
    return ts.tv_sec + 1e-9 * ts.tv_nsec;
}

Result run(DynamicsModel model, bool friction, double sim_seconds) {
    ArmModel arm;
    PlantOptions opt;
    opt.model = model;
    opt.friction = friction;
    Plant plant(arm, opt);
    plant.reset(JointVec(0.0, 0.3, -0.5));
    const double tick = 1e-3;
    const long ticks = static_cast<long>(sim_seconds / tick);
    // Precomputed so the loop times the plant, not std::sin.
    static double wave[1000][3];
    for (int k = 0; k < 1000; ++k)
        for (int j = 0; j < 3; ++j) wave[k][j] = 30.0 * std::sin(2.0 * kPi * (k / 1000.0) * (j + 1));
    const auto t0 = std::chrono::steady_clock::now();
    const double c0 = thread_cpu_seconds();
    for (long k = 0; k < ticks; ++k) {
        const double* w = wave[k % 1000];
        plant.step_voltage(JointVec(w[0], w[1], w[2]), tick);
    }
    const double cpu = thread_cpu_seconds() - c0;
    const auto t1 = std::chrono::steady_clock::now();
    const double wall = std::chrono::duration<double>(t1 - t0).count();
    const double subs = static_cast<double>(plant.substeps());
    return {sim_seconds / cpu, sim_seconds / wall, cpu * 1e9 / subs,
            plant.state().q.sum() + plant.state().current.sum()};
}

}  // namespace

int main() {
    // Warm up caches and the CPU clock, then take the best of 5 runs of 60
    // simulated seconds (600,000 substeps each).  The machine is shared by
    // several jobs, so the headline figure uses this thread's CPU time (the
    // plant's own cost on one core); wall-clock time is printed beside it.
    (void)run(DynamicsModel::kRigid, true, 5.0);
    struct Case {
        const char* name;
        DynamicsModel model;
        bool friction;
    } cases[] = {
        {"rigid, friction on (default)", DynamicsModel::kRigid, true},
        {"rigid, friction off", DynamicsModel::kRigid, false},
        {"thesis_signfix, friction on", DynamicsModel::kThesisSignFix, true},
    };
    for (const Case& c : cases) {
        Result best{0, 0, 0, 0};
        for (int r = 0; r < 5; ++r) {
            const Result x = run(c.model, c.friction, 60.0);
            if (x.rtf_cpu > best.rtf_cpu) best = x;
        }
        std::printf("plant %-30s substep 0.1 ms: %7.0fx real time (CPU time), %6.1f ns/substep;"
                    " wall clock %7.0fx (checksum %.6g)\n",
                    c.name, best.rtf_cpu, best.ns_per_substep, best.rtf_wall, best.checksum);
    }
    return 0;
}
