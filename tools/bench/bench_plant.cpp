// Real-time factor of armsim::Plant: simulated seconds per wall-clock second
// at a 0.1 ms RK4 substep, voltage-driven through the motor model, one core,
// for the reference integrator (Integrator::kFixed) and, alternating with it
// in the same run, the long step (Integrator::kLongStep; its accuracy:
// bench_plant_accuracy).
// Target (docs/benchmarks.md, Plant): >= 2000x real time for the rigid model.
//
// Two loads, both with the command changing every 1 ms tick as from the
// firmware: a closed PD loop making smooth moves (what the SIL and the tuner
// run), and open-loop +/-30 V sine waves on every joint, which throw the arm
// about (link 3 at ~1000 rad/s^2, so the plant's series shortcuts often fall
// back to libm): the worst case.
#include <chrono>
#include <cmath>
#include <cstdio>
#include <ctime>

#include "armsim/dynamics.hpp"
#include "armsim/encoder.hpp"
#include "armsim/plant.hpp"
#include "bench_util.hpp"

using namespace armsim;

namespace {

struct Result {
    double rtf_cpu;   // simulated s per s of this thread's CPU time
    double rtf_wall;  // simulated s per s of wall-clock time
    double ns_per_substep;  // CPU time
    double checksum;
};

// SIL-like load: a PD position loop at 1 kHz on the encoder counts, moving
// between poses every 2 s, plus gravity feed-forward (as the firmware does).
Result run_pd(double sim_seconds, Integrator in = Integrator::kFixed) {
    ArmModel arm;
    PlantOptions opt;
    opt.integrator = in;
    Plant plant(arm, opt);
    plant.reset(JointVec(0.0, 0.3, -0.5));
    const JointVec goals[4] = {JointVec(1.0, 0.8, -0.9), JointVec(-0.5, 0.2, 0.6),
                               JointVec(2.0, 1.2, -1.5), JointVec(0.0, -0.3, 0.3)};
    const double tick = 1e-3, kp = 60.0, kd = 3.0;
    const double to_v = arm.motor_ra / (arm.gear_ratio * arm.motor_km);  // N m -> V at stall
    const long ticks = static_cast<long>(sim_seconds / tick);
    JointVec prev = plant.state().q;
    const double c0 = bench::thread_cpu_seconds();
    const auto t0 = std::chrono::steady_clock::now();
    for (long k = 0; k < ticks; ++k) {
        const auto c = plant.encoder_counts();
        JointVec q;
        for (int i = 0; i < 3; ++i) q[i] = encoder_angle(c[i], arm.encoder_counts_per_rev);
        const JointVec& g = goals[(k / 2000) % 4];
        const JointVec v = kp * (g - q) - kd * (q - prev) / tick;
        prev = q;
        plant.step_voltage(v + to_v * gravity_torque(arm, q), tick);
    }
    const double cpu = bench::thread_cpu_seconds() - c0;
    const double wall =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    return {sim_seconds / cpu, sim_seconds / wall, cpu * 1e9 / static_cast<double>(plant.substeps()),
            plant.state().q.sum()};
}

Result run(DynamicsModel model, bool friction, double sim_seconds, Integrator in = Integrator::kFixed) {
    ArmModel arm;
    PlantOptions opt;
    opt.integrator = in;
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
    const double c0 = bench::thread_cpu_seconds();
    for (long k = 0; k < ticks; ++k) {
        const double* w = wave[k % 1000];
        plant.step_voltage(JointVec(w[0], w[1], w[2]), tick);
    }
    const double cpu = bench::thread_cpu_seconds() - c0;
    const auto t1 = std::chrono::steady_clock::now();
    const double wall = std::chrono::duration<double>(t1 - t0).count();
    const double subs = static_cast<double>(plant.substeps());
    return {sim_seconds / cpu, sim_seconds / wall, cpu * 1e9 / subs,
            plant.state().q.sum() + plant.state().current.sum()};
}

}  // namespace

void print(const char* name, const char* integrator, const Result& best, double ratio) {
    std::printf("plant %-30s %-13s %7.0fx real time (CPU time), %6.1f ns/RK4 step;"
                " wall clock %7.0fx (checksum %.17g)",
                name, integrator, best.rtf_cpu, best.ns_per_substep, best.rtf_wall, best.checksum);
    if (ratio > 0) std::printf("; %.2fx the reference", ratio);
    std::printf("\n");
}

// Best of 5 of each integrator, alternating, so that both see the same load.
template <class F>
void compare(const char* name, F load) {
    Result best[2] = {{0, 0, 0, 0}, {0, 0, 0, 0}};
    for (int r = 0; r < 5; ++r)
        for (int k = 0; k < 2; ++k) {
            const Result x = load(k == 0 ? Integrator::kFixed : Integrator::kLongStep);
            if (x.rtf_cpu > best[k].rtf_cpu) best[k] = x;
        }
    print(name, "0.1 ms fixed:", best[0], 0.0);
    print(name, "long step:", best[1], best[1].rtf_cpu / best[0].rtf_cpu);
}

int main() {
    // Warm up caches and the CPU clock, then take the best of 5 runs of 60
    // simulated seconds (600,000 substeps each).  The machine is shared by
    // several jobs, so the headline figure uses this thread's CPU time (the
    // plant's own cost on one core); wall-clock time is printed beside it.
    (void)run(DynamicsModel::kRigid, true, 5.0);
    compare("rigid, PD loop (SIL-like)", [](Integrator in) { return run_pd(60.0, in); });
    struct Case {
        const char* name;
        DynamicsModel model;
        bool friction;
    } cases[] = {
        {"rigid, +/-30 V waves (default)", DynamicsModel::kRigid, true},
        {"rigid, friction off", DynamicsModel::kRigid, false},
    };
    for (const Case& c : cases)
        compare(c.name, [&c](Integrator in) { return run(c.model, c.friction, 60.0, in); });
    // The thesis models always integrate with the fixed substep.
    Result best{0, 0, 0, 0};
    for (int r = 0; r < 5; ++r) {
        const Result x = run(DynamicsModel::kThesisSignFix, true, 60.0);
        if (x.rtf_cpu > best.rtf_cpu) best = x;
    }
    print("thesis_signfix, friction on", "0.1 ms fixed:", best, 0.0);
    return 0;
}
