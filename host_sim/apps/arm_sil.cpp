// arm_sil: run a scenario software-in-the-loop in one command.
//
//   arm_sil SCENARIO.json [--out DIR] [--single-process] [--tolerance DEG] [--seed N]
//           [--timeout S] [--plant-substep S] [--plant-integrator fixed|long]
//           [--free-run SPEED [--firmware-own-clock]] [--wall-timeout S]
//           [--inject FAULT@S ...] [--quiet] [--firmware PROGRAM] [--allow-tube-breach]
//
// Three-process mode (default): starts arm_plant, arm_firmware and
// arm_planner (same directory as this program) in one process group on a
// private LCM bus udpm://239.255.76.67:PORT?ttl=0 (PORT unique and checked
// free), waits for the plant to finish the run, stops the others (SIGTERM,
// then SIGKILL), and completes DIR/result.json.  Ctrl-C stops the run
// cleanly (the plant still writes what it recorded).  --single-process runs
// the same nodes in this process (sil_batch.hpp).
// --inject FAULT@S (tests): FAULT is kill-planner, kill-firmware,
// stall-planner (stopped 200 ms of every 300 ms for 3 s: alive but late), or one of
// arm_inject's forged messages (plan-range, plan-fingerprint, plan-truncated,
// plan-too-long, obstacles-forged, reply-empty-string, reply-utime-max,
// sensor-tick-max, sensor-tick-min), applied at sim time S.
// --timeout is simulated time (default: the scenario's sil.timeout_s);
// --wall-timeout stops a run that takes longer than that in wall time.
// --firmware PROGRAM runs PROGRAM (with arm_firmware's arguments) in place of
// arm_firmware, e.g. build/bin/arm_pil for a processor-in-the-loop run.
// Outputs: docs/runs.md.  Exit status: 0 goal reached without collision and
// inside the certified tube all the way (result.json tube_breaches = 0),
// 1 run failed, 2 bad input, 3 goal reached without collision but the arm
// left the tube (--allow-tube-breach, for experiments, makes that 0),
// 130 interrupted.
#include <signal.h>
#include <sys/stat.h>
#include <time.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <exception>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>
#include <vector>

#include "armsim/process.hpp"
#include "armsim/sil_auth.hpp"
#include "armsim/sil_batch.hpp"
#include "armsim/sil_protocol.hpp"
#include "armsim/sil_record.hpp"
#include "armsim/sil_cli.hpp"
#include "armsim/sil_scenario.hpp"

