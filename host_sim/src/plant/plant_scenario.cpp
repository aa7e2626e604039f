#include "armsim/plant_scenario.hpp"

#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <limits>
#include <sstream>
#include <stdexcept>

#include "armsim/arm_model_json.hpp"
#include "armsim/json_check.hpp"

namespace armsim {

namespace {
constexpr double kInf = std::numeric_limits<double>::infinity();

InputProfile parse_profile(const nlohmann::json& v, const std::string& where, const char* field,
                           const char* unit) {
    using namespace jsonck;
    const std::string what = std::string("a number (") + unit +
                             "), {\"ramp\": {\"start\": .., \"slope_per_s\": ..}} or "
                             "{\"table\": [[t_s, value], ...]}";
    InputProfile p;
    if (v.is_number()) {
        nlohmann::json wrap = {{field, v}};
        p.kind = InputProfile::Kind::kConstant;
        p.constant = number(wrap, where, field, -kInf, kInf, std::string("a finite number (") + unit + ")");
        return p;
    }
    if (!v.is_object() || v.size() != 1 || !(has(v, "ramp") || has(v, "table")))
        fail(where, field, what, v);
    const std::string sub = join(where, field);
    if (has(v, "ramp")) {
        const nlohmann::json& r = v["ramp"];
        const std::string rw = sub + ".ramp";
        require_object(r, rw);
        reject_unknown_keys(r, rw, {"start", "slope_per_s"});
        p.kind = InputProfile::Kind::kRamp;
        p.start = number(r, rw, "start", -kInf, kInf, std::string("a finite number (") + unit + ")");
        p.slope = number(r, rw, "slope_per_s", -kInf, kInf,
                         std::string("a finite number (") + unit + "/s)");
        return p;
    }
    const nlohmann::json& t = v["table"];
    const std::string twhat = std::string("a non-empty array of [t_s, value (") + unit +
                              ")] pairs with t_s >= 0 non-decreasing";
    if (!t.is_array() || t.empty()) fail(sub, "table", twhat, t);
    p.kind = InputProfile::Kind::kTable;
    double last_t = 0.0;
    for (size_t i = 0; i < t.size(); ++i) {
        const std::string f = "table[" + std::to_string(i) + "]";
        const nlohmann::json& e = t[i];
        if (!e.is_array() || e.size() != 2 || !e[0].is_number() || !e[1].is_number())
            fail(sub, f, std::string("a pair [t_s, value (") + unit + ")]", e);
        const double ti = e[0].get<double>(), vi = e[1].get<double>();
        if (!std::isfinite(ti) || !std::isfinite(vi) || ti < 0 || (i > 0 && ti < last_t))
            fail(sub, f, "finite numbers with t_s >= 0 and not before the previous point", e);
        last_t = ti;
        p.table.emplace_back(ti, vi);
    }
    return p;
}

void append_row(std::string* out, const double* v, int n) {
    char buf[64];
    for (int i = 0; i < n; ++i) {
        // t with fixed microseconds; the rest with 10 significant digits.
        const int len = i == 0 ? std::snprintf(buf, sizeof buf, "%.6f", v[i])
                               : std::snprintf(buf, sizeof buf, ",%.10g", v[i]);
        out->append(buf, static_cast<size_t>(len));
    }
    out->push_back('\n');
}
}  // namespace

double InputProfile::at(double t) const {
    switch (kind) {
        case Kind::kConstant: return constant;
        case Kind::kRamp: return start + slope * t;
        case Kind::kTable: break;
    }
    if (t <= table.front().first) return table.front().second;
    // Last point at or before t (so a repeated time takes the later value).
    size_t i = 0;
    while (i + 1 < table.size() && table[i + 1].first <= t) ++i;
    if (i + 1 == table.size()) return table.back().second;
    const auto& a = table[i];
    const auto& b = table[i + 1];
    return a.second + (b.second - a.second) * (t - a.first) / (b.first - a.first);
}

PlantScenario parse_plant_scenario(const nlohmann::json& j, const std::string& file) {
    using namespace jsonck;
    const std::string where = file + ":";
    require_object(j, file);
    reject_unknown_keys(j, where,
                        {"description", "model", "friction", "duration_s", "output_rate_hz",
                         "substep_s", "q0_deg", "qd0_deg_s", "joints", "arm"});
    PlantScenario s;
    if (has(j, "description")) s.description = string(j, where, "description");
    if (has(j, "model")) {
        const std::string m = string(j, where, "model");
        try {
            s.options.model = parse_dynamics_model(m);
        } catch (const std::invalid_argument&) {
            fail(where, "model", "\"rigid\", \"thesis\" or \"thesis_signfix\"", j["model"]);
        }
    }
    if (has(j, "friction")) s.options.friction = boolean(j, where, "friction");
    s.duration_s = number_above(j, where, "duration_s", 0, 1e6, "a number > 0 (s)");
    if (has(j, "substep_s"))
        s.options.substep_s = number_above(j, where, "substep_s", 0, 0.01, "a number in (0, 0.01] (s)");
    if (has(j, "output_rate_hz"))
        s.output_rate_hz = number_above(j, where, "output_rate_hz", 0, 1e6, "a number > 0 (Hz)");
    s.q0 = vec3(j, where, "q0_deg", -kInf, kInf, "finite (deg)", kRadPerDeg);
    if (has(j, "qd0_deg_s"))
        s.qd0 = vec3(j, where, "qd0_deg_s", -kInf, kInf, "finite (deg/s)", kRadPerDeg);
    if (has(j, "arm")) s.arm = arm_model_from_json(j["arm"], join(where, "arm"));

    // The time grid: whole substeps per output interval and per run.
    const double h = s.options.substep_s;
    const double per_out = 1.0 / (s.output_rate_hz * h);
    if (std::fabs(per_out - std::round(per_out)) > 1e-6 * per_out || std::round(per_out) < 1)
        fail(where, "output_rate_hz",
             "a rate whose period is a whole number of substeps (substep_s = " +
                 std::to_string(h) + " s)",
             j["output_rate_hz"]);
    const double n = s.duration_s / h;
    if (std::fabs(n - std::round(n)) > 1e-6 * n)
        fail(where, "duration_s", "a whole number of substeps (substep_s = " + std::to_string(h) + " s)",
             j["duration_s"]);

    const std::string jwhat = "an array of 3 objects, one per joint, each {\"torque_nm\": ...} or "
                              "{\"voltage_v\": ...}";
    if (!has(j, "joints")) fail(where, "joints", jwhat, nullptr);
    const nlohmann::json& js = j["joints"];
    if (!js.is_array() || js.size() != 3) fail(where, "joints", jwhat, js);
    for (int i = 0; i < 3; ++i) {
        const nlohmann::json& e = js[static_cast<size_t>(i)];
        const std::string jw = join(where, "joints[" + std::to_string(i) + "]");
        require_object(e, jw);
        reject_unknown_keys(e, jw, {"torque_nm", "voltage_v"});
        if (has(e, "torque_nm") == has(e, "voltage_v"))
            fail(jw, "exactly one of torque_nm or voltage_v");
        if (has(e, "torque_nm")) {
            s.modes[i] = Drive::kTorque;
            s.inputs[i] = parse_profile(e["torque_nm"], jw, "torque_nm", "N m");
        } else {
            s.modes[i] = Drive::kVoltage;
            s.inputs[i] = parse_profile(e["voltage_v"], jw, "voltage_v", "V");
        }
    }
    // Model-dependent checks (e.g. the thesis model needs m c^2 > 0).
    try {
        Plant probe(s.arm, s.options);
    } catch (const std::exception& e) {
        fail(where, e.what());
    }
    return s;
}

PlantScenario load_plant_scenario(const std::string& path) {
    std::ifstream in(path, std::ios::binary);
    if (!in) throw std::runtime_error(path + ": cannot open: " + std::strerror(errno));
    std::stringstream ss;
    ss << in.rdbuf();
    nlohmann::json j;
    try {
        j = nlohmann::json::parse(ss.str());
    } catch (const nlohmann::json::exception& e) {  // parse_error, or out_of_range for 1e309
        throw std::runtime_error(path + ": malformed JSON: " + e.what());
    }
    return parse_plant_scenario(j, path);
}

std::string plant_csv_header() {
    return "t_s,alpha_deg,sigma_deg,eta_deg,alpha_rate_deg_s,sigma_rate_deg_s,eta_rate_deg_s,"
           "voltage1_v,voltage2_v,voltage3_v,current1_a,current2_a,current3_a,"
           "torque1_nm,torque2_nm,torque3_nm\n";
}

void run_plant_scenario(const PlantScenario& s, const std::string& where, std::string* csv) {
    Plant plant(s.arm, s.options);
    plant.reset(s.q0, s.qd0);
    const double h = s.options.substep_s;
    const long n = std::lround(s.duration_s / h);
    const long every = std::lround(1.0 / (s.output_rate_hz * h));
    const double nkm = s.arm.gear_ratio * s.arm.motor_km;
    csv->append(plant_csv_header());
    JointVec u;
    for (long k = 0;; ++k) {
        // Integer step count for time, so t does not drift from k * h.
        const double t = static_cast<double>(k) * h;
        for (int i = 0; i < 3; ++i) u[i] = s.inputs[i].at(t);
        if (k % every == 0) {
            const PlantState& st = plant.state();
            double row[16];
            row[0] = t;
            for (int i = 0; i < 3; ++i) {
                if (!std::isfinite(st.q[i]) || !std::isfinite(st.qd[i]) ||
                    !std::isfinite(st.current[i])) {
                    char msg[160];
                    std::snprintf(msg, sizeof msg,
                                  ": the simulation diverged (non-finite state) at t = %.4f s", t);
                    throw std::runtime_error(where + msg);
                }
                const bool volt = s.modes[i] == Drive::kVoltage;
                const double v = volt ? std::fmax(-s.arm.supply_v, std::fmin(s.arm.supply_v, u[i])) : 0.0;
                row[1 + i] = st.q[i] * kDegPerRad;
                row[4 + i] = st.qd[i] * kDegPerRad;
                row[7 + i] = v;
                row[10 + i] = st.current[i];
                row[13 + i] = volt ? nkm * st.current[i] : u[i];
            }
            append_row(csv, row, 16);
        }
        if (k == n) break;
        plant.step(u, s.modes, h);
    }
}

}  // namespace armsim
