// bench_peer: the certified planner (arm_plan's pipeline, lazy and full map)
// against OMPL 1.5 RRTConnect (+ its path simplifier) and PRM, side by side
// in one run, on the shipped ch8 scenes and 50 seeded random scenes
// (armsim/random_scene.hpp defaults: 1-6 spheres of radius 0.05-0.25 m).
//
// OMPL's state validity checker is the project's independent collision
// checker (armsim/collision_check.hpp): link capsules, the metric margin,
// self-collision; motion checked at 0.1 deg.  Path lengths are the weighted
// joint-space length of the returned polyline (alpha the short way), the
// same measure for every planner.  Built and run by `make bench-peer` only
// (OMPL is a bench-only dependency).
//
//   bench_peer [--scenes N] [--seed S] [--timeout S] [--no-rss] [--before ARM_PLAN [--after ARM_PLAN]]
//
// --before: also run an older build's arm_plan (and --after, default
// build/bin/arm_plan, this one) as child processes on every scene, lazy A*,
// interleaved, and compare the plan times they print (old vs new in one run).
#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <map>
#include <string>
#include <vector>

#include <ompl/base/SpaceInformation.h>
#include <ompl/base/spaces/RealVectorStateSpace.h>
#include <ompl/base/spaces/SO2StateSpace.h>
#include <ompl/geometric/PathSimplifier.h>
#include <ompl/geometric/SimpleSetup.h>
#include <ompl/geometric/planners/prm/PRM.h>
#include <ompl/geometric/planners/rrt/RRTConnect.h>
#include <ompl/util/Console.h>
#include <ompl/util/RandomNumbers.h>

#include "armsim/collision_check.hpp"
#include "armsim/kinematics.hpp"
#include "armsim/planner.hpp"
#include "armsim/random_scene.hpp"
#include "armsim/scenario.hpp"

namespace ob = ompl::base;
namespace og = ompl::geometric;
using namespace armsim;

namespace {

struct Run {
    bool ok = false;
    double ms = 0;
    double length = 0;
};

double now_ms() {
    return std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now().time_since_epoch()).count();
}

double poly_length(const std::vector<JointVec>& p, const JointVec& w) {
    double L = 0;
    for (size_t i = 1; i < p.size(); ++i) L += joint_distance(p[i - 1], p[i], w);
    return L;
}

ArmCheckOptions checker_options(const PlannerConfig& cfg) {
    ArmCheckOptions o;
    o.required_clearance_m = cfg.clearance.margin.metric_m();
    o.base_column_radius_m = cfg.clearance.self.column_radius_m;
    o.base_column_height_m = cfg.clearance.self.column_height_m;
    o.self_collision = cfg.clearance.self.enabled;
    return o;
}

Run run_armsim(const Scenario& sc, bool lazy, PlannerKind kind, double spacing_deg) {
    PlannerConfig cfg = planner_config(sc);
    cfg.lazy_map = lazy;
    cfg.planner = kind;
    cfg.spacing_deg = spacing_deg;
    const double t0 = now_ms();
    const Planner p(sc.planning_arm, sc.obstacles, cfg);
    const PlanResult r = p.plan(sc.start, sc.goal);
    Run out;
    out.ms = now_ms() - t0;
    out.ok = r.status == PlanStatus::kSolved;
    out.length = r.path_length_rad;
    return out;
}

JointVec endpoint_q(const Scenario& sc, const Endpoint& e) {
    if (!e.is_position) return e.q;
    const auto s = inverse_kinematics(sc.planning_arm, e.p);
    return s.empty() ? JointVec(0, 0, 0) : s.front();
}

