/* The gain tuner (tools/tune/gain_tuner.cpp): manoeuvres, the eq. 5.1
 * fitness with the firmware servo in the loop, one cell tuned on a small
 * budget, warm-start order, checkpoints and settings validation. */
// Library headers before CMocka: its fail() macro clashes with std::ios::fail().
#include <fstream>
#include <nlohmann/json.hpp>

#include "armsil_test.h"

#include <unistd.h>

#include <cmath>
#include <cstdio>
#include <set>
#include <stdexcept>
#include <string>

#include "armsim/dynamics.hpp"
#include "armtune/gain_tuner.hpp"

using armsim::kDegPerRad;
using armsim::kRadPerDeg;

namespace {

armsim::GainSetQ16 default_gains() {
    pid_gains_t out[3];
    gain_schedule_t gs;
    assert_int_equal(gain_schedule_init(&gs, &gain_table_default), ARMFW_OK);
    gain_schedule_lookup(&gs, 0, 0, out);
    armsim::GainSetQ16 g;
    for (int j = 0; j < 3; ++j) g[j] = armsim::GainQ16{out[j].kp, out[j].ki, out[j].kd};
    return g;
}

void test_default_grid_has_eleven_by_sixteen_twenty_degree_cells(void** st) {
    (void)st;
    const armsim::ArmModel arm;
    const armsim::TuneSettings s;
    const armsim::CellGrid g = armsim::make_cell_grid(arm, s);
    assert_int_equal(g.n_sigma, 11);
    assert_int_equal(g.n_eta, 16);
    assert_true(std::fabs(g.sigma_centre_deg(0) - -30.0) < 1e-9);
    assert_true(std::fabs(g.eta_centre_deg(15) - 130.0) < 1e-9);
    // The first (cold) cell is the one at sigma = eta = -10 (nearest the origin).
    const int f = armsim::first_cell(g);
    assert_true(std::fabs(g.sigma_centre_deg(f / g.n_eta) - -10.0) < 1e-9);
    assert_true(std::fabs(g.eta_centre_deg(f % g.n_eta) - -10.0) < 1e-9);
}

/* Every joint steps across its cell (alpha by the fixed 20 deg), and every
 * manoeuvre stays inside the joint ranges even when the spacing does not
 * divide them. */
void test_manoeuvre_steps_every_joint_across_its_cell_inside_the_ranges(void** st) {
    (void)st;
    const armsim::ArmModel arm;
    for (double spacing : {20.0, 30.0, 45.0}) {
        armsim::TuneSettings s;
        s.spacing_deg = spacing;
        const armsim::CellGrid g = armsim::make_cell_grid(arm, s);
        for (int i = 0; i < g.n_sigma; ++i)
            for (int e = 0; e < g.n_eta; ++e) {
                const armsim::Manoeuvre m = armsim::cell_manoeuvre(arm, s, g, i, e);
                assert_true(std::fabs((m.end[0] - m.start[0]) * kDegPerRad - 20.0) < 1e-9);
                assert_true(std::fabs((m.end[1] - m.start[1]) * kDegPerRad - spacing) < 1e-9);
                assert_true(std::fabs((m.end[2] - m.start[2]) * kDegPerRad - spacing) < 1e-9);
                for (int j = 1; j < 3; ++j) {
                    assert_true(m.start[j] >= arm.q_min[j] - 1e-12 && m.end[j] <= arm.q_max[j] + 1e-12);
                }
                if (spacing == 20.0) {  // divides both ranges: exactly the cell's edges
                    assert_true(std::fabs(m.start[1] * kDegPerRad - (-40.0 + 20 * i)) < 1e-9);
                    assert_true(std::fabs(m.start[2] * kDegPerRad - (-180.0 + 20 * e)) < 1e-9);
                }
            }
    }
}

/* Eq. 5.1 as implemented: the mean over joints of the integral of the
 * squared error against q0 + dq (1 - exp(-t / tau)), recomputed here from
 * the recorded trace; the early exit returns more than the cutoff and never
 * more than the full value, and is exact when the cutoff is not reached. */
void test_fitness_is_the_eq_5_1_error_integral_and_early_exit_is_safe(void** st) {
    (void)st;
    const armsim::ArmModel arm;
    armsim::TuneSettings s;
    s.horizon_s = 2.0;
    const armsim::CellGrid g = armsim::make_cell_grid(arm, s);
    const armsim::Manoeuvre m = armsim::cell_manoeuvre(arm, s, g, 5, 9);
    armsim::StepTrace tr;
    const double f = armsim::step_fitness(arm, s, m, default_gains(), 1e300, &tr);
    assert_int_equal(tr.t.size(), 2000);
    double acc = 0;
    for (std::size_t k = 0; k < tr.t.size(); ++k) {
        const double t = tr.t[k];
        assert_true(std::fabs(t - 0.001 * double(k + 1)) < 1e-12);
        for (int j = 0; j < 3; ++j) {
            const double ideal = m.start[j] + (m.end[j] - m.start[j]) * (1.0 - std::exp(-t / s.tau_s));
            assert_true(std::fabs(tr.ideal[k][j] - ideal) < 1e-12);
            acc += (tr.q[k][j] - ideal) * (tr.q[k][j] - ideal) * 0.001 / 3.0;
        }
    }
    assert_true(std::fabs(acc - f) <= 1e-12 * f);
    const double cut = f / 3.0;
    const double early = armsim::step_fitness(arm, s, m, default_gains(), cut);
    assert_true(early > cut && early <= f);
    assert_true(armsim::step_fitness(arm, s, m, default_gains(), 2.0 * f) == f);
    // Deterministic: the same gains give the same bits.
    assert_true(armsim::step_fitness(arm, s, m, default_gains()) == f);
}

/* The long-step plant (--plant-integrator long) gives the fitness of the
 * 0.1 ms reference to 1e-3 of its value, and the setting survives the JSON
 * of the checkpoint and provenance; the default (fixed) stays out of the
 * JSON so schedules tuned before the option keep their bytes. */
void test_fitness_with_the_long_step_plant_matches_the_reference(void** st) {
    (void)st;
    const armsim::ArmModel arm;
    armsim::TuneSettings s;
    s.horizon_s = 2.0;
    const armsim::CellGrid g = armsim::make_cell_grid(arm, s);
    const armsim::Manoeuvre m = armsim::cell_manoeuvre(arm, s, g, 5, 9);
    const double f = armsim::step_fitness(arm, s, m, default_gains());
    assert_false(s.to_json().contains("plant_integrator"));
    armsim::TuneSettings l = s;
    l.plant_integrator = armsim::Integrator::kLongStep;
    const double fl = armsim::step_fitness(arm, l, m, default_gains());
    assert_true(fl != f);  // a different integrator, not the same code
    assert_true(std::fabs(fl - f) <= 1e-3 * f);
    const nlohmann::json j = l.to_json();
    assert_true(j.at("plant_integrator") == "long");
    assert_true(armsim::TuneSettings::from_json(j, "t.json").plant_integrator == armsim::Integrator::kLongStep);
    nlohmann::json bad = j;
    bad["plant_integrator"] = "fixed";  // the default is spelt by leaving it out
    bool threw = false;
    try {
        (void)armsim::TuneSettings::from_json(bad, "t.json");
    } catch (const std::runtime_error& e) {
        threw = std::string(e.what()).find("settings.plant_integrator") != std::string::npos;
    }
    assert_true(threw);
}

/* The tuner's acceptance test: one cell tuned with a small budget (GA,
 * population 20, <= 10 generations, 3 s horizon, tau 0.25 s) beats the
 * default table's gains on that cell's manoeuvres by a wide margin (the
 * default's uniform gains limit-cycle on the coupled sigma/eta joints; see
 * docs/tuning.md). */
void test_tuned_cell_fitness_is_better_than_the_default_tables(void** st) {
    (void)st;
    const armsim::ArmModel arm;
    armsim::TuneSettings s;
    s.tau_s = 0.25;
    s.horizon_s = 3.0;
    s.population = 20;
    s.first_generations = 10;
    s.first_restarts = 1;
    const armsim::CellGrid g = armsim::make_cell_grid(arm, s);
    const int cell = g.index(6, 4);  // sigma 90, eta -90 deg
    const auto ms = armsim::cell_manoeuvres(arm, s, g, 6, 4);
    const double f_default = armsim::cell_fitness(arm, s, ms, default_gains());
    const armsim::CellResult r = armsim::tune_cell(arm, s, g, cell, {}, -1, {}, 2);
    std::printf("    cell (90, -90): default table fitness %.3e, tuned %.3e rad^2 s (%d generations, %ld evaluations)\n",
                f_default, r.fitness, r.generations, r.evaluations);
    assert_true(r.fitness < 0.5 * f_default);
    // The recorded fitness is that of the quantised gains that go in the table.
    assert_true(armsim::cell_fitness(arm, s, ms, r.gains) == r.fitness);
}

/* The cell's manoeuvres: up, back down, and alpha alone at the pose of least
 * alpha inertia, which a finer search of the cell cannot beat by much. */
void test_cell_manoeuvres_include_the_reverse_step_and_the_lightest_alpha_pose(void** st) {
    (void)st;
    const armsim::ArmModel arm;
    const armsim::TuneSettings s;
    const armsim::CellGrid g = armsim::make_cell_grid(arm, s);
    const int is = 8, ie = 5;  // sigma 120..140, eta -80..-60: lightest inside the cell
    const auto ms = armsim::cell_manoeuvres(arm, s, g, is, ie);
    assert_int_equal(ms.size(), 3);
    assert_true(ms[1].start == ms[0].end && ms[1].end == ms[0].start);
    const armsim::Manoeuvre& l = ms[2];
    assert_true(l.start[1] == l.end[1] && l.start[2] == l.end[2]);
    assert_true(std::fabs((l.end[0] - l.start[0]) * kDegPerRad - 20.0) < 1e-9);
    for (int j = 1; j < 3; ++j) assert_true(l.start[j] >= ms[0].start[j] && l.start[j] <= ms[0].end[j]);
    const double m_light = armsim::mass_matrix(arm, l.start)(0, 0);
    double m_fine = 1e9, m_corner = 1e9;
    for (int a = 0; a <= 40; ++a)
        for (int b = 0; b <= 40; ++b) {
            const armsim::JointVec q(0, ms[0].start[1] + (ms[0].end[1] - ms[0].start[1]) * a / 40.0,
                                     ms[0].start[2] + (ms[0].end[2] - ms[0].start[2]) * b / 40.0);
            const double m = armsim::mass_matrix(arm, q)(0, 0);
            m_fine = std::min(m_fine, m);
            if ((a == 0 || a == 40) && (b == 0 || b == 40)) m_corner = std::min(m_corner, m);
        }
    assert_true(m_light <= 1.05 * m_fine);
    assert_true(m_light < 0.6 * m_corner);  // the two steps' corners alone would miss it
    armsim::TuneSettings thesis;
    thesis.directions = "up";
    thesis.alpha_light_step = false;
    assert_int_equal(armsim::cell_manoeuvres(arm, thesis, g, is, ie).size(), 1);
}

void test_tune_cell_is_identical_with_one_or_two_threads(void** st) {
    (void)st;
    const armsim::ArmModel arm;
    armsim::TuneSettings s;
    s.horizon_s = 1.0;
    s.population = 10;
    s.max_generations = 3;
    const armsim::CellGrid g = armsim::make_cell_grid(arm, s);
    const armsim::Genome x0 = armsim::initial_estimate(s, g, 30);
    const auto a = armsim::tune_cell(arm, s, g, 30, x0, 29, {}, 1);
    const auto b = armsim::tune_cell(arm, s, g, 30, x0, 29, {}, 2);
    assert_true(a.genome == b.genome);
    assert_true(a.fitness == b.fitness);
    assert_int_equal(a.evaluations, b.evaluations);
    s.seed = 2;
    const auto c = armsim::tune_cell(arm, s, g, 30, x0, 29, {}, 2);
    assert_true(c.genome != a.genome);
}

/* Thesis 9.1: each cell starts from an already tuned neighbour. */
void test_tuning_order_visits_every_cell_once_from_a_tuned_neighbour(void** st) {
    (void)st;
    const armsim::ArmModel arm;
    const armsim::TuneSettings s;
    const armsim::CellGrid g = armsim::make_cell_grid(arm, s);
    const auto order = armsim::tuning_order(g, armsim::first_cell(g));
    assert_int_equal(order.size(), g.count());
    assert_int_equal(order[0].second, -1);
    std::set<int> seen;
    for (const auto& o : order) {
        assert_true(seen.insert(o.first).second);
        if (o.second < 0) continue;
        assert_true(seen.count(o.second) == 1);  // tuned before
        const int di = std::abs(o.first / g.n_eta - o.second / g.n_eta);
        const int de = std::abs(o.first % g.n_eta - o.second % g.n_eta);
        assert_int_equal(di + de, 1);  // a 4-neighbour
    }
}

void test_checkpoint_round_trips_and_bad_checkpoints_are_refused(void** st) {
    (void)st;
    armsim::TuneCheckpoint c;
    c.settings.seed = 77;
    c.settings.tau_s = 0.5;
    armsim::CellResult r;
    r.cell = 24;
    r.gains = default_gains();
    r.genome = armsim::gains_to_genome(r.gains);
    r.genome[4] = 0.1 + 1e-13;  // full double precision must survive
    r.fitness = 1.234567890123e-4;
    r.generations = 33;
    r.evaluations = 1290;
    r.stop = armsim::OptStop::kStalled;
    c.done.push_back(r);
    const std::string path = "/tmp/armsil_test_ckpt_" + std::to_string(::getpid()) + ".json";
    armsim::save_checkpoint(path, c);
    const armsim::TuneCheckpoint b = armsim::load_checkpoint(path);
    assert_true(b.settings.to_json() == c.settings.to_json());
    assert_int_equal(b.done.size(), 1);
    assert_true(b.done[0].genome == r.genome);
    assert_true(b.done[0].fitness == r.fitness);
    assert_true(b.done[0].gains[1] == r.gains[1]);
    assert_true(b.done[0].stop == armsim::OptStop::kStalled);
    // A corrupted field is named in the error.
    {
        std::ofstream o(path);
        nlohmann::json j = nlohmann::json::parse(R"({"format":"armsil-tune-checkpoint","version":1})");
        j["settings"] = c.settings.to_json();
        j["settings"]["tau_s"] = -1;
        j["done"] = nlohmann::json::array();
        o << j.dump();
    }
    bool named = false;
    try {
        armsim::load_checkpoint(path);
    } catch (const std::runtime_error& e) {
        named = std::string(e.what()).find("settings.tau_s") != std::string::npos &&
                std::string(e.what()).find(path) != std::string::npos;
    }
    assert_true(named);
    std::remove(path.c_str());
}

void test_settings_out_of_range_are_refused_naming_the_field(void** st) {
    (void)st;
    auto refused = [](armsim::TuneSettings s, const char* field) {
        try {
            s.validate();
        } catch (const std::invalid_argument& e) {
            return std::string(e.what()).find(field) != std::string::npos;
        }
        return false;
    };
    armsim::TuneSettings s;
    s.spacing_deg = 0;
    assert_true(refused(s, "spacing_deg"));
    s = armsim::TuneSettings{};
    s.optimiser = "pso";
    assert_true(refused(s, "optimiser"));
    s = armsim::TuneSettings{};
    s.log_kd_max = 3.0;  // above PID_KD_MAX = 256
    assert_true(refused(s, "log_kd_max"));
    s = armsim::TuneSettings{};
    s.population = 9;  // less than one family of 10
    assert_true(refused(s, "population"));
}

/* The schedule's breakpoints are the cell centres, in the firmware's Q16.16. */
void test_schedule_breakpoints_are_the_cell_centres(void** st) {
    (void)st;
    const armsim::ArmModel arm;
    const armsim::TuneSettings s;
    const armsim::CellGrid g = armsim::make_cell_grid(arm, s);
    std::vector<armsim::CellResult> res(std::size_t(g.count()));
    for (int c = 0; c < g.count(); ++c) res[std::size_t(c)].cell = c;
    const armsim::GainSchedule sc = armsim::schedule_from_results(g, res, {});
    assert_int_equal(sc.n_sigma, 11);
    assert_int_equal(sc.n_eta, 16);
    assert_int_equal(sc.sigma0, armsim::to_q16(-30.0 * kRadPerDeg));
    assert_int_equal(sc.sigma_step, armsim::to_q16(20.0 * kRadPerDeg));
    assert_int_equal(sc.eta0, armsim::to_q16(-170.0 * kRadPerDeg));
    res.pop_back();
    bool threw = false;
    try {
        armsim::schedule_from_results(g, res, {});
    } catch (const std::invalid_argument&) {
        threw = true;
    }
    assert_true(threw);
}

}  // namespace

int main(void) {
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_default_grid_has_eleven_by_sixteen_twenty_degree_cells),
        cmocka_unit_test(test_manoeuvre_steps_every_joint_across_its_cell_inside_the_ranges),
        cmocka_unit_test(test_fitness_is_the_eq_5_1_error_integral_and_early_exit_is_safe),
        cmocka_unit_test(test_fitness_with_the_long_step_plant_matches_the_reference),
        cmocka_unit_test(test_tuned_cell_fitness_is_better_than_the_default_tables),
        cmocka_unit_test(test_cell_manoeuvres_include_the_reverse_step_and_the_lightest_alpha_pose),
        cmocka_unit_test(test_tune_cell_is_identical_with_one_or_two_threads),
        cmocka_unit_test(test_tuning_order_visits_every_cell_once_from_a_tuned_neighbour),
        cmocka_unit_test(test_checkpoint_round_trips_and_bad_checkpoints_are_refused),
        cmocka_unit_test(test_settings_out_of_range_are_refused_naming_the_field),
        cmocka_unit_test(test_schedule_breakpoints_are_the_cell_centres),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
