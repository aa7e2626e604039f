#include "armsim/gain_tuner.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <deque>
#include <fstream>
#include <random>
#include <set>
#include <stdexcept>

#include "armsim/dynamics.hpp"
#include "armsim/ga.hpp"
#include "armsim/nelder_mead.hpp"
#include "armsim/plant.hpp"

namespace armsim {
namespace {

std::uint64_t splitmix64(std::uint64_t x) {
    x += 0x9E3779B97F4A7C15ull;
    x = (x ^ (x >> 30)) * 0xBF58476D1CE4E5B9ull;
    x = (x ^ (x >> 27)) * 0x94D049BB133111EBull;
    return x ^ (x >> 31);
}

// Per-cell seed: independent streams for every (seed, cell).
std::uint64_t cell_seed(std::uint64_t seed, int cell) {
    return splitmix64(splitmix64(seed) ^ (0xD1B54A32D192ED03ull * std::uint64_t(cell + 1)));
}

std::int32_t q16_rad(double rad) { return to_q16(rad); }

[[noreturn]] void bad(const std::string& file, const std::string& path, const std::string& msg) {
    throw std::runtime_error(file + ": " + path + ": " + msg);
}

}  // namespace

// ---- settings -------------------------------------------------------------

nlohmann::json TuneSettings::to_json() const {
    return {{"spacing_deg", spacing_deg},
            {"alpha_step_deg", alpha_step_deg},
            {"tau_s", tau_s},
            {"horizon_s", horizon_s},
            {"directions", directions},
            {"alpha_light_step", alpha_light_step},
            {"optimiser", optimiser},
            {"initial", initial},
            {"seed", seed},
            {"population", population},
            {"first_generations", first_generations},
            {"max_generations", max_generations},
            {"stall_generations", stall_generations},
            {"stall_rel_tol", stall_rel_tol},
            {"first_spread", first_spread},
            {"warm_spread", warm_spread},
            {"nm_max_evaluations", nm_max_evaluations},
            {"first_restarts", first_restarts},
            {"log_kp_min", log_kp_min},
            {"log_kp_max", log_kp_max},
            {"log_ki_min", log_ki_min},
            {"log_ki_max", log_ki_max},
            {"log_kd_min", log_kd_min},
            {"log_kd_max", log_kd_max}};
}

TuneSettings TuneSettings::from_json(const nlohmann::json& j, const std::string& file) {
    TuneSettings s;
    if (!j.is_object()) bad(file, "settings", "expected an object");
    const nlohmann::json ref = s.to_json();
    for (auto it = j.begin(); it != j.end(); ++it)
        if (!ref.contains(it.key())) bad(file, "settings." + it.key(), "unknown setting");
    for (auto it = ref.begin(); it != ref.end(); ++it)
        if (!j.contains(it.key())) bad(file, "settings." + it.key(), "missing");
    auto num = [&](const char* k) {
        const auto& v = j.at(k);
        if (!v.is_number()) bad(file, std::string("settings.") + k, "expected a number, got " + v.dump());
        return v.get<double>();
    };
    auto integer = [&](const char* k) {
        const auto& v = j.at(k);
        if (!v.is_number_integer()) bad(file, std::string("settings.") + k, "expected an integer, got " + v.dump());
        return v.get<long long>();
    };
    auto str = [&](const char* k) {
        const auto& v = j.at(k);
        if (!v.is_string()) bad(file, std::string("settings.") + k, "expected a string, got " + v.dump());
        return v.get<std::string>();
    };
    s.spacing_deg = num("spacing_deg");
    s.alpha_step_deg = num("alpha_step_deg");
    s.tau_s = num("tau_s");
    s.horizon_s = num("horizon_s");
    s.directions = str("directions");
    if (!j.at("alpha_light_step").is_boolean()) bad(file, "settings.alpha_light_step", "expected true or false");
    s.alpha_light_step = j.at("alpha_light_step").get<bool>();
    s.optimiser = str("optimiser");
    s.initial = str("initial");
    if (!j.at("seed").is_number_unsigned() && !j.at("seed").is_number_integer())
        bad(file, "settings.seed", "expected a non-negative integer");
    s.seed = j.at("seed").get<std::uint64_t>();
    s.population = int(integer("population"));
    s.first_generations = int(integer("first_generations"));
    s.max_generations = int(integer("max_generations"));
    s.stall_generations = int(integer("stall_generations"));
    s.stall_rel_tol = num("stall_rel_tol");
    s.first_spread = num("first_spread");
    s.warm_spread = num("warm_spread");
    s.nm_max_evaluations = long(integer("nm_max_evaluations"));
    s.first_restarts = int(integer("first_restarts"));
    s.log_kp_min = num("log_kp_min");
    s.log_kp_max = num("log_kp_max");
    s.log_ki_min = num("log_ki_min");
    s.log_ki_max = num("log_ki_max");
    s.log_kd_min = num("log_kd_min");
    s.log_kd_max = num("log_kd_max");
    try {
        s.validate();
    } catch (const std::invalid_argument& e) {
        throw std::runtime_error(file + ": " + e.what());
    }
    return s;
}

void TuneSettings::validate() const {
    auto need = [](bool ok, const std::string& field, const std::string& what, double got) {
        if (!ok) {
            char buf[64];
            std::snprintf(buf, sizeof buf, "%g", got);
            throw std::invalid_argument("settings." + field + ": expected " + what + ", got " + buf);
        }
    };
    need(spacing_deg >= 1.0 && spacing_deg <= 110.0, "spacing_deg", "a spacing in [1, 110] deg", spacing_deg);
    need(std::fabs(alpha_step_deg) <= 90.0, "alpha_step_deg", "|step| <= 90 deg", alpha_step_deg);
    need(tau_s > 0.0 && tau_s <= 100.0, "tau_s", "a time constant in (0, 100] s", tau_s);
    need(horizon_s >= 0.01 && horizon_s <= 600.0, "horizon_s", "a horizon in [0.01, 600] s", horizon_s);
    if (directions != "up" && directions != "both")
        throw std::invalid_argument("settings.directions: expected \"up\" or \"both\", got \"" + directions + "\"");
    if (optimiser != "ga" && optimiser != "nm")
        throw std::invalid_argument("settings.optimiser: expected \"ga\" or \"nm\", got \"" + optimiser + "\"");
    if (initial != "default" && initial != "random")
        throw std::invalid_argument("settings.initial: expected \"default\" or \"random\", got \"" + initial + "\"");
    need(population >= 10 && population <= 100000, "population", "at least one family of 10 (2 + 2^3)",
         population);
    need(first_generations >= 1, "first_generations", ">= 1", first_generations);
    need(max_generations >= 1, "max_generations", ">= 1", max_generations);
    need(stall_generations >= 0, "stall_generations", ">= 0", stall_generations);
    need(stall_rel_tol >= 0.0 && stall_rel_tol < 1.0, "stall_rel_tol", "a value in [0, 1)", stall_rel_tol);
    need(first_spread > 0.0 && first_spread <= 1.0, "first_spread", "a value in (0, 1]", first_spread);
    need(warm_spread > 0.0 && warm_spread <= 1.0, "warm_spread", "a value in (0, 1]", warm_spread);
    need(first_restarts >= 1 && first_restarts <= 64, "first_restarts", "1..64", first_restarts);
    need(nm_max_evaluations >= 10, "nm_max_evaluations", ">= 10", double(nm_max_evaluations));
    const double kp_cap = std::log10(from_q16(PID_KP_MAX)), ki_cap = std::log10(from_q16(PID_KI_MAX)),
                 kd_cap = std::log10(from_q16(PID_KD_MAX));
    need(log_kp_min < log_kp_max && log_kp_max <= kp_cap && log_kp_min >= -6, "log_kp_max",
         "log_kp_min < log_kp_max <= log10(PID_KP_MAX)", log_kp_max);
    need(log_ki_min < log_ki_max && log_ki_max <= ki_cap && log_ki_min >= -6, "log_ki_max",
         "log_ki_min < log_ki_max <= log10(PID_KI_MAX)", log_ki_max);
    need(log_kd_min < log_kd_max && log_kd_max <= kd_cap && log_kd_min >= -6, "log_kd_max",
         "log_kd_min < log_kd_max <= log10(PID_KD_MAX)", log_kd_max);
}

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

