// arm_tune: tune the (sigma, eta) gain schedule with the firmware's servo in
// the loop (thesis ch. 5), write it as the firmware's gain-table C source and
// a JSON copy.  Method: armtune/gain_tuner.hpp and docs/tuning.md.
#include <mpi.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <csignal>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <limits>
#include <map>
#include <set>
#include <sstream>
#include <string>
#include <type_traits>
#include <sys/resource.h>
#include <sys/stat.h>
#include <vector>

#include "armsim/cli.hpp"
#include "armsim/sil_cli.hpp"
#include "armtune/gain_tuner.hpp"
#include "armtune/progress.hpp"
#include "armtune/tuned_table.hpp"

using namespace armsim;

namespace {

volatile std::sig_atomic_t g_interrupted = 0;
extern "C" void on_sigint(int) {
    g_interrupted = 1;
    std::signal(SIGINT, SIG_DFL);  // a second Ctrl-C ends the program at once
}

std::string with_extension(const std::string& path, const std::string& ext) {
    const std::size_t slash = path.find_last_of('/');
    const std::size_t dot = path.find_last_of('.');
    if (dot != std::string::npos && (slash == std::string::npos || dot > slash)) return path.substr(0, dot) + ext;
    return path + ext;
}

void make_parent_dirs(const std::string& path) {
    for (std::size_t p = path.find('/', 1); p != std::string::npos; p = path.find('/', p + 1)) {
        const std::string d = path.substr(0, p);
        ::mkdir(d.c_str(), 0777);
    }
}

void write_atomically(const std::string& path, const std::string& text) {
    make_parent_dirs(path);
    const std::string tmp = path + ".tmp";
    {
        std::ofstream o(tmp, std::ios::trunc | std::ios::binary);
        if (!o) throw std::runtime_error(tmp + ": cannot open for writing");
        o << text;
        if (!o) throw std::runtime_error(tmp + ": write failed");
    }
    if (std::rename(tmp.c_str(), path.c_str()) != 0) throw std::runtime_error(path + ": cannot write");
}

bool file_exists(const std::string& p) {
    struct stat st;
    return ::stat(p.c_str(), &st) == 0;
}

std::string fmt(const char* f, double v) {
    char b[64];
    std::snprintf(b, sizeof b, f, v);
    return b;
}

// CPU seconds of this process (all threads): a load-independent cost figure
// on a machine shared with other jobs.
double cpu_seconds() {
    struct rusage ru;
    getrusage(RUSAGE_SELF, &ru);
    return double(ru.ru_utime.tv_sec + ru.ru_stime.tv_sec) + 1e-6 * double(ru.ru_utime.tv_usec + ru.ru_stime.tv_usec);
}

double median(std::vector<double> v) {
    if (v.empty()) return 0;
    std::sort(v.begin(), v.end());
    const std::size_t n = v.size();
    return n % 2 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
}

// This process in MPI_COMM_WORLD (one rank without a launcher).
struct MpiPlace {
    int rank = 0;
    int size = 1;
};
MpiPlace mpi;

// Every rank's text, concatenated in rank order, on every rank.
std::string mpi_allgather_text(const std::string& mine) {
    int n = int(mine.size());
    std::vector<int> counts(std::size_t(mpi.size)), offsets(std::size_t(mpi.size));
    MPI_Allgather(&n, 1, MPI_INT, counts.data(), 1, MPI_INT, MPI_COMM_WORLD);
    int total = 0;
    for (int r = 0; r < mpi.size; ++r) offsets[std::size_t(r)] = total, total += counts[std::size_t(r)];
    std::string all(std::size_t(total), '\0');
    MPI_Allgatherv(mine.data(), n, MPI_CHAR, &all[0], counts.data(), offsets.data(), MPI_CHAR, MPI_COMM_WORLD);
    return all;
}

// True on every rank when it is true on any.
bool mpi_any(bool mine) {
    int v = mine ? 1 : 0, any = 0;
    MPI_Allreduce(&v, &any, 1, MPI_INT, MPI_MAX, MPI_COMM_WORLD);
    return any != 0;
}

int tune_main(int argc, char** argv);

}  // namespace

