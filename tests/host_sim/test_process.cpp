// Process groups for the SIL runner (host_sim/src/sil/process.cpp): exit codes
// and signals reported, and stop_all leaving nothing behind, even a child
// that ignores SIGTERM or one that started children of its own.
#include <signal.h>
#include <unistd.h>

#include <cerrno>
#include <cstdio>
#include <cstdlib>
#include <string>
#include <vector>

#include "armsim/process.hpp"

#include "armsil_test.h"  // last: CMocka's fail() macro clashes with <ios>

using armsim::ChildExit;
using armsim::ProcessGroup;

namespace {

// Running (not a zombie waiting for its new parent to reap it).
bool alive(long pid) {
    if (kill(static_cast<pid_t>(pid), 0) != 0) return false;
    FILE* f = std::fopen(("/proc/" + std::to_string(pid) + "/stat").c_str(), "r");
    if (!f) return false;
    char state = '?';
    const int n = std::fscanf(f, "%*d %*s %c", &state);
    std::fclose(f);
    return n == 1 && state != 'Z' && state != 'X';
}

std::vector<ChildExit> wait_all(ProcessGroup& pg, double max_s) {
    std::vector<ChildExit> out;
    for (int i = 0; i < static_cast<int>(max_s * 100) && pg.running_count() > 0; ++i) {
        const auto e = pg.poll();
        out.insert(out.end(), e.begin(), e.end());
        usleep(10000);
    }
    return out;
}

void test_exit_status_and_killing_signal_are_reported(void** state) {
    (void)state;
    ProcessGroup pg;
    pg.spawn("three", {"/bin/sh", "-c", "exit 3"}, "");
    const pid_t k = pg.spawn("killed", {"/bin/sh", "-c", "kill -9 $$"}, "");
    const auto ex = wait_all(pg, 10);
    assert_int_equal(ex.size(), 2);
    for (const auto& e : ex) {
        if (e.pid == k) {
            assert_true(e.signaled);
            assert_int_equal(e.code, SIGKILL);
        } else {
            assert_false(e.signaled);
            assert_int_equal(e.code, 3);
            assert_string_equal(e.describe().c_str(), "exited with status 3");
        }
    }
}

void test_stop_all_leaves_no_process_even_one_ignoring_sigterm_or_with_children(void** state) {
    (void)state;
    ProcessGroup pg;
    char tmpl[] = "/tmp/armsil_pg_XXXXXX";
    const int fd = mkstemp(tmpl);
    assert_true(fd >= 0);
    close(fd);
    const std::string pidfile = tmpl;
    const pid_t stubborn = pg.spawn("stubborn", {"/bin/sh", "-c", "trap '' TERM; sleep 60"}, "");
    // A grandchild the group must also take down.
    pg.spawn("parent", {"/bin/sh", "-c", "sleep 60 & echo $! > " + pidfile + "; wait"}, "");
    usleep(300000);
    FILE* f = std::fopen(pidfile.c_str(), "r");
    assert_non_null(f);
    long grandchild = 0;
    assert_int_equal(std::fscanf(f, "%ld", &grandchild), 1);
    std::fclose(f);
    std::remove(pidfile.c_str());
    assert_true(alive(grandchild));

    const auto ex = pg.stop_all(0.5);
    assert_int_equal(pg.running_count(), 0);
    assert_int_equal(ex.size(), 2);
    assert_false(alive(stubborn));
    usleep(100000);  // the SIGKILL to the group reaches the grandchild
    assert_false(alive(grandchild));
}

void test_exec_failure_shows_as_status_127(void** state) {
    (void)state;
    ProcessGroup pg;
    pg.spawn("missing", {"/nonexistent/program"}, "");
    const auto ex = wait_all(pg, 10);
    assert_int_equal(ex.size(), 1);
    assert_int_equal(ex[0].code, 127);
}

// docs/security.md: the secret reaches only the child it is for, through the
// descriptor its variable names, and is on no command line or in no value.
void test_a_secret_reaches_only_its_child_through_an_inherited_pipe(void** state) {
    (void)state;
    char dir[] = "/tmp/armsil_secret_XXXXXX";
    assert_non_null(mkdtemp(dir));
    const std::string d(dir);
    ProcessGroup pg;
    armsim::InheritedSecret sec{"ARMSIL_TEST_FD", {'k', 'e', 'y', 0x01, 0xfe, 'x'}};
    // The child reads its secret and records its environment; a sibling
    // started after it looks for any pipe it might have inherited.
    pg.spawn("with", {"/bin/sh", "-c", "cat <&$ARMSIL_TEST_FD > " + d + "/got; env > " + d + "/env"}, "", &sec);
    pg.spawn("without", {"/bin/sh", "-c", "ls -l /proc/self/fd > " + d + "/pipes; env > " + d + "/env2"},
             "");
    const auto ex = wait_all(pg, 10);
    assert_int_equal(ex.size(), 2);
    auto slurp = [](const std::string& p) {
        std::string s;
        if (FILE* f = std::fopen(p.c_str(), "rb")) {
            char b[4096];
            size_t n;
            while ((n = std::fread(b, 1, sizeof b, f)) > 0) s.append(b, n);
            std::fclose(f);
        }
        return s;
    };
    assert_true(slurp(d + "/got") == std::string(sec.bytes.begin(), sec.bytes.end()));
    assert_true(slurp(d + "/env").find("ARMSIL_TEST_FD=") != std::string::npos);
    assert_true(slurp(d + "/env").find("key") == std::string::npos);
    assert_true(slurp(d + "/env2").find("ARMSIL_TEST_FD") == std::string::npos);
    // The sibling does not hold the descriptor the secret came on.
    const std::string env = slurp(d + "/env");
    const size_t at = env.find("ARMSIL_TEST_FD=");
    const std::string fdn = env.substr(at + 15, env.find('\n', at) - at - 15);
    assert_true(slurp(d + "/pipes").find(" " + fdn + " -> pipe:") == std::string::npos);
    for (const char* f : {"/got", "/env", "/env2", "/pipes"}) ::unlink((d + f).c_str());
    ::rmdir(dir);
}

}  // namespace

int main() {
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_exit_status_and_killing_signal_are_reported),
        cmocka_unit_test(test_stop_all_leaves_no_process_even_one_ignoring_sigterm_or_with_children),
        cmocka_unit_test(test_exec_failure_shows_as_status_127),
        cmocka_unit_test(test_a_secret_reaches_only_its_child_through_an_inherited_pipe),
    };
    return cmocka_run_group_tests(tests, nullptr, nullptr);
}
