/**
 * @file gain_table_io.hpp
 * @brief Gain schedules on the host: the firmware's C table source (writer),
 *        a JSON copy (writer and validating reader), and in-memory firmware
 *        tables built from either.
 *
 * A schedule holds one gain set (Kp, Ki, Kd for each of the three joints) per
 * breakpoint of a regular (sigma, eta) grid, in exactly the firmware's
 * representation: Q16.16 integers, breakpoint i of an axis at
 * origin + i * step (Q16.16 rad), row-major with sigma the major index
 * (armfw/gain_schedule.h).  The tuner puts the breakpoints at the centres of
 * its tuning cells (thesis ch. 5.4: each cell's gains belong to its centre,
 * and the firmware interpolates between centres and holds the edge values
 * outside them).
 *
 * Alongside the gains each point carries how it was obtained (fitness,
 * generations, ...), which goes into the C header comment and the JSON.
 */
#pragma once

#include <array>
#include <cstdint>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "armsim/firmware.hpp"

namespace armsim {

/** One joint's gains in Q16.16 (Kp V/rad, Ki V/(rad s), Kd V s/rad). */
struct GainQ16 {
    std::int32_t kp = 0, ki = 0, kd = 0;
    bool operator==(const GainQ16& o) const { return kp == o.kp && ki == o.ki && kd == o.kd; }
    bool operator!=(const GainQ16& o) const { return !(*this == o); }
};
/** Gains of joints alpha, sigma, eta. */
using GainSetQ16 = std::array<GainQ16, 3>;

/** Q16.16 raw value of x, rounded to nearest and clamped to [lo, hi]. */
std::int32_t to_q16(double x, std::int32_t lo = INT32_MIN, std::int32_t hi = INT32_MAX);
/** x / 65536. */
inline double from_q16(std::int32_t raw) { return double(raw) / 65536.0; }

/** Gains from doubles (V/rad ...), each rounded and clamped into the
 *  firmware's [0, PID_*_MAX]. */
GainSetQ16 gains_to_q16(const std::array<std::array<double, 3>, 3>& g);

/** One breakpoint of a schedule and how it was obtained. */
struct SchedulePoint {
    GainSetQ16 gains{};              ///< the table entry
    double fitness = -1.0;           ///< eq. 5.1 fitness of these gains on the point's manoeuvre (< 0: unknown)
    int generations = 0;             ///< optimiser generations (or iterations)
    long evaluations = 0;            ///< objective calls
    std::string stop;                ///< why the optimiser stopped
    int warm_from = -1;              ///< index of the point this one was warm-started from, -1: none
};

/** A gain schedule in the firmware's grid representation. */
struct GainSchedule {
    int n_sigma = 0, n_eta = 0;                        ///< breakpoints per axis (>= 2)
    std::int32_t sigma0 = 0, sigma_step = 0;           ///< Q16.16 rad
    std::int32_t eta0 = 0, eta_step = 0;               ///< Q16.16 rad
    double sigma0_deg = 0, sigma_step_deg = 0;         ///< the same, in degrees as requested
    double eta0_deg = 0, eta_step_deg = 0;             ///< (for people; the Q16 values rule)
    std::vector<SchedulePoint> points;                 ///< n_sigma * n_eta, point (i, j) at i * n_eta + j
    nlohmann::json meta = nlohmann::json::object();    ///< provenance: command, seed, settings

    /** Point (i_sigma, i_eta). */
    SchedulePoint& at(int i_sigma, int i_eta) { return points[std::size_t(i_sigma * n_eta + i_eta)]; }
    const SchedulePoint& at(int i_sigma, int i_eta) const {
        return points[std::size_t(i_sigma * n_eta + i_eta)];
    }
    /** Breakpoint positions in degrees, from the Q16 values. */
    double sigma_deg(int i) const;
    double eta_deg(int i) const;
};

/**
 * An empty schedule (all gains 0) with breakpoints at deg0 + i * step_deg,
 * converted to Q16.16 radians.
 * @throws std::invalid_argument if a count is < 2 or > GAIN_TABLE_MAX_BREAKPOINTS
 *         or a step is <= 0.
 */
GainSchedule make_schedule(int n_sigma, double sigma0_deg, double sigma_step_deg, int n_eta,
                           double eta0_deg, double eta_step_deg);

/**
 * The schedule as firmware C source defining `const gain_table_t SYMBOL`
 * (and its static points array), in the format of gain_schedule.h.
 * @p header is the text of the leading comment (lines without comment
 * markers).  Byte-for-byte deterministic for the same input.
 * @throws std::invalid_argument if SYMBOL is not a C identifier or the
 *         schedule is malformed.
 */
std::string gain_schedule_to_c(const GainSchedule& s, const std::string& symbol, const std::string& header);

/** The schedule as JSON ("format": "armsil-gain-schedule", version 1):
 *  axes, every point's gains (Q16 raw and decimal) and provenance. */
nlohmann::json gain_schedule_to_json(const GainSchedule& s);

/**
 * Parse the JSON written by gain_schedule_to_json().
 * @param file name used in error messages
 * @throws std::runtime_error "FILE: points[3].gains[1].kp: expected ..." on
 *         any missing, mistyped or out-of-range field.
 */
GainSchedule gain_schedule_from_json(const nlohmann::json& j, const std::string& file);

/** Read and parse a JSON schedule file. @throws std::runtime_error (file named). */
GainSchedule load_gain_schedule(const std::string& path);

/** A schedule holding a firmware table's contents (e.g. gain_table_default). */
GainSchedule gain_schedule_from_table(const gain_table_t& t);

/**
 * A firmware gain_table_t in memory, owning its points: what servo_init()
 * takes.  Built from a schedule, or uniform (2 x 2 breakpoints with one gain
 * set: the lookup returns exactly that set at every pose — the tuner's
 * one-cell table for evaluating a candidate).
 */
class FwGainTable {
public:
    explicit FwGainTable(const GainSchedule& s);
    /** Uniform table of @p g. */
    static FwGainTable uniform(const GainSetQ16& g);

    FwGainTable(const FwGainTable& o) : points_(o.points_), table_(o.table_) { table_.points = points_.data(); }
    FwGainTable& operator=(const FwGainTable& o) {
        points_ = o.points_;
        table_ = o.table_;
        table_.points = points_.data();
        return *this;
    }

    /** The table (valid while this object lives). */
    const gain_table_t* table() const { return &table_; }

private:
    FwGainTable() = default;
    std::vector<gain_point_t> points_;
    gain_table_t table_{};
};

}  // namespace armsim
