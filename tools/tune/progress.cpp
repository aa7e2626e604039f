#include "armtune/progress.hpp"

#include <unistd.h>

#include <algorithm>
#include <cmath>

namespace armsim {

std::string format_duration(double s) {
    if (!(s >= 0) || !std::isfinite(s)) return "?";
    char buf[32];
    const long t = long(std::lround(s));
    if (t < 60) std::snprintf(buf, sizeof buf, "%lds", t);
    else if (t < 3600) std::snprintf(buf, sizeof buf, "%ldm%02lds", t / 60, t % 60);
    else std::snprintf(buf, sizeof buf, "%ldh%02ldm", t / 3600, (t % 3600) / 60);
    return buf;
}

ProgressMeter::ProgressMeter(std::FILE* out, double total, int tty, double line_period_s)
    : out_(out),
      total_(total > 0 ? total : 1.0),
      tty_(tty < 0 ? (out && isatty(fileno(out)) != 0) : tty != 0),
      line_period_s_(line_period_s),
      start_(std::chrono::steady_clock::now()) {}

double ProgressMeter::elapsed() const {
    return std::chrono::duration<double>(std::chrono::steady_clock::now() - start_).count();
}

double ProgressMeter::eta(double done) const {
    const double here = done - baseline_;
    if (here <= 0) return -1.0;
    return elapsed() / here * std::max(0.0, total_ - done);
}

std::string ProgressMeter::line(double done, const std::string& status) const {
    char head[96];
    std::snprintf(head, sizeof head, "[%5.1f%%] elapsed %s  ETA %s  ", 100.0 * done / total_,
                  format_duration(elapsed()).c_str(), format_duration(eta(done)).c_str());
    return head + status;
}

void ProgressMeter::update(double done, const std::string& status) {
    if (!out_) return;
    const double now = elapsed();
    if (tty_) {
        if (now - last_draw_ < 0.2) return;
        std::string l = line(done, status);
        const std::size_t len = l.size();
        if (len < last_len_) l.append(last_len_ - len, ' ');  // erase the tail of a longer line
        std::fprintf(out_, "\r%s", l.c_str());
        std::fflush(out_);
        last_len_ = len;
    } else {
        if (now - last_draw_ < line_period_s_) return;
        std::fprintf(out_, "%s\n", line(done, status).c_str());
        std::fflush(out_);
    }
    last_draw_ = now;
}

void ProgressMeter::finish(const std::string& status) {
    if (!out_) return;
    if (tty_) {
        std::string l = line(total_, status);
        if (l.size() < last_len_) l.append(last_len_ - l.size(), ' ');
        std::fprintf(out_, "\r%s\n", l.c_str());
    } else {
        std::fprintf(out_, "%s\n", line(total_, status).c_str());
    }
    std::fflush(out_);
}

}  // namespace armsim
