#include "armsim/sil_record.hpp"

#include <sys/stat.h>

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <limits>
#include <nlohmann/json.hpp>
#include <stdexcept>

#include "armsim/sil_check.hpp"
#include "armsim/sil_protocol.hpp"

namespace armsim::sil {

namespace {

double wrap_pi(double a) {
    a = std::fmod(a + kPi, 2.0 * kPi);
    if (a < 0) a += 2.0 * kPi;
    return a - kPi;
}

// Fixed-point decimal formatting without printf: a run writes tens of
// thousands of rows and snprintf alone would cost more than the simulation.
// The value is rounded once to an integer number of 10^-decimals units, so
// the text depends only on the double, never on locale or libc version.
void append_fixed(std::string& s, double v, int decimals) {
    static const double kScale[] = {1, 10, 100, 1e3, 1e4, 1e5, 1e6, 1e7, 1e8, 1e9};
    if (!std::isfinite(v)) {
        s += std::isnan(v) ? "nan" : (v > 0 ? "inf" : "-inf");
        return;
    }
    const double scaled = std::nearbyint(v * kScale[decimals]);
    if (std::fabs(scaled) >= 9.0e18) {  // beyond int64: not a value a run produces
        char b[64];
        std::snprintf(b, sizeof b, "%.*f", decimals, v);
        s += b;
        return;
    }
    long long n = static_cast<long long>(scaled);
    if (n < 0) {
        s += '-';
        n = -n;
    }
    char digits[32];
    int len = 0;
    do {
        digits[len++] = static_cast<char>('0' + n % 10);
        n /= 10;
    } while (n > 0 || len <= decimals);
    for (int i = len - 1; i >= 0; --i) {
        s += digits[i];
        if (i == decimals && decimals > 0) s += '.';
    }
}

void append_int(std::string& s, long long v) {
    char b[32];
    const int n = std::snprintf(b, sizeof b, "%lld", v);
    s.append(b, static_cast<size_t>(n));
}

double q16_deg(int32_t q) { return from_q16(q) * kDegPerRad; }

// Distance (deg) in joint space from p to segment a-b, alpha measured the short way.
double joint_segment_distance_deg(const JointVec& p, const JointVec& a, const JointVec& b) {
    JointVec v = b - a;
    v[0] = wrap_pi(v[0]);
    JointVec w = p - a;
    w[0] = wrap_pi(w[0]);
    const double vv = v.squaredNorm();
    double s = vv > 0 ? w.dot(v) / vv : 0.0;
    s = std::clamp(s, 0.0, 1.0);
    JointVec d = w - s * v;
    return d.norm() * kDegPerRad;
}

int time_decimals(int64_t tick_us) { return tick_us % 1000 == 0 ? 3 : 6; }

// Index of the plan that was running at `tick` (-1 before the first plan).
int plan_at(const RunRecord& rec, int64_t tick) {
    int k = -1;
    for (size_t i = 0; i < rec.plans.size(); ++i) {
        if (rec.plans[i].first_tick <= tick) k = static_cast<int>(i);
    }
    return k;
}

}  // namespace

const char* mode_name(int8_t mode) {
    switch (mode) {
        case armsil::status_t::MODE_IDLE: return "idle";
        case armsil::status_t::MODE_TRACKING: return "tracking";
        case armsil::status_t::MODE_HOLDING: return "holding";
        case armsil::status_t::MODE_FAULT: return "fault";
        default: return "unknown";
    }
}

SilResult evaluate_run(const SilSetup& setup, const RunRecord& rec) {
    SilResult r;
    r.status = rec.status;
    r.error = rec.error;
    r.notes = rec.notes;
    r.reached_goal = rec.status == "reached_goal";
    r.scenario = setup.name;
    r.seed = setup.seed;
    r.tolerance_deg = setup.tolerance_rad * kDegPerRad;
    r.plant_substep_s = setup.plant_substep_s;
    r.plant_integrator = integrator_name(setup.plant_integrator);
    r.shaping = setup.shaping == Shaping::kLowpass  ? "lowpass"
                : setup.shaping == Shaping::kLinear ? "linear"
                                                    : "step";
    const double dt = setup.tick_s();
    r.ticks = static_cast<int64_t>(rec.ticks.size());
    r.sim_time_s = static_cast<double>(rec.ticks.size()) * dt;
    r.wall_time_s = rec.wall_time_s;
    r.real_time_factor = rec.wall_time_s > 0 ? r.sim_time_s / rec.wall_time_s : 0.0;
    r.heartbeat_gate_wall_s = rec.heartbeat_gate_wall_s;
    r.startup_wall_s = rec.startup_wall_s;
    r.free_run_ticks = rec.free_run_ticks;
    r.late_actuator_ticks = rec.late_actuator_ticks;
    r.plant_late_ticks = rec.plant_late_ticks;
    r.max_plant_lag_s = rec.max_plant_lag_s;
    if (rec.lockstep_round_trips > 0) {
        r.round_trip_us = 1e6 * rec.lockstep_wall_s / static_cast<double>(rec.lockstep_round_trips);
    }

    // Tracking error: shaped reference vs measured angle, while a plan drives the arm.
    for (const auto& ts : rec.ticks) {
        const auto& st = ts.status;
        if (st.mode != armsil::status_t::MODE_TRACKING && st.mode != armsil::status_t::MODE_HOLDING) {
            continue;
        }
        for (int j = 0; j < 3; ++j) {
            double e = from_q16(st.reference_q16[j]) - from_q16(st.measured_q16[j]);
            if (j == 0) e = wrap_pi(e);
            r.max_tracking_error_deg = std::max(r.max_tracking_error_deg, std::fabs(e) * kDegPerRad);
        }
    }

    // Path deviation: each measured sample against the polyline of the plan
    // in force at that tick, starting from the pose that plan was made from.
    for (size_t i = 0; i < rec.ticks.size(); ++i) {
        const int k = plan_at(rec, static_cast<int64_t>(i));
        if (k < 0) continue;
        const PlanLog& pl = rec.plans[static_cast<size_t>(k)];
        const JointVec p = joints_from_q16(rec.ticks[i].status.measured_q16);
        double best = std::numeric_limits<double>::infinity();
        JointVec prev = pl.start;
        for (const auto& w : pl.waypoints) {
            best = std::min(best, joint_segment_distance_deg(p, prev, w));
            prev = w;
        }
        if (pl.waypoints.empty()) best = joint_segment_distance_deg(p, pl.start, pl.start);
        r.max_path_deviation_euclid_deg = std::max(r.max_path_deviation_euclid_deg, best);
    }

    // The tube: the plant's true angles against the certified polyline.
    const TubeCheck tc = check_tube(setup, rec);
    r.tube_deg = setup.tube_rad * kDegPerRad;
    r.max_path_deviation_deg = tc.max_dev_rad * kDegPerRad;
    r.tube_max_ratio = tc.max_ratio;
    r.tube_breaches = tc.breach_ticks;
    int64_t scaled = 0;
    for (const auto& ts : rec.ticks) {
        scaled += ts.status.mode == armsil::status_t::MODE_TRACKING && ts.status.speed_scale_q16 < 65536;
    }
    r.time_scaled_s = static_cast<double>(scaled) * dt;

    // Waypoints of the plan in force at the end of the run.
    if (!rec.plans.empty()) {
        const PlanLog& last = rec.plans.back();
        r.waypoints_total = static_cast<int>(last.waypoints.size());
        int reached = 0;
        for (size_t i = static_cast<size_t>(std::max<int64_t>(0, last.first_tick));
             i < rec.ticks.size(); ++i) {
            const auto& st = rec.ticks[i].status;
            if (st.plan_id != last.plan_id) continue;
            const int n = st.mode == armsil::status_t::MODE_HOLDING ? st.waypoint_count
                                                                    : st.waypoint_index;
            reached = std::max(reached, n);
        }
        r.waypoints_reached = std::min(reached, r.waypoints_total);
        r.plan_time_ms = rec.plans.front().plan_time_ms;
        r.map_time_ms = rec.plans.front().map_time_ms;
        for (size_t i = 1; i < rec.plans.size(); ++i) {
            r.replan_time_ms += rec.plans[i].map_time_ms + rec.plans[i].plan_time_ms;
        }
        r.replans = static_cast<int>(rec.plans.size()) - 1;
        for (size_t i = static_cast<size_t>(std::max<int64_t>(0, last.first_tick)); i < rec.ticks.size(); ++i) {
            const auto& st = rec.ticks[i].status;
            if (st.plan_id == last.plan_id && st.mode == armsil::status_t::MODE_HOLDING) {
                r.time_to_goal_s = static_cast<double>(i) * dt;
                break;
            }
        }
    }

    r.rejected_auth = rec.rejected_auth;
    r.dropped_messages = rec.dropped_messages;
    if (rec.have_firmware_counters || !rec.ticks.empty()) {
        const auto& st = rec.have_firmware_counters ? rec.firmware_counters : rec.ticks.back().status;
        r.rejected_plans = st.rejected_plans;
        r.rejected_messages = st.rejected_messages;
        r.missed_ticks = st.missed_ticks;
        r.last_error = st.last_error;
        r.fault_flags = st.fault_flags;
        r.firmware_tube_breaches = st.tube_breaches;
    }

    const MotionCheck mc = check_executed_motion(setup, rec);
    r.collision = mc.collision;
    r.min_clearance_m = mc.min_clearance_m;
    r.min_clearance_t_s = static_cast<double>(mc.tick_at_min) * dt;
    return r;
}

std::string trajectory_csv(const SilSetup& setup, const RunRecord& rec) {
    std::string s =
        "t_s,waypoint_index,ref_alpha_deg,ref_sigma_deg,ref_eta_deg,meas_alpha_deg,"
        "meas_sigma_deg,meas_eta_deg,volt_alpha_V,volt_sigma_V,volt_eta_V\n";
    s.reserve(s.size() + rec.ticks.size() * 100);
    const int td = time_decimals(setup.tick_us);
    for (size_t i = 0; i < rec.ticks.size(); ++i) {
        const auto& ts = rec.ticks[i];
        const auto& st = ts.status;
        append_fixed(s, static_cast<double>(st.tick * setup.tick_us) * 1e-6, td);
        s += ',';
        append_int(s, st.waypoint_index);
        for (int j = 0; j < 3; ++j) {
            s += ',';
            append_fixed(s, q16_deg(st.reference_q16[j]), 4);
        }
        for (int j = 0; j < 3; ++j) {
            s += ',';
            append_fixed(s, q16_deg(st.measured_q16[j]), 4);
        }
        for (int j = 0; j < 3; ++j) {
            s += ',';
            append_fixed(s, from_q16(ts.volts_q16[j]), 4);
        }
        s += '\n';
    }
    return s;
}

std::string telemetry_csv(const SilSetup& setup, const RunRecord& rec) {
    std::string s =
        "t_s,mode,err_alpha_deg,err_sigma_deg,err_eta_deg,kp_alpha,kp_sigma,kp_eta,ki_alpha,"
        "ki_sigma,ki_eta,kd_alpha,kd_sigma,kd_eta,clearance_m,dev_alpha_deg,dev_sigma_deg,"
        "dev_eta_deg,tube_ratio,speed_scale\n";
    s.reserve(s.size() + rec.ticks.size() * 180);
    const std::vector<double> clearance = clearance_per_tick(setup, rec);
    const TubeCheck tube = check_tube(setup, rec);
    const int td = time_decimals(setup.tick_us);
    for (size_t i = 0; i < rec.ticks.size(); ++i) {
        const auto& st = rec.ticks[i].status;
        append_fixed(s, static_cast<double>(st.tick * setup.tick_us) * 1e-6, td);
        s += ',';
        append_int(s, st.mode);
        for (int j = 0; j < 3; ++j) {
            s += ',';
            append_fixed(s, q16_deg(st.error_q16[j]), 4);
        }
        for (const int32_t* g : {st.kp_q16, st.ki_q16, st.kd_q16}) {
            for (int j = 0; j < 3; ++j) {
                s += ',';
                append_fixed(s, from_q16(g[j]), 4);
            }
        }
        s += ',';
        append_fixed(s, clearance[i], 6);
        for (int j = 0; j < 3; ++j) {
            s += ',';
            append_fixed(s, tube.per_tick[i].dev[j] * kDegPerRad, 4);
        }
        s += ',';
        append_fixed(s, tube.per_tick[i].ratio, 4);
        s += ',';
        append_fixed(s, from_q16(st.speed_scale_q16), 4);
        s += '\n';
    }
    return s;
}

std::string waypoints_csv(const RunRecord& rec) {
    const bool multi = rec.plans.size() > 1;
    std::string s = multi ? "plan_id,index,alpha_deg,sigma_deg,eta_deg\n"
                          : "index,alpha_deg,sigma_deg,eta_deg\n";
    for (const auto& pl : rec.plans) {
        for (size_t i = 0; i < pl.waypoints.size(); ++i) {
            if (multi) {
                append_int(s, pl.plan_id);
                s += ',';
            }
            append_int(s, static_cast<long long>(i));
            for (int j = 0; j < 3; ++j) {
                s += ',';
                append_fixed(s, pl.waypoints[i][j] * kDegPerRad, 4);
            }
            s += '\n';
        }
    }
    return s;
}

std::string result_json(const SilResult& r) {
    nlohmann::ordered_json j;
    j["status"] = r.status;
    j["reached_goal"] = r.reached_goal;
    j["collision"] = r.collision;
    j["min_clearance_m"] = r.min_clearance_m;
    j["min_clearance_t_s"] = r.min_clearance_t_s;
    j["max_tracking_error_deg"] = r.max_tracking_error_deg;
    auto joints = [](const JointVec& v) { return nlohmann::ordered_json::array({v[0], v[1], v[2]}); };
    j["max_path_deviation_deg"] = joints(r.max_path_deviation_deg);
    j["max_path_deviation_euclid_deg"] = r.max_path_deviation_euclid_deg;
    j["tube_deg"] = joints(r.tube_deg);
    j["tube_max_ratio"] = r.tube_max_ratio;
    j["tube_breaches"] = r.tube_breaches;
    j["firmware_tube_breaches"] = r.firmware_tube_breaches;
    j["time_scaled_s"] = r.time_scaled_s;
    if (r.time_to_goal_s >= 0) {
        j["time_to_goal_s"] = r.time_to_goal_s;
    } else {
        j["time_to_goal_s"] = nullptr;
    }
    j["waypoints_reached"] = r.waypoints_reached;
    j["waypoints_total"] = r.waypoints_total;
    j["plan_time_ms"] = r.plan_time_ms;
    j["map_time_ms"] = r.map_time_ms;
    j["replans"] = r.replans;
    j["replan_time_ms"] = r.replan_time_ms;
    j["sim_time_s"] = r.sim_time_s;
    j["wall_time_s"] = r.wall_time_s;
    j["real_time_factor"] = r.real_time_factor;
    j["round_trip_us"] = r.round_trip_us;
    j["heartbeat_gate_wall_s"] = r.heartbeat_gate_wall_s;
    j["startup_wall_s"] = r.startup_wall_s;
    j["ticks"] = r.ticks;
    j["seed"] = r.seed;
    j["scenario"] = r.scenario;
    j["tolerance_deg"] = r.tolerance_deg;
    j["shaping"] = r.shaping;
    j["plant_substep_s"] = r.plant_substep_s;
    j["plant_integrator"] = r.plant_integrator;
    j["mode"] = r.mode;
    j["rejected_plans"] = r.rejected_plans;
    j["rejected_messages"] = r.rejected_messages;
    j["rejected_auth"] = r.rejected_auth;
    j["missed_ticks"] = r.missed_ticks;
    if (r.free_run_ticks > 0) {
        // Real time (free-running runs only): the firmware's deadline
        // misses are missed_ticks above; these are the plant's side.
        j["free_run"] = {{"ticks", r.free_run_ticks},
                         {"late_actuator_ticks", r.late_actuator_ticks},
                         {"plant_late_ticks", r.plant_late_ticks},
                         {"max_plant_lag_ms", 1e3 * r.max_plant_lag_s}};
    }
    j["last_error"] = r.last_error;
    j["fault_flags"] = r.fault_flags;
    j["dropped_messages"] = r.dropped_messages;
    j["notes"] = r.notes;
    j["command"] = r.command;
    j["error"] = r.error;
    return j.dump(2) + "\n";
}

void write_file_atomic(const std::string& path, const std::string& text) {
    const std::string tmp = path + ".tmp";
    {
        std::ofstream f(tmp, std::ios::binary | std::ios::trunc);
        if (!f) throw std::runtime_error(tmp + ": cannot create: " + std::strerror(errno));
        f.write(text.data(), static_cast<std::streamsize>(text.size()));
        f.close();
        if (!f) throw std::runtime_error(tmp + ": write failed");
    }
    if (std::rename(tmp.c_str(), path.c_str()) != 0) {
        throw std::runtime_error(path + ": cannot rename from " + tmp + ": " + std::strerror(errno));
    }
}

void make_dirs(const std::string& dir) {
    std::string cur;
    for (size_t i = 0; i <= dir.size(); ++i) {
        if (i == dir.size() || dir[i] == '/') {
            if (!cur.empty() && ::mkdir(cur.c_str(), 0755) != 0 && errno != EEXIST) {
                throw std::runtime_error(cur + ": cannot create directory: " + std::strerror(errno));
            }
        }
        if (i < dir.size()) cur += dir[i];
    }
}

void write_run_dir(const std::string& dir, const SilSetup& setup, const RunRecord& rec,
                   const SilResult& result) {
    make_dirs(dir);
    if (!setup.file_text.empty()) write_file_atomic(dir + "/scenario.json", setup.file_text);
    write_file_atomic(dir + "/trajectory.csv", trajectory_csv(setup, rec));
    write_file_atomic(dir + "/telemetry.csv", telemetry_csv(setup, rec));
    write_file_atomic(dir + "/waypoints.csv", waypoints_csv(rec));
    write_file_atomic(dir + "/result.json", result_json(result));
}

}  // namespace armsim::sil
