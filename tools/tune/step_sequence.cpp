#include "armtune/step_sequence.hpp"

#include <algorithm>
#include <cmath>
#include <random>
#include <stdexcept>

#include "armsim/parallel_for.hpp"
#include "armsim/plant.hpp"

namespace armsim {
namespace {

double wrap_pi(double a) {
    a = std::fmod(a + kPi, 2.0 * kPi);
    if (a < 0) a += 2.0 * kPi;
    return a - kPi;
}

PathOutcome run_path(const ArmModel& arm, const gain_table_t* table, const StepSeqOptions& o,
                     const std::vector<JointVec>& wps) {
    servo_cfg_t cfg;
    servo_default_cfg(&cfg);
    cfg.gain_table = table;
    if (o.integrator_limit_v >= 0) cfg.integrator_limit_v = to_q16(o.integrator_limit_v);
    servo_t servo;
    int rc = servo_init(&servo, &cfg);
    if (rc != ARMFW_OK) throw std::runtime_error("step sequence: servo_init refused the gain table: code " + std::to_string(rc));
    std::vector<q16_t> flat;
    for (const auto& w : wps)
        for (int j = 0; j < 3; ++j) flat.push_back(to_q16(w[j]));
    tracker_plan_t plan{};
    plan.plan_id = 1;
    plan.shaping = o.shaping;
    plan.tolerance = to_q16(o.tolerance_deg * kRadPerDeg);
    for (int j = 0; j < 3; ++j) {
        // The widest tube: the sequence measures the loop's own tracking,
        // with no obstacle certificate to keep.
        plan.tube[j] = TRACKER_TOL_MAX;
        plan.max_velocity[j] = to_q16(o.max_velocity_rad_s);
        plan.max_accel[j] = to_q16(o.max_accel_rad_s2);
    }
    plan.count = std::uint32_t(wps.size());
    plan.waypoints = flat.data();
    rc = servo_load_plan(&servo, &plan);
    if (rc != ARMFW_OK) throw std::runtime_error("step sequence: servo_load_plan refused the plan: code " + std::to_string(rc));

    Plant plant(arm);
    plant.reset(o.start);
    const double dt = double(cfg.tick_us) * 1e-6;
    const long timeout_ticks = long(std::ceil(o.timeout_per_waypoint_s / dt));
    const long trace_every = o.trace_period_s > 0 ? std::max(1L, long(std::llround(o.trace_period_s / dt))) : 0;

    PathOutcome out;
    out.waypoints.resize(wps.size());
    for (std::size_t i = 0; i < wps.size(); ++i) out.waypoints[i].target = wps[i];
    std::size_t cur = 0;
    long seg_start = 0;
    // Direction each joint approaches the current waypoint from.
    auto approach = [&](std::size_t i, const JointVec& q) {
        JointVec d;
        for (int j = 0; j < 3; ++j) {
            double e = wps[i][j] - q[j];
            if (j == 0) e = wrap_pi(e);
            d[j] = e > 0 ? 1.0 : (e < 0 ? -1.0 : 0.0);
        }
        return d;
    };
    JointVec dir = approach(0, o.start);
    servo_status_t st;
    std::int32_t counts[3];
    q16_t volts[3];
    for (long k = 0;; ++k) {
        const auto c = plant.encoder_counts();
        for (int j = 0; j < 3; ++j) counts[j] = c[j];
        servo_step(&servo, counts, volts);
        servo_get_status(&servo, &st);
        const double t = double(k) * dt;
        const bool holding = st.mode == TRACKER_MODE_HOLDING;
        const std::size_t idx = std::size_t(std::max<int>(0, st.waypoint_index));
        // Waypoints passed at this tick (the tracker moves one per tick).
        while (cur < wps.size() && (idx > cur || (holding && cur + 1 == wps.size()))) {
            out.waypoints[cur].reached = true;
            out.waypoints[cur].time_s = double(k - seg_start) * dt;
            ++out.reached;
            ++cur;
            seg_start = k;
            if (cur < wps.size()) {
                const JointVec qm(from_q16(st.measured_q16[0]), from_q16(st.measured_q16[1]),
                                  from_q16(st.measured_q16[2]));
                dir = approach(cur, qm);
            }
        }
        if (cur >= wps.size()) {
            out.total_time_s = t;
            break;
        }
        // Overshoot: error (waypoint - measured) of the opposite sign to the approach.
        for (int j = 0; j < 3; ++j) {
            const double past = -from_q16(st.error_q16[j]) * dir[j] * kDegPerRad;
            out.waypoints[cur].overshoot_deg = std::max(out.waypoints[cur].overshoot_deg, past);
        }
        if (trace_every && k % trace_every == 0) {
            StepSeqSample smp;
            smp.t = t;
            smp.waypoint = int(cur);
            for (int j = 0; j < 3; ++j) {
                smp.q[j] = from_q16(st.measured_q16[j]);
                smp.ref[j] = from_q16(st.reference_q16[j]);
                smp.volts[j] = from_q16(st.voltage_q16[j]);
                smp.gains[j] = GainQ16{st.kp_q16[j], st.ki_q16[j], st.kd_q16[j]};
            }
            out.trace.push_back(smp);
        }
        if (k - seg_start >= timeout_ticks) {
            out.waypoints[cur].time_s = double(k - seg_start) * dt;
            out.total_time_s = t;
            break;
        }
        plant.step_voltage(JointVec(from_q16(volts[0]), from_q16(volts[1]), from_q16(volts[2])), dt);
    }
    for (const auto& w : out.waypoints) out.max_overshoot_deg = std::max(out.max_overshoot_deg, w.overshoot_deg);
    return out;
}

}  // namespace

std::vector<std::vector<JointVec>> step_sequence_waypoints(const ArmModel& arm, const StepSeqOptions& o) {
    if (o.paths < 1 || o.waypoints < 1 || o.waypoints > int(TRACKER_CAPACITY))
        throw std::invalid_argument("step sequence: need >= 1 path and 1.." + std::to_string(TRACKER_CAPACITY) +
                                    " waypoints per path");
    std::mt19937_64 rng(o.seed);
    auto u = [&rng] { return double(rng() >> 11) * 0x1.0p-53; };  // [0, 1), library-independent
    std::vector<std::vector<JointVec>> paths(std::size_t(o.paths));
    // Stay one Q16.16 lsb inside each end so the firmware's range check
    // (done in Q16.16) can never refuse a drawn waypoint.
    const double lsb = 2.0 / 65536.0;
    for (auto& p : paths) {
        p.resize(std::size_t(o.waypoints));
        for (auto& w : p)
            for (int j = 0; j < 3; ++j) {
                const double lo = arm.q_min[j] + lsb, hi = arm.q_max[j] - lsb;
                w[j] = lo + u() * (hi - lo);
            }
    }
    return paths;
}

std::vector<PathOutcome> run_step_sequence(const ArmModel& arm, const gain_table_t* table, const StepSeqOptions& o) {
    if (!(o.tolerance_deg > 0)) throw std::invalid_argument("step sequence: tolerance must be > 0 deg");
    if (!(o.timeout_per_waypoint_s > 0)) throw std::invalid_argument("step sequence: timeout must be > 0 s");
    const auto paths = step_sequence_waypoints(arm, o);
    std::vector<PathOutcome> out(paths.size());
    parallel_for(paths.size(), o.threads, [&](std::size_t i) { out[i] = run_path(arm, table, o, paths[i]); });
    return out;
}

}  // namespace armsim
