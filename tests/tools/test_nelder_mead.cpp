/* Nelder-Mead (tools/tune/nelder_mead.cpp), the comparison optimiser, on
 * standard test problems from their classic starting points. */
#include "armsil_test.h"

#include <cmath>
#include <stdexcept>
#include <string>

#include "armtune/nelder_mead.hpp"
#include "tools/opt_test_functions.hpp"

namespace {

const opttest::Problem& problem(const std::string& name) {
    static const std::vector<opttest::Problem> all = opttest::problems();
    for (const auto& p : all)
        if (p.name == name) return p;
    fail_msg("no test problem %s", name.c_str());
    return all.front();
}

void expect_nm_finds(const std::string& name, const armsim::Genome& x0, double tol) {
    const auto& p = problem(name);
    armsim::NelderMeadOptions o;
    const auto r = armsim::nelder_mead_minimise(p.f, x0, armsim::Bounds{}, o);
    const double d = opttest::distance_to_minimum(p, r.best);
    if (d > tol || r.stop != armsim::OptStop::kStalled)
        fail_msg("%s: Nelder-Mead stopped (%s) at distance %.3g from the minimum (tol %.3g) after %ld evaluations",
                 name.c_str(), armsim::opt_stop_name(r.stop), d, tol, r.evaluations);
}

void test_nm_finds_rosenbrock_minimum_from_classic_start(void** s) {
    (void)s;
    expect_nm_finds("rosenbrock", {-1.2, 1.0}, 1e-6);
}
void test_nm_finds_beale_minimum(void** s) { (void)s; expect_nm_finds("beale", {1.0, 1.0}, 1e-6); }
void test_nm_finds_booth_minimum(void** s) { (void)s; expect_nm_finds("booth", {0.0, 0.0}, 1e-6); }
void test_nm_finds_rosenbrock_4d_minimum(void** s) {
    (void)s;
    expect_nm_finds("rosenbrock4", {-1.2, 1.0, -1.2, 1.0}, 1e-4);
}

/* A local method stays in the basin it starts in: from near a cross-in-tray
 * local minimum it does not find the global one (the reason the thesis
 * preferred the GA for the multi-modal arm problem). */
void test_nm_stays_in_the_local_basin_of_a_multimodal_function(void** s) {
    (void)s;
    const auto& p = problem("holder_table");
    armsim::NelderMeadOptions o;
    const auto r = armsim::nelder_mead_minimise(p.f, {0.5, 0.5}, armsim::Bounds{}, o);
    assert_true(r.best_fitness > p.f_min + 1.0);
}

void test_nm_respects_bounds_and_ends_on_the_active_one(void** s) {
    (void)s;
    const auto& p = problem("booth");  // minimum (1, 3) lies outside the box below
    armsim::Bounds b{{-5.0, -5.0}, {5.0, 2.0}};
    bool inside = true;
    auto f = [&](const armsim::Genome& x) {
        if (x[1] > 2.0) inside = false;
        return p.f(x);
    };
    armsim::NelderMeadOptions o;
    const auto r = armsim::nelder_mead_minimise(f, {0.0, 0.0}, b, o);
    assert_true(inside);
    assert_true(std::fabs(r.best[1] - 2.0) < 1e-6);
    // On y = 2: (x - 3)^2 + (2x - 3)^2 is smallest at x = 1.8.
    assert_true(std::fabs(r.best[0] - 1.8) < 1e-5);
}

void test_nm_stops_at_the_evaluation_budget(void** s) {
    (void)s;
    const auto& p = problem("rosenbrock");
    armsim::NelderMeadOptions o;
    o.max_evaluations = 40;
    const auto r = armsim::nelder_mead_minimise(p.f, {-1.2, 1.0}, armsim::Bounds{}, o);
    assert_true(r.stop == armsim::OptStop::kMaxEvaluations);
    assert_true(r.evaluations <= 40);
    assert_true(r.best_fitness < p.f({-1.2, 1.0}));
}

void test_nm_is_identical_with_one_or_two_threads(void** s) {
    (void)s;
    const auto& p = problem("beale");
    armsim::NelderMeadOptions o;
    o.threads = 1;
    const auto r1 = armsim::nelder_mead_minimise(p.f, {1.0, 1.0}, armsim::Bounds{}, o);
    o.threads = 2;
    const auto r2 = armsim::nelder_mead_minimise(p.f, {1.0, 1.0}, armsim::Bounds{}, o);
    assert_true(r1.best == r2.best);
    assert_int_equal(r1.evaluations, r2.evaluations);
}

void test_nm_rejects_bad_input(void** s) {
    (void)s;
    const auto& p = problem("booth");
    armsim::NelderMeadOptions o;
    bool threw = false;
    try {
        armsim::nelder_mead_minimise(p.f, {}, armsim::Bounds{}, o);
    } catch (const std::invalid_argument& e) {
        threw = std::string(e.what()).find("x0") != std::string::npos;
    }
    assert_true(threw);
    o.initial_step = {0.1};
    threw = false;
    try {
        armsim::nelder_mead_minimise(p.f, {0.0, 0.0}, armsim::Bounds{}, o);
    } catch (const std::invalid_argument& e) {
        threw = std::string(e.what()).find("initial_step") != std::string::npos;
    }
    assert_true(threw);
}

}  // namespace

int main(void) {
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_nm_finds_rosenbrock_minimum_from_classic_start),
        cmocka_unit_test(test_nm_finds_beale_minimum),
        cmocka_unit_test(test_nm_finds_booth_minimum),
        cmocka_unit_test(test_nm_finds_rosenbrock_4d_minimum),
        cmocka_unit_test(test_nm_stays_in_the_local_basin_of_a_multimodal_function),
        cmocka_unit_test(test_nm_respects_bounds_and_ends_on_the_active_one),
        cmocka_unit_test(test_nm_stops_at_the_evaluation_budget),
        cmocka_unit_test(test_nm_is_identical_with_one_or_two_threads),
        cmocka_unit_test(test_nm_rejects_bad_input),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