    Plant plant(arm);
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

// ---- genome ---------------------------------------------------------------

GainSetQ16 genome_to_gains(const Genome& x) {
    if (x.size() != 9) throw std::invalid_argument("genome_to_gains: expected 9 genes, got " + std::to_string(x.size()));
    std::array<std::array<double, 3>, 3> g{};
    for (int j = 0; j < 3; ++j)
        for (int k = 0; k < 3; ++k) g[j][k] = std::pow(10.0, x[std::size_t(3 * j + k)]);
    return gains_to_q16(g);
}

Genome gains_to_genome(const GainSetQ16& g) {
    Genome x(9);
    for (int j = 0; j < 3; ++j) {
        const std::int32_t v[3] = {g[j].kp, g[j].ki, g[j].kd};
        for (int k = 0; k < 3; ++k) x[std::size_t(3 * j + k)] = v[k] > 0 ? std::log10(from_q16(v[k])) : -6.0;
    }
    return x;
}

Bounds gain_search_box(const TuneSettings& s) {
    Bounds b;
    for (int j = 0; j < 3; ++j) {
        b.lo.insert(b.lo.end(), {s.log_kp_min, s.log_ki_min, s.log_kd_min});
        b.hi.insert(b.hi.end(), {s.log_kp_max, s.log_ki_max, s.log_kd_max});
    }
    return b;
}

// ---- tuning ---------------------------------------------------------------

CellResult tune_cell(const ArmModel& arm, const TuneSettings& s, const CellGrid& g, int cell, const Genome& x0,
                     int warm_from, const std::vector<Genome>& extra, int threads, const CellProgress& progress) {
    const int is = cell / g.n_eta, ie = cell % g.n_eta;
    const std::vector<Manoeuvre> ms = cell_manoeuvres(arm, s, g, is, ie);
    const Bounds box = gain_search_box(s);
    const Genome start = x0.empty() ? initial_estimate(s, g, cell) : x0;
    // The objective sees the quantised gains the firmware will really use.
    CutoffObjective f = [&arm, &s, ms](const Genome& x, double cutoff) {
        return cell_fitness(arm, s, ms, genome_to_gains(x), cutoff);
    };
    CellResult r;
    r.cell = cell;
    r.warm_from = warm_from;
    if (s.optimiser == "ga") {
        const bool warm = warm_from >= 0;
        // The cold cell's landscape has several basins (e.g. high-Ki and
        // low-Ki solutions); independent restarts from the same estimate
        // make the result far less dependent on luck.  Warm cells start next
        // to a good solution and need one run.
        const int runs = warm ? 1 : s.first_restarts;
        int gen_offset = 0;
        r.fitness = std::numeric_limits<double>::infinity();
        for (int run = 0; run < runs; ++run) {
            GaOptions o;
            o.population = s.population;
            o.chromosomes = {3, 3, 3};  // one chromosome (Kp, Ki, Kd) per joint, Table 5-1
            o.max_generations = warm ? s.max_generations : s.first_generations;
            o.stall_generations = s.stall_generations;
            o.stall_rel_tol = s.stall_rel_tol;
            o.init_spread = warm ? s.warm_spread : s.first_spread;
            o.extra_initial = extra;
            o.seed = splitmix64(cell_seed(s.seed, cell) + std::uint64_t(run));
            o.threads = threads;
            if (progress)
                o.on_generation = [&](const GaProgress& p) {
                    return progress(gen_offset + p.generation, r.evaluations + p.evaluations,
                                    std::min(r.fitness, p.best_fitness));
                };
            const GaResult ga = ga_minimise(f, box, start, o);
            r.generations += ga.generations;
            r.evaluations += ga.evaluations;
            gen_offset += ga.generations;
            if (ga.best_fitness < r.fitness) {
                r.genome = ga.best;
                r.fitness = ga.best_fitness;
                r.stop = ga.stop;
            }
            if (ga.stop == OptStop::kInterrupted) {
                r.stop = OptStop::kInterrupted;
                break;
            }
        }
    } else {
        NelderMeadOptions o;
        o.max_evaluations = s.nm_max_evaluations;
        o.tol_x = 1e-3;  // log10 units: 0.2 % of a gain
        o.tol_f = 1e-7;  // rad^2 s
        o.threads = threads;
        o.initial_step.assign(9, 0.1);  // +0.1 in log10: +26 % on each gain
        if (progress) o.on_iteration = [&](int it, long ev, double best) { return progress(it, ev, best); };
        Objective fp = [&f](const Genome& x) { return f(x, std::numeric_limits<double>::infinity()); };
        const NelderMeadResult nm = nelder_mead_minimise(fp, start, box, o);
        r.genome = nm.best;
        r.fitness = nm.best_fitness;
        r.generations = nm.iterations;
        r.evaluations = nm.evaluations;
        r.stop = nm.stop;
    }
    r.gains = genome_to_gains(r.genome);
    return r;
}

std::vector<std::pair<int, int>> tuning_order(const CellGrid& g, int start) {
    std::vector<std::pair<int, int>> order;
    std::vector<char> seen(std::size_t(g.count()), 0);
    std::deque<int> q;
    q.push_back(start);
    seen[std::size_t(start)] = 1;
    order.push_back({start, -1});
    while (!q.empty()) {
        const int c = q.front();
        q.pop_front();
        const int is = c / g.n_eta, ie = c % g.n_eta;
        const int nb[4][2] = {{is, ie - 1}, {is, ie + 1}, {is - 1, ie}, {is + 1, ie}};
        for (const auto& p : nb) {
            if (p[0] < 0 || p[0] >= g.n_sigma || p[1] < 0 || p[1] >= g.n_eta) continue;
            const int k = g.index(p[0], p[1]);
            if (seen[std::size_t(k)]) continue;
            seen[std::size_t(k)] = 1;
            order.push_back({k, c});
            q.push_back(k);
        }
    }
    return order;
}

int first_cell(const CellGrid& g) {
    int best = 0;
    double bd = 1e300;
    for (int i = 0; i < g.n_sigma; ++i)
        for (int j = 0; j < g.n_eta; ++j) {
            const double d = std::hypot(g.sigma_centre_deg(i), g.eta_centre_deg(j));
            if (d < bd - 1e-9) {
                bd = d;
                best = g.index(i, j);
            }
        }
    return best;
}

Genome initial_estimate(const TuneSettings& s, const CellGrid& g, int cell) {
    const Bounds box = gain_search_box(s);
    if (s.initial == "random") {
        std::mt19937_64 rng(cell_seed(s.seed, -2));
        Genome x(9);
        for (std::size_t i = 0; i < 9; ++i) x[i] = box.lo[i] + double(rng() >> 11) * 0x1.0p-53 * (box.hi[i] - box.lo[i]);
        return x;
    }
    gain_schedule_t gs;
    if (gain_schedule_init(&gs, &gain_table_default) != ARMFW_OK)
        throw std::runtime_error("initial_estimate: gain_table_default is invalid");
    pid_gains_t out[3];
    gain_schedule_lookup(&gs, q16_rad(g.sigma_centre_deg(cell / g.n_eta) * kRadPerDeg),
                         q16_rad(g.eta_centre_deg(cell % g.n_eta) * kRadPerDeg), out);
    GainSetQ16 gq;
    for (int j = 0; j < 3; ++j) gq[j] = GainQ16{out[j].kp, out[j].ki, out[j].kd};
    return box.clamp(gains_to_genome(gq));
}

// ---- checkpoint -------------------------------------------------------------

nlohmann::json cell_result_to_json(const CellResult& r) {
    nlohmann::json g = nlohmann::json::array();
    for (const auto& j : r.gains) g.push_back({j.kp, j.ki, j.kd});
    return {{"cell", r.cell},           {"gains_q16", g},
            {"genome", r.genome},       {"fitness", r.fitness},
            {"generations", r.generations}, {"evaluations", r.evaluations},
            {"stop", opt_stop_name(r.stop)}, {"warm_from", r.warm_from}};
}

CellResult cell_result_from_json(const nlohmann::json& j, const std::string& where) {
    auto fail = [&](const std::string& f, const std::string& m) { throw std::runtime_error(where + "." + f + ": " + m); };
    if (!j.is_object()) throw std::runtime_error(where + ": expected an object");
    for (const char* k : {"cell", "gains_q16", "genome", "fitness", "generations", "evaluations", "stop", "warm_from"})
        if (!j.contains(k)) fail(k, "missing");
    CellResult r;
    if (!j["cell"].is_number_integer()) fail("cell", "expected an integer");
    r.cell = j["cell"].get<int>();
    const auto& g = j["gains_q16"];
    if (!g.is_array() || g.size() != 3) fail("gains_q16", "expected 3 joints of [kp, ki, kd]");
    for (int q = 0; q < 3; ++q) {
        if (!g[q].is_array() || g[q].size() != 3 || !g[q][0].is_number_integer() || !g[q][1].is_number_integer() ||
            !g[q][2].is_number_integer())
            fail("gains_q16[" + std::to_string(q) + "]", "expected 3 integers");
        r.gains[q] = GainQ16{g[q][0].get<std::int32_t>(), g[q][1].get<std::int32_t>(), g[q][2].get<std::int32_t>()};
    }
    const auto& x = j["genome"];
    if (!x.is_array() || x.size() != 9) fail("genome", "expected 9 numbers");
    for (const auto& v : x) {
        if (!v.is_number()) fail("genome", "expected 9 numbers");
        r.genome.push_back(v.get<double>());
    }
    if (!j["fitness"].is_number()) fail("fitness", "expected a number");
    r.fitness = j["fitness"].get<double>();
    if (!j["generations"].is_number_integer()) fail("generations", "expected an integer");
    r.generations = j["generations"].get<int>();
    if (!j["evaluations"].is_number_integer()) fail("evaluations", "expected an integer");
    r.evaluations = j["evaluations"].get<long>();
    if (!j["warm_from"].is_number_integer()) fail("warm_from", "expected an integer");
    r.warm_from = j["warm_from"].get<int>();
    const std::string stop = j["stop"].is_string() ? j["stop"].get<std::string>() : "";
    bool ok = false;
    for (OptStop s : {OptStop::kMaxGenerations, OptStop::kMaxEvaluations, OptStop::kTargetReached, OptStop::kStalled,
                      OptStop::kInterrupted})
        if (stop == opt_stop_name(s)) {
            r.stop = s;
            ok = true;
        }
    if (!ok) fail("stop", "expected a stop reason, got " + j["stop"].dump());
    return r;
}

void save_checkpoint(const std::string& path, const TuneCheckpoint& c) {
    nlohmann::json j;
    j["format"] = "armsil-tune-checkpoint";
    j["version"] = 1;
    j["settings"] = c.settings.to_json();
    nlohmann::json done = nlohmann::json::array();
    for (const auto& r : c.done) done.push_back(cell_result_to_json(r));
    j["done"] = done;
    const std::string tmp = path + ".tmp";
    {
        std::ofstream out(tmp, std::ios::trunc);
        if (!out) throw std::runtime_error(tmp + ": cannot open for writing");
        out << j.dump(1) << "\n";
        if (!out) throw std::runtime_error(tmp + ": write failed");
    }
    if (std::rename(tmp.c_str(), path.c_str()) != 0) throw std::runtime_error(path + ": cannot replace the checkpoint");
}

TuneCheckpoint load_checkpoint(const std::string& path) {
    std::ifstream in(path);
    if (!in) throw std::runtime_error(path + ": cannot open for reading");
    nlohmann::json j;
    try {
        in >> j;
    } catch (const nlohmann::json::exception& e) {
        throw std::runtime_error(path + ": not valid JSON: " + e.what());
    }
    if (!j.is_object() || !j.contains("format") || j["format"] != "armsil-tune-checkpoint")
        throw std::runtime_error(path + ": format: expected \"armsil-tune-checkpoint\"");
    if (!j.contains("version") || j["version"] != 1) throw std::runtime_error(path + ": version: expected 1");
    if (!j.contains("settings")) throw std::runtime_error(path + ": settings: missing");
    if (!j.contains("done") || !j["done"].is_array()) throw std::runtime_error(path + ": done: expected an array");
    TuneCheckpoint c;
    c.settings = TuneSettings::from_json(j["settings"], path);
    std::set<int> seen;
    for (std::size_t i = 0; i < j["done"].size(); ++i) {
        c.done.push_back(cell_result_from_json(j["done"][i], path + ": done[" + std::to_string(i) + "]"));
        if (!seen.insert(c.done.back().cell).second)
            throw std::runtime_error(path + ": done[" + std::to_string(i) + "].cell: cell " +
                                     std::to_string(c.done.back().cell) + " appears twice");
    }
    return c;
}

GainSchedule schedule_from_results(const CellGrid& g, const std::vector<CellResult>& results,
                                   const nlohmann::json& meta) {
    // Breakpoints at the cell centres; an axis of one cell gets a second,
    // identical breakpoint (the firmware needs two).
    const int ns = std::max(2, g.n_sigma), ne = std::max(2, g.n_eta);
    GainSchedule s = make_schedule(ns, g.sigma_centre_deg(0), g.spacing_deg, ne, g.eta_centre_deg(0), g.spacing_deg);
    s.meta = meta;
    std::vector<char> have(std::size_t(g.count()), 0);
    for (const auto& r : results) {
        if (r.cell < 0 || r.cell >= g.count())
            throw std::invalid_argument("schedule_from_results: cell " + std::to_string(r.cell) + " outside the grid");
        have[std::size_t(r.cell)] = 1;
    }
    for (int c = 0; c < g.count(); ++c)
        if (!have[std::size_t(c)])
            throw std::invalid_argument("schedule_from_results: cell " + std::to_string(c) + " was not tuned");
    for (const auto& r : results) {
        const int is = r.cell / g.n_eta, ie = r.cell % g.n_eta;
        for (int a = is; a < (g.n_sigma == 1 ? 2 : is + 1); ++a)
            for (int b = ie; b < (g.n_eta == 1 ? 2 : ie + 1); ++b) {
                SchedulePoint& p = s.at(a, b);
                p.gains = r.gains;
                p.fitness = r.fitness;
                p.generations = r.generations;
                p.evaluations = r.evaluations;
                p.stop = opt_stop_name(r.stop);
                p.warm_from = r.warm_from;
            }
    }
    return s;
}

}  // namespace armsim
