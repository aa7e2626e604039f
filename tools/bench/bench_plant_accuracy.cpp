// bench_plant_accuracy: the long-step plant (Integrator::kLongStep) against
// the 0.1 ms RK4 reference (Integrator::kFixed), side by side in one run.
//
//   build/bench/bench_plant_accuracy [SCENARIO.json ...]   (default: host_sim/scenarios/*.json)
//
// 1. Open loop, 20 simulated s, the same 1 kHz voltage sequence into every
//    plant: the reference at 0.1 ms, the same at 0.05 ms and at 0.01 ms
//    ("fine": the reference's own error is its distance from this), and the
//    long step on the 0.1 ms grid.  Loads: the PD loop of bench_plant
//    (recorded once from the reference, then replayed), +/-30 V sine waves,
//    and the PD sequence with friction off (smooth: no stick/slip at all).
//    Speed: CPU time of the replay, best of 5, the two integrators
//    alternating.
// 2. Closed loop: single-process SIL of every shipped scenario with a plan,
//    the plant at 0.1 ms (reference), at 0.05 ms, and long-step: the largest
//    joint difference over the run from the reference, the first tick at
//    which an encoder count differs, and the verdicts (status, collision,
//    clearance, tube breaches, time to goal, tracking error) side by side;
//    real-time factor of the tick loop, best of 3, alternating.

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <ctime>
#include <memory>
#include <string>
#include <vector>

#include "armsim/dynamics.hpp"
#include "armsim/encoder.hpp"
#include "armsim/plant.hpp"
#include "bench_util.hpp"
#include "armsim/sil_batch.hpp"

using namespace armsim;
using namespace armsim::sil;

