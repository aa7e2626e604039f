// The tuner's settings (armtune/tune_settings.hpp): JSON in and out, range checks.
#include "armtune/tune_settings.hpp"

#include <cmath>
#include <cstdio>
#include <stdexcept>

#include "armtune/gain_table_io.hpp"

namespace armsim {
namespace {

[[noreturn]] void bad(const std::string& file, const std::string& path, const std::string& msg) {
    throw std::runtime_error(file + ": " + path + ": " + msg);
}

}  // namespace

nlohmann::json TuneSettings::to_json() const {
    nlohmann::json j = {{"spacing_deg", spacing_deg},
            {"alpha_step_deg", alpha_step_deg},
            {"tau_s", tau_s},
            {"horizon_s", horizon_s},
            {"directions", directions},
            {"alpha_light_step", alpha_light_step},
            {"optimiser", optimiser},
            {"initial", initial},
            {"seed", seed},
            {"population", population},
            {"first_generations", first_generations},
            {"max_generations", max_generations},
            {"stall_generations", stall_generations},
            {"stall_rel_tol", stall_rel_tol},
            {"first_spread", first_spread},
            {"warm_spread", warm_spread},
            {"nm_max_evaluations", nm_max_evaluations},
            {"first_restarts", first_restarts},
            {"log_kp_min", log_kp_min},
            {"log_kp_max", log_kp_max},
            {"log_ki_min", log_ki_min},
            {"log_ki_max", log_ki_max},
            {"log_kd_min", log_kd_min},
            {"log_kd_max", log_kd_max}};
    if (plant_integrator != Integrator::kFixed) j["plant_integrator"] = integrator_name(plant_integrator);
    return j;
}

TuneSettings TuneSettings::from_json(const nlohmann::json& j, const std::string& file) {
    TuneSettings s;
    if (!j.is_object()) bad(file, "settings", "expected an object");
    const nlohmann::json ref = s.to_json();
    for (auto it = j.begin(); it != j.end(); ++it)
        if (!ref.contains(it.key()) && it.key() != "plant_integrator")
            bad(file, "settings." + it.key(), "unknown setting");
    for (auto it = ref.begin(); it != ref.end(); ++it)
        if (!j.contains(it.key())) bad(file, "settings." + it.key(), "missing");
    auto num = [&](const char* k) {
        const auto& v = j.at(k);
        if (!v.is_number()) bad(file, std::string("settings.") + k, "expected a number, got " + v.dump());
        return v.get<double>();
    };
    auto integer = [&](const char* k) {
        const auto& v = j.at(k);
        if (!v.is_number_integer()) bad(file, std::string("settings.") + k, "expected an integer, got " + v.dump());
        return v.get<long long>();
    };
    auto str = [&](const char* k) {
        const auto& v = j.at(k);
        if (!v.is_string()) bad(file, std::string("settings.") + k, "expected a string, got " + v.dump());
        return v.get<std::string>();
    };
    s.spacing_deg = num("spacing_deg");
    s.alpha_step_deg = num("alpha_step_deg");
    s.tau_s = num("tau_s");
    s.horizon_s = num("horizon_s");
    s.directions = str("directions");
    if (!j.at("alpha_light_step").is_boolean()) bad(file, "settings.alpha_light_step", "expected true or false");
    s.alpha_light_step = j.at("alpha_light_step").get<bool>();
    s.optimiser = str("optimiser");
    s.initial = str("initial");
    if (!j.at("seed").is_number_unsigned() && !j.at("seed").is_number_integer())
        bad(file, "settings.seed", "expected a non-negative integer");
    s.seed = j.at("seed").get<std::uint64_t>();
    s.population = int(integer("population"));
    s.first_generations = int(integer("first_generations"));
    s.max_generations = int(integer("max_generations"));
    s.stall_generations = int(integer("stall_generations"));
    s.stall_rel_tol = num("stall_rel_tol");
    s.first_spread = num("first_spread");
    s.warm_spread = num("warm_spread");
    s.nm_max_evaluations = long(integer("nm_max_evaluations"));
    s.first_restarts = int(integer("first_restarts"));
    s.log_kp_min = num("log_kp_min");
    s.log_kp_max = num("log_kp_max");
    s.log_ki_min = num("log_ki_min");
    s.log_ki_max = num("log_ki_max");
    s.log_kd_min = num("log_kd_min");
    s.log_kd_max = num("log_kd_max");
    if (j.contains("plant_integrator")) {
        const std::string name = str("plant_integrator");
        if (!parse_integrator(name, &s.plant_integrator) || s.plant_integrator == Integrator::kFixed)
            bad(file, "settings.plant_integrator", "expected \"long\" (absent means \"fixed\"), got \"" + name + "\"");
    }
    try {
        s.validate();
    } catch (const std::invalid_argument& e) {
        throw std::runtime_error(file + ": " + e.what());
    }
    return s;
}

void TuneSettings::validate() const {
    auto need = [](bool ok, const std::string& field, const std::string& what, double got) {
        if (!ok) {
            char buf[64];
            std::snprintf(buf, sizeof buf, "%g", got);
            throw std::invalid_argument("settings." + field + ": expected " + what + ", got " + buf);
        }
    };
    need(spacing_deg >= 1.0 && spacing_deg <= 110.0, "spacing_deg", "a spacing in [1, 110] deg", spacing_deg);
    need(std::fabs(alpha_step_deg) <= 90.0, "alpha_step_deg", "|step| <= 90 deg", alpha_step_deg);
    need(tau_s > 0.0 && tau_s <= 100.0, "tau_s", "a time constant in (0, 100] s", tau_s);
    need(horizon_s >= 0.01 && horizon_s <= 600.0, "horizon_s", "a horizon in [0.01, 600] s", horizon_s);
    if (directions != "up" && directions != "both")
        throw std::invalid_argument("settings.directions: expected \"up\" or \"both\", got \"" + directions + "\"");
    if (optimiser != "ga" && optimiser != "nm")
        throw std::invalid_argument("settings.optimiser: expected \"ga\" or \"nm\", got \"" + optimiser + "\"");
    if (initial != "default" && initial != "random")
        throw std::invalid_argument("settings.initial: expected \"default\" or \"random\", got \"" + initial + "\"");
    need(population >= 10 && population <= 100000, "population", "at least one family of 10 (2 + 2^3)",
         population);
    need(first_generations >= 1, "first_generations", ">= 1", first_generations);
    need(max_generations >= 1, "max_generations", ">= 1", max_generations);
    need(stall_generations >= 0, "stall_generations", ">= 0", stall_generations);
    need(stall_rel_tol >= 0.0 && stall_rel_tol < 1.0, "stall_rel_tol", "a value in [0, 1)", stall_rel_tol);
    need(first_spread > 0.0 && first_spread <= 1.0, "first_spread", "a value in (0, 1]", first_spread);
    need(warm_spread > 0.0 && warm_spread <= 1.0, "warm_spread", "a value in (0, 1]", warm_spread);
    need(first_restarts >= 1 && first_restarts <= 64, "first_restarts", "1..64", first_restarts);
    need(nm_max_evaluations >= 10, "nm_max_evaluations", ">= 10", double(nm_max_evaluations));
    const double kp_cap = std::log10(from_q16(PID_KP_MAX)), ki_cap = std::log10(from_q16(PID_KI_MAX)),
                 kd_cap = std::log10(from_q16(PID_KD_MAX));
    need(log_kp_min < log_kp_max && log_kp_max <= kp_cap && log_kp_min >= -6, "log_kp_max",
         "log_kp_min < log_kp_max <= log10(PID_KP_MAX)", log_kp_max);
    need(log_ki_min < log_ki_max && log_ki_max <= ki_cap && log_ki_min >= -6, "log_ki_max",
         "log_ki_min < log_ki_max <= log10(PID_KI_MAX)", log_ki_max);
    need(log_kd_min < log_kd_max && log_kd_max <= kd_cap && log_kd_min >= -6, "log_kd_max",
         "log_kd_min < log_kd_max <= log10(PID_KD_MAX)", log_kd_max);
}

}  // namespace armsim