// Cells are spread over MPI ranks (docs/campaigns.md); threads inside a rank stay.
int main(int argc, char** argv) {
    MPI_Init(&argc, &argv);
    MPI_Comm_rank(MPI_COMM_WORLD, &mpi.rank);
    MPI_Comm_size(MPI_COMM_WORLD, &mpi.size);
    if (mpi.rank != 0 && !std::freopen("/dev/null", "w", stdout)) return 1;  // --help once
    const int rc = tune_main(argc, argv);
    MPI_Finalize();
    return rc;
}

namespace {

int tune_main(int argc, char** argv) {
    namespace cli = armsim::cli;
    TuneSettings s;
    std::string out = "build/gen/gain_table_tuned.c", json_path, ckpt_path, symbol = "gain_table_tuned";
    std::string progress_mode = "auto", stats_path;
    bool resume = false, install = false, no_alpha_light_step = false;
    int threads = 2;
    long max_cells = -1;
    CLI::App app{"Tune the gain schedule cell by cell (GA of thesis Table 5-1, fitness eq. 5.1) with the "
                 "firmware's servo_step driving the simulated plant; write the firmware gain-table C source "
                 "and a JSON copy.  Ctrl-C stops after saving the checkpoint; --resume continues from it.",
                 "arm_tune"};
    cli::setup(app);
    // The result-defining options are recorded, in command-line order, in
    // the reproducing command of the output.
    std::set<const CLI::Option*> recorded;
    const std::string result = "result-defining options (recorded in the output)";
    const std::string run = "output and run options (do not change the result)";
    auto rec = [&](CLI::Option* o) {
        recorded.insert(o);
        return o->group(result);
    };
    // An integer field; its range is checked by TuneSettings::validate().
    auto integer = [&](const std::string& name, auto* field, const std::string& help) {
        using T = std::remove_pointer_t<decltype(field)>;
        return cli::integer(app, name, [field](long long x) { *field = T(x); }, help, "N",
                            std::numeric_limits<T>::min(), std::numeric_limits<T>::max(), "an integer");
    };
    rec(cli::number(app, "--spacing", &s.spacing_deg, "cell size in sigma and eta (default 20: 11 x 16 cells)", "DEG"));
    rec(cli::number(app, "--tau", &s.tau_s, "time constant of the ideal response 1/(tau s + 1) (default 1)", "S"));
    rec(cli::number(app, "--horizon", &s.horizon_s, "simulated seconds per evaluation (default 5)", "S"));
    rec(cli::number(app, "--alpha-step", &s.alpha_step_deg, "alpha's step in each manoeuvre (default 20)", "DEG"));
    rec(app.add_option("--directions", s.directions,
                       "step each cell up only (thesis) or up and back down (default both)")
            ->type_name("up|both"));
    rec(app.add_flag("--no-alpha-light-step", no_alpha_light_step,
                     "omit the alpha-only step at the cell's pose of least alpha inertia"));
    rec(cli::integer(app, "--seed", [&](long long x) { s.seed = std::uint64_t(x); }, "master seed (default 1)", "N",
                     0));
    rec(app.add_option("--optimiser", s.optimiser, "GA (default) or Nelder-Mead")->type_name("ga|nm"));
    rec(app.add_option("--initial", s.initial, "first cell's initial estimate (default: gain_table_default)")
            ->type_name("default|random"));
    rec(integer("--population", &s.population, "GA population (default 50)"));
    rec(integer("--generations", &s.max_generations, "GA generations per warm-started cell (default 60)"));
    rec(integer("--first-generations", &s.first_generations, "GA generations per run on the first cell (default 60)"));
    rec(integer("--first-restarts", &s.first_restarts, "GA runs on the first cell, best kept (default 4)"));
    rec(integer("--stall", &s.stall_generations,
                "GA stops after N generations without 0.1 % improvement (default 12)"));
    rec(sil::add_plant_integrator_option(app, [&](Integrator in) { s.plant_integrator = in; }));
    rec(integer("--nm-evaluations", &s.nm_max_evaluations, "Nelder-Mead budget per cell (default 2000)"));
    rec(app.add_option("--symbol", symbol, "C symbol of the table (default gain_table_tuned)")->type_name("NAME"));
    rec(app.add_option("--out", out, "C source (default build/gen/gain_table_tuned.c)")->type_name("FILE.c"));
    rec(app.add_option("--json", json_path, "JSON copy (default: FILE.c with .json)")->type_name("FILE"));
    app.add_option("--checkpoint", ckpt_path, "checkpoint (default: FILE.c with .ckpt.json)")
        ->type_name("FILE")
        ->group(run);
    app.add_flag("--resume", resume, "continue from the checkpoint if it exists")->group(run);
    integer("--max-cells", &max_cells, "stop (checkpoint only) after N cells of this run")->group(run);
    app.add_flag("--install", install,
                 "also copy the JSON to docs/data/SYMBOL.json, from which the build generates the firmware's "
                 "C table")
        ->group(run);
    cli::integer(app, "--threads", [&](long long x) { threads = int(x); },
                 "evaluation threads (default 2; the result does not depend on it)", "N", 1, 256)
        ->group(run);
    app.add_option("--progress", progress_mode, "progress display on stderr (default auto)")
        ->type_name("auto|tty|lines|none")
        ->group(run);
    app.add_option("--stats", stats_path, "write wall time and counts as JSON (not deterministic)")
        ->type_name("FILE")
        ->group(run);
    cli::parse(app, argc, argv);
    if (no_alpha_light_step) s.alpha_light_step = false;
    std::string command = "build/bin/arm_tune";
    std::map<const CLI::Option*, std::size_t> nth;
    for (const CLI::Option* o : app.parse_order()) {
        if (!recorded.count(o)) continue;
        const std::string& v = o->results().at(nth[o]++);
        command += " " + o->get_name();
        if (o->get_expected_max() > 0 && !v.empty()) command += " " + v;
    }
    auto usage_error = [&app](const std::string& m) { cli::usage_error(app, m); };
    if (json_path.empty()) json_path = with_extension(out, ".json");
    if (ckpt_path.empty()) ckpt_path = with_extension(out, ".ckpt.json");
    int tty = -1;
    if (progress_mode == "tty") tty = 1;
    else if (progress_mode == "lines") tty = 0;
    else if (progress_mode != "auto" && progress_mode != "none")
        usage_error("--progress: expected auto, tty, lines or none, got \"" + progress_mode + "\"");

    try {
        s.validate();
        const ArmModel arm;
        const CellGrid g = make_cell_grid(arm, s);
        const int first = first_cell(g);
        const auto order = tuning_order(g, first);
        std::vector<int> pos(std::size_t(g.count()), -1);
        for (std::size_t k = 0; k < order.size(); ++k) pos[std::size_t(order[k].first)] = int(k);

        TuneCheckpoint ck;
        ck.settings = s;
        if (resume && file_exists(ckpt_path)) {
            TuneCheckpoint old = load_checkpoint(ckpt_path);
            const nlohmann::json a = old.settings.to_json(), b = s.to_json();
            for (auto it = b.begin(); it != b.end(); ++it)
                if (a[it.key()] != it.value())
                    throw std::runtime_error(ckpt_path + ": settings." + it.key() + ": the checkpoint has " +
                                             a[it.key()].dump() + ", this command " + it.value().dump() +
                                             " (use the same options, or delete the checkpoint)");
            for (std::size_t k = 0; k < old.done.size(); ++k)
                if (k >= order.size() || old.done[k].cell != order[k].first)
                    throw std::runtime_error(ckpt_path + ": done[" + std::to_string(k) +
                                             "].cell: not the tuning order of this grid");
            ck.done = old.done;
            if (mpi.rank == 0)
                std::fprintf(stderr, "arm_tune: resuming from %s: %zu of %d cells done\n", ckpt_path.c_str(),
                         ck.done.size(), g.count());
        }
        make_parent_dirs(ckpt_path);

        std::map<int, CellResult> done;
        for (const auto& r : ck.done) done[r.cell] = r;

        // Work units for the ETA: a cell's generation budget.
        const double cold_units = s.optimiser == "ga" ? double(s.first_restarts) * s.first_generations : 1.0;
        const double warm_units = s.optimiser == "ga" ? double(s.max_generations) : 1.0;
        auto units_of = [&](int c) { return c == first ? cold_units : warm_units; };
        double total_units = 0, done_units = 0;
        for (const auto& o : order) {
            total_units += units_of(o.first);
            if (done.count(o.first)) done_units += units_of(o.first);
        }
        ProgressMeter meter(progress_mode == "none" || mpi.rank != 0 ? nullptr : stderr, total_units, tty, 10.0);
        meter.set_baseline(done_units);
        std::signal(SIGINT, on_sigint);

        const auto t_start = std::chrono::steady_clock::now();
        long cells_this_run = 0, evals_this_run = 0;
        // Wavefront: a cell's level is its breadth-first depth from the first
        // cell.  On the 4-neighbour grid the neighbours tuned before a cell are
        // exactly those one level up, so the cells of one level are
        // independent: they are dealt to the ranks (the k-th to rank k mod N)
        // and gathered before the next level, and every cell starts from the
        // same genomes whatever the rank count.
        std::vector<int> level(std::size_t(g.count()), 0);
        for (const auto& o : order) level[std::size_t(o.first)] = o.second < 0 ? 0 : level[std::size_t(o.second)] + 1;
        bool stop = false;
        for (std::size_t k0 = 0; k0 < order.size() && !stop;) {
            std::size_t k1 = k0;
            while (k1 < order.size() && level[std::size_t(order[k1].first)] == level[std::size_t(order[k0].first)]) ++k1;
            std::vector<std::size_t> todo;
            for (std::size_t k = k0; k < k1; ++k)
                if (!done.count(order[k].first)) todo.push_back(k);
            if (max_cells >= 0 && long(todo.size()) > max_cells - cells_this_run) {
                todo.resize(std::size_t(std::max(0L, max_cells - cells_this_run)));
                stop = true;
            }
            std::string mine;
            for (std::size_t t = std::size_t(mpi.rank); t < todo.size(); t += std::size_t(mpi.size)) {
                const std::size_t k = todo[t];
                const int c = order[k].first, parent = order[k].second;
                if (g_interrupted) break;
                Genome x0 = parent >= 0 ? done.at(parent).genome : initial_estimate(s, g, c);
                // Other neighbours tuned before this cell (one level up) join the first population.
                std::vector<Genome> extra;
                const int is = c / g.n_eta, ie = c % g.n_eta;
                const int nb[4][2] = {{is, ie - 1}, {is, ie + 1}, {is - 1, ie}, {is + 1, ie}};
                for (const auto& p : nb) {
                    if (p[0] < 0 || p[0] >= g.n_sigma || p[1] < 0 || p[1] >= g.n_eta) continue;
                    const int n = g.index(p[0], p[1]);
                    if (n != parent && level[std::size_t(n)] < level[std::size_t(c)]) extra.push_back(done.at(n).genome);
                }
                const double u0 = done_units, cu = units_of(c);
                char where[96];
                std::snprintf(where, sizeof where, "cell %zu/%d (sigma %g, eta %g)", k + 1, g.count(),
                              g.sigma_centre_deg(is), g.eta_centre_deg(ie));
                CellProgress cb = [&](int gen, long ev, double best) {
                    if (g_interrupted) return false;
                    meter.update(u0 + std::min(cu, double(gen)) * 0.999, std::string(where) + " gen " +
                                                                             std::to_string(gen) + " evals " +
                                                                             std::to_string(ev) + " best " +
                                                                             fmt("%.3e", best));
                    return true;
                };
                CellResult r = tune_cell(arm, s, g, c, x0, parent, extra, threads, cb);
                if (r.stop == OptStop::kInterrupted) break;
                mine += cell_result_to_json(r).dump() + "\n";
                if (mpi.rank == 0) {
                    done_units += cu;
                    meter.update(done_units, std::string(where) + " done: fitness " + fmt("%.3e", r.fitness));
                }
            }
            // Gather the level on every rank; the checkpoint keeps the tuning-order prefix.
            std::istringstream all(mpi_allgather_text(mine));
            std::string line;
            long n_level = 0;
            while (std::getline(all, line)) {
                const CellResult r = cell_result_from_json(nlohmann::json::parse(line), "gathered cell");
                done[r.cell] = r;
                ++n_level;
                evals_this_run += r.evaluations;
            }
            cells_this_run += n_level;
            const std::size_t before = ck.done.size();
            while (ck.done.size() < order.size() && done.count(order[ck.done.size()].first))
                ck.done.push_back(done.at(order[ck.done.size()].first));
            if (mpi.rank == 0 && ck.done.size() != before) save_checkpoint(ckpt_path, ck);
            done_units = 0;
            for (const auto& o : order)
                if (done.count(o.first)) done_units += units_of(o.first);
            if (mpi_any(g_interrupted != 0)) g_interrupted = 1, stop = true;
            k0 = k1;
        }
        const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - t_start).count();
        if (mpi.rank != 0) return ck.done.size() < std::size_t(g.count()) && g_interrupted ? 130 : 0;
        if (!stats_path.empty()) {
            nlohmann::json st = {{"wall_s", wall}, {"cpu_s", cpu_seconds()}, {"cells_this_run", cells_this_run},
                                 {"evaluations_this_run", evals_this_run}, {"threads", threads},
                                 {"ranks", mpi.size},
                                 {"cells_done", ck.done.size()}, {"cells_total", g.count()}};
            write_atomically(stats_path, st.dump(1) + "\n");
        }
        if (ck.done.size() < std::size_t(g.count())) {
            meter.finish("stopped");
            std::fprintf(stderr,
                         "arm_tune: %s after %zu of %d cells; checkpoint %s\n"
                         "  resume with: %s --resume%s\n",
                         g_interrupted ? "interrupted" : "stopped", ck.done.size(), g.count(), ckpt_path.c_str(),
                         command.c_str(), ckpt_path != with_extension(out, ".ckpt.json")
                                              ? (" --checkpoint " + ckpt_path).c_str() : "");
            return g_interrupted ? 130 : 0;
        }
        std::vector<double> fit;
        long evals = 0;
        for (const auto& r : ck.done) {
            fit.push_back(r.fitness);
            evals += r.evaluations;
        }
        nlohmann::json meta = {{"command", command}, {"settings", s.to_json()}, {"symbol", symbol},
                               {"first_cell", first}, {"fitness_median", median(fit)},
                               {"fitness_worst", *std::max_element(fit.begin(), fit.end())},
                               {"evaluations", evals}};
        const GainSchedule sched = schedule_from_results(g, ck.done, meta);
        const std::string csrc = tuned_table_source(sched, out);
        const std::string jtext = gain_schedule_to_json(sched).dump(1) + "\n";
        write_atomically(out, csrc);
        write_atomically(json_path, jtext);
        // The JSON is the one committed source: the build generates the
        // firmware's C table from it (arm_gain_table, the same writer).
        if (install) write_atomically("docs/data/" + symbol + ".json", jtext);
        meter.finish("done");
        std::fprintf(stderr,
                     "arm_tune: %d cells, fitness median %.3e worst %.3e rad^2 s, %ld evaluations; "
                     "%.1f s wall, %.1f s CPU this run (%d threads)\n  wrote %s and %s%s\n",
                     g.count(), median(fit), *std::max_element(fit.begin(), fit.end()), evals, wall, cpu_seconds(), threads,
                     out.c_str(), json_path.c_str(),
                     install ? (", installed docs/data/" + symbol + ".json").c_str()
                             : "");
    } catch (const std::exception& e) {
        std::fprintf(stderr, "arm_tune: rank %d: %s\n", mpi.rank, e.what());
        if (mpi.size > 1) MPI_Abort(MPI_COMM_WORLD, 1);
        return 1;
    }
    return 0;
}

}  // namespace
