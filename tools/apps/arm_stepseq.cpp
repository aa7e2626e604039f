// arm_stepseq: the random step-sequence test of thesis ch. 5.5 with the
// firmware servo driving the simulated plant (armtune/step_sequence.hpp).
#include <sys/stat.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <optional>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "armsim/cli.hpp"
#include "armtune/step_sequence.hpp"

#include "armfw/gain_table_tuned.h"

using namespace armsim;

namespace {

// A number of --fixed-gains; an empty string, or what is wrong with v.
std::string read_gain(const std::string& v, double* x) {
    char* end = nullptr;
    *x = std::strtod(v.c_str(), &end);
    if (v.empty() || *end || !std::isfinite(*x)) return "expected a number, got '" + v + "'";
    return "";
}

// A;S;E, each kp,ki,kd; an empty string, or what is wrong with text.
std::string read_fixed(const std::string& text, GainSetQ16* out) {
    std::array<std::array<double, 3>, 3> g{};
    std::stringstream ss(text);
    std::string joint;
    int j = 0;
    while (std::getline(ss, joint, ';')) {
        if (j >= 3) return "expected 3 joints separated by ';'";
        std::stringstream js(joint);
        std::string v;
        int k = 0;
        while (std::getline(js, v, ',')) {
            if (k >= 3) return "expected kp,ki,kd for each joint";
            const std::string e = read_gain(v, &g[j][k++]);
            if (!e.empty()) return e;
        }
        if (k != 3) return "expected kp,ki,kd for each joint";
        ++j;
    }
    if (j != 3) return "expected 3 joints separated by ';'";
    *out = gains_to_q16(g);
    return "";
}

void mkdirs(const std::string& dir) {
    for (std::size_t p = 1; p <= dir.size(); ++p)
        if (p == dir.size() || dir[p] == '/') ::mkdir(dir.substr(0, p).c_str(), 0777);
}

}  // namespace

