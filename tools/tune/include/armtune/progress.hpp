/**
 * @file progress.hpp
 * @brief Progress and ETA display for long host jobs (the gain tuner).
 *
 * On a terminal the meter redraws one line in place ("\r", at most 5 times a
 * second); on a pipe or file it prints a full line at most every
 * @c line_period_s seconds (and on every finish()), so logs stay short.  The
 * ETA is the mean wall time per completed unit of work times the units left;
 * work units are whatever the caller counts (cells, or weighted cells).
 */
#pragma once

#include <chrono>
#include <cstdio>
#include <string>

namespace armsim {

/** Format seconds as "42s", "3m07s" or "1h02m". */
std::string format_duration(double seconds);

/** A one-line progress meter on a stdio stream (normally stderr). */
class ProgressMeter {
public:
    /**
     * @param out    stream to draw on (not owned)
     * @param total  units of work in the job (> 0)
     * @param tty    -1: detect with isatty(fileno(out)); 0: line mode; 1: redraw mode
     * @param line_period_s  minimum seconds between lines in line mode
     */
    ProgressMeter(std::FILE* out, double total, int tty = -1, double line_period_s = 10.0);

    /**
     * Report @p done units finished (monotonic, <= total) and a status text.
     * Units already done before this run (a resumed job) should be passed to
     * set_baseline() so they do not distort the rate.
     */
    void update(double done, const std::string& status);

    /** Units that were already done when this run started (resume). */
    void set_baseline(double done) { baseline_ = done; }

    /** Print the final line (always), ending the redraw line with "\n". */
    void finish(const std::string& status);

    /** Seconds since construction. */
    double elapsed() const;

    /** Estimated seconds left, or a negative value while unknown. */
    double eta(double done) const;

    /** True when drawing in place on a terminal. */
    bool is_tty() const { return tty_; }

private:
    std::string line(double done, const std::string& status) const;

    std::FILE* out_;
    double total_;
    bool tty_;
    double line_period_s_;
    double baseline_ = 0.0;
    std::chrono::steady_clock::time_point start_;
    double last_draw_ = -1e9;
    std::size_t last_len_ = 0;
};

}  // namespace armsim