namespace {

using namespace armsim;
using namespace armsim::sil;

volatile sig_atomic_t g_interrupt = 0;
void on_signal(int) { g_interrupt = 1; }

double mono_now() {
    timespec ts{};
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return static_cast<double>(ts.tv_sec) + 1e-9 * static_cast<double>(ts.tv_nsec);
}

bool file_exists(const std::string& p) {
    struct stat st {};
    return ::stat(p.c_str(), &st) == 0;
}

std::string read_text(const std::string& p) {
    std::ifstream f(p, std::ios::binary);
    std::ostringstream ss;
    ss << f.rdbuf();
    return ss.str();
}

std::string tail(const std::string& path, size_t lines) {
    const std::string t = read_text(path);
    size_t pos = t.size(), n = 0;
    while (pos > 0 && n <= lines) {
        --pos;
        if (t[pos] == '\n') ++n;
    }
    return t.substr(pos == 0 ? 0 : pos + 1);
}

struct Inject {
    std::string kind;
    double at_s;
};

void print_summary(const nlohmann::json& r, const std::string& dir, const std::string& how) {
    auto num = [&](const char* k) { return r.contains(k) && r[k].is_number() ? r[k].get<double>() : NAN; };
    auto str = [&](const char* k) { return r.contains(k) && r[k].is_string() ? r[k].get<std::string>() : ""; };
    std::printf("arm_sil: %s (%s)\n", str("scenario").c_str(), how.c_str());
    std::printf("  status          %s%s%s\n", str("status").c_str(), str("error").empty() ? "" : ": ",
                str("error").c_str());
    const bool col = r.value("collision", false);
    std::printf("  collision       %s (min clearance %.4f m at t = %.3f s, independent check)\n",
                col ? "YES" : "no", num("min_clearance_m"), num("min_clearance_t_s"));
    auto joint = [&](const char* k, int j) {
        return r.contains(k) && r[k].is_array() && r[k].size() == 3 && r[k][j].is_number() ? r[k][j].get<double>()
                                                                                       : NAN;
    };
    std::printf("  tracking        max error %.2f deg (tolerance %.2f deg, %s)\n", num("max_tracking_error_deg"),
                num("tolerance_deg"), str("shaping").c_str());
    std::printf("  tube            deviation %.3f / %.3f / %.3f deg of %.3f / %.3f / %.3f deg, %lld tick(s) "
                "outside (independent check; firmware counted %d), %.2f s slowed\n",
                joint("max_path_deviation_deg", 0), joint("max_path_deviation_deg", 1),
                joint("max_path_deviation_deg", 2), joint("tube_deg", 0), joint("tube_deg", 1), joint("tube_deg", 2),
                static_cast<long long>(r.value("tube_breaches", 0LL)), r.value("firmware_tube_breaches", 0),
                num("time_scaled_s"));
    std::printf("  waypoints       %d / %d reached, %d re-plan(s)\n", r.value("waypoints_reached", 0),
                r.value("waypoints_total", 0), r.value("replans", 0));
    std::printf("  time            map %.0f ms, plan %.0f ms; %.2f s sim in %.2f s wall = %.1fx real time",
                num("map_time_ms"), num("plan_time_ms"), num("sim_time_s"), num("wall_time_s"),
                num("real_time_factor"));
    if (num("round_trip_us") > 0) std::printf(", LCM round trip %.0f us/tick", num("round_trip_us"));
    std::printf("\n");
    if (r.value("rejected_plans", 0) || r.value("rejected_messages", 0) || r.value("fault_flags", 0)) {
        std::printf("  firmware        rejected plans %d, rejected messages %d, last error %d, fault flags 0x%x\n",
                    r.value("rejected_plans", 0), r.value("rejected_messages", 0),
                    r.value("last_error", 0), static_cast<unsigned>(r.value("fault_flags", 0)));
    }
    std::printf("  outputs         %s/ (result.json trajectory.csv telemetry.csv waypoints.csv lcm.log)\n",
                dir.c_str());
}

const char* const kFaults[] = {"kill-planner",      "kill-firmware",      "stall-planner",      "plan-range",      "plan-fingerprint",
                               "plan-truncated",    "plan-too-long",      "obstacles-forged", "reply-empty-string",
                               "reply-utime-max",   "sensor-tick-max",    "sensor-tick-min",
                               // forgeries (docs/security.md): refused by authentication
                               "forge-plan-wrong-key", "forge-plan-flipped", "forge-plan-replay",
                               "forge-obstacles-wrong-key", "forge-obstacles-flipped", "forge-obstacles-replay",
                               "forge-actuator-wrong-key", "forge-actuator-flipped", "forge-actuator-replay",
                               "forge-sensor-wrong-key", "forge-sensor-flipped", "forge-sensor-replay",
                               "forge-status-wrong-key", "forge-status-flipped", "forge-status-replay"};

// FAULT@SECONDS of --inject; an empty error when it is one.
std::string parse_inject(const std::string& v, Inject* out) {
    const size_t at = v.find('@');
    char* end = nullptr;
    const double t = at == std::string::npos ? NAN : std::strtod(v.c_str() + at + 1, &end);
    if (at == std::string::npos || at + 1 == v.size() || *end != '\0' || !std::isfinite(t) || t < 0)
        return "expected FAULT@SECONDS (SECONDS a number >= 0), got '" + v + "'";
    const std::string k = v.substr(0, at);
    for (const char* f : kFaults)
        if (k == f) {
            *out = Inject{k, t};
            return "";
        }
    std::string known;
    for (const char* f : kFaults) known += (known.empty() ? "" : ", ") + std::string(f);
    return "unknown fault '" + k + "' (expected one of " + known + ")";
}

// The exit status of a finished run (see the file comment).
int exit_status(bool reached_clear, long long tube_breaches, bool allow_breach) {
    if (!reached_clear) return 1;
    if (tube_breaches > 0) {
        std::fprintf(stderr, "arm_sil: the arm left the certified tube at %lld tick(s)%s\n", tube_breaches,
                     allow_breach ? " (allowed by --allow-tube-breach)" : "");
        return allow_breach ? 0 : 3;
    }
    return 0;
}

}  // namespace

