/**
 * @file gain_tuner.hpp
 * @brief Gain-schedule tuning (thesis ch. 5.1-5.4) with the firmware's own
 *        servo code in the loop.
 *
 * The (sigma, eta) operating ranges are cut into square cells of
 * TuneSettings::spacing_deg (20 deg: 11 x 16 cells).  For each cell the
 * candidate gains are written into a uniform in-memory firmware gain table
 * (FwGainTable::uniform) and handed to servo_init(); the plant
 * (armsim::Plant, rigid model, friction on, 0.1 ms RK4 substeps) is then
 * driven by servo_step() at the firmware's 1 kHz tick, in fixed point, with
 * the gravity feed-forward on (servo_default_cfg()), through the cell's step
 * manoeuvre:
 *
 *  - the arm starts at rest at the cell's lower corner
 *    (alpha = 0, sigma = sigma_lo, eta = eta_lo) and at t = 0 receives a
 *    one-waypoint plan (TRACKER_SHAPING_STEP, i.e. a raw step) to the upper
 *    corner (alpha_step_deg, sigma_lo + spacing, eta_lo + spacing): every
 *    joint steps across the cell (thesis ch. 5.3.1: each scenario moves every
 *    joint through the 20-degree range, alpha always through the same 20
 *    degrees; ch. 5.2.2 used the same kind of simultaneous step).  Only one
 *    direction is tuned: with gravity fed forward the thesis argues the
 *    remaining dynamics (inertia) do not depend on the direction.  A cell
 *    that sticks out of the range (a spacing that does not divide it) has its
 *    manoeuvre shifted back inside the range.
 *  - with directions = "both" (the default) the cell is also stepped back
 *    down, upper corner to lower corner.  The thesis tuned one direction,
 *    arguing that with gravity fed forward the dynamics are symmetric; they
 *    are not for stability: each step settles at ONE corner, and the
 *    stretched-arm corner (eta = 0, where the sigma/eta mass matrix is
 *    nearly singular and the relative mode is lightest) is where a high Kd
 *    turns into a limit cycle.  Settling at both corners catches it.
 *  - with alpha_light_step (the default) the cell is also given an alpha-only
 *    step at its pose of least alpha inertia.  M11 falls by two orders of
 *    magnitude where the arm folds back over the base (r3 = l1 + l2 cos s +
 *    c3 cos(s + e) crosses 0), often inside a cell rather than at a corner;
 *    alpha gains tuned only at the corners limit-cycle there.
 *  - fitness (thesis eq. 5.1): the mean over the three joints of the summed
 *    squared error between the joint angle and the ideal first-order
 *    response q0 + dq (1 - exp(-t / tau)), sampled at every tick over
 *    horizon_s and multiplied by the tick (so it is the integral of e^2,
 *    rad^2 s, independent of the sampling rate); with two directions, the
 *    mean of the two.
 *
 * The GA (ga.hpp) searches the nine gains as log10 values (one chromosome
 * per joint), so that gains differing by decades are mutated alike.  The
 * first cell (nearest sigma = eta = 0) starts from an initial estimate (the
 * default table's gains, or random); every other cell is warm-started from
 * an already tuned neighbour (thesis ch. 9.1: it halves the generations),
 * visiting the grid breadth-first from the first cell.
 *
 * Implemented by seam: tune_settings.cpp (TuneSettings), tune_fitness.cpp
 * (grid, manoeuvres, fitness), tune_search.cpp (genomes, tune_cell, order,
 * initial estimate), tune_checkpoint.cpp (results as JSON, checkpoint,
 * schedule_from_results).
 */
#pragma once

#include <array>
#include <cstdint>
#include <functional>
#include <limits>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "armsim/arm_model.hpp"
#include "armsim/eigen_types.hpp"
#include "armtune/gain_table_io.hpp"
#include "armtune/optimise.hpp"
#include "armtune/tune_settings.hpp"

