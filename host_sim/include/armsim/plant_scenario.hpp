/**
 * @file plant_scenario.hpp
 * @brief Open-loop plant scenarios: read from JSON, run, write CSV.
 *
 * The engine of build/bin/arm_plant_sim (the file formats are documented in
 * docs/plant.md).  A scenario is an initial state, a dynamics model, and per
 * joint a torque or a voltage given as a constant, a ramp or a
 * piecewise-linear table over time.  Reading validates everything before
 * anything runs; every error names the file, the field and what was
 * expected (see json_check.hpp).
 */
#pragma once

#include <array>
#include <iosfwd>
#include <string>
#include <utility>
#include <vector>

#include <nlohmann/json.hpp>

#include "armsim/arm_model.hpp"
#include "armsim/plant.hpp"

namespace armsim {

/** A command signal u(t): constant, ramp, or piecewise-linear table. */
struct InputProfile {
    enum class Kind { kConstant, kRamp, kTable };
    Kind kind = Kind::kConstant;
    double constant = 0.0;  ///< kConstant: u(t) = constant
    double start = 0.0;     ///< kRamp: u(t) = start + slope * t
    double slope = 0.0;     ///< kRamp: per second
    /** kTable: (t_s, value) points, t non-decreasing, at least one.  Linear
     *  between points, held at the ends; a repeated time is a step (u takes
     *  the later value from that time on). */
    std::vector<std::pair<double, double>> table;

    /** u(t). */
    double at(double t) const;
};

/** Everything arm_plant_sim needs for one run. */
struct PlantScenario {
    std::string description;
    ArmModel arm;
    PlantOptions options;
    JointVec q0 = JointVec::Zero();   ///< rad
    JointVec qd0 = JointVec::Zero();  ///< rad/s
    DriveModes modes{Drive::kTorque, Drive::kTorque, Drive::kTorque};
    std::array<InputProfile, 3> inputs;
    double duration_s = 0.0;
    double output_rate_hz = 100.0;
};

/**
 * Reads a scenario object.  `where` names the file for messages, e.g.
 * "s01.json".  @throws std::runtime_error naming the field on any problem.
 */
PlantScenario parse_plant_scenario(const nlohmann::json& j, const std::string& where);

/** Reads and parses the file at `path` (errors name `path`, including
 *  unreadable files and malformed JSON). */
PlantScenario load_plant_scenario(const std::string& path);

/** The CSV header row (with its newline). */
std::string plant_csv_header();

/**
 * Runs the scenario and appends the CSV (header row first) to `csv`.  The
 * command is sampled at every substep and held over it.  Deterministic: the
 * same scenario gives the same bytes.
 * @throws std::runtime_error "<where>: ... diverged ... at t = ..." if the
 *         state stops being finite (the printed thesis model does this).
 */
void run_plant_scenario(const PlantScenario& s, const std::string& where, std::string* csv);

}  // namespace armsim