Run run_ompl(const Scenario& sc, bool prm, double timeout_s, unsigned seed) {
    const PlannerConfig cfg = planner_config(sc);
    ArmModel arm = sc.planning_arm;
    arm.link_radius = cfg.clearance.link_radius_m;
    const ArmChecker checker(arm, sc.obstacles, checker_options(cfg));
    const double need = cfg.clearance.margin.metric_m();

    auto so2 = std::make_shared<ob::SO2StateSpace>();
    auto rv = std::make_shared<ob::RealVectorStateSpace>(2);
    ob::RealVectorBounds b(2);
    for (int j = 1; j < 3; ++j) {
        b.setLow(j - 1, arm.q_min[j]);
        b.setHigh(j - 1, arm.q_max[j]);
    }
    rv->setBounds(b);
    auto space = std::make_shared<ob::CompoundStateSpace>();
    space->addSubspace(so2, 1.0);
    space->addSubspace(rv, 1.0);
    og::SimpleSetup ss(space);
    const auto to_q = [](const ob::State* s) {
        const auto* c = s->as<ob::CompoundState>();
        const double a = c->as<ob::SO2StateSpace::StateType>(0)->value;
        const double* v = c->as<ob::RealVectorStateSpace::StateType>(1)->values;
        return JointVec(a, v[0], v[1]);
    };
    ss.setStateValidityChecker([&](const ob::State* s) {
        const Clearance c = checker.clearance(to_q(s));
        return c.obstacle_m >= need && c.self_m >= 0;
    });
    // 0.1 deg of motion in the space's metric (the longest extent).
    ss.getSpaceInformation()->setStateValidityCheckingResolution(0.1 * kRadPerDeg / space->getMaximumExtent());
    const auto set = [&](ob::ScopedState<>& st, const JointVec& q) {
        auto* c = st->as<ob::CompoundState>();
        c->as<ob::SO2StateSpace::StateType>(0)->value = wrap_angle(q[0]);
        c->as<ob::RealVectorStateSpace::StateType>(1)->values[0] = q[1];
        c->as<ob::RealVectorStateSpace::StateType>(1)->values[1] = q[2];
    };
    ob::ScopedState<> start(space), goal(space);
    set(start, endpoint_q(sc, sc.start));
    set(goal, endpoint_q(sc, sc.goal));
    ss.setStartAndGoalStates(start, goal);
    if (prm) ss.setPlanner(std::make_shared<og::PRM>(ss.getSpaceInformation()));
    else ss.setPlanner(std::make_shared<og::RRTConnect>(ss.getSpaceInformation()));
    ompl::RNG::setSeed(seed);
    Run out;
    const double t0 = now_ms();
    const ob::PlannerStatus st = ss.solve(timeout_s);
    out.ok = st == ob::PlannerStatus::EXACT_SOLUTION;
    if (out.ok && !prm) ss.simplifySolution();
    out.ms = now_ms() - t0;
    if (out.ok) {
        std::vector<JointVec> poly;
        for (const ob::State* s : ss.getSolutionPath().getStates()) poly.push_back(to_q(s));
        out.length = poly_length(poly, cfg.weights);
    }
    return out;
}

struct Column {
    std::string name;
    std::vector<Run> runs;
};

double pct(std::vector<double> v, double p) {
    if (v.empty()) return NAN;
    std::sort(v.begin(), v.end());
    const size_t i = std::min(v.size() - 1, static_cast<size_t>(std::ceil(p * v.size())) - (p > 0 ? 1 : 0));
    return v[i];
}

void table(const char* title, const std::vector<Column>& cols, const std::vector<bool>& exists) {
    std::printf("\n%s\n\n| planner | success (where a certified path exists) | median ms | p90 ms | median path rad |\n"
                "|---|---|---|---|---|\n", title);
    for (const Column& c : cols) {
        std::vector<double> t, len;
        int ok = 0, n = 0;
        for (size_t i = 0; i < c.runs.size(); ++i) {
            t.push_back(c.runs[i].ms);
            if (!exists[i]) continue;
            ++n;
            if (c.runs[i].ok) {
                ++ok;
                len.push_back(c.runs[i].length);
            }
        }
        std::printf("| %s | %d/%d | %.2f | %.2f | %.3f |\n", c.name.c_str(), ok, n, pct(t, 0.5), pct(t, 0.9),
                    pct(len, 0.5));
    }
}

// Peak resident size (MiB) of a child process that plans one scene.
double child_rss_mib(const Scenario& sc, bool lazy, double spacing_deg, double* ms, double* cpu_ms) {
    int fd[2];
    if (pipe(fd) != 0) return NAN;
    const pid_t pid = fork();
    if (pid == 0) {
        close(fd[0]);
        const Run r = run_armsim(sc, lazy, lazy ? PlannerKind::kAStar : PlannerKind::kDijkstra, spacing_deg);
        if (write(fd[1], &r.ms, sizeof r.ms) != sizeof r.ms) _exit(1);
        _exit(r.ok ? 0 : 3);
    }
    close(fd[1]);
    if (read(fd[0], ms, sizeof *ms) != sizeof *ms) *ms = NAN;
    close(fd[0]);
    int status = 0;
    struct rusage ru;
    wait4(pid, &status, 0, &ru);
    *cpu_ms = (ru.ru_utime.tv_sec + ru.ru_stime.tv_sec) * 1e3 + (ru.ru_utime.tv_usec + ru.ru_stime.tv_usec) * 1e-3;
    return ru.ru_maxrss / 1024.0;
}

// One arm_plan process (lazy A*): the plan time and grid cost it prints.
struct ChildPlan {
    bool ok = false;
    double ms = NAN;
    std::string cost;  // "grid path X rad", as printed
};

