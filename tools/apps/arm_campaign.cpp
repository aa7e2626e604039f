// arm_campaign: a Monte-Carlo SIL campaign over seeded random scenes on MPI.
//
//   mpirun -np N build/bin/arm_campaign --scenes 1000 --seed 7 --out DIR
//
// Scenes are dealt deterministically (the k-th missing scene to rank k mod N);
// each rank runs its scenes in-process (armcampaign::run_scene) and appends
// every finished scene to its own checkpoint file before telling rank 0, so a
// Ctrl-C or a dying rank loses at most the scenes being run.  Rank 0 draws
// the progress, gathers, sorts by scene index and writes the verdict.  The
// compared files (results.jsonl, campaign.json) hold no wall-clock figure,
// so they are the same bytes for any N.  Layout: docs/campaigns.md.
#include <mpi.h>
#include <unistd.h>
#include <dirent.h>
#include <sys/stat.h>

#include <algorithm>
#include <csignal>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <deque>
#include <fstream>
#include <map>
#include <sstream>
#include <string>
#include <vector>

#include "armcampaign/campaign.hpp"
#include "armsim/cli.hpp"
#include "armsim/sil_cli.hpp"
#include "armsim/sil_record.hpp"
#include "armtune/progress.hpp"

using armcampaign::CampaignOptions;
using armcampaign::SceneOutcome;
using armcampaign::SceneTiming;
using nlohmann::json;