int main(int argc, char** argv) {
    std::string scenario, out, firmware_exe;
    bool single = false, quiet = false, allow_breach = false;
    double free_run = 0, wall_timeout = 0;
    bool own_clock = false;
    SilOverrides ov;
    std::vector<Inject> injects;
    CLI::App app{"Run a scenario software-in-the-loop in one command.  Three-process mode (default): "
                 "arm_plant, arm_firmware and arm_planner (from this program's directory) on a private "
                 "LCM bus; --single-process runs the same nodes in this process.  Outputs: docs/runs.md.  "
                 "Exit 0 goal reached without collision inside the certified tube, 1 run failed, 2 bad input, "
                 "3 goal reached but the arm left the tube (see --allow-tube-breach), 130 interrupted.",
                 "arm_sil"};
    cli::setup(app);
    app.add_option("SCENARIO", scenario, "scenario file (JSON)")->required();
    app.add_option("--out", out, "run directory (default runs/NAME)")->type_name("DIR");
    app.add_flag("--single-process", single, "run the nodes in this process");
    add_override_options(app, &ov, true);
    cli::number(app, "--free-run", &free_run, "free-running plant at SPEED x real time instead of lockstep", "SPEED",
                cli::at_least(1e-3));
    app.add_flag("--firmware-own-clock", own_clock,
                 "with --free-run: the firmware steps on its own clock and numbers its ticks itself (a target on "
                 "its SysTick: ARMSIL_PIL_TICK_SOURCE=systick with --firmware arm_pil or arm_hil)");
    cli::number(app, "--wall-timeout", &wall_timeout,
                "stop a run that takes longer than S of wall time (default 120 + 2 x the timeout)", "S",
                cli::at_least(1e-3));
    app.add_option("--inject", "fault injection (tests), repeatable: FAULT is kill-planner, kill-firmware, "
                               "stall-planner (SIGSTOP 200 ms of every 300 ms, for 3 s) or "
                               "one of arm_inject's forged messages (plan-range, plan-fingerprint, "
                               "plan-truncated, plan-too-long, obstacles-forged, reply-empty-string, "
                               "reply-utime-max, sensor-tick-max, sensor-tick-min) or a forgery "
                               "forge-CH-wrong-key|flipped|replay (CH plan, obstacles, actuator, sensor, status; "
                               "docs/security.md), applied at sim time "
                               "SECONDS")
        ->type_name("FAULT@SECONDS")
        ->multi_option_policy(CLI::MultiOptionPolicy::TakeAll)
        ->check(CLI::Validator(
            [](std::string& v) {
                Inject i;
                return parse_inject(v, &i);
            },
            ""))
        ->each([&](const std::string& v) {
            Inject i;
            parse_inject(v, &i);
            injects.push_back(i);
        });
    app.add_flag("--quiet", quiet, "no summary on stdout");
    app.add_flag("--allow-tube-breach", allow_breach,
                 "exit 0, not 3, when the goal is reached without collision but the arm left the "
                 "certified tube (experiments)");
    int force_port = 0;
    cli::number(app, "--lcm-port", [&](double x) { force_port = static_cast<int>(x); },
                "tests: use this udpm port even if another run uses it (docs/security.md: two runs on "
                "one port keep apart by their keys)", "PORT", cli::at_least(1024));
    app.add_option("--firmware", firmware_exe,
                   "run PROGRAM (with arm_firmware's arguments) in place of arm_firmware, e.g. "
                   "build/bin/arm_pil for a processor-in-the-loop run")
        ->type_name("PROGRAM");
    cli::parse(app, argc, argv);
    if (own_clock && free_run <= 0) {
        std::fprintf(stderr, "arm_sil: --firmware-own-clock needs --free-run\n");
        return 2;
    }
    if (single && (!injects.empty() || free_run > 0 || !firmware_exe.empty())) {
        std::fprintf(stderr, "arm_sil: --inject, --free-run and --firmware need the three-process mode\n");
        return 2;
    }
    std::string command;
    for (int i = 0; i < argc; ++i) command += (i ? " " : "") + shell_quote(argv[i]);

    // Validate everything before anything is started or written.
    Scenario sc;
    SilSetup setup;
    PlanFn plan;
    try {
        sc = load_scenario_with_seed(scenario, ov.seed);
        if (single) {
            PreparedRun run = prepare_sil_run(sc, ov);
            setup = std::move(run.setup);
            plan = std::move(run.plan);
        } else {
            // The processes resolve the start themselves; here only validate.
            Scenario joints = sc;
            joints.start = Endpoint::joints(JointVec::Zero());
            setup = sil_setup_from_scenario(joints, ov);
        }
    } catch (const std::exception& e) {
        std::fprintf(stderr, "arm_sil: %s\n", e.what());
        return 2;
    }
    if (out.empty()) out = "runs/" + setup.name;
    try {
        make_dirs(out);
        make_dirs(out + "/logs");
    } catch (const std::exception& e) {
        std::fprintf(stderr, "arm_sil: %s\n", e.what());
        return 2;
    }
    for (const char* f : {"result.json", "trajectory.csv", "telemetry.csv", "waypoints.csv",
                          "lcm.log", "scenario.json", "logs/arm_plant.log", "logs/arm_firmware.log",
                          "logs/arm_planner.log", "logs/arm_inject.log"}) {
        ::unlink((out + "/" + f).c_str());
    }

    // A result.json that says only how the run ended, for when no node wrote one.
    const std::string mode = single ? "single-process" : "three-process";
    auto bare_result = [&](const std::string& status, const std::string& error) {
        SilResult f;
        f.status = status;
        f.scenario = setup.name;
        f.seed = setup.seed;
        f.tolerance_deg = setup.tolerance_rad * kDegPerRad;
        f.mode = mode;
        f.command = command;
        f.error = error;
        return result_json(f);
    };
    // A run killed from here on leaves a result.json that says so.
    {
        try {
            write_file_atomic(out + "/result.json",
                              bare_result("running", "the run has not finished (if no arm_sil is running, it was killed)"));
        } catch (const std::exception& e) {
            std::fprintf(stderr, "arm_sil: %s\n", e.what());
            return 2;
        }
    }

    struct sigaction sa {};
    sa.sa_handler = on_signal;
    sigemptyset(&sa.sa_mask);
    sigaction(SIGINT, &sa, nullptr);
    sigaction(SIGTERM, &sa, nullptr);

    if (single) {
        try {
            SilOptions opt;
            opt.out_dir = out;
            opt.command = command;
            opt.overrides = ov;
            opt.stop = &g_interrupt;
            const SilResult r = run_sil_batch(setup, plan, opt);
            if (!quiet) print_summary(nlohmann::json::parse(result_json(r)), out, "single-process");
            if (g_interrupt) return 130;
            return exit_status(r.reached_goal && !r.collision, r.tube_breaches, allow_breach);
        } catch (const std::exception& e) {
            std::fprintf(stderr, "arm_sil: %s\n", e.what());
            try {
                write_file_atomic(out + "/result.json", bare_result("error", e.what()));
            } catch (const std::exception&) {
            }
            return 1;
        }
    }

    // ---- three processes on a private bus --------------------------------
    const std::string bin = executable_dir();
    for (const char* b : {"arm_plant", "arm_firmware", "arm_planner"}) {
        if (!file_exists(bin + "/" + b)) {
            std::fprintf(stderr, "arm_sil: %s/%s not found (build it with make)\n", bin.c_str(), b);
            return 2;
        }
    }
    if (firmware_exe.empty()) firmware_exe = bin + "/arm_firmware";
    if (!file_exists(firmware_exe)) {
        std::fprintf(stderr, "arm_sil: --firmware %s: not found\n", firmware_exe.c_str());
        return 2;
    }
    int port = force_port;
    try {
        if (port == 0) port = choose_free_lcm_port(static_cast<uint64_t>(getpid()) ^
                                    (static_cast<uint64_t>(time(nullptr)) << 20));
    } catch (const std::exception& e) {
        std::fprintf(stderr, "arm_sil: %s\n", e.what());
        return 1;
    }
    const std::string url = lcm_url_for_port(port);
    std::vector<std::string> common;
    // Full precision: the children must run exactly the numbers given here.
    auto exact = [](double v) {
        char b[64];
        std::snprintf(b, sizeof b, "%.17g", v);
        return std::string(b);
    };
    if (ov.tolerance_deg) common.insert(common.end(), {"--tolerance", exact(*ov.tolerance_deg)});
    if (ov.seed) common.insert(common.end(), {"--seed", std::to_string(*ov.seed)});

    // The run key (docs/security.md): made here, handed to each child on an
    // inherited pipe, never on a command line or in a file.
    InheritedSecret key;
    try {
        const RunKey k = make_run_key();
        key = InheritedSecret{MSG_AUTH_KEY_FD_ENV, std::vector<uint8_t>(k.begin(), k.end())};
    } catch (const std::exception& e) {
        std::fprintf(stderr, "arm_sil: %s\n", e.what());
        return 1;
    }
    const double t_start = mono_now();
    ProcessGroup pg;
    pid_t plant = 0, firmware = 0, planner = 0;
    const std::string planner_stats = out + "/logs/arm_planner.stats.json";
    ::unlink(planner_stats.c_str());
    std::vector<std::string> incidents;
    try {
        std::vector<std::string> pa = {bin + "/arm_plant", scenario, "--lcm-url", url, "--out", out,
                                       "--command", command};
        pa.insert(pa.end(), common.begin(), common.end());
        if (ov.timeout_s) pa.insert(pa.end(), {"--timeout", exact(*ov.timeout_s)});
        if (ov.plant_substep_s) pa.insert(pa.end(), {"--plant-substep", exact(*ov.plant_substep_s)});
        if (ov.plant_integrator) pa.insert(pa.end(), {"--plant-integrator", integrator_name(*ov.plant_integrator)});
        if (free_run > 0) pa.insert(pa.end(), {"--free-run", exact(free_run)});
        if (own_clock) pa.push_back("--firmware-own-clock");
        plant = pg.spawn("arm_plant", pa, out + "/logs/arm_plant.log", &key);
        firmware = pg.spawn("arm_firmware", {firmware_exe, "--lcm-url", url},
                            out + "/logs/arm_firmware.log", &key);
        std::vector<std::string> la = {bin + "/arm_planner", scenario, "--lcm-url", url, "--stats",
                                       planner_stats};
        la.insert(la.end(), common.begin(), common.end());
        planner = pg.spawn("arm_planner", la, out + "/logs/arm_planner.log", &key);
        for (const auto& inj : injects) {
            std::vector<std::string> ia = {bin + "/arm_inject", "--lcm-url", url, "--at",
                                           std::to_string(inj.at_s)};
            if (inj.kind == "kill-planner" || inj.kind == "kill-firmware") {
                ia.insert(ia.end(), {"kill", "--pid",
                                     std::to_string(inj.kind == "kill-planner" ? planner : firmware)});
            } else if (inj.kind == "stall-planner") {
                ia.insert(ia.end(), {"stall", "--pid", std::to_string(planner), "--count", "10"});
            } else {
                ia.push_back(inj.kind);
            }
            pg.spawn("arm_inject", ia, out + "/logs/arm_inject.log", &key);
        }
    } catch (const std::exception& e) {
        std::fprintf(stderr, "arm_sil: %s\n", e.what());
        pg.stop_all(1.0);
        return 1;
    }
    if (!quiet) {
        std::printf("arm_sil: %s: arm_plant %d, arm_firmware %d, arm_planner %d on %s\n",
                    setup.name.c_str(), plant, firmware, planner, url.c_str());
        std::fflush(stdout);
    }

    // Generous by default: the map may take seconds, the loop runs >= 10x real time.
    if (wall_timeout <= 0) wall_timeout = 120.0 + 2.0 * setup.timeout_s;
    bool interrupted = false, timed_out = false;
    ChildExit plant_exit;
    bool plant_done = false;
    std::vector<ChildExit> exits;
    double stop_sent = -1;
    std::string node_died;  // a node that died on its own: the run fails at once, naming it
    auto injected_kill = [&](pid_t pid) {
        for (const auto& inj : injects)
            if ((inj.kind == "kill-planner" && pid == planner) || (inj.kind == "kill-firmware" && pid == firmware))
                return true;
        return false;
    };
    while (!plant_done) {
        for (const auto& e : pg.poll()) {
            exits.push_back(e);
            if (e.pid == plant) {
                plant_exit = e;
                plant_done = true;
            } else if (e.name != "arm_inject") {
                incidents.push_back(e.name + " " + e.describe() + " during the run (t_wall = " +
                                    std::to_string(mono_now() - t_start).substr(0, 6) + " s)");
                // Killed on purpose (--inject), the run must show what the
                // arm does without it; otherwise waiting (up to the 300 s plan
                // timeout) tells nobody anything more.
                if (!injected_kill(e.pid) && node_died.empty()) node_died = e.name + " " + e.describe();
            }
        }
        if (plant_done) break;
        if (stop_sent < 0 && (g_interrupt || !node_died.empty() || mono_now() - t_start > wall_timeout)) {
            interrupted = g_interrupt != 0;
            timed_out = !interrupted && node_died.empty();
            pg.signal(plant, SIGTERM);  // the plant stops and writes what it has
            stop_sent = mono_now();
        }
        if (stop_sent > 0 && mono_now() - stop_sent > 10.0) break;  // it did not stop: kill all
        usleep(10000);
    }
    for (const auto& e : pg.stop_all(2.0)) {
        exits.push_back(e);
        if (e.pid == plant && !plant_done) {
            plant_exit = e;
            plant_done = true;
        }
    }

    // ---- complete result.json -------------------------------------------------
    nlohmann::ordered_json r;
    const std::string rpath = out + "/result.json";
    bool have_result = false;
    if (file_exists(rpath)) {
        try {
            r = nlohmann::ordered_json::parse(read_text(rpath));
            // Still the marker written at the start: the plant wrote nothing.
            have_result = r.is_object() && r.value("status", "") != "running";
        } catch (const std::exception&) {
            have_result = false;
        }
    }
    if (!have_result) {
        r = nlohmann::ordered_json::parse(bare_result(
            "error", "arm_plant " + plant_exit.describe() + " without writing result.json; see " + out +
                         "/logs/arm_plant.log"));
    }
    if (interrupted) {
        r["status"] = "aborted";
        r["reached_goal"] = false;
        r["error"] = "interrupted (SIGINT/SIGTERM)";
    } else if (!node_died.empty()) {
        r["status"] = "failed";
        r["reached_goal"] = false;
        r["error"] = node_died + " before the run ended; see " + out + "/logs/";
    } else if (timed_out) {
        r["status"] = "failed";
        r["reached_goal"] = false;
        r["error"] = "wall-clock timeout: the run took longer than " + std::to_string(wall_timeout) + " s";
    }
    // The other nodes' authentication refusals, from the line each prints on exit.
    for (const char* node : {"arm_firmware", "arm_planner"}) {
        const std::string log = read_text(out + "/logs/" + node + ".log");
        const std::string tag = ": rejected_auth ";  // "arm_pil: ..." when it stands in
        const size_t at = log.rfind(tag);
        if (at != std::string::npos) {
            r["rejected_auth"][node] = std::strtoull(log.c_str() + at + tag.size(), nullptr, 10);
        }
    }
    // A firmware on its own clock (arm_pil / arm_hil --tick-source systick):
    // its tick count and the samples its line could not take in time.
    {
        const std::string log = read_text(out + "/logs/arm_firmware.log");
        const std::string tag = ": target's own ticks ";
        const size_t at = log.rfind(tag);
        unsigned long long own = 0, late = 0, samples = 0;
        double lat_mean = 0, lat_max = 0;
        if (at != std::string::npos && r.contains("free_run") && r["free_run"].is_object() &&
            std::sscanf(log.c_str() + at + tag.size(),
                        "%llu; samples_late %llu of %llu; sample to DONE mean %lf us, max %lf us", &own, &late,
                        &samples, &lat_mean, &lat_max) == 5) {
            r["free_run"]["target_ticks"] = own;
            r["free_run"]["samples_late"] = late;
            r["free_run"]["samples"] = samples;
            r["free_run"]["sample_latency_mean_ms"] = lat_mean / 1000.0;
            r["free_run"]["sample_latency_max_ms"] = lat_max / 1000.0;
        }
    }
    // Messages dropped per node: the plant's own count is in its result, the
    // firmware counts in its status, the planner reports on exit.
    if (!r.contains("dropped_messages") || !r["dropped_messages"].is_object())
        r["dropped_messages"] = nlohmann::ordered_json::object();
    r["dropped_messages"]["arm_firmware"] = std::max(0, r.value("rejected_messages", 0));
    try {
        if (file_exists(planner_stats)) {
            const auto ps = nlohmann::json::parse(read_text(planner_stats));
            r["dropped_messages"]["arm_planner"] = ps.at("dropped_messages").get<uint64_t>();
        }
    } catch (const std::exception& e) {
        incidents.push_back(planner_stats + ": " + e.what());
    }
    r["command"] = command;
    r["lcm_url"] = url;
    r["total_wall_time_s"] = mono_now() - t_start;
    nlohmann::ordered_json procs = nlohmann::ordered_json::array();
    for (const auto& e : exits) procs.push_back({{"name", e.name}, {"pid", e.pid}, {"exit", e.describe()}});
    r["processes"] = procs;
    if (!incidents.empty()) r["incidents"] = incidents;
    try {
        write_file_atomic(rpath, r.dump(2) + "\n");
    } catch (const std::exception& e) {
        std::fprintf(stderr, "arm_sil: %s\n", e.what());
    }
    if (!quiet) {
        print_summary(nlohmann::json::parse(r.dump()), out, "three-process, " + url);
        for (const auto& s : incidents) std::printf("  incident        %s\n", s.c_str());
    }
    const bool ok = r.value("reached_goal", false) && !r.value("collision", true);
    if (!ok && !quiet) {
        std::fprintf(stderr, "arm_sil: run failed; last lines of %s/logs/arm_plant.log:\n%s", out.c_str(),
                     tail(out + "/logs/arm_plant.log", 5).c_str());
    }
    if (interrupted) return 130;
    return exit_status(ok, r.value("tube_breaches", 0LL), allow_breach);
}
