#include "armtune/gain_table_io.hpp"

#include <cctype>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <sstream>
#include <stdexcept>

namespace armsim {
namespace {

constexpr double kPiLocal = 3.14159265358979323846;
const char* const kJointNames[3] = {"alpha", "sigma", "eta"};

bool is_c_identifier(const std::string& s) {
    if (s.empty() || !(std::isalpha((unsigned char)s[0]) || s[0] == '_')) return false;
    for (char c : s)
        if (!(std::isalnum((unsigned char)c) || c == '_')) return false;
    return true;
}

void check_shape(const GainSchedule& s, const char* what) {
    if (s.n_sigma < 2 || s.n_eta < 2 || s.n_sigma > int(GAIN_TABLE_MAX_BREAKPOINTS) ||
        s.n_eta > int(GAIN_TABLE_MAX_BREAKPOINTS))
        throw std::invalid_argument(std::string(what) + ": breakpoints per axis must be in [2, " +
                                    std::to_string(GAIN_TABLE_MAX_BREAKPOINTS) + "], got " +
                                    std::to_string(s.n_sigma) + " x " + std::to_string(s.n_eta));
    if (s.points.size() != std::size_t(s.n_sigma) * std::size_t(s.n_eta))
        throw std::invalid_argument(std::string(what) + ": expected " + std::to_string(s.n_sigma * s.n_eta) +
                                    " points, got " + std::to_string(s.points.size()));
}

std::string fmt(const char* f, double v) {
    char buf[64];
    std::snprintf(buf, sizeof buf, f, v);
    return buf;
}

// ---- JSON reading with field paths in the errors -------------------------
struct Reader {
    const std::string& file;
    [[noreturn]] void fail(const std::string& path, const std::string& msg) const {
        throw std::runtime_error(file + ": " + path + ": " + msg);
    }
    const nlohmann::json& field(const nlohmann::json& j, const std::string& path, const char* key) const {
        if (!j.is_object()) fail(path, "expected an object");
        auto it = j.find(key);
        if (it == j.end()) fail(path.empty() ? key : path + "." + key, "missing");
        return *it;
    }
    long long integer(const nlohmann::json& j, const std::string& path, const char* key, long long lo,
                      long long hi) const {
        const auto& v = field(j, path, key);
        const std::string p = path.empty() ? key : path + "." + key;
        if (!v.is_number_integer()) fail(p, "expected an integer, got " + v.dump());
        const long long x = v.get<long long>();
        if (x < lo || x > hi)
            fail(p, "expected an integer in [" + std::to_string(lo) + ", " + std::to_string(hi) + "], got " +
                        std::to_string(x));
        return x;
    }
    double number(const nlohmann::json& j, const std::string& path, const char* key) const {
        const auto& v = field(j, path, key);
        if (!v.is_number()) fail(path.empty() ? key : path + "." + key, "expected a number, got " + v.dump());
        return v.get<double>();
    }
};

}  // namespace

std::int32_t to_q16(double x, std::int32_t lo, std::int32_t hi) {
    if (std::isnan(x)) return lo;
    const double r = std::floor(x * 65536.0 + 0.5);
    if (r <= double(lo)) return lo;
    if (r >= double(hi)) return hi;
    return std::int32_t(r);
}

GainSetQ16 gains_to_q16(const std::array<std::array<double, 3>, 3>& g) {
    GainSetQ16 out;
    for (int j = 0; j < 3; ++j) {
        out[j].kp = to_q16(g[j][0], 0, PID_KP_MAX);
        out[j].ki = to_q16(g[j][1], 0, PID_KI_MAX);
        out[j].kd = to_q16(g[j][2], 0, PID_KD_MAX);
    }
    return out;
}

double GainSchedule::sigma_deg(int i) const {
    return (double(sigma0) + double(i) * double(sigma_step)) / 65536.0 * 180.0 / kPiLocal;
}
double GainSchedule::eta_deg(int i) const {
    return (double(eta0) + double(i) * double(eta_step)) / 65536.0 * 180.0 / kPiLocal;
}

GainSchedule make_schedule(int n_sigma, double sigma0_deg, double sigma_step_deg, int n_eta, double eta0_deg,
                           double eta_step_deg) {
    if (!(sigma_step_deg > 0) || !(eta_step_deg > 0))
        throw std::invalid_argument("make_schedule: steps must be > 0 deg");
    GainSchedule s;
    s.n_sigma = n_sigma;
    s.n_eta = n_eta;
    s.sigma0_deg = sigma0_deg;
    s.sigma_step_deg = sigma_step_deg;
    s.eta0_deg = eta0_deg;
    s.eta_step_deg = eta_step_deg;
    const double r = kPiLocal / 180.0;
    s.sigma0 = to_q16(sigma0_deg * r);
    s.sigma_step = to_q16(sigma_step_deg * r);
    s.eta0 = to_q16(eta0_deg * r);
    s.eta_step = to_q16(eta_step_deg * r);
    if (n_sigma >= 0 && n_eta >= 0) s.points.resize(std::size_t(n_sigma) * std::size_t(n_eta));
    check_shape(s, "make_schedule");
    return s;
}

std::string gain_schedule_to_c(const GainSchedule& s, const std::string& symbol, const std::string& header) {
    check_shape(s, "gain_schedule_to_c");
    if (!is_c_identifier(symbol))
        throw std::invalid_argument("gain_schedule_to_c: symbol: expected a C identifier, got \"" + symbol + "\"");
    std::ostringstream o;
    // The header text must not end the comment early.
    std::string h = header;
    for (std::size_t p; (p = h.find("*/")) != std::string::npos;) h.replace(p, 2, "* /");
    o << "/*";
    std::istringstream hs(h);
    std::string line;
    bool first = true;
    while (std::getline(hs, line)) {
        o << (first ? " " : " * ") << line;
        while (!line.empty() && line.back() == ' ') line.pop_back();
        o << "\n";
        first = false;
    }
    if (first) o << "\n";
    o << " *\n * GENERATED FILE: do not edit by hand; re-run the command above.\n"
      << " * Format: armfw/gain_schedule.h.  Values are Q16.16 integers: gains Kp V/rad,\n"
      << " * Ki V/(rad s), Kd V s/rad; breakpoints in rad.  Row-major, sigma major.\n */\n"
      << "#include \"armfw/gain_schedule.h\"\n\n";
    const std::string pts = symbol + "_points";
    o << "extern const gain_table_t " << symbol << ";\n\n";
    o << "static const gain_point_t " << pts << "[" << s.n_sigma << " * " << s.n_eta << "] = {\n";
    char buf[256];
    for (int i = 0; i < s.n_sigma; ++i) {
        o << "    /* sigma " << fmt("%g", s.sigma0_deg + i * s.sigma_step_deg) << " deg */\n";
        for (int j = 0; j < s.n_eta; ++j) {
            const SchedulePoint& p = s.at(i, j);
            o << "    {{";
            for (int k = 0; k < 3; ++k) {
                std::snprintf(buf, sizeof buf, "{%d, %d, %d}%s", p.gains[k].kp, p.gains[k].ki, p.gains[k].kd,
                              k < 2 ? ", " : "");
                o << buf;
            }
            o << "}}, /* eta " << fmt("%g", s.eta0_deg + j * s.eta_step_deg);
            for (int k = 0; k < 3; ++k) {
                std::snprintf(buf, sizeof buf, "%s %.3f/%.3f/%.3f", k == 0 ? ":" : ",", from_q16(p.gains[k].kp),
                              from_q16(p.gains[k].ki), from_q16(p.gains[k].kd));
                o << buf;
            }
            o << " */\n";
        }
    }
    o << "};\n\n";
    o << "const gain_table_t " << symbol << " = {\n"
      << "    .n_sigma = " << s.n_sigma << ",\n"
      << "    .n_eta = " << s.n_eta << ",\n"
      << "    .sigma0 = " << s.sigma0 << ",     /* " << fmt("%g", s.sigma0_deg) << " deg */\n"
      << "    .sigma_step = " << s.sigma_step << ", /* " << fmt("%g", s.sigma_step_deg) << " deg */\n"
      << "    .eta0 = " << s.eta0 << ",       /* " << fmt("%g", s.eta0_deg) << " deg */\n"
      << "    .eta_step = " << s.eta_step << ",   /* " << fmt("%g", s.eta_step_deg) << " deg */\n"
      << "    .points = " << pts << ",\n"
      << "};\n";
    return o.str();
}

nlohmann::json gain_schedule_to_json(const GainSchedule& s) {
    check_shape(s, "gain_schedule_to_json");
    nlohmann::json j;
    j["format"] = "armsil-gain-schedule";
    j["version"] = 1;
    j["meta"] = s.meta;
    j["n_sigma"] = s.n_sigma;
    j["n_eta"] = s.n_eta;
    j["sigma0_q16"] = s.sigma0;
    j["sigma_step_q16"] = s.sigma_step;
    j["eta0_q16"] = s.eta0;
    j["eta_step_q16"] = s.eta_step;
    j["sigma0_deg"] = s.sigma0_deg;
    j["sigma_step_deg"] = s.sigma_step_deg;
    j["eta0_deg"] = s.eta0_deg;
    j["eta_step_deg"] = s.eta_step_deg;
    nlohmann::json sd = nlohmann::json::array(), ed = nlohmann::json::array();
    // Nominal breakpoints for plots; the Q16 origin/step above are the truth.
    for (int i = 0; i < s.n_sigma; ++i) sd.push_back(s.sigma0_deg + i * s.sigma_step_deg);
    for (int i = 0; i < s.n_eta; ++i) ed.push_back(s.eta0_deg + i * s.eta_step_deg);
    j["sigma_deg"] = sd;
    j["eta_deg"] = ed;
    nlohmann::json pts = nlohmann::json::array();
    for (int i = 0; i < s.n_sigma; ++i) {
        for (int e = 0; e < s.n_eta; ++e) {
            const SchedulePoint& p = s.at(i, e);
            nlohmann::json pj;
            pj["i_sigma"] = i;
            pj["i_eta"] = e;
            nlohmann::json g = nlohmann::json::array();
            for (int k = 0; k < 3; ++k) {
                g.push_back({{"joint", kJointNames[k]},
                             {"kp_q16", p.gains[k].kp}, {"ki_q16", p.gains[k].ki}, {"kd_q16", p.gains[k].kd},
                             {"kp", from_q16(p.gains[k].kp)}, {"ki", from_q16(p.gains[k].ki)},
                             {"kd", from_q16(p.gains[k].kd)}});
            }
            pj["gains"] = g;
            pj["fitness"] = p.fitness;
            pj["generations"] = p.generations;
            pj["evaluations"] = p.evaluations;
            pj["stop"] = p.stop;
            pj["warm_from"] = p.warm_from;
            pts.push_back(pj);
        }
    }
    j["points"] = pts;
    return j;
}

GainSchedule gain_schedule_from_json(const nlohmann::json& j, const std::string& file) {
    Reader r{file};
    const auto& fmt_field = r.field(j, "", "format");
    if (!fmt_field.is_string() || fmt_field.get<std::string>() != "armsil-gain-schedule")
        r.fail("format", "expected \"armsil-gain-schedule\", got " + fmt_field.dump());
    r.integer(j, "", "version", 1, 1);
    GainSchedule s;
    const long long nmax = GAIN_TABLE_MAX_BREAKPOINTS;
    s.n_sigma = int(r.integer(j, "", "n_sigma", 2, nmax));
    s.n_eta = int(r.integer(j, "", "n_eta", 2, nmax));
    s.sigma0 = std::int32_t(r.integer(j, "", "sigma0_q16", INT32_MIN, INT32_MAX));
    s.sigma_step = std::int32_t(r.integer(j, "", "sigma_step_q16", 2, INT32_MAX));
    s.eta0 = std::int32_t(r.integer(j, "", "eta0_q16", INT32_MIN, INT32_MAX));
    s.eta_step = std::int32_t(r.integer(j, "", "eta_step_q16", 2, INT32_MAX));
    s.sigma0_deg = r.number(j, "", "sigma0_deg");
    s.sigma_step_deg = r.number(j, "", "sigma_step_deg");
    s.eta0_deg = r.number(j, "", "eta0_deg");
    s.eta_step_deg = r.number(j, "", "eta_step_deg");
    if (j.contains("meta")) s.meta = j["meta"];
    const auto& pts = r.field(j, "", "points");
    if (!pts.is_array() || pts.size() != std::size_t(s.n_sigma) * std::size_t(s.n_eta))
        r.fail("points", "expected an array of n_sigma * n_eta = " + std::to_string(s.n_sigma * s.n_eta) +
                             " points, got " + (pts.is_array() ? std::to_string(pts.size()) : pts.dump()));
    s.points.resize(pts.size());
    for (std::size_t k = 0; k < pts.size(); ++k) {
        const std::string pp = "points[" + std::to_string(k) + "]";
        const auto& pj = pts[k];
        const long long is = r.integer(pj, pp, "i_sigma", 0, s.n_sigma - 1);
        const long long ie = r.integer(pj, pp, "i_eta", 0, s.n_eta - 1);
        if (std::size_t(is * s.n_eta + ie) != k)
            r.fail(pp, "expected row-major order (i_sigma " + std::to_string(k / std::size_t(s.n_eta)) +
                           ", i_eta " + std::to_string(k % std::size_t(s.n_eta)) + "), got (" +
                           std::to_string(is) + ", " + std::to_string(ie) + ")");
        const auto& g = r.field(pj, pp, "gains");
        if (!g.is_array() || g.size() != 3) r.fail(pp + ".gains", "expected 3 joints (alpha, sigma, eta)");
        SchedulePoint& p = s.points[k];
        for (int q = 0; q < 3; ++q) {
            const std::string gp = pp + ".gains[" + std::to_string(q) + "]";
            p.gains[q].kp = std::int32_t(r.integer(g[q], gp, "kp_q16", 0, PID_KP_MAX));
            p.gains[q].ki = std::int32_t(r.integer(g[q], gp, "ki_q16", 0, PID_KI_MAX));
            p.gains[q].kd = std::int32_t(r.integer(g[q], gp, "kd_q16", 0, PID_KD_MAX));
        }
        if (pj.contains("fitness") && pj["fitness"].is_number()) p.fitness = pj["fitness"].get<double>();
        if (pj.contains("generations") && pj["generations"].is_number_integer())
            p.generations = pj["generations"].get<int>();
        if (pj.contains("evaluations") && pj["evaluations"].is_number_integer())
            p.evaluations = pj["evaluations"].get<long>();
        if (pj.contains("stop") && pj["stop"].is_string()) p.stop = pj["stop"].get<std::string>();
        if (pj.contains("warm_from") && pj["warm_from"].is_number_integer())
            p.warm_from = pj["warm_from"].get<int>();
    }
    const std::int64_t last_s = std::int64_t(s.sigma0) + std::int64_t(s.n_sigma - 1) * s.sigma_step;
    const std::int64_t last_e = std::int64_t(s.eta0) + std::int64_t(s.n_eta - 1) * s.eta_step;
    if (last_s > INT32_MAX) r.fail("sigma_step_q16", "last breakpoint is not representable in Q16.16");
    if (last_e > INT32_MAX) r.fail("eta_step_q16", "last breakpoint is not representable in Q16.16");
    return s;
}

GainSchedule load_gain_schedule(const std::string& path) {
    std::ifstream in(path);
    if (!in) throw std::runtime_error(path + ": cannot open for reading");
    nlohmann::json j;
    try {
        in >> j;
    } catch (const nlohmann::json::exception& e) {
        throw std::runtime_error(path + ": not valid JSON: " + e.what());
    }
    return gain_schedule_from_json(j, path);
}

GainSchedule gain_schedule_from_table(const gain_table_t& t) {
    GainSchedule s;
    s.n_sigma = t.n_sigma;
    s.n_eta = t.n_eta;
    s.sigma0 = t.sigma0;
    s.sigma_step = t.sigma_step;
    s.eta0 = t.eta0;
    s.eta_step = t.eta_step;
    s.sigma0_deg = s.sigma_deg(0);
    s.sigma_step_deg = double(t.sigma_step) / 65536.0 * 180.0 / kPiLocal;
    s.eta0_deg = s.eta_deg(0);
    s.eta_step_deg = double(t.eta_step) / 65536.0 * 180.0 / kPiLocal;
    s.points.resize(std::size_t(t.n_sigma) * t.n_eta);
    for (std::size_t k = 0; k < s.points.size(); ++k)
        for (int q = 0; q < 3; ++q)
            s.points[k].gains[q] = GainQ16{t.points[k].joint[q].kp, t.points[k].joint[q].ki, t.points[k].joint[q].kd};
    return s;
}

FwGainTable::FwGainTable(const GainSchedule& s) {
    check_shape(s, "FwGainTable");
    points_.resize(s.points.size());
    for (std::size_t k = 0; k < s.points.size(); ++k)
        for (int q = 0; q < 3; ++q)
            points_[k].joint[q] = pid_gains_t{s.points[k].gains[q].kp, s.points[k].gains[q].ki, s.points[k].gains[q].kd};
    table_.n_sigma = std::uint16_t(s.n_sigma);
    table_.n_eta = std::uint16_t(s.n_eta);
    table_.sigma0 = s.sigma0;
    table_.sigma_step = s.sigma_step;
    table_.eta0 = s.eta0;
    table_.eta_step = s.eta_step;
    table_.points = points_.data();
}

FwGainTable FwGainTable::uniform(const GainSetQ16& g) {
    FwGainTable t;
    t.points_.resize(4);
    for (auto& p : t.points_)
        for (int q = 0; q < 3; ++q) p.joint[q] = pid_gains_t{g[q].kp, g[q].ki, g[q].kd};
    // Two breakpoints per axis spanning more than the joint ranges; with
    // equal corners the lookup returns g exactly everywhere (lerp of equals).
    t.table_.n_sigma = 2;
    t.table_.n_eta = 2;
    t.table_.sigma0 = to_q16(-4.0);
    t.table_.sigma_step = to_q16(8.0);
    t.table_.eta0 = to_q16(-4.0);
    t.table_.eta_step = to_q16(8.0);
    t.table_.points = t.points_.data();
    return t;
}

}  // namespace armsim
