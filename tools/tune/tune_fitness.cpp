// The tuner's evaluation (armtune/gain_tuner.hpp): the cell grid, each cell's
// step manoeuvres, and the eq. 5.1 fitness of the firmware servo driving the plant.
#include "armtune/gain_tuner.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>

#include "armsim/dynamics.hpp"
#include "armsim/plant.hpp"

namespace armsim {
namespace {

std::int32_t q16_rad(double rad) { return to_q16(rad); }

}  // namespace

// ---- grid and manoeuvres --------------------------------------------------

CellGrid make_cell_grid(const ArmModel& arm, const TuneSettings& s) {
    s.validate();
    CellGrid g;
    g.spacing_deg = s.spacing_deg;
    g.sigma_lo_deg = arm.q_min[1] * kDegPerRad;
    g.eta_lo_deg = arm.q_min[2] * kDegPerRad;
    const double rs = (arm.q_max[1] - arm.q_min[1]) * kDegPerRad;
    const double re = (arm.q_max[2] - arm.q_min[2]) * kDegPerRad;
    // ceil with a tolerance so that 220 / 20 is 11, not 12 after rounding.
    g.n_sigma = std::max(1, int(std::ceil(rs / s.spacing_deg - 1e-9)));
    g.n_eta = std::max(1, int(std::ceil(re / s.spacing_deg - 1e-9)));
    return g;
}

Manoeuvre cell_manoeuvre(const ArmModel& arm, const TuneSettings& s, const CellGrid& g, int i_sigma, int i_eta) {
    const double d = g.spacing_deg * kRadPerDeg;
    auto lower = [&](double lo_deg, int i, int axis) {
        double lo = (lo_deg + i * g.spacing_deg) * kRadPerDeg;
        // Keep the whole step inside the joint range (the tracker refuses
        // waypoints outside it): shift a cell that sticks out back in.
        lo = std::min(lo, arm.q_max[axis] - d);
        return std::max(lo, arm.q_min[axis]);
    };
    Manoeuvre m;
    m.start = JointVec(0.0, lower(g.sigma_lo_deg, i_sigma, 1), lower(g.eta_lo_deg, i_eta, 2));
    m.end = JointVec(s.alpha_step_deg * kRadPerDeg, m.start[1] + d, m.start[2] + d);
    return m;
}

std::vector<Manoeuvre> cell_manoeuvres(const ArmModel& arm, const TuneSettings& s, const CellGrid& g, int i_sigma,
                                       int i_eta) {
    const Manoeuvre up = cell_manoeuvre(arm, s, g, i_sigma, i_eta);
    std::vector<Manoeuvre> ms{up};
    if (s.directions == "both") {
        Manoeuvre down;
        down.start = up.end;
        down.end = up.start;
        ms.push_back(down);
    }
    if (s.alpha_light_step) {
        JointVec best = up.start;
        double m11 = std::numeric_limits<double>::infinity();
        for (int a = 0; a <= 8; ++a)
            for (int b = 0; b <= 8; ++b) {
                const JointVec q(0.0, up.start[1] + (up.end[1] - up.start[1]) * a / 8.0,
                                 up.start[2] + (up.end[2] - up.start[2]) * b / 8.0);
                const double v = mass_matrix(arm, q)(0, 0);
                if (v < m11 - 1e-15) {
                    m11 = v;
                    best = q;
                }
            }
        Manoeuvre light;
        light.start = best;
        light.end = best;
        light.end[0] = up.end[0];
        ms.push_back(light);
    }
    return ms;
}

double cell_fitness(const ArmModel& arm, const TuneSettings& s, const std::vector<Manoeuvre>& ms, const GainSetQ16& g,
                    double cutoff) {
    // Mean of the manoeuvres' eq. 5.1 values; the running sum is compared
    // with n x cutoff so the early exit stays exact for values <= cutoff.
    const double n = double(ms.size());
    double sum = 0.0;
    for (const Manoeuvre& m : ms) {
        sum += step_fitness(arm, s, m, g, n * cutoff - sum);
        if (sum > n * cutoff) break;
    }
    return sum / n;
}

// ---- the evaluation: plant + firmware servo --------------------------------

double step_fitness(const ArmModel& arm, const TuneSettings& s, const Manoeuvre& m, const GainSetQ16& g,
                    double cutoff, StepTrace* trace, const gain_table_t* table) {
    const FwGainTable uniform = FwGainTable::uniform(g);
    servo_cfg_t cfg;
    servo_default_cfg(&cfg);  // 1 kHz, 14-bit encoders, gravity feed-forward on, 2 ms D filter
    cfg.gain_table = table ? table : uniform.table();
    servo_t servo;
    int rc = servo_init(&servo, &cfg);
    if (rc != ARMFW_OK) throw std::runtime_error("step_fitness: servo_init refused the gain table: code " + std::to_string(rc));

    q16_t wp[3];
    for (int j = 0; j < 3; ++j) wp[j] = q16_rad(m.end[j]);
    tracker_plan_t plan{};
    plan.plan_id = 1;
    plan.shaping = TRACKER_SHAPING_STEP;  // the thesis tunes on the raw step response
    plan.tolerance = q16_rad(0.5 * kRadPerDeg);
    for (int j = 0; j < 3; ++j) {
        // The widest tube: the tuner studies the raw step response, which a
        // tube must not shape (a step of up to TRACKER_TUBE_STOP x the tube,
        // 67.5 deg, is taken at once; the cells step 20 deg).
        plan.tube[j] = TRACKER_TOL_MAX;
        plan.max_velocity[j] = Q16_ONE;
        plan.max_accel[j] = Q16_ONE;
    }
    plan.count = 1;
    plan.waypoints = wp;
    // Loaded before the first tick: that tick latches the start pose and the
    // reference steps to the waypoint at once, i.e. the step is at t = 0.
    rc = servo_load_plan(&servo, &plan);
    if (rc != ARMFW_OK) throw std::runtime_error("step_fitness: servo_load_plan refused the step: code " + std::to_string(rc));

    PlantOptions popt;
    popt.integrator = s.plant_integrator;
    Plant plant(arm, popt);
    plant.reset(m.start);
    const double dt = double(cfg.tick_us) * 1e-6;
    const long n = long(std::llround(s.horizon_s / dt));
    const JointVec dq = m.end - m.start;
    const double w = dt / 3.0;  // eq. 5.1: mean over the three joints; x dt: integral form
    double acc = 0.0;
    std::int32_t counts[3];
    q16_t volts[3];
    if (trace) {
        trace->t.reserve(std::size_t(n));
        trace->q.reserve(std::size_t(n));
        trace->ideal.reserve(std::size_t(n));
        trace->volts.reserve(std::size_t(n));
    }
    for (long k = 0; k < n; ++k) {
        const auto c = plant.encoder_counts();
        for (int j = 0; j < 3; ++j) counts[j] = c[j];
        servo_step(&servo, counts, volts);
        const JointVec v(from_q16(volts[0]), from_q16(volts[1]), from_q16(volts[2]));
        plant.step_voltage(v, dt);
        const double t = double(k + 1) * dt;
        const JointVec ideal = m.start + dq * (1.0 - std::exp(-t / s.tau_s));
        const JointVec e = plant.state().q - ideal;
        acc += w * e.squaredNorm();
        if (trace) {
            trace->t.push_back(t);
            trace->q.push_back(plant.state().q);
            trace->ideal.push_back(ideal);
            trace->volts.push_back(v);
        }
        if (acc > cutoff && !trace) break;  // cannot be selected: stop (ga.hpp)
    }
    return acc;
}

}  // namespace armsim
