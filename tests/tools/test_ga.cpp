/* The Table 5-1 genetic algorithm (tools/tune/ga.cpp) on standard test
 * problems with known minima, and its structural promises: elitism, family
 * sizes, seeding, thread-count independence, bad-input errors. */
#include "armsil_test.h"

#include <atomic>
#include <cmath>
#include <cstdio>
#include <stdexcept>
#include <string>

#include "armtune/ga.hpp"
#include "tools/opt_test_functions.hpp"

namespace {

const opttest::Problem& problem(const std::string& name) {
    static const std::vector<opttest::Problem> all = opttest::problems();
    for (const auto& p : all)
        if (p.name == name) return p;
    fail_msg("no test problem %s", name.c_str());
    return all.front();
}

/* Default settings (population 50, 300 generations, one gene per chromosome,
 * random initial estimate), seeds 1..5: every run must end within tol of a
 * known minimiser and within ftol of the minimum value. */
void expect_ga_finds(const std::string& name, double tol, double ftol) {
    const auto& p = problem(name);
    for (std::uint64_t seed = 1; seed <= 5; ++seed) {
        armsim::GaOptions o;
        o.seed = seed;
        o.stall_generations = 0;  // run the full thesis budget of 300 generations
        const auto r = armsim::ga_minimise(p.f, p.box, {}, o);
        const double d = opttest::distance_to_minimum(p, r.best);
        if (d > tol || r.best_fitness - p.f_min > ftol)
            fail_msg("%s seed %llu: GA ended at distance %.3g (tol %.3g), f - f_min = %.3g (tol %.3g)",
                     name.c_str(), (unsigned long long)seed, d, tol, r.best_fitness - p.f_min, ftol);
    }
}

void test_ga_finds_rosenbrock_minimum(void** s) { (void)s; expect_ga_finds("rosenbrock", 1e-2, 1e-4); }
void test_ga_finds_beale_minimum(void** s) { (void)s; expect_ga_finds("beale", 1e-3, 1e-6); }
void test_ga_finds_booth_minimum(void** s) { (void)s; expect_ga_finds("booth", 1e-3, 1e-6); }
void test_ga_finds_matyas_minimum(void** s) { (void)s; expect_ga_finds("matyas", 1e-3, 1e-6); }
void test_ga_finds_three_hump_camel_minimum(void** s) { (void)s; expect_ga_finds("three_hump_camel", 1e-3, 1e-6); }
void test_ga_finds_a_himmelblau_minimum(void** s) { (void)s; expect_ga_finds("himmelblau", 1e-3, 1e-6); }
void test_ga_finds_easom_needle_in_flat_plain(void** s) { (void)s; expect_ga_finds("easom", 1e-3, 1e-6); }
void test_ga_finds_a_cross_in_tray_minimum(void** s) { (void)s; expect_ga_finds("cross_in_tray", 1e-3, 1e-6); }
void test_ga_finds_a_holder_table_minimum(void** s) { (void)s; expect_ga_finds("holder_table", 1e-3, 1e-5); }

/* Elitism: the parents survive unchanged, so the best never gets worse. */
void test_ga_best_fitness_never_increases(void** s) {
    (void)s;
    const auto& p = problem("rosenbrock");
    armsim::GaOptions o;
    o.seed = 7;
    o.max_generations = 120;
    const auto r = armsim::ga_minimise(p.f, p.box, {-3, 4}, o);
    assert_true(r.history.size() == std::size_t(r.generations));
    for (std::size_t i = 1; i < r.history.size(); ++i) assert_true(r.history[i] <= r.history[i - 1]);
    assert_true(r.history.back() < r.history.front());
    assert_true(r.best_fitness == p.f(r.best));
}

/* Table 5-1 families for the arm's 3 chromosomes x 3 genes: 2 parents + 8
 * children, 5 families in a population of 50, so every generation after the
 * first evaluates exactly 40 new individuals. */
void test_ga_three_chromosome_families_evaluate_forty_children_per_generation(void** s) {
    (void)s;
    armsim::Bounds b{armsim::Genome(9, -1.0), armsim::Genome(9, 1.0)};
    auto sphere = [](const armsim::Genome& x) {
        double v = 0;
        for (double xi : x) v += xi * xi;
        return v;
    };
    armsim::GaOptions o;
    o.chromosomes = {3, 3, 3};
    o.max_generations = 12;
    o.stall_generations = 0;
    const auto r = armsim::ga_minimise(sphere, b, {}, o);
    assert_int_equal(r.generations, 12);
    assert_int_equal(r.evaluations, 50 + 40 * 11);
    assert_true(r.stop == armsim::OptStop::kMaxGenerations);
    // 9-D sphere from a random start: the GA makes real progress in 12 generations.
    assert_true(r.history.back() < 0.1 * r.history.front());
}

/* The initial estimate is the first individual, unmutated: a warm start at
 * the optimum can only be kept. */
void test_ga_warm_start_at_the_optimum_is_kept(void** s) {
    (void)s;
    const auto& p = problem("booth");
    armsim::GaOptions o;
    o.max_generations = 5;
    const auto r = armsim::ga_minimise(p.f, p.box, {1, 3}, o);
    assert_true(r.history.front() == 0.0);
    assert_true(r.best_fitness == 0.0);
}

void test_ga_same_seed_gives_identical_result_with_one_or_two_threads(void** s) {
    (void)s;
    const auto& p = problem("beale");
    armsim::GaOptions o;
    o.seed = 42;
    o.max_generations = 60;
    o.threads = 1;
    const auto r1 = armsim::ga_minimise(p.f, p.box, {}, o);
    o.threads = 2;
    const auto r2 = armsim::ga_minimise(p.f, p.box, {}, o);
    assert_true(r1.best == r2.best);
    assert_true(r1.history == r2.history);
    assert_int_equal(r1.evaluations, r2.evaluations);
    o.seed = 43;
    const auto r3 = armsim::ga_minimise(p.f, p.box, {}, o);
    assert_true(r3.history != r1.history);  // the seed really drives the search
}

/* Early exit above the worst parent's fitness changes nothing but the work:
 * same best, same history, same evaluation count, fewer terms computed. */
void test_ga_early_exit_objective_gives_the_identical_run(void** s) {
    (void)s;
    // A sum of 200 non-negative terms, like the step-response fitness.
    auto term = [](const armsim::Genome& x, int k) {
        const double t = 0.01 * k;
        const double e = x[0] * std::exp(-x[1] * t) - std::exp(-2.0 * t) * (1.0 + 0.5 * std::sin(3 * t));
        return e * e;
    };
    std::atomic<long> full_terms{0}, cut_terms{0};
    armsim::Objective plain = [&](const armsim::Genome& x) {
        double acc = 0;
        for (int k = 0; k < 200; ++k) acc += term(x, k);
        full_terms += 200;
        return acc;
    };
    armsim::CutoffObjective early = [&](const armsim::Genome& x, double cutoff) {
        double acc = 0;
        for (int k = 0; k < 200; ++k) {
            acc += term(x, k);
            ++cut_terms;
            if (acc > cutoff) break;
        }
        return acc;
    };
    armsim::Bounds b{{0.0, 0.0}, {5.0, 10.0}};
    armsim::GaOptions o;
    o.seed = 3;
    o.max_generations = 80;
    o.threads = 2;
    const auto r1 = armsim::ga_minimise(plain, b, {}, o);
    const auto r2 = armsim::ga_minimise(early, b, {}, o);
    assert_true(r1.best == r2.best);
    assert_true(r1.history == r2.history);
    assert_int_equal(r1.evaluations, r2.evaluations);
    assert_true(cut_terms.load() < full_terms.load() * 9 / 10);
}

void test_ga_stops_when_target_reached_or_stalled(void** s) {
    (void)s;
    const auto& p = problem("booth");
    armsim::GaOptions o;
    o.target_fitness = 1e-3;
    auto r = armsim::ga_minimise(p.f, p.box, {}, o);
    assert_true(r.stop == armsim::OptStop::kTargetReached);
    assert_true(r.best_fitness <= 1e-3);
    assert_true(r.generations < 300);
    // A constant objective never improves: stop after the stall window.
    armsim::GaOptions o2;
    o2.stall_generations = 10;
    r = armsim::ga_minimise([](const armsim::Genome&) { return 1.0; }, p.box, {}, o2);
    assert_true(r.stop == armsim::OptStop::kStalled);
    assert_int_equal(r.generations, 11);
}

void test_ga_callback_can_interrupt(void** s) {
    (void)s;
    const auto& p = problem("rosenbrock");
    armsim::GaOptions o;
    int calls = 0;
    o.on_generation = [&](const armsim::GaProgress& g) {
        ++calls;
        assert_true(g.best != nullptr);
        return g.generation < 3;
    };
    const auto r = armsim::ga_minimise(p.f, p.box, {}, o);
    assert_true(r.stop == armsim::OptStop::kInterrupted);
    assert_int_equal(r.generations, 3);
    assert_int_equal(calls, 3);
}

void test_ga_children_stay_inside_the_bounds(void** s) {
    (void)s;
    armsim::Bounds b{{0.0, -2.0}, {1.0, -1.0}};
    bool inside = true;
    auto f = [&](const armsim::Genome& x) {
        if (x[0] < 0.0 || x[0] > 1.0 || x[1] < -2.0 || x[1] > -1.0) inside = false;
        return -x[0] - x[1];  // optimum on the corner (1, -1)
    };
    armsim::GaOptions o;
    o.max_generations = 100;
    const auto r = armsim::ga_minimise(f, b, {}, o);
    assert_true(inside);
    assert_true(std::fabs(r.best[0] - 1.0) < 1e-3 && std::fabs(r.best[1] + 1.0) < 1e-3);
}

template <class F>
bool throws_invalid(F fn, const char* needle) {
    try {
        fn();
    } catch (const std::invalid_argument& e) {
        return std::string(e.what()).find(needle) != std::string::npos;
    }
    return false;
}

void test_ga_rejects_bad_configuration_with_named_field(void** s) {
    (void)s;
    const auto& p = problem("booth");
    armsim::GaOptions o;
    o.chromosomes = {1, 2};
    assert_true(throws_invalid([&] { armsim::ga_minimise(p.f, p.box, {}, o); }, "chromosomes"));
    armsim::GaOptions o2;
    o2.population = 5;  // family of 2 + 2^2 = 6 does not fit
    assert_true(throws_invalid([&] { armsim::ga_minimise(p.f, p.box, {}, o2); }, "population"));
    armsim::GaOptions o3;
    assert_true(throws_invalid([&] { armsim::ga_minimise(p.f, p.box, {1, 2, 3}, o3); }, "x0"));
    armsim::Bounds bad{{0, 1}, {1, 1}};
    assert_true(throws_invalid([&] { armsim::ga_minimise(p.f, bad, {}, o3); }, "bounds[1]"));
}

}  // namespace