ChildPlan run_arm_plan(const std::string& bin, const std::string& scene, double spacing_deg, const std::string& out) {
    const std::string cmd = bin + " --spacing " + std::to_string(spacing_deg) + " --planner astar --map lazy --out " +
                            out + " " + scene + " 2>&1";
    ChildPlan r;
    FILE* f = popen(cmd.c_str(), "r");
    if (!f) return r;
    char line[1024];
    while (std::fgets(line, sizeof line, f)) {
        double ms = 0;
        char kind[64];
        if (std::sscanf(line, "plan: %63[^,], %lf ms", kind, &ms) == 2) r.ms = ms;
        if (const char* g = std::strstr(line, "(grid path ")) r.cost = std::string(g + 11, std::strcspn(g + 11, " "));
    }
    r.ok = pclose(f) == 0;
    return r;
}

// Old and new arm_plan on the same scenes, interleaved: plan times and the ratio.
void before_after(const char* title, const std::string& before, const std::string& after,
                  const std::vector<std::string>& files, const std::vector<std::string>& names, double spacing_deg,
                  const std::string& out) {
    std::printf("\n%s, arm_plan lazy (A*) at %g deg, before vs after (plan ms as printed, one process each)\n\n"
                "| scene | before ms | after ms | after / before | same status and grid cost |\n|---|---|---|---|---|\n",
                title, spacing_deg);
    std::vector<double> b, a;
    int same = 0;
    for (size_t i = 0; i < files.size(); ++i) {
        const ChildPlan rb = run_arm_plan(before, files[i], spacing_deg, out);
        const ChildPlan ra = run_arm_plan(after, files[i], spacing_deg, out);
        const bool eq = rb.ok == ra.ok && rb.cost == ra.cost;
        same += eq;
        b.push_back(rb.ms);
        a.push_back(ra.ms);
        if (files.size() <= 10)
            std::printf("| %s | %.1f | %.1f | %.2f | %s |\n", names[i].c_str(), rb.ms, ra.ms, ra.ms / rb.ms, eq ? "yes" : "NO");
        std::fflush(stdout);
    }
    const auto sum = [](const std::vector<double>& v) {
        double t = 0;
        for (double x : v) t += x;
        return t;
    };
    std::printf("| median / total (%zu scenes) | %.2f / %.1f | %.2f / %.1f | %.2f / %.2f | %d/%zu |\n", files.size(),
                pct(b, 0.5), sum(b), pct(a, 0.5), sum(a), pct(a, 0.5) / pct(b, 0.5), sum(a) / sum(b), same, files.size());
}

}  // namespace

