/**
 * @file json_check.hpp
 * @brief Strict reading of JSON input files with errors that say where.
 *
 * Every reader of a human-written JSON file (plant scenarios, arm overrides)
 * goes through these helpers so that a bad file always fails the same way:
 * a std::runtime_error whose message is
 *
 *     "<where>.<field>: expected <what>, got <value>"
 *
 * where `where` names the file and the object path inside it, `field` the
 * key, and `what` the expected type/range.  A `where` ending in ':' names a
 * file's top level and is joined with a space instead of a dot:
 * where "s01.json:" + field "duration_s" -> "s01.json: duration_s: ...";
 * where "s01.json: arm" + "mass_kg[1]" -> "s01.json: arm.mass_kg[1]: ...".  Nothing is defaulted silently:
 * an absent key is either optional (the caller supplies the default) or an
 * error.
 */
#pragma once

#include <initializer_list>
#include <string>

#include <nlohmann/json.hpp>

#include "armsim/eigen_types.hpp"

namespace armsim {
namespace jsonck {

/** Deepest nesting of arrays and objects a JSON input file may have (the
 *  deepest real file is about 6; 100,000 used to overflow the stack). */
inline constexpr int kMaxJsonDepth = 64;

/**
 * Read and parse the JSON file at @p path.  Every failure is a
 * std::runtime_error starting "<path>: ": not a regular file (a directory),
 * cannot be read (with strerror), nested deeper than kMaxJsonDepth, or any
 * nlohmann exception (malformed JSON, a number out of range such as 1e309).
 */
nlohmann::json parse_file(const std::string& path);

/** "<where>.<field>", or "<where> <field>" when where ends in ':'. */
std::string join(const std::string& where, const std::string& field);

/** Throws std::runtime_error("<where>.<field>: expected <what>, got <value>"). */
[[noreturn]] void fail(const std::string& where, const std::string& field, const std::string& what,
                       const nlohmann::json& got);

/** Throws std::runtime_error("<where>: <message>"). */
[[noreturn]] void fail(const std::string& where, const std::string& message);

/** j must be a JSON object (else fail naming `where`). */
void require_object(const nlohmann::json& j, const std::string& where);

/** Fails on any key of object j that is not in `known` (catches typos). */
void reject_unknown_keys(const nlohmann::json& j, const std::string& where,
                         std::initializer_list<const char*> known);

/** True if object j has key `field`. */
bool has(const nlohmann::json& j, const char* field);

/** A finite number in [lo, hi] (use +-infinity for open ends). `what` is
 *  used in the message, e.g. "a number >= 0 (kg)". */
double number(const nlohmann::json& j, const std::string& where, const char* field, double lo,
              double hi, const std::string& what);

/** Like number() but the range excludes lo: (lo, hi]. */
double number_above(const nlohmann::json& j, const std::string& where, const char* field,
                    double lo, double hi, const std::string& what);

/** An integer in [lo, hi]. */
long long integer(const nlohmann::json& j, const std::string& where, const char* field,
                  long long lo, long long hi, const std::string& what);

/** A boolean. */
bool boolean(const nlohmann::json& j, const std::string& where, const char* field);

/** A string. */
std::string string(const nlohmann::json& j, const std::string& where, const char* field);

/** An array of exactly 3 finite numbers, each in [lo, hi]; `scale` multiplies
 *  every element (e.g. kRadPerDeg). */
Vec3 vec3(const nlohmann::json& j, const std::string& where, const char* field, double lo,
          double hi, const std::string& what, double scale = 1.0);

}  // namespace jsonck
}  // namespace armsim
