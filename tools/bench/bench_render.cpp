// bench_render: render time per frame (arm_render --bench, at the report's
// 1280x720 and other settings) and wall time of a whole report (arm_report)
// per run directory.  Target (docs/reports.md): a full report in under 20 s.
//
//   bench_render [--run DIR]...     (tools/bench/bench_render.sh supplies runs)
//
// OSMesa is linked into arm_render only, so this program times that binary
// rather than linking the renderer itself.
#include <sys/resource.h>
#include <sys/wait.h>

#include <array>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <memory>
#include <string>
#include <vector>

namespace fs = std::filesystem;

namespace {

std::string build_dir() {
    const char* b = std::getenv("ARMSIL_BUILD");
    return b && *b ? b : "build";
}

/** Run a shell command, return its stdout; exit status in *rc. */
std::string capture(const std::string& cmd, int* rc) {
    std::string out;
    FILE* p = popen(cmd.c_str(), "r");
    if (!p) {
        *rc = -1;
        return out;
    }
    std::array<char, 512> buf{};
    while (std::fgets(buf.data(), buf.size(), p)) out += buf.data();
    const int st = pclose(p);
    *rc = WIFEXITED(st) ? WEXITSTATUS(st) : -1;
    return out;
}

std::string quote(const std::string& s) {
    std::string q = "'";
    for (char c : s) q += c == '\'' ? std::string("'\\''") : std::string(1, c);
    return q + "'";
}

}  // namespace

int main(int argc, char** argv) {
    std::vector<std::string> runs;
    for (int i = 1; i < argc; ++i) {
        const std::string a = argv[i];
        if (a == "--run" && i + 1 < argc) {
            runs.push_back(argv[++i]);
        } else {
            std::fprintf(stderr, "usage: bench_render [--run DIR]...\n");
            return 2;
        }
    }
    const std::string bin = build_dir() + "/bin/";
    const std::string render = bin + "arm_render", report = bin + "arm_report";
    if (!fs::exists(render)) {
        std::fprintf(stderr, "bench_render: %s not built\n", render.c_str());
        return 1;
    }
    int status = 0;
    // Still frames of a shipped scenario and of each run (the run adds the
    // executed/planned tubes and ghost poses), at the report's settings and
    // at the cheaper ones, so the cost of antialiasing is visible.
    std::vector<std::string> inputs;
    if (fs::exists("host_sim/scenarios/ch8_5_hole.json")) inputs.push_back("host_sim/scenarios/ch8_5_hole.json");
    for (const auto& r : runs) inputs.push_back(r);
    struct Setting {
        const char* args;
        const char* what;
    };
    const Setting settings[] = {
        {"--size 1280x720 --ss 3", "report still (ss3 = 9 samples/pixel)"},
        {"--size 1280x720 --ss 2", "4 samples/pixel"},
        {"--size 1280x720 --ss 1", "no antialiasing"},
        {"--size 640x360 --ss 2", "report animation frame"},
    };
    for (const auto& in : inputs) {
        for (const auto& s : settings) {
            int rc = 0;
            const std::string out = capture("env -u DISPLAY " + quote(render) + " " + quote(in) + " " + s.args +
                                                " --ghosts 7 --bench 5 2>&1",
                                            &rc);
            std::printf("%-40s %-38s %s", fs::path(in).filename().string().c_str(), s.what,
                        rc == 0 ? out.c_str() : ("FAILED: " + out).c_str());
            if (rc != 0) status = 1;
        }
    }
    // Whole reports, timed end to end (renders, animation, C-space, plots, HTML).
    for (const auto& r : runs) {
        int rc = 0;
        rusage u0{}, u1{};
        getrusage(RUSAGE_CHILDREN, &u0);
        const auto t0 = std::chrono::steady_clock::now();
        const std::string out = capture("env -u DISPLAY " + quote(report) + " " + quote(r) + " 2>&1", &rc);
        const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
        getrusage(RUSAGE_CHILDREN, &u1);
        auto secs = [](const timeval& a, const timeval& b) { return (b.tv_sec - a.tv_sec) + 1e-6 * (b.tv_usec - a.tv_usec); };
        const double cpu = secs(u0.ru_utime, u1.ru_utime) + secs(u0.ru_stime, u1.ru_stime);
        std::printf("report %-34s %6.1f s wall, %5.1f s CPU (all processes) (target < 20 s wall) %s\n",
                    fs::path(r).filename().string().c_str(), s, cpu, rc == 0 ? "" : "FAILED");
        if (rc != 0) {
            std::printf("%s", out.c_str());
            status = 1;
        }
    }
    return status;
}