int main(int argc, char** argv) {
    int nscenes = 50;
    uint64_t seed = 1;
    double timeout_s = 5;
    bool rss = true;
    std::string before, after = "build/bin/arm_plan";
    for (int i = 1; i < argc; ++i) {
        if (!std::strcmp(argv[i], "--scenes") && i + 1 < argc) nscenes = std::atoi(argv[++i]);
        else if (!std::strcmp(argv[i], "--seed") && i + 1 < argc) seed = std::strtoull(argv[++i], nullptr, 10);
        else if (!std::strcmp(argv[i], "--timeout") && i + 1 < argc) timeout_s = std::atof(argv[++i]);
        else if (!std::strcmp(argv[i], "--no-rss")) rss = false;
        else if (!std::strcmp(argv[i], "--before") && i + 1 < argc) before = argv[++i];
        else if (!std::strcmp(argv[i], "--after") && i + 1 < argc) after = argv[++i];
        else {
            std::fprintf(stderr, "usage: bench_peer [--scenes N] [--seed S] [--timeout S] [--no-rss] "
                                 "[--before ARM_PLAN [--after ARM_PLAN]]\n");
            return 2;
        }
    }
    ompl::msg::setLogLevel(ompl::msg::LOG_NONE);
    std::vector<Scenario> ch8, rnd;
    for (const char* n : {"ch8_1_one_sphere", "ch8_2_two_spheres", "ch8_3_four_spheres", "ch8_4_four_spheres_b",
                          "ch8_5_hole", "ch8_6_narrow_passage"})
        ch8.push_back(load_scenario(std::string("host_sim/scenarios/") + n + ".json"));
    for (int i = 0; i < nscenes; ++i) {
        const nlohmann::json doc = random_scene(seed, static_cast<uint64_t>(i));
        rnd.push_back(scenario_from_json(doc, doc["name"].get<std::string>() + ".json", "."));
    }

    const auto bench = [&](const char* title, const std::vector<Scenario>& scenes) {
        std::vector<Column> cols{{"arm_plan lazy (A*), 2 deg", {}}, {"arm_plan full (Dijkstra), 2 deg", {}},
                                 {"arm_plan full (A*), 2 deg", {}}, {"OMPL RRTConnect + simplify", {}},
                                 {"OMPL PRM", {}}};
        std::vector<bool> exists;
        for (size_t i = 0; i < scenes.size(); ++i) {
            // Interleaved per scene: the same machine load for every planner.
            cols[0].runs.push_back(run_armsim(scenes[i], true, PlannerKind::kAStar, 2.0));
            cols[1].runs.push_back(run_armsim(scenes[i], false, PlannerKind::kDijkstra, 2.0));
            cols[2].runs.push_back(run_armsim(scenes[i], false, PlannerKind::kAStar, 2.0));
            cols[3].runs.push_back(run_ompl(scenes[i], false, timeout_s, static_cast<unsigned>(i + 1)));
            cols[4].runs.push_back(run_ompl(scenes[i], true, timeout_s, static_cast<unsigned>(i + 1)));
            exists.push_back(cols[1].runs.back().ok);
            std::fprintf(stderr, "%s: lazy %.1f ms, full %.1f ms, rrtc %.1f ms, prm %.1f ms\n", scenes[i].name.c_str(),
                         cols[0].runs.back().ms, cols[1].runs.back().ms, cols[3].runs.back().ms,
                         cols[4].runs.back().ms);
        }
        table(title, cols, exists);
        double lazy_med = pct([&] { std::vector<double> v; for (auto& r : cols[0].runs) v.push_back(r.ms); return v; }(), 0.5);
        double rrt_med = pct([&] { std::vector<double> v; for (auto& r : cols[3].runs) v.push_back(r.ms); return v; }(), 0.5);
        std::printf("\nlazy / RRTConnect median time: %.2f\n", lazy_med / rrt_med);
    };
    bench("ch8 scenes", ch8);
    bench(("random scenes (seed " + std::to_string(seed) + ", " + std::to_string(nscenes) + ")").c_str(), rnd);

    if (rss) {
        std::printf("\n1 deg, ch8 scenes, one process per plan (map + plan time, peak resident size)\n\n"
                    "| scene | lazy (A*) ms | lazy CPU ms | lazy MiB | full (Dijkstra) ms | full CPU ms | full MiB |\n"
                    "|---|---|---|---|---|---|---|\n");
        for (const Scenario& sc : ch8) {
            double ml = 0, mf = 0, cl = 0, cf = 0;
            const double rl = child_rss_mib(sc, true, 1.0, &ml, &cl);
            const double rf = child_rss_mib(sc, false, 1.0, &mf, &cf);
            std::printf("| %s | %.1f | %.1f | %.1f | %.1f | %.1f | %.1f |\n", sc.name.c_str(), ml, cl, rl, mf, cf, rf);
            std::fflush(stdout);
        }
    }

    if (!before.empty()) {
        char dir[] = "/tmp/bench_peer.XXXXXX";
        if (!mkdtemp(dir)) {
            std::perror("bench_peer: mkdtemp");
            return 1;
        }
        const std::string out = std::string(dir) + "/out";
        std::vector<std::string> ch8_files, ch8_names, rnd_files, rnd_names;
        for (const Scenario& sc : ch8) {
            ch8_files.push_back("host_sim/scenarios/" + sc.name + ".json");
            ch8_names.push_back(sc.name);
        }
        for (int i = 0; i < nscenes; ++i) {
            const nlohmann::json doc = random_scene(seed, static_cast<uint64_t>(i));
            const std::string f = std::string(dir) + "/" + doc["name"].get<std::string>() + ".json";
            FILE* fp = std::fopen(f.c_str(), "w");
            if (!fp) {
                std::perror(f.c_str());
                return 1;
            }
            std::fputs(doc.dump(2).c_str(), fp);
            std::fclose(fp);
            rnd_files.push_back(f);
            rnd_names.push_back(doc["name"].get<std::string>());
        }
        std::printf("\nbefore: %s\nafter:  %s\n", before.c_str(), after.c_str());
        before_after("ch8 scenes", before, after, ch8_files, ch8_names, 1.0, out);
        before_after("ch8 scenes", before, after, ch8_files, ch8_names, 2.0, out);
        before_after("random scenes", before, after, rnd_files, rnd_names, 2.0, out);
        for (const std::string& f : rnd_files) std::remove(f.c_str());
        const std::string rm = "rm -rf " + std::string(dir);
        if (std::system(rm.c_str()) != 0) std::fprintf(stderr, "bench_peer: could not remove %s\n", dir);
    }
    return 0;
}