namespace {

constexpr int kTagScene = 1;   // record line '\n' timing line
constexpr int kTagDone = 2;    // int: 1 finished, 0 interrupted

// Exit codes (docs/campaigns.md; 2 is a usage error, from armsim::cli).
constexpr int kExitCollision = 1;
constexpr int kExitError = 3;
constexpr int kExitInterrupted = 130;

volatile std::sig_atomic_t g_stop = 0;
volatile std::sig_atomic_t g_rank = 0;
volatile long long g_scene = -1;   // scene this rank is running (-1: none)

extern "C" void on_stop(int) { g_stop = 1; }

// A dying rank names itself and its scene (async-signal-safe writes only).
void put_num(char* buf, std::size_t& n, long long v) {
    char d[24];
    int k = 0;
    if (v < 0) buf[n++] = '-', v = -v;
    do d[k++] = char('0' + v % 10), v /= 10; while (v && k < 23);
    while (k) buf[n++] = d[--k];
}
extern "C" void on_fatal(int sig) {
    char buf[256];
    std::size_t n = 0;
    auto put = [&](const char* s) { while (*s && n < 200) buf[n++] = *s++; };
    put("arm_campaign: rank ");
    put_num(buf, n, g_rank);
    put(" died (signal ");
    put_num(buf, n, sig);
    put(") while running scene ");
    put_num(buf, n, g_scene);
    put("; finished scenes are in the checkpoint: rerun with --resume\n");
    ssize_t w = ::write(2, buf, n);
    (void)w;
    std::signal(sig, SIG_DFL);
    std::raise(sig);
}

bool exists(const std::string& p) {
    struct stat st;
    return ::stat(p.c_str(), &st) == 0;
}

std::string read_file(const std::string& p) {
    std::ifstream f(p, std::ios::binary);
    if (!f) throw std::runtime_error(p + ": cannot read");
    std::ostringstream s;
    s << f.rdbuf();
    return s.str();
}

std::vector<std::string> list_dir(const std::string& dir, const std::string& suffix) {
    std::vector<std::string> out;
    if (DIR* d = ::opendir(dir.c_str())) {
        while (const dirent* e = ::readdir(d)) {
            const std::string n = e->d_name;
            if (n.size() > suffix.size() && n.compare(n.size() - suffix.size(), suffix.size(), suffix) == 0)
                out.push_back(dir + "/" + n);
        }
        ::closedir(d);
    }
    std::sort(out.begin(), out.end());
    return out;
}

// JSON lines of a checkpoint file; a torn last line (the writer was killed)
// is dropped, a bad line elsewhere is an error naming file and line.
std::vector<json> read_lines(const std::string& path) {
    std::vector<json> out;
    std::istringstream in(read_file(path));
    std::string line;
    int n = 0;
    while (std::getline(in, line)) {
        ++n;
        if (line.empty()) continue;
        try {
            out.push_back(json::parse(line));
        } catch (const json::exception& e) {
            if (in.peek() == EOF) break;  // torn tail
            throw std::runtime_error(path + ":" + std::to_string(n) + ": not a checkpoint line (" + e.what() + ")");
        }
    }
    return out;
}

struct Checkpoint {
    std::map<uint64_t, json> records;
    std::map<uint64_t, SceneTiming> timings;
};

Checkpoint read_checkpoint(const std::string& dir, uint64_t scenes) {
    Checkpoint c;
    for (const std::string& p : list_dir(dir, ".records.jsonl")) {
        for (json& r : read_lines(p)) {
            const uint64_t i = r.at("index").get<uint64_t>();
            if (i < scenes) c.records.emplace(i, std::move(r));
        }
    }
    for (const std::string& p : list_dir(dir, ".timings.jsonl"))
        for (const json& t : read_lines(p)) {
            const SceneTiming st = armcampaign::timing_from_json(t);
            c.timings[st.index] = st;
        }
    return c;
}

struct Args {
    uint64_t scenes = 100;
    std::string out;
    bool resume = false;
    std::string baseline;
    std::string progress = "auto";
    bool report = true;
    long long render_run = -1;
    long long die_at = -1;
    CampaignOptions opt;
};

// Rank 0 only: write the result files and the report, return the exit code.
int finish(const Args& a, const Checkpoint& ck) {
    const json settings = armcampaign::options_json(a.opt, a.scenes);
    std::vector<json> records;
    std::vector<SceneTiming> timings;
    std::string results, tlines;
    for (const auto& [i, r] : ck.records) {
        records.push_back(r);
        results += armcampaign::record_line(r) + "\n";
        const auto t = ck.timings.find(i);
        if (t != ck.timings.end()) timings.push_back(t->second), tlines += armcampaign::timing_line(t->second) + "\n";
    }
    const json verdict = armcampaign::summarise(settings, records);
    armsim::sil::write_file_atomic(a.out + "/results.jsonl", results);
    armsim::sil::write_file_atomic(a.out + "/campaign.json", verdict.dump(2) + "\n");
    armsim::sil::write_file_atomic(a.out + "/timings.jsonl", tlines);
    armsim::sil::write_file_atomic(a.out + "/timings.json", armcampaign::summarise_timings(timings).dump(2) + "\n");

    const json& c = verdict["counts"];
    std::printf("arm_campaign: %s: %d scenes: %d solved, %d no path, %d reached goal, %d collisions, %d timeouts, "
                "%d errors\n",
                a.out.c_str(), c["scenes"].get<int>(), c["solved"].get<int>(), c["no_path"].get<int>(),
                c["reached_goal"].get<int>(), c["collisions"].get<int>(), c["timeouts"].get<int>(),
                c["errors"].get<int>());
    if (a.report) {
        char self[4096];
        const ssize_t n = ::readlink("/proc/self/exe", self, sizeof self - 1);
        std::string bin = n > 0 ? std::string(self, std::size_t(n)) : std::string("build/bin/arm_campaign");
        bin = bin.substr(0, bin.find_last_of('/') + 1) + "arm_campaign_report";
        std::string cmd = "'" + bin + "' '" + a.out + "'";
        if (!a.baseline.empty()) cmd += " --baseline '" + a.baseline + "'";
        if (std::system(cmd.c_str()) != 0) {
            std::fprintf(stderr, "arm_campaign: the report failed (%s)\n", cmd.c_str());
            return kExitError;
        }
    }
    if (c["collisions"].get<int>() > 0) {
        std::fprintf(stderr, "arm_campaign: %d run(s) collided (independent check):", c["collisions"].get<int>());
        for (const json& f : verdict["failing_runs"])
            if (f["collision"].get<bool>()) std::fprintf(stderr, " %s", f["name"].get<std::string>().c_str());
        std::fprintf(stderr, "\n");
        return kExitCollision;
    }
    return 0;
}

// --render-run I: run scene I again with a run directory and its report.
int render_run(const Args& a) {
    const std::string settings_path = a.out + "/checkpoint/settings.json";
    const json s = json::parse(read_file(settings_path));
    const CampaignOptions opt = armcampaign::options_from_json(s);
    const uint64_t i = uint64_t(a.render_run);
    const std::string name = "random_" + std::to_string(opt.seed) + "_" + std::to_string(i);
    const std::string dir = a.out + "/runs/" + name;
    const SceneOutcome o = armcampaign::run_scene(opt, i, dir);
    std::printf("%s: %s\n", dir.c_str(), o.record.value("status", "").c_str());
    char self[4096];
    const ssize_t n = ::readlink("/proc/self/exe", self, sizeof self - 1);
    std::string bin = n > 0 ? std::string(self, std::size_t(n)) : std::string("build/bin/arm_campaign");
    bin = bin.substr(0, bin.find_last_of('/') + 1) + "arm_report";
    const std::string cmd = "'" + bin + "' '" + dir + "'";
    return std::system(cmd.c_str()) == 0 ? 0 : kExitError;
}

}  // namespace