int main(int argc, char** argv) {
    namespace cli = armsim::cli;
    StepSeqOptions o;
    std::string gains = "tuned", out_dir, shaping = "lowpass";
    std::optional<GainSetQ16> fixed;
    bool quiet = false;
    o.trace_period_s = 0.01;
    CLI::App app{"Thesis ch. 5.5: PATHS paths of WAYPOINTS uniformly random joint-space waypoints inside "
                 "the operating ranges, each switched when all three joints are within the tolerance; the "
                 "firmware servo (tracker, gain schedule, PID, gravity feed-forward) drives the plant.  "
                 "Exit 0 if every path reached all its waypoints, 3 if not, 1 on an error, 2 on bad usage.",
                 "arm_stepseq"};
    cli::setup(app);
    cli::number(app, "--tolerance", &o.tolerance_deg, "switch tolerance (default 2; the thesis also used 0.5)", "DEG");
    app.add_option("--gains", gains,
                   "gain_table_default, gain_table_tuned (the committed schedule), one gain set everywhere "
                   "(see --fixed-gains), or a JSON schedule written by arm_tune (default tuned)")
        ->type_name("default|tuned|fixed|FILE.json");
    app.add_option("--fixed-gains",
                   "the fixed set, each joint kp,ki,kd (default: the tuned schedule's gains at sigma = eta = "
                   "-10 deg, its first cell)")
        ->type_name("A;S;E")
        ->check(CLI::Validator(
            [](std::string& v) {
                GainSetQ16 g;
                return read_fixed(v, &g);
            },
            ""))
        ->each([&fixed](const std::string& v) {
            GainSetQ16 g;
            read_fixed(v, &g);
            fixed = g;
        });
    cli::integer(app, "--seed", [&](long long x) { o.seed = std::uint64_t(x); }, "waypoint seed (default 1)", "N", 0);
    cli::number(app, "--timeout-per-waypoint", &o.timeout_per_waypoint_s,
                "give up a path after S s at one waypoint (default 30)", "S");
    cli::number(app, "--paths", [&](double x) { o.paths = int(x); }, "paths (default 20)", "N");
    cli::number(app, "--waypoints", [&](double x) { o.waypoints = int(x); }, "waypoints per path (default 20)", "N");
    app.add_option("--shaping", shaping,
                   "reference shaping (default lowpass: the thesis's F(s) = 0.9091/(s + 0.9091); step: raw "
                   "waypoint steps)")
        ->type_name("lowpass|step|linear");
    cli::number(app, "--trace-period", &o.trace_period_s,
                "gains/reference CSV sample period (default 0.01; 0: no trace)", "S");
    app.add_option("--out", out_dir, "write summary.json, paths.csv, waypoints.csv, gains.csv")->type_name("DIR");
    cli::number(app, "--threads", [&](double x) { o.threads = int(x); },
                "paths in parallel (default 2; results do not depend on it)", "N");
    app.add_flag("--quiet", quiet, "no per-path table on stdout");
    cli::number(app, "--integrator-limit", &o.integrator_limit_v, "PID integrator clamp (default: servo_default_cfg's)",
                "V");
    cli::parse(app, argc, argv);
    auto usage_error = [&app](const std::string& m) { cli::usage_error(app, m); };
    if (shaping == "step") o.shaping = TRACKER_SHAPING_STEP;
    else if (shaping == "lowpass") o.shaping = TRACKER_SHAPING_LOWPASS;
    else if (shaping == "linear") o.shaping = TRACKER_SHAPING_LINEAR;
    else usage_error("--shaping: expected step, lowpass or linear, got \"" + shaping + "\"");
    if (!(o.tolerance_deg > 0) || o.tolerance_deg > 90) usage_error("--tolerance: expected (0, 90] deg");
    if (!(o.timeout_per_waypoint_s > 0)) usage_error("--timeout-per-waypoint: expected > 0 s");
    if (o.threads < 1) usage_error("--threads: expected >= 1");

    try {
        const ArmModel arm;
        std::vector<FwGainTable> keep;
        const gain_table_t* table = nullptr;
        std::string gains_desc = gains;
        if (gains == "default") table = &gain_table_default;
        else if (gains == "tuned") table = &gain_table_tuned;
        else if (gains == "fixed") {
            GainSetQ16 g;
            if (fixed) g = *fixed;
            else {
                gain_schedule_t gs;
                if (gain_schedule_init(&gs, &gain_table_tuned) != ARMFW_OK)
                    throw std::runtime_error("gain_table_tuned is invalid");
                pid_gains_t pg[3];
                gain_schedule_lookup(&gs, to_q16(-10 * kRadPerDeg), to_q16(-10 * kRadPerDeg), pg);
                for (int j = 0; j < 3; ++j) g[j] = GainQ16{pg[j].kp, pg[j].ki, pg[j].kd};
            }
            keep.push_back(FwGainTable::uniform(g));
            table = keep.back().table();
            char buf[256];
            std::snprintf(buf, sizeof buf, "fixed %.3f,%.3f,%.3f;%.3f,%.3f,%.3f;%.3f,%.3f,%.3f", from_q16(g[0].kp),
                          from_q16(g[0].ki), from_q16(g[0].kd), from_q16(g[1].kp), from_q16(g[1].ki),
                          from_q16(g[1].kd), from_q16(g[2].kp), from_q16(g[2].ki), from_q16(g[2].kd));
            gains_desc = buf;
        } else {
            keep.emplace_back(load_gain_schedule(gains));
            table = keep.back().table();
        }

        const auto t0 = std::chrono::steady_clock::now();
        const auto res = run_step_sequence(arm, table, o);
        const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();

        int full = 0, reached = 0, total = 0;
        double worst_wp = 0, sum_t = 0, worst_os = 0, sim = 0;
        int n_t = 0;
        nlohmann::json jp = nlohmann::json::array();
        if (!quiet)
            std::printf("gains %s, tolerance %g deg, shaping %s, seed %llu\n%4s %8s %10s %10s %10s %12s\n",
                        gains_desc.c_str(), o.tolerance_deg, shaping.c_str(), (unsigned long long)o.seed, "path",
                        "reached", "mean_s", "max_s", "total_s", "overshoot_deg");
        for (std::size_t p = 0; p < res.size(); ++p) {
            const auto& r = res[p];
            double mx = 0, sm = 0;
            int n = 0;
            for (const auto& w : r.waypoints)
                if (w.reached) {
                    mx = std::max(mx, w.time_s);
                    sm += w.time_s;
                    ++n;
                }
            full += r.reached == int(r.waypoints.size());
            reached += r.reached;
            total += int(r.waypoints.size());
            worst_wp = std::max(worst_wp, mx);
            sum_t += sm;
            n_t += n;
            worst_os = std::max(worst_os, r.max_overshoot_deg);
            sim += r.total_time_s;
            if (!quiet)
                std::printf("%4zu %5d/%-2zu %10.2f %10.2f %10.2f %12.2f\n", p, r.reached, r.waypoints.size(),
                            n ? sm / n : 0.0, mx, r.total_time_s, r.max_overshoot_deg);
            jp.push_back({{"path", p}, {"reached", r.reached}, {"waypoints", r.waypoints.size()},
                          {"mean_time_per_waypoint_s", n ? sm / n : 0.0}, {"max_time_per_waypoint_s", mx},
                          {"total_time_s", r.total_time_s}, {"max_overshoot_deg", r.max_overshoot_deg}});
        }
        std::printf("paths complete %d/%zu, waypoints reached %d/%d, time per waypoint mean %.2f s max %.2f s, "
                    "max overshoot %.2f deg; %.0f s simulated in %.1f s wall\n",
                    full, res.size(), reached, total, n_t ? sum_t / n_t : 0.0, worst_wp, worst_os, sim, wall);

        if (!out_dir.empty()) {
            mkdirs(out_dir);
            nlohmann::json sj = {{"gains", gains_desc}, {"tolerance_deg", o.tolerance_deg}, {"shaping", shaping},
                                 {"seed", o.seed}, {"paths", o.paths}, {"waypoints_per_path", o.waypoints},
                                 {"timeout_per_waypoint_s", o.timeout_per_waypoint_s},
                                 {"paths_complete", full}, {"waypoints_reached", reached},
                                 {"waypoints_total", total}, {"mean_time_per_waypoint_s", n_t ? sum_t / n_t : 0.0},
                                 {"max_time_per_waypoint_s", worst_wp}, {"max_overshoot_deg", worst_os},
                                 {"per_path", jp}};
            std::ofstream(out_dir + "/summary.json") << sj.dump(1) << "\n";
            std::ofstream pc(out_dir + "/paths.csv");
            pc << "path,reached,waypoints,mean_time_per_waypoint_s,max_time_per_waypoint_s,total_time_s,max_overshoot_deg\n";
            for (const auto& x : jp)
                pc << x["path"] << ',' << x["reached"] << ',' << x["waypoints"] << ','
                   << x["mean_time_per_waypoint_s"].get<double>() << ',' << x["max_time_per_waypoint_s"].get<double>()
                   << ',' << x["total_time_s"].get<double>() << ',' << x["max_overshoot_deg"].get<double>() << "\n";
            std::ofstream wc(out_dir + "/waypoints.csv");
            wc << "path,index,alpha_deg,sigma_deg,eta_deg,reached,time_s,overshoot_deg\n";
            char buf[512];
            for (std::size_t p = 0; p < res.size(); ++p)
                for (std::size_t i = 0; i < res[p].waypoints.size(); ++i) {
                    const auto& w = res[p].waypoints[i];
                    std::snprintf(buf, sizeof buf, "%zu,%zu,%.4f,%.4f,%.4f,%d,%.3f,%.4f\n", p, i,
                                  w.target[0] * kDegPerRad, w.target[1] * kDegPerRad, w.target[2] * kDegPerRad,
                                  w.reached ? 1 : 0, w.time_s, w.overshoot_deg);
                    wc << buf;
                }
            std::ofstream gc(out_dir + "/gains.csv");
            gc << "path,t_s,waypoint_index,meas_alpha_deg,meas_sigma_deg,meas_eta_deg,ref_alpha_deg,ref_sigma_deg,"
                  "ref_eta_deg,volt_alpha_V,volt_sigma_V,volt_eta_V,kp_alpha,kp_sigma,kp_eta,ki_alpha,ki_sigma,"
                  "ki_eta,kd_alpha,kd_sigma,kd_eta\n";
            for (std::size_t p = 0; p < res.size(); ++p)
                for (const auto& s : res[p].trace) {
                    std::snprintf(buf, sizeof buf,
                                  "%zu,%.3f,%d,%.4f,%.4f,%.4f,%.4f,%.4f,%.4f,%.3f,%.3f,%.3f,%.4f,%.4f,%.4f,%.4f,%.4f,"
                                  "%.4f,%.4f,%.4f,%.4f\n",
                                  p, s.t, s.waypoint, s.q[0] * kDegPerRad, s.q[1] * kDegPerRad, s.q[2] * kDegPerRad,
                                  s.ref[0] * kDegPerRad, s.ref[1] * kDegPerRad, s.ref[2] * kDegPerRad, s.volts[0],
                                  s.volts[1], s.volts[2], from_q16(s.gains[0].kp), from_q16(s.gains[1].kp),
                                  from_q16(s.gains[2].kp), from_q16(s.gains[0].ki), from_q16(s.gains[1].ki),
                                  from_q16(s.gains[2].ki), from_q16(s.gains[0].kd), from_q16(s.gains[1].kd),
                                  from_q16(s.gains[2].kd));
                    gc << buf;
                }
            std::printf("wrote %s/{summary.json,paths.csv,waypoints.csv,gains.csv}\n", out_dir.c_str());
        }
        return full == int(res.size()) ? 0 : 3;
    } catch (const std::exception& e) {
        std::fprintf(stderr, "arm_stepseq: %s\n", e.what());
        return 1;
    }
}