int main(void) {
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_ga_finds_rosenbrock_minimum),
        cmocka_unit_test(test_ga_finds_beale_minimum),
        cmocka_unit_test(test_ga_finds_booth_minimum),
        cmocka_unit_test(test_ga_finds_matyas_minimum),
        cmocka_unit_test(test_ga_finds_three_hump_camel_minimum),
        cmocka_unit_test(test_ga_finds_a_himmelblau_minimum),
        cmocka_unit_test(test_ga_finds_easom_needle_in_flat_plain),
        cmocka_unit_test(test_ga_finds_a_cross_in_tray_minimum),
        cmocka_unit_test(test_ga_finds_a_holder_table_minimum),
        cmocka_unit_test(test_ga_best_fitness_never_increases),
        cmocka_unit_test(test_ga_three_chromosome_families_evaluate_forty_children_per_generation),
        cmocka_unit_test(test_ga_warm_start_at_the_optimum_is_kept),
        cmocka_unit_test(test_ga_same_seed_gives_identical_result_with_one_or_two_threads),
        cmocka_unit_test(test_ga_early_exit_objective_gives_the_identical_run),
        cmocka_unit_test(test_ga_stops_when_target_reached_or_stalled),
        cmocka_unit_test(test_ga_callback_can_interrupt),
        cmocka_unit_test(test_ga_children_stay_inside_the_bounds),
        cmocka_unit_test(test_ga_rejects_bad_configuration_with_named_field),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
