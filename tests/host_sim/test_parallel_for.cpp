// parallel_for: every index runs exactly once, results do not depend on the
// thread count, and a failure surfaces as the lowest failing index's
// exception, as a single-threaded run would throw it.
#include <atomic>
#include <chrono>
#include <cstdint>
#include <stdexcept>
#include <string>
#include <thread>
#include <vector>

#include "armsim/parallel_for.hpp"
// CMocka last: its fail() macro would break <ios> member std::ios::fail().
#include "armsil_test.h"

using armsim::parallel_for;

namespace {

// Uneven work, so that with several threads the items finish out of order.
std::uint64_t work(std::size_t i) {
    std::uint64_t x = i * 0x9E3779B97F4A7C15ull + 1;
    for (std::size_t k = 0; k < (i % 7) * 2000; ++k) x = x * 6364136223846793005ull + 1442695040888963407ull;
    return x;
}

}  // namespace

static void test_every_index_runs_once_for_any_thread_count(void** state) {
    (void)state;
    for (int threads : {-1, 0, 1, 2, 3, 8}) {
        for (std::size_t n : {std::size_t(0), std::size_t(1), std::size_t(2), std::size_t(97)}) {
            std::vector<std::atomic<int>> runs(n);
            for (auto& r : runs) r = 0;
            parallel_for(n, threads, [&](std::size_t i) { runs[i].fetch_add(1); });
            for (std::size_t i = 0; i < n; ++i) assert_int_equal(runs[i].load(), 1);
        }
    }
}

static void test_results_by_index_are_identical_on_one_and_two_threads(void** state) {
    (void)state;
    const std::size_t n = 301;
    std::vector<std::uint64_t> one(n), two(n), many(n);
    parallel_for(n, 1, [&](std::size_t i) { one[i] = work(i); });
    parallel_for(n, 2, [&](std::size_t i) { two[i] = work(i); });
    parallel_for(n, 7, [&](std::size_t i) { many[i] = work(i); });
    assert_true(one == two);
    assert_true(one == many);
}

static void test_two_threads_really_run_concurrently(void** state) {
    (void)state;
    // Item 0 waits until item 1 has started: it can only finish if another
    // thread picks item 1 up while item 0 is still running.
    std::atomic<bool> second_started{false};
    bool saw = false;
    parallel_for(2, 2, [&](std::size_t i) {
        if (i == 1) {
            second_started = true;
            return;
        }
        const auto until = std::chrono::steady_clock::now() + std::chrono::seconds(20);
        while (!second_started && std::chrono::steady_clock::now() < until) std::this_thread::yield();
        saw = second_started;
    });
    assert_true(saw);
}

static void test_lowest_failing_index_is_rethrown_whatever_the_thread_count(void** state) {
    (void)state;
    for (int threads : {1, 2, 4}) {
        std::string what;
        try {
            parallel_for(200, threads, [&](std::size_t i) {
                (void)work(i);
                if (i == 37 || i == 38 || i == 150) throw std::runtime_error("item " + std::to_string(i));
            });
        } catch (const std::runtime_error& e) {
            what = e.what();
        }
        assert_string_equal(what.c_str(), "item 37");
    }
}

int main(void) {
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_every_index_runs_once_for_any_thread_count),
        cmocka_unit_test(test_results_by_index_are_identical_on_one_and_two_threads),
        cmocka_unit_test(test_two_threads_really_run_concurrently),
        cmocka_unit_test(test_lowest_failing_index_is_rethrown_whatever_the_thread_count),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