namespace armsim {

/** The tuning grid: cells of spacing_deg over the sigma and eta ranges. */
struct CellGrid {
    int n_sigma = 0, n_eta = 0;      ///< cells per axis
    double sigma_lo_deg = 0, eta_lo_deg = 0;  ///< lower edge of cell 0
    double spacing_deg = 0;
    /** Cell index of (i_sigma, i_eta): i_sigma * n_eta + i_eta. */
    int index(int i_sigma, int i_eta) const { return i_sigma * n_eta + i_eta; }
    int count() const { return n_sigma * n_eta; }
    double sigma_centre_deg(int i) const { return sigma_lo_deg + (i + 0.5) * spacing_deg; }
    double eta_centre_deg(int i) const { return eta_lo_deg + (i + 0.5) * spacing_deg; }
};

/** Cells of spacing over the arm's ranges: ceil(range / spacing) per axis. */
CellGrid make_cell_grid(const ArmModel& arm, const TuneSettings& s);

/** A step manoeuvre: start and end poses (rad). */
struct Manoeuvre {
    JointVec start = JointVec::Zero();
    JointVec end = JointVec::Zero();
};

/** The step manoeuvre of cell (i_sigma, i_eta) (see the file comment). */
Manoeuvre cell_manoeuvre(const ArmModel& arm, const TuneSettings& s, const CellGrid& g, int i_sigma, int i_eta);

/** The manoeuvres a cell is tuned on: its step up; for directions = "both"
 *  also the step back down (end -> start); for alpha_light_step also an
 *  alpha-only step of alpha_step_deg at the pose of the cell (9 x 9 samples,
 *  edges included) where alpha's inertia M11 is least. */
std::vector<Manoeuvre> cell_manoeuvres(const ArmModel& arm, const TuneSettings& s, const CellGrid& g, int i_sigma,
                                       int i_eta);

/** Time series of one evaluation (for plots and tests). */
struct StepTrace {
    std::vector<double> t;           ///< s, after each tick
    std::vector<JointVec> q;         ///< plant joint angles (rad)
    std::vector<JointVec> ideal;     ///< ideal first-order response (rad)
    std::vector<JointVec> volts;     ///< servo output (V)
};

/**
 * Eq. 5.1 fitness of gains @p g on manoeuvre @p m (rad^2 s, see the file
 * comment).  Stops early and returns the partial sum (> cutoff) once it
 * exceeds @p cutoff.  Thread-safe; deterministic.
 * @param table  the firmware table to run with; nullptr: FwGainTable::uniform(g)
 * @throws std::runtime_error if servo_init() or servo_load_plan() refuses
 *         (the code is in the message).
 */
double step_fitness(const ArmModel& arm, const TuneSettings& s, const Manoeuvre& m, const GainSetQ16& g,
                    double cutoff = std::numeric_limits<double>::infinity(), StepTrace* trace = nullptr,
                    const gain_table_t* table = nullptr);

/**
 * A cell's fitness: the mean of step_fitness() over cell_manoeuvres(), with
 * the same early-exit contract (values <= cutoff are exact).
 */
double cell_fitness(const ArmModel& arm, const TuneSettings& s, const std::vector<Manoeuvre>& ms, const GainSetQ16& g,
                    double cutoff = std::numeric_limits<double>::infinity());

/** The nine gains of a genome (log10 Kp, Ki, Kd per joint), in Q16.16. */
GainSetQ16 genome_to_gains(const Genome& x);
/** log10 of the gains (a gain of 0 maps to -6). */
Genome gains_to_genome(const GainSetQ16& g);
/** The GA/NM search box from the settings. */
Bounds gain_search_box(const TuneSettings& s);

/** One tuned cell. */
struct CellResult {
    int cell = -1;                   ///< grid index
    GainSetQ16 gains{};              ///< the gains written to the table
    Genome genome;                   ///< optimiser's best genome (log10 gains), warm start of neighbours
    double fitness = 0.0;            ///< step_fitness() of gains
    int generations = 0;             ///< GA generations or NM iterations
    long evaluations = 0;            ///< objective calls
    OptStop stop = OptStop::kMaxGenerations;
    int warm_from = -1;              ///< grid index of the neighbour it started from, -1: initial estimate
};

/** Per-generation progress of tune_cell(): (generation, evaluations, best);
 *  return false to interrupt. */
using CellProgress = std::function<bool(int, long, double)>;

/**
 * Tune one cell.  @p x0 = initial estimate (genome; empty: initial_estimate()),
 * a warm start if @p warm_from >= 0; @p extra = further genomes put unmutated
 * into the first population (the other tuned neighbours).  The cold cell
 * (warm_from < 0) gets first_restarts independent GA runs, best kept.
 * Seeded from (settings.seed, cell index): the result depends only on the
 * settings and the inputs, not on threads or on interrupting other cells.
 */
CellResult tune_cell(const ArmModel& arm, const TuneSettings& s, const CellGrid& g, int cell, const Genome& x0,
                     int warm_from, const std::vector<Genome>& extra, int threads,
                     const CellProgress& progress = nullptr);

/** Visiting order: breadth-first over 4-neighbours from @p start; each entry
 *  is (cell, the already visited neighbour it is warm-started from, or -1). */
std::vector<std::pair<int, int>> tuning_order(const CellGrid& g, int start);

/** The cell whose centre is nearest sigma = eta = 0 (ties: lowest index). */
int first_cell(const CellGrid& g);

/** The initial estimate of the first cell: the default table's gains at the
 *  cell centre, or uniform random in the box (seeded) for initial = "random". */
Genome initial_estimate(const TuneSettings& s, const CellGrid& g, int cell);

/** Checkpoint: settings and the cells done so far (JSON, written atomically). */
struct TuneCheckpoint {
    TuneSettings settings;
    std::vector<CellResult> done;    ///< in tuning order
};
/** Write @p c to @p path (via path.tmp + rename). @throws std::runtime_error */
void save_checkpoint(const std::string& path, const TuneCheckpoint& c);
/** Read a checkpoint. @throws std::runtime_error naming the file and field */
TuneCheckpoint load_checkpoint(const std::string& path);

/** Cell result <-> JSON (used by the checkpoint). */
nlohmann::json cell_result_to_json(const CellResult& r);
CellResult cell_result_from_json(const nlohmann::json& j, const std::string& where);

/** Table breakpoints at the cell centres with the tuned gains and provenance.
 *  @p results must cover every cell of @p g. */
GainSchedule schedule_from_results(const CellGrid& g, const std::vector<CellResult>& results,
                                   const nlohmann::json& meta);

}  // namespace armsim
