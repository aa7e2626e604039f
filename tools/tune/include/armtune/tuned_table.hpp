/**
 * @file tuned_table.hpp
 * @brief The firmware C source of a tuned gain schedule, written from the
 *        schedule alone: the one writer of gain_table_tuned.c.
 *
 * arm_tune writes it next to its JSON copy (--out), and the build generates
 * the firmware's table from the committed JSON (docs/data/gain_table_tuned.json,
 * the one source) with arm_gain_table, which calls this same function: the
 * C that the firmware compiles is the C that arm_tune printed.
 *
 * The leading comment records the provenance that arm_tune puts into the
 * schedule's meta (command, settings, symbol, first_cell, fitness_median,
 * fitness_worst, evaluations) and each point's fitness.
 */
#pragma once

#include <string>

#include "armtune/gain_table_io.hpp"

namespace armsim {

/**
 * The C source defining `const gain_table_t SYMBOL` (gain_schedule_to_c())
 * under the provenance comment; SYMBOL is meta.symbol.
 * @param file names the schedule's origin in error messages
 * @throws std::runtime_error "FILE: meta.first_cell: expected ..., missing"
 *         (armsim/json_check.hpp) if a field of the provenance is missing or
 *         malformed.
 */
std::string tuned_table_source(const GainSchedule& s, const std::string& file);

}  // namespace armsim
