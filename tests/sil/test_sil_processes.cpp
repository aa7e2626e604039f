// SIL, three-process mode: arm_sil starting arm_plant, arm_firmware and
// arm_planner on a private udpm bus.  Same bytes as the single-process mode,
// a replayable LCM log, no orphan processes, and the fault behaviour with
// real processes killed and real bad messages on the wire (arm_inject).
#include <lcm/eventlog.h>
#include <signal.h>
#include <stdlib.h>
#include <sys/stat.h>
#include <time.h>
#include <unistd.h>

#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <map>
#include <nlohmann/json.hpp>
#include <set>
#include <sstream>
#include <string>
#include <vector>

#include "armfw/status.h"
#include "armsim/process.hpp"

#include "armsil_test.h"  // last: CMocka's fail() macro clashes with <ios>

namespace {

std::string build_dir() {
    const char* b = getenv("ARMSIL_BUILD");
    return b && *b ? b : "build";
}

std::string tmpdir() {
    static std::string base;
    if (base.empty()) {
        char t[] = "/tmp/armsil_sil_test_XXXXXX";
        const char* d = mkdtemp(t);
        base = d ? d : "/tmp";
    }
    return base;
}

std::string slurp(const std::string& p) {
    std::ifstream f(p, std::ios::binary);
    std::ostringstream ss;
    ss << f.rdbuf();
    return ss.str();
}

double now_s() {
    timespec ts{};
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return static_cast<double>(ts.tv_sec) + 1e-9 * static_cast<double>(ts.tv_nsec);
}

// Runs arm_sil to completion (at most 240 s); returns its exit status (or
// 128 + signal).  Sends SIGINT after interrupt_after_s if that is > 0.
int arm_sil(const std::vector<std::string>& args, double interrupt_after_s = 0) {
    std::vector<std::string> argv = {build_dir() + "/bin/arm_sil"};
    argv.insert(argv.end(), args.begin(), args.end());
    armsim::ProcessGroup pg;
    const pid_t pid = pg.spawn("arm_sil", argv, tmpdir() + "/arm_sil.log");
    const double t0 = now_s();
    bool interrupted = false;
    while (now_s() - t0 < 240) {
        for (const auto& e : pg.poll()) {
            if (e.pid == pid) return e.signaled ? 128 + e.code : e.code;
        }
        if (interrupt_after_s > 0 && !interrupted && now_s() - t0 > interrupt_after_s) {
            pg.signal(pid, SIGINT);
            interrupted = true;
        }
        usleep(20000);
    }
    pg.stop_all(1.0);
    return -1;
}

nlohmann::json result(const std::string& dir) { return nlohmann::json::parse(slurp(dir + "/result.json")); }

// Every process arm_sil started has exited (none left behind).
void expect_no_survivors(const nlohmann::json& r) {
    assert_true(r.contains("processes"));
    assert_true(r["processes"].size() >= 3);
    for (const auto& p : r["processes"]) {
        const pid_t pid = p["pid"].get<pid_t>();
        bool alive = kill(pid, 0) == 0;
        if (alive) {  // a zombie is dead: only its new parent has not reaped it yet
            FILE* f = std::fopen(("/proc/" + std::to_string(pid) + "/stat").c_str(), "r");
            char st = 'X';
            if (f) {
                if (std::fscanf(f, "%*d %*s %c", &st) != 1) st = 'X';
                std::fclose(f);
            }
            alive = st != 'Z' && st != 'X';
        }
        if (alive) std::printf("    still running: %s pid %d\n", p["name"].get<std::string>().c_str(), pid);
        assert_false(alive);
    }
}

struct Csv {
    std::vector<std::string> header;
    std::vector<std::vector<double>> rows;
    size_t col(const std::string& name) const {
        for (size_t i = 0; i < header.size(); ++i) {
            if (header[i] == name) return i;
        }
        return header.size();
    }
};

Csv read_csv(const std::string& path) {
    Csv c;
    std::istringstream in(slurp(path));
    std::string line;
    bool first = true;
    while (std::getline(in, line)) {
        std::vector<std::string> cells;
        std::stringstream ss(line);
        std::string cell;
        while (std::getline(ss, cell, ',')) cells.push_back(cell);
        if (first) {
            c.header = cells;
            first = false;
            continue;
        }
        std::vector<double> v;
        for (const auto& x : cells) v.push_back(std::strtod(x.c_str(), nullptr));
        c.rows.push_back(v);
    }
    return c;
}

const std::string kHole = "host_sim/scenarios/ch8_5_hole.json";
const std::string kTwo = "host_sim/scenarios/ch8_2_two_spheres.json";

void test_three_processes_give_the_single_process_trajectory_bytes_and_a_full_log(void** state) {
    (void)state;
    const std::string a = tmpdir() + "/hole_3p", b = tmpdir() + "/hole_1p";
    assert_int_equal(arm_sil({kHole, "--out", a, "--quiet"}), 0);
    assert_int_equal(arm_sil({kHole, "--out", b, "--quiet", "--single-process"}), 0);
    const std::string ta = slurp(a + "/trajectory.csv");
    assert_true(ta.size() > 100000);
    assert_true(ta == slurp(b + "/trajectory.csv"));
    assert_true(slurp(a + "/telemetry.csv") == slurp(b + "/telemetry.csv"));
    assert_true(slurp(a + "/scenario.json") == slurp(kHole));
    const nlohmann::json r = result(a);
    assert_string_equal(r["status"].get<std::string>().c_str(), "reached_goal");
    assert_string_equal(r["mode"].get<std::string>().c_str(), "three-process");
    assert_true(r["round_trip_us"].get<double>() > 0);
    expect_no_survivors(r);

    // The LCM log holds every channel of the run, one sensor message per tick.
    lcm_eventlog_t* log = lcm_eventlog_create((a + "/lcm.log").c_str(), "r");
    assert_non_null(log);
    std::map<std::string, long> n;
    while (lcm_eventlog_event_t* ev = lcm_eventlog_read_next_event(log)) {
        ++n[std::string(ev->channel, static_cast<size_t>(ev->channellen))];
        lcm_eventlog_free_event(ev);
    }
    lcm_eventlog_destroy(log);
    for (const char* ch : {"ARM_SENSOR", "ARM_ACTUATOR", "ARM_STATUS", "ARM_PLAN", "ARM_PLAN_REPLY"}) {
        std::printf("    %-15s %ld messages\n", ch, n[ch]);
        assert_true(n[ch] > 0);
    }
    const long ticks = r["ticks"].get<long>();
    assert_true(n["ARM_SENSOR"] >= ticks);
    assert_true(n["ARM_ACTUATOR"] >= ticks);
}

// Every shipped scenario, three processes, at its own tolerance: inside the
// certified tube all the way (independent check, and the firmware's count),
// at the goal (or "no path" for the gaps built to have none), and the same
// trajectory bytes as the single-process run.
void test_every_shipped_scenario_three_process_stays_in_the_tube_with_the_single_process_bytes(void** state) {
    (void)state;
    const char* const kAll[] = {"ch8_1_one_sphere", "ch8_2_two_spheres", "ch8_3_four_spheres",
                                "ch8_4_four_spheres_b", "ch8_5_hole", "ch8_6_narrow_passage",
                                "ch7_gap_047", "ch7_gap_0475", "ch7_gap_048"};
    int failures = 0;
    for (const char* name : kAll) {
        const std::string f = std::string("host_sim/scenarios/") + name + ".json";
        const std::string a = tmpdir() + "/" + name + "_3p", b = tmpdir() + "/" + name + "_1p";
        const bool no_path = std::string(name) == "ch7_gap_0475" || std::string(name) == "ch7_gap_048";
        const int rc3 = arm_sil({f, "--out", a, "--quiet"});
        const int rc1 = arm_sil({f, "--out", b, "--quiet", "--single-process"});
        const nlohmann::json r = result(a);
        const bool same = slurp(a + "/trajectory.csv") == slurp(b + "/trajectory.csv") &&
                          slurp(a + "/telemetry.csv") == slurp(b + "/telemetry.csv");
        const bool ok = rc3 == (no_path ? 1 : 0) && rc1 == rc3 && same &&
                        r["status"] == (no_path ? "no_path" : "reached_goal") && r["tube_breaches"] == 0 &&
                        r["firmware_tube_breaches"] == 0 && r["mode"] == "three-process";
        std::printf("    %-22s exit %d/%d, %s, %lld tick(s) outside the tube, deviation %s deg of %s, %s\n",
                    name, rc3, rc1, r["status"].get<std::string>().c_str(), r["tube_breaches"].get<long long>(),
                    r["max_path_deviation_deg"].dump().c_str(), r["tube_deg"].dump().c_str(),
                    same ? "same bytes" : "BYTES DIFFER");
        failures += !ok;
        expect_no_survivors(r);
    }
    assert_int_equal(failures, 0);
}

void test_bad_messages_on_the_wire_are_rejected_counted_and_the_motion_is_kept(void** state) {
    (void)state;
    const std::string a = tmpdir() + "/two_bad", b = tmpdir() + "/two_clean";
    assert_int_equal(arm_sil({kTwo, "--out", a, "--quiet", "--inject", "plan-range@1.0", "--inject",
                              "plan-fingerprint@2.0", "--inject", "plan-truncated@3.0", "--inject",
                              "plan-too-long@4.0"}),
                     0);
    assert_int_equal(arm_sil({kTwo, "--out", b, "--quiet", "--single-process"}), 0);
    const nlohmann::json r = result(a);
    std::printf("    rejected_plans %d rejected_messages %d\n", r["rejected_plans"].get<int>(),
                r["rejected_messages"].get<int>());
    assert_int_equal(r["rejected_plans"].get<int>(), 1);     // out-of-range angle: the servo
    assert_int_equal(r["rejected_messages"].get<int>(), 3);  // fingerprint, truncated, too long: the HAL
    assert_true(slurp(a + "/trajectory.csv") == slurp(b + "/trajectory.csv"));
    expect_no_survivors(r);
}

void test_killed_planner_makes_the_firmware_hold_its_pose_and_report_the_fault(void** state) {
    (void)state;
    const std::string a = tmpdir() + "/two_planner_killed";
    assert_int_equal(arm_sil({kTwo, "--out", a, "--quiet", "--inject", "kill-planner@1.5"}), 1);
    const nlohmann::json r = result(a);
    assert_string_equal(r["status"].get<std::string>().c_str(), "fault");
    assert_true((r["fault_flags"].get<unsigned>() & ARMFW_FAULT_HEARTBEAT) != 0);
    const Csv tel = read_csv(a + "/telemetry.csv");
    const Csv tr = read_csv(a + "/trajectory.csv");
    const size_t mode = tel.col("mode");
    size_t onset = 0;
    while (onset < tel.rows.size() && tel.rows[onset][mode] != 3) ++onset;
    assert_true(onset > 1500 && onset < tel.rows.size());
    assert_true(tr.rows.size() >= onset + 2000);
    double worst = 0;
    for (const char* j : {"meas_alpha_deg", "meas_sigma_deg", "meas_eta_deg"}) {
        const size_t c = tr.col(j);
        for (size_t i = onset; i < onset + 2000; ++i) {
            worst = std::max(worst, std::fabs(tr.rows[i][c] - tr.rows[onset][c]));
        }
    }
    std::printf("    fault at t = %.3f s; largest joint motion in the next 2 s: %.4f deg\n",
                tel.rows[onset][0], worst);
    assert_true(worst < 1.0);
    expect_no_survivors(r);
}

// A planner the machine does not schedule (stopped 200 ms of every 300 ms
// for 3 s) is alive but late: its socket overflows and it loses the
// statuses it would heartbeat on.  Sim time waits for it (the plant repeats
// its last sensor_t at the gate); nothing faults and the bytes are the
// single-process run's.  (The gate used to give up after 2 s and the
// firmware's heartbeat watchdog faulted the run.)
void test_stalled_planner_is_waited_for_and_the_run_keeps_the_single_process_bytes(void** state) {
    (void)state;
    const std::string a = tmpdir() + "/two_planner_stalled", b = tmpdir() + "/two_stall_clean";
    assert_int_equal(arm_sil({kTwo, "--out", a, "--quiet", "--inject", "stall-planner@1.0"}), 0);
    assert_int_equal(arm_sil({kTwo, "--out", b, "--quiet", "--single-process"}), 0);
    const nlohmann::json r = result(a);
    std::printf("    %s, fault_flags %u, %.2f s wall at the heartbeat gate\n", r["status"].get<std::string>().c_str(),
                r["fault_flags"].get<unsigned>(), r["heartbeat_gate_wall_s"].get<double>());
    assert_string_equal(r["status"].get<std::string>().c_str(), "reached_goal");
    assert_int_equal(r["fault_flags"].get<unsigned>(), 0);
    assert_true(slurp(a + "/trajectory.csv") == slurp(b + "/trajectory.csv"));
    expect_no_survivors(r);
}

void test_killed_firmware_ends_the_run_with_an_error_naming_the_missing_tick(void** state) {
    (void)state;
    const std::string a = tmpdir() + "/two_firmware_killed";
    const double t0 = now_s();
    assert_int_equal(arm_sil({kTwo, "--out", a, "--quiet", "--inject", "kill-firmware@1.0"}), 1);
    const nlohmann::json r = result(a);
    const std::string err = r["error"].get<std::string>();
    std::printf("    %s (%.1f s)\n", err.c_str(), now_s() - t0);
    assert_string_equal(r["status"].get<std::string>().c_str(), "no_reply");
    const size_t at = err.find("for tick ");
    assert_true(at != std::string::npos);
    const long tick = std::strtol(err.c_str() + at + 9, nullptr, 10);
    assert_int_equal(tick, r["ticks"].get<long>());  // the first tick without an answer
    assert_true(tick >= 1000);
    expect_no_survivors(r);
}

void test_interrupt_stops_every_process_and_still_writes_the_run(void** state) {
    (void)state;
    const std::string a = tmpdir() + "/two_interrupted";
    // --free-run 1: paced to the wall clock, so the 20 s run is still going after 8 s.
    assert_int_equal(arm_sil({kHole, "--out", a, "--quiet", "--free-run", "1"}, 8.0), 130);
    const nlohmann::json r = result(a);
    assert_string_equal(r["status"].get<std::string>().c_str(), "aborted");
    assert_true(r["ticks"].get<long>() > 100);
    expect_no_survivors(r);
}

const std::string kReplan = "tests/sil/data/replan_sphere.json";

// Issue 16: each forged message, replayed against a live three-process run,
// leaves the run as it would have been without it (the same trajectory bytes
// as a clean run), and is counted where it was refused.
void test_forged_messages_are_dropped_counted_and_the_run_is_unchanged(void** state) {
    (void)state;
    const std::string a = tmpdir() + "/replan_forged", b = tmpdir() + "/replan_clean";
    // The forged obstacles_t comes before the real event at 0.3 s: it used to
    // replace the planner's world (collision) and make revision 1 look old.
    assert_int_equal(arm_sil({kReplan, "--out", a, "--quiet", "--inject", "obstacles-forged@0.1", "--inject",
                              "reply-empty-string@0.5", "--inject", "reply-utime-max@0.7", "--inject",
                              "sensor-tick-max@0.9", "--inject", "sensor-tick-min@1.1"}),
                     0);
    assert_int_equal(arm_sil({kReplan, "--out", b, "--quiet", "--single-process"}), 0);
    const nlohmann::json r = result(a);
    std::printf("    dropped %s, rejected_auth %s, rejected_messages %d\n", r["dropped_messages"].dump().c_str(),
                r["rejected_auth"].dump().c_str(),
                r["rejected_messages"].get<int>());
    assert_string_equal(r["status"].get<std::string>().c_str(), "reached_goal");
    assert_false(r["collision"].get<bool>());
    assert_int_equal(r["replans"].get<int>(), 1);  // the real event was still planned for
    // Sent unsigned, as an outsider would: refused by authentication before
    // any value check (the value checks behind it: test_sil_faults).
    assert_true(r["rejected_auth"]["arm_planner"].get<int>() >= 1);  // obstacles_t
    assert_true(r["rejected_auth"]["arm_plant"].get<int>() >= 2);    // both plan_reply_t
    // The firmware: the two plan_reply_t and the two sensor_t.
    assert_int_equal(r["rejected_messages"].get<int>(), 4);
    assert_int_equal(r["dropped_messages"]["arm_firmware"].get<int>(), 4);
    assert_true(slurp(a + "/trajectory.csv") == slurp(b + "/trajectory.csv"));
    expect_no_survivors(r);
}

void test_heartbeat_from_the_future_does_not_hide_a_killed_planner(void** state) {
    (void)state;
    const std::string a = tmpdir() + "/two_future_heartbeat";
    assert_int_equal(arm_sil({kTwo, "--out", a, "--quiet", "--inject", "reply-utime-max@1.0", "--inject",
                              "kill-planner@1.5"}),
                     1);
    const nlohmann::json r = result(a);
    assert_string_equal(r["status"].get<std::string>().c_str(), "fault");
    assert_true((r["fault_flags"].get<unsigned>() & ARMFW_FAULT_HEARTBEAT) != 0);
    expect_no_survivors(r);
}

// remove_obstacle and set_goal across processes (the new goal travels as a
// signed plan_request_t from the plant to the planner): the run reaches the
// new goal, clean and inside the tube, with the single-process bytes.
void test_removed_obstacle_and_moved_goal_three_process_match_the_single_process_run(void** state) {
    (void)state;
    const std::string ev = "tests/sil/data/replan_events.json";
    const std::string a = tmpdir() + "/events_3p", b = tmpdir() + "/events_1p";
    assert_int_equal(arm_sil({ev, "--out", a, "--quiet"}), 0);
    assert_int_equal(arm_sil({ev, "--out", b, "--quiet", "--single-process"}), 0);
    const nlohmann::json r = result(a);
    assert_string_equal(r["status"].get<std::string>().c_str(), "reached_goal");
    assert_false(r["collision"].get<bool>());
    assert_int_equal(r["replans"].get<int>(), 2);
    assert_int_equal(r["tube_breaches"].get<int>(), 0);
    assert_true(slurp(a + "/trajectory.csv") == slurp(b + "/trajectory.csv"));
    expect_no_survivors(r);
}

}  // namespace

int main() {
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_three_processes_give_the_single_process_trajectory_bytes_and_a_full_log),
        cmocka_unit_test(test_every_shipped_scenario_three_process_stays_in_the_tube_with_the_single_process_bytes),
        cmocka_unit_test(test_bad_messages_on_the_wire_are_rejected_counted_and_the_motion_is_kept),
        cmocka_unit_test(test_killed_planner_makes_the_firmware_hold_its_pose_and_report_the_fault),
        cmocka_unit_test(test_stalled_planner_is_waited_for_and_the_run_keeps_the_single_process_bytes),
        cmocka_unit_test(test_killed_firmware_ends_the_run_with_an_error_naming_the_missing_tick),
        cmocka_unit_test(test_interrupt_stops_every_process_and_still_writes_the_run),
        cmocka_unit_test(test_forged_messages_are_dropped_counted_and_the_run_is_unchanged),
        cmocka_unit_test(test_heartbeat_from_the_future_does_not_hide_a_killed_planner),
        cmocka_unit_test(test_removed_obstacle_and_moved_goal_three_process_match_the_single_process_run),
    };
    return cmocka_run_group_tests(tests, nullptr, nullptr);
}
