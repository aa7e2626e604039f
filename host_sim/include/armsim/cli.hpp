/**
 * @file cli.hpp
 * @brief The command line of every C++ program (host_sim/apps, tools/apps),
 *        on CLI11: one parser, one set of conventions.
 *
 *  - options are long (`--name VALUE` or `--name=VALUE`); a repeated option
 *    takes its last value, except those that collect (arm_sil --inject);
 *  - `-h`/`--help` prints the help on stdout and exits 0;
 *  - a bad command line (unknown option, missing or malformed value, value
 *    out of range, missing argument) changes nothing: it prints
 *        PROG: --name: expected WHAT, got 'VALUE'
 *        (PROG --help for usage)
 *    on stderr and exits 2.
 *
 * Numbers are read as before the programs shared this parser: the whole
 * value must be a number (strtod, strtoll base 10), finite, and within the
 * option's range; the value stored is exactly strtod's, so a number a
 * program passes on to another (arm_sil to its nodes, "%.17g") arrives
 * unchanged.
 */
#pragma once

#include <cerrno>
#include <climits>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <functional>
#include <string>
#include <utility>

#include <CLI/CLI.hpp>

namespace armsim::cli {

/** The conventions above for @p app; call before adding options. */
inline void setup(CLI::App& app) {
    app.option_defaults()->multi_option_policy(CLI::MultiOptionPolicy::TakeLast);
    app.get_formatter()->column_width(34);
}

/** "PROG: MESSAGE" and the help hint on stderr, exit 2. */
[[noreturn]] inline void usage_error(const CLI::App& app, const std::string& message) {
    const std::string& prog = app.get_name();
    std::fprintf(stderr, "%s: %s\n(%s --help for usage)\n", prog.c_str(), message.c_str(), prog.c_str());
    std::exit(2);
}

/** Parse argv: --help prints the help and exits 0, an error exits 2 (usage_error()). */
inline void parse(CLI::App& app, int argc, char** argv) {
    try {
        app.parse(argc, argv);
    } catch (const CLI::Success&) {  // --help
        std::fputs(app.help().c_str(), stdout);
        std::exit(0);
    } catch (const CLI::ParseError& e) {
        usage_error(app, e.what());
    }
}

/** What a number option accepts: @p ok on the parsed value, described as
 *  @p what in the error ("a number >= 0"). */
struct Accept {
    std::function<bool(double)> ok;
    std::string what;
};
/** Any finite number. */
inline Accept any_number() { return {[](double) { return true; }, "a number"}; }
/** A finite number >= lo. */
inline Accept at_least(double lo) {
    char b[64];
    std::snprintf(b, sizeof b, "a number >= %g", lo);
    return {[lo](double x) { return x >= lo; }, b};
}
/** A finite number > lo, with the unit or meaning in @p what ("seconds > 0"). */
inline Accept above(double lo, const std::string& what) {
    return {[lo](double x) { return x > lo; }, what};
}
/** A finite number in [lo, hi], described as @p what. */
inline Accept within(double lo, double hi, const std::string& what) {
    return {[lo, hi](double x) { return x >= lo && x <= hi; }, what};
}

/** Option @p name taking a number (strtod of the whole value, finite, @p a);
 *  @p set receives each accepted value in command-line order. */
inline CLI::Option* number(CLI::App& app, const std::string& name, std::function<void(double)> set,
                           const std::string& help, const std::string& metavar, Accept a = any_number()) {
    CLI::Validator check(
        [a](std::string& v) -> std::string {
            char* end = nullptr;
            const double x = std::strtod(v.c_str(), &end);
            if (v.empty() || *end != '\0' || !std::isfinite(x) || !a.ok(x))
                return "expected " + a.what + ", got '" + v + "'";
            return "";
        },
        "");
    return app.add_option(name, help)
        ->type_name(metavar)
        ->check(check)
        ->each([set](const std::string& v) { set(std::strtod(v.c_str(), nullptr)); });
}
/** The same, stored in @p out. */
inline CLI::Option* number(CLI::App& app, const std::string& name, double* out, const std::string& help,
                           const std::string& metavar, Accept a = any_number()) {
    return number(app, name, [out](double x) { *out = x; }, help, metavar, std::move(a));
}

/** Option @p name taking an integer in [lo, hi] (strtoll base 10 of the whole
 *  value); @p set receives each accepted value in command-line order.  The
 *  error states @p expected, by default the range ("an integer", "an integer
 *  >= 0", "an integer in [1, 4]"). */
inline CLI::Option* integer(CLI::App& app, const std::string& name, std::function<void(long long)> set,
                            const std::string& help, const std::string& metavar, long long lo = LLONG_MIN,
                            long long hi = LLONG_MAX, const std::string& expected = "") {
    const std::string what =
        !expected.empty() ? expected
        : hi != LLONG_MAX ? "an integer in [" + std::to_string(lo) + ", " + std::to_string(hi) + "]"
        : lo != LLONG_MIN ? "an integer >= " + std::to_string(lo)
                          : "an integer";
    CLI::Validator check(
        [lo, hi, what](std::string& v) -> std::string {
            char* end = nullptr;
            errno = 0;
            const long long x = std::strtoll(v.c_str(), &end, 10);
            if (v.empty() || *end != '\0' || errno != 0 || x < lo || x > hi)
                return "expected " + what + ", got '" + v + "'";
            return "";
        },
        "");
    return app.add_option(name, help)
        ->type_name(metavar)
        ->check(check)
        ->each([set](const std::string& v) { set(std::strtoll(v.c_str(), nullptr, 10)); });
}

}  // namespace armsim::cli