int main(int argc, char** argv) {
    MPI_Init(&argc, &argv);
    int rank = 0, size = 1;
    MPI_Comm_rank(MPI_COMM_WORLD, &rank);
    MPI_Comm_size(MPI_COMM_WORLD, &size);
    g_rank = rank;

    Args a;
    CLI::App app{"Monte-Carlo SIL campaign over seeded random scenes (MPI; docs/campaigns.md)", "arm_campaign"};
    armsim::cli::setup(app);
    armsim::cli::integer(app, "--scenes", [&](long long x) { a.scenes = uint64_t(x); }, "number of scenes (default 100)",
                         "N", 1, 100000000);
    armsim::cli::integer(app, "--seed", [&](long long x) { a.opt.seed = uint64_t(x); }, "campaign seed (default 7)", "S",
                         0);
    app.add_option("--out", a.out, "campaign directory")->type_name("DIR")->required();
    app.add_flag("--resume", a.resume, "finish the scenes missing from DIR's checkpoint");
    app.add_option("--baseline", a.baseline, "compare with this earlier campaign in the report")->type_name("DIR");
    armsim::cli::integer(app, "--spheres-max", [&](long long x) { a.opt.scene.spheres_max = int(x); },
                         "spheres per scene at most (default 6)", "N", 0, 64);
    armsim::cli::integer(app, "--boxes-max", [&](long long x) { a.opt.scene.boxes_max = int(x); },
                         "boxes per scene at most (default 2)", "N", 0, 64);
    armsim::cli::integer(app, "--cloud-points", [&](long long x) { a.opt.scene.cloud_points = int(x); },
                         "points of the point-cloud obstacle (default 40; 0: none)", "N", 0, 100000);
    armsim::cli::number(app, "--spacing", &a.opt.scene.spacing_deg, "planner grid spacing (default 2)", "DEG",
                        armsim::cli::above(0, "a number > 0"));
    armsim::cli::number(app, "--timeout", &a.opt.scene.timeout_s, "sim-time limit per run (default 30)", "S",
                        armsim::cli::above(0, "a number > 0"));
    armsim::cli::number(app, "--plant-substep", &a.opt.plant_substep_s, "plant RK4 substep (default 1e-4)", "S",
                        armsim::cli::above(0, "a number > 0"));
    armsim::sil::add_plant_integrator_option(app, [&](armsim::Integrator in) { a.opt.plant_integrator = in; });
    app.add_option("--inject-bad-plan", a.opt.inject_bad_plan,
                   "bypass the planner for scene I: drive into an obstacle (drill; repeatable)")
        ->type_name("I")->multi_option_policy(CLI::MultiOptionPolicy::TakeAll);
    app.add_option("--progress", a.progress, "progress on stderr: auto, tty, lines, none")->type_name("MODE");
    app.add_flag("!--no-report", a.report, "do not write report.html");
    armsim::cli::integer(app, "--render-run", [&](long long x) { a.render_run = x; },
                         "re-run scene I of DIR with a run directory and its report, then exit", "I", 0);
    armsim::cli::integer(app, "--die-at", [&](long long x) { a.die_at = x; },
                         "drill: the rank running scene I aborts (tests the checkpoint)", "I", 0)
        ->group("");
    a.opt.scene.boxes_max = 2;
    a.opt.scene.cloud_points = 40;
    a.opt.scene.timeout_s = 30.0;
    if (rank != 0) std::freopen("/dev/null", "w", stdout);  // --help once
    armsim::cli::parse(app, argc, argv);
    int tty = -1;
    if (a.progress == "tty") tty = 1;
    else if (a.progress == "lines") tty = 0;
    else if (a.progress != "auto" && a.progress != "none")
        armsim::cli::usage_error(app, "--progress: expected auto, tty, lines or none, got \"" + a.progress + "\"");
    try {
        armsim::validate(a.opt.scene);
    } catch (const std::exception& e) {
        armsim::cli::usage_error(app, std::string("scene options: ") + e.what());
    }

    if (a.render_run >= 0) {
        int rc = 0;
        if (rank == 0) {
            try {
                rc = render_run(a);
            } catch (const std::exception& e) {
                std::fprintf(stderr, "arm_campaign: %s\n", e.what());
                rc = kExitError;
            }
        }
        MPI_Finalize();
        return rc;
    }

    std::signal(SIGINT, on_stop);
    std::signal(SIGTERM, on_stop);
    std::signal(SIGSEGV, on_fatal);
    std::signal(SIGABRT, on_fatal);
    std::signal(SIGBUS, on_fatal);
    std::signal(SIGFPE, on_fatal);

    const std::string ckdir = a.out + "/checkpoint";
    // Rank 0 checks the directory and finds what is missing; every rank
    // receives the attempt number and the missing scenes.
    Checkpoint ck;
    std::vector<uint64_t> todo;
    long long attempt = 0;
    int failed = 0;
    std::string why;
    if (rank == 0) {
        try {
            const json settings = armcampaign::options_json(a.opt, a.scenes);
            const std::string spath = ckdir + "/settings.json";
            if (exists(spath)) {
                if (!a.resume)
                    throw std::runtime_error(a.out + ": holds a campaign checkpoint; pass --resume to finish it or "
                                             "choose another --out");
                const json old = json::parse(read_file(spath));
                if (old != settings)
                    throw std::runtime_error(spath + ": the checkpoint was made with other settings (" + old.dump() +
                                             "); --resume needs the same options");
                ck = read_checkpoint(ckdir, a.scenes);
            } else {
                armsim::sil::make_dirs(ckdir);
                armsim::sil::write_file_atomic(spath, settings.dump(2) + "\n");
            }
            // A new attempt number: this run's files never append to an old run's.
            while (exists(ckdir + "/a" + std::to_string(attempt) + "-r0.records.jsonl")) ++attempt;
            for (uint64_t i = 0; i < a.scenes; ++i)
                if (!ck.records.count(i)) todo.push_back(i);
        } catch (const std::exception& e) {
            failed = 1;
            why = e.what();
        }
    }
    MPI_Bcast(&failed, 1, MPI_INT, 0, MPI_COMM_WORLD);
    if (failed) {
        if (rank == 0) std::fprintf(stderr, "arm_campaign: %s\n", why.c_str());
        MPI_Finalize();
        return kExitError;
    }
    unsigned long long ntodo = todo.size();
    MPI_Bcast(&attempt, 1, MPI_LONG_LONG, 0, MPI_COMM_WORLD);
    MPI_Bcast(&ntodo, 1, MPI_UNSIGNED_LONG_LONG, 0, MPI_COMM_WORLD);
    todo.resize(ntodo);
    if (ntodo) MPI_Bcast(todo.data(), int(ntodo), MPI_UINT64_T, 0, MPI_COMM_WORLD);

    // Each rank's own checkpoint files (append, one line per finished scene).
    const std::string stem = ckdir + "/a" + std::to_string(attempt) + "-r" + std::to_string(rank);
    std::FILE* rec_f = std::fopen((stem + ".records.jsonl").c_str(), "a");
    std::FILE* tim_f = std::fopen((stem + ".timings.jsonl").c_str(), "a");
    if (!rec_f || !tim_f) {
        std::fprintf(stderr, "arm_campaign: rank %d: %s: cannot write the checkpoint\n", rank, stem.c_str());
        MPI_Abort(MPI_COMM_WORLD, kExitError);
    }

    armsim::ProgressMeter meter(rank == 0 && a.progress != "none" ? stderr : nullptr, double(a.scenes), tty, 10.0);
    meter.set_baseline(double(ck.records.size()));
    long collisions = 0;
    for (const auto& [i, r] : ck.records) collisions += r.value("collision", false);
    int ranks_done = 0, interrupted = 0;
    auto take = [&](const std::string& msg, int from) {
        const std::size_t nl = msg.find('\n');
        json r = json::parse(msg.substr(0, nl));
        const SceneTiming t = armcampaign::timing_from_json(json::parse(msg.substr(nl + 1)));
        const uint64_t i = r.at("index").get<uint64_t>();
        collisions += r.value("collision", false);
        ck.timings[i] = t;
        ck.records[i] = std::move(r);
        meter.update(double(ck.records.size()),
                     "scene " + std::to_string(i) + " (rank " + std::to_string(from) + "), " +
                         std::to_string(collisions) + " collisions");
    };
    auto poll = [&](bool block) {
        for (;;) {
            MPI_Status st;
            int flag = 0;
            if (block) MPI_Probe(MPI_ANY_SOURCE, MPI_ANY_TAG, MPI_COMM_WORLD, &st), flag = 1;
            else MPI_Iprobe(MPI_ANY_SOURCE, MPI_ANY_TAG, MPI_COMM_WORLD, &flag, &st);
            if (!flag) return;
            int count = 0;
            MPI_Get_count(&st, MPI_CHAR, &count);
            std::string buf(std::size_t(count), '\0');
            MPI_Recv(&buf[0], count, MPI_CHAR, st.MPI_SOURCE, st.MPI_TAG, MPI_COMM_WORLD, MPI_STATUS_IGNORE);
            if (st.MPI_TAG == kTagScene) take(buf, st.MPI_SOURCE);
            else ++ranks_done, interrupted |= buf == "0";
            if (block) return;
        }
    };

    std::deque<std::string> out_bufs;
    std::vector<MPI_Request> reqs;
    bool stopped = false;
    for (std::size_t k = std::size_t(rank); k < todo.size(); k += std::size_t(size)) {
        if (g_stop) {
            stopped = true;
            break;
        }
        const uint64_t i = todo[k];
        g_scene = (long long)i;
        if ((long long)i == a.die_at) std::abort();
        SceneOutcome o = armcampaign::run_scene(a.opt, i);
        g_scene = -1;
        const std::string status = o.record.value("status", "");
        if (status == "error" || status == "scene_error")
            std::fprintf(stderr, "arm_campaign: rank %d: scene %llu (%s): %s\n", rank, (unsigned long long)i,
                         o.record.value("name", "").c_str(), o.record.value("error", "").c_str());
        const std::string rl = armcampaign::record_line(o.record), tl = armcampaign::timing_line(o.timing);
        // Timing first: a scene counts as done once its record line is out.
        std::fprintf(tim_f, "%s\n", tl.c_str());
        std::fflush(tim_f);
        std::fprintf(rec_f, "%s\n", rl.c_str());
        std::fflush(rec_f);
        if (rank == 0) {
            take(rl + "\n" + tl, 0);
            poll(false);
        } else {
            out_bufs.push_back(rl + "\n" + tl);
            reqs.emplace_back();
            MPI_Isend(out_bufs.back().data(), int(out_bufs.back().size()), MPI_CHAR, 0, kTagScene, MPI_COMM_WORLD,
                      &reqs.back());
            // Bounded memory on long campaigns: rank 0 takes messages between its own scenes.
            if (reqs.size() >= 256) {
                MPI_Waitall(int(reqs.size()), reqs.data(), MPI_STATUSES_IGNORE);
                reqs.clear();
                out_bufs.clear();
            }
        }
    }
    std::fclose(rec_f);
    std::fclose(tim_f);
    int rc = 0;
    if (rank != 0) {
        out_bufs.push_back(stopped ? "0" : "1");
        reqs.emplace_back();
        MPI_Isend(out_bufs.back().data(), 1, MPI_CHAR, 0, kTagDone, MPI_COMM_WORLD, &reqs.back());
        MPI_Waitall(int(reqs.size()), reqs.data(), MPI_STATUSES_IGNORE);
    } else {
        interrupted |= stopped;
        while (ranks_done < size - 1) poll(true);
        if (interrupted || ck.records.size() < a.scenes) {
            meter.finish("interrupted");
            std::fprintf(stderr, "arm_campaign: interrupted with %zu of %llu scenes done; the checkpoint is in %s: "
                         "finish with --resume\n", ck.records.size(), (unsigned long long)a.scenes, ckdir.c_str());
            rc = kExitInterrupted;
        } else {
            meter.finish(std::to_string(collisions) + " collisions");
            try {
                rc = finish(a, ck);
            } catch (const std::exception& e) {
                std::fprintf(stderr, "arm_campaign: %s\n", e.what());
                rc = kExitError;
            }
        }
    }
    MPI_Finalize();
    return rc;
}
