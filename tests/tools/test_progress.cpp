/* The progress/ETA meter (tools/tune/progress.cpp). */
#include "armsil_test.h"

#include <cstdio>
#include <chrono>
#include <cmath>
#include <cstring>
#include <string>
#include <thread>

#include "armtune/progress.hpp"

namespace {

std::string read_all(std::FILE* f) {
    std::fflush(f);
    std::rewind(f);
    std::string s;
    char buf[512];
    std::size_t n;
    while ((n = std::fread(buf, 1, sizeof buf, f)) > 0) s.append(buf, n);
    return s;
}

void test_durations_are_formatted_for_people(void** st) {
    (void)st;
    assert_string_equal(armsim::format_duration(42.4).c_str(), "42s");
    assert_string_equal(armsim::format_duration(187).c_str(), "3m07s");
    assert_string_equal(armsim::format_duration(3720).c_str(), "1h02m");
    assert_string_equal(armsim::format_duration(-1).c_str(), "?");
}

/* ETA = elapsed / (units done in this run) x units left; units done before a
 * resume do not count towards the rate. */
void test_eta_uses_only_work_done_in_this_run(void** st) {
    (void)st;
    armsim::ProgressMeter m(nullptr, 100.0, 0);
    m.set_baseline(50.0);
    assert_true(m.eta(50.0) < 0);  // nothing done yet: unknown
    std::this_thread::sleep_for(std::chrono::milliseconds(200));
    const double e = m.eta(60.0), t = m.elapsed();
    assert_true(std::fabs(e - t / 10.0 * 40.0) < 0.05 * e + 1e-3);
}

/* On a pipe: whole lines, throttled; on a terminal: one line redrawn with \r. */
void test_line_mode_prints_lines_and_tty_mode_redraws(void** st) {
    (void)st;
    std::FILE* f = std::tmpfile();
    armsim::ProgressMeter lines(f, 10.0, 0, 3600.0);
    lines.update(1, "cell 1");
    lines.update(2, "cell 2");  // within the period: suppressed
    lines.finish("done");
    const std::string a = read_all(f);
    assert_true(a.find("cell 1") != std::string::npos);
    assert_true(a.find("cell 2") == std::string::npos);
    assert_true(a.find("done") != std::string::npos);
    assert_true(a.find('\r') == std::string::npos);
    std::fclose(f);
    f = std::tmpfile();
    armsim::ProgressMeter tty(f, 10.0, 1);
    tty.update(5, "half way");
    tty.finish("done");
    const std::string b = read_all(f);
    assert_true(b.find("\r[ 50.0%]") != std::string::npos);
    assert_true(b.find("ETA") != std::string::npos);
    assert_true(b.back() == '\n');
    std::fclose(f);
}

}  // namespace

int main(void) {
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_durations_are_formatted_for_people),
        cmocka_unit_test(test_eta_uses_only_work_done_in_this_run),
        cmocka_unit_test(test_line_mode_prints_lines_and_tty_mode_redraws),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