namespace {

constexpr double kTick = 1e-3;
const JointVec kStart(0.0, 0.3, -0.5);

// bench_plant's PD load, run on the reference plant; returns the voltages.
std::vector<JointVec> pd_voltages(double seconds) {
    ArmModel arm;
    Plant plant(arm);
    plant.reset(kStart);
    const JointVec goals[4] = {JointVec(1.0, 0.8, -0.9), JointVec(-0.5, 0.2, 0.6), JointVec(2.0, 1.2, -1.5),
                               JointVec(0.0, -0.3, 0.3)};
    const double kp = 60.0, kd = 3.0;
    const double to_v = arm.motor_ra / (arm.gear_ratio * arm.motor_km);
    std::vector<JointVec> u;
    JointVec prev = plant.state().q;
    for (long k = 0; k < static_cast<long>(seconds / kTick); ++k) {
        const auto c = plant.encoder_counts();
        JointVec q;
        for (int i = 0; i < 3; ++i) q[i] = encoder_angle(c[i], arm.encoder_counts_per_rev);
        const JointVec v = kp * (goals[(k / 2000) % 4] - q) - kd * (q - prev) / kTick + to_v * gravity_torque(arm, q);
        prev = q;
        u.push_back(v);
        plant.step_voltage(v, kTick);
    }
    return u;
}

std::vector<JointVec> wave_voltages(double seconds) {
    std::vector<JointVec> u;
    for (long k = 0; k < static_cast<long>(seconds / kTick); ++k) {
        JointVec w;
        for (int j = 0; j < 3; ++j) w[j] = 30.0 * std::sin(2.0 * kPi * ((k % 1000) / 1000.0) * (j + 1));
        u.push_back(w);
    }
    return u;
}

struct Replay {
    std::vector<JointVec> q;  // after every tick
    double cpu_s = 0.0;
    double steps_per_tick = 0.0;
};

Replay replay(const std::vector<JointVec>& u, Integrator in, double substep, bool friction) {
    ArmModel arm;
    PlantOptions o;
    o.integrator = in;
    o.substep_s = substep;
    o.friction = friction;
    Plant p(arm, o);
    p.reset(kStart);
    Replay r;
    r.q.reserve(u.size());
    const double c0 = bench::thread_cpu_seconds();
    for (const JointVec& v : u) {
        p.step_voltage(v, kTick);
        r.q.push_back(p.state().q);
    }
    r.cpu_s = bench::thread_cpu_seconds() - c0;
    r.steps_per_tick = static_cast<double>(p.substeps()) / static_cast<double>(u.size());
    return r;
}

double max_diff(const std::vector<JointVec>& a, const std::vector<JointVec>& b) {
    double m = 0.0;
    for (size_t k = 0; k < std::min(a.size(), b.size()); ++k) m = std::max(m, (a[k] - b[k]).cwiseAbs().maxCoeff());
    return m;
}

void open_loop() {
    const double seconds = 20.0;
    struct Load {
        const char* name;
        std::vector<JointVec> u;
        bool friction;
    } loads[] = {{"PD loop (SIL-like)", pd_voltages(seconds), true},
                 {"+/-30 V waves", wave_voltages(seconds), true},
                 {"PD sequence, friction off", pd_voltages(seconds), false}};
    std::printf("1. open loop, %.0f s, same voltages into every plant; max |dq| over the run (rad)\n", seconds);
    std::printf("%-26s %10s %10s %10s %10s %10s | %8s %8s %6s %6s\n", "load", "ref-fine", "long-fine",
                "half-fine", "long-ref", "half-ref", "ref_rtf", "long_rtf", "ratio", "st/tk");
    for (const Load& l : loads) {
        const Replay fine = replay(l.u, Integrator::kFixed, 1e-5, l.friction);
        const Replay half = replay(l.u, Integrator::kFixed, 5e-5, l.friction);
        Replay ref, lng;
        double best_ref = 1e30, best_long = 1e30;
        for (int rep = 0; rep < 5; ++rep) {
            ref = replay(l.u, Integrator::kFixed, 1e-4, l.friction);
            lng = replay(l.u, Integrator::kLongStep, 1e-4, l.friction);
            best_ref = std::min(best_ref, ref.cpu_s);
            best_long = std::min(best_long, lng.cpu_s);
        }
        std::printf("%-26s %10.3g %10.3g %10.3g %10.3g %10.3g | %8.0f %8.0f %6.2f %6.2f\n", l.name,
                    max_diff(ref.q, fine.q), max_diff(lng.q, fine.q), max_diff(half.q, fine.q),
                    max_diff(lng.q, ref.q), max_diff(half.q, ref.q), seconds / best_ref, seconds / best_long,
                    best_ref / best_long, lng.steps_per_tick);
    }
    std::printf("ref = RK4 0.1 ms (kFixed), half = 0.05 ms, fine = 0.01 ms, long = kLongStep on the 0.1 ms grid;\n"
                "rtf = simulated s per CPU s (best of 5, alternating), ratio = long / ref speed,\n"
                "st/tk = RK4 steps per 1 ms tick of the long-step plant (the reference takes 10).\n\n");
}

struct SilRun {
    SilResult r;
    RunRecord rec;
    double cpu_s = 0.0;  // thread CPU time of the whole run_sil_batch call
};

SilRun sil_run(const PreparedRun& prep, Integrator in, double substep) {
    SilSetup setup = prep.setup;
    setup.plant_integrator = in;
    setup.plant_substep_s = substep;
    SilRun x;
    const double c0 = bench::thread_cpu_seconds();
    x.r = run_sil_batch(setup, prep.plan, SilOptions{}, &x.rec);
    x.cpu_s = bench::thread_cpu_seconds() - c0;
    return x;
}

double max_diff_deg(const SilRun& a, const SilRun& b) {
    double m = 0.0;
    const size_t n = std::min(a.rec.ticks.size(), b.rec.ticks.size());
    for (size_t k = 0; k < n; ++k) m = std::max(m, (a.rec.ticks[k].q_true - b.rec.ticks[k].q_true).cwiseAbs().maxCoeff());
    return m * kDegPerRad;
}

// First tick whose encoder counts differ (-1: none over the common length).
long first_count_difference(const SilRun& a, const SilRun& b, int counts_per_rev) {
    const size_t n = std::min(a.rec.ticks.size(), b.rec.ticks.size());
    for (size_t k = 0; k < n; ++k)
        for (int j = 0; j < 3; ++j)
            if (encoder_count(a.rec.ticks[k].q_true[j], counts_per_rev, j == 0) !=
                encoder_count(b.rec.ticks[k].q_true[j], counts_per_rev, j == 0))
                return static_cast<long>(k);
    return -1;
}

std::string verdict(const SilResult& r) {
    char b[200];
    std::snprintf(b, sizeof b, "%s coll=%d clear=%.4f m tube_br=%lld goal@%.3f s trk=%.2f deg", r.status.c_str(),
                  r.collision ? 1 : 0, r.min_clearance_m, static_cast<long long>(r.tube_breaches), r.time_to_goal_s,
                  r.max_tracking_error_deg);
    return b;
}

int closed_loop(const std::vector<std::string>& files) {
    std::printf("2. single-process SIL, every shipped scenario with a plan\n");
    std::printf("%-22s %7s | %9s %9s | %9s %9s | %7s %7s %6s | %7s %7s %6s | %s\n", "scenario", "sim_s", "long-ref",
                "half-ref", "1st_cnt_L", "1st_cnt_H", "ref_rtf", "long_rtf", "ratio", "ref_cpu", "long_cpu", "ratio",
                "verdicts");
    int failures = 0, differing = 0;
    for (const std::string& file : files) {
        Scenario sc;
        try {
            sc = load_scenario(file);
        } catch (const std::exception& e) {
            std::printf("%s: %s\n", file.c_str(), e.what());
            ++failures;
            continue;
        }
        const PreparedRun prep = prepare_sil_run(sc);
        const SilRun half = sil_run(prep, Integrator::kFixed, 5e-5);
        if (half.r.status == "no_path") {
            std::printf("%-22s no path\n", sc.name.c_str());
            continue;
        }
        SilRun ref, lng;
        double rtf_ref = 0.0, rtf_long = 0.0, cpu_ref = 1e30, cpu_long = 1e30;
        for (int rep = 0; rep < 3; ++rep) {
            ref = sil_run(prep, Integrator::kFixed, 1e-4);
            lng = sil_run(prep, Integrator::kLongStep, 1e-4);
            rtf_ref = std::max(rtf_ref, ref.r.real_time_factor);
            rtf_long = std::max(rtf_long, lng.r.real_time_factor);
            cpu_ref = std::min(cpu_ref, ref.cpu_s);
            cpu_long = std::min(cpu_long, lng.cpu_s);
        }
        const int n = prep.setup.arm.encoder_counts_per_rev;
        const std::string vr = verdict(ref.r), vl = verdict(lng.r), vh = verdict(half.r);
        const bool same = ref.r.status == lng.r.status && ref.r.collision == lng.r.collision &&
                          ref.r.tube_breaches == lng.r.tube_breaches && ref.r.reached_goal == lng.r.reached_goal;
        if (!same) ++differing;
        const double sim = ref.r.sim_time_s;
        std::printf("%-22s %7.2f | %9.3g %9.3g | %9ld %9ld | %7.0f %7.0f %6.2f | %7.0f %7.0f %6.2f | %s\n",
                    sc.name.c_str(), sim, max_diff_deg(lng, ref), max_diff_deg(half, ref),
                    first_count_difference(lng, ref, n), first_count_difference(half, ref, n), rtf_ref, rtf_long,
                    rtf_long / rtf_ref, sim / cpu_ref, sim / cpu_long, cpu_ref / cpu_long, same ? "same" : "DIFFERENT");
        std::printf("%-22s ref  %s\n%-22s long %s\n%-22s half %s\n", "", vr.c_str(), "", vl.c_str(), "", vh.c_str());
        std::fflush(stdout);
    }
    std::printf("long-ref / half-ref: max joint difference from the reference over the run (deg);\n"
                "1st_cnt: first tick at which an encoder count differs from the reference's (-1: never);\n"
                "rtf: tick-loop real-time factor (wall clock, best of 3, alternating); ratio = long / ref;\n"
                "cpu: sim s per CPU s of the whole single-process call (tick loop, independent checks;\n"
                "     the plan is made once beforehand), best of 3;\n"
                "verdicts same = status, collision, goal reached and tube breaches equal to the reference's.\n");
    std::printf("%d scenario(s) with a different verdict\n", differing);
    return failures + differing;
}

}  // namespace

int main(int argc, char** argv) {
    std::vector<std::string> files;
    for (int i = 1; i < argc; ++i) files.push_back(argv[i]);
    if (files.empty()) files = bench::shipped_scenarios();
    double load[3] = {0, 0, 0};
    if (getloadavg(load, 3) < 0) load[0] = -1;
    std::printf("bench_plant_accuracy: long-step plant vs the 0.1 ms RK4 reference (load average %.2f at start)\n\n",
                load[0]);
    open_loop();
    return closed_loop(files) ? 1 : 0;
}
