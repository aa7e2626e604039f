#include <cmath>
#include <limits>
#include <sstream>
#include <stdexcept>

#include "armsim/arm_model.hpp"
#include "armsim/arm_model_json.hpp"
#include "armsim/json_check.hpp"

namespace armsim {

namespace {
constexpr double kInf = std::numeric_limits<double>::infinity();

std::string num(double x) {
    std::ostringstream s;
    s.precision(9);
    s << x;
    return s.str();
}

void check(bool ok, const std::string& where, const std::string& field, const std::string& what,
           double got) {
    if (!ok) throw std::runtime_error(jsonck::join(where, field) + ": expected " + what + ", got " + num(got));
}
}  // namespace

void validate_arm_model(const ArmModel& a, const std::string& where) {
    for (int i = 0; i < 3; ++i) {
        const std::string k = "[" + std::to_string(i) + "]";
        check(std::isfinite(a.length[i]) && a.length[i] > 0, where, "length_m" + k, "> 0 m",
              a.length[i]);
        check(std::isfinite(a.com[i]) && a.com[i] >= 0 && a.com[i] <= a.length[i], where,
              "com_m" + k, "0 <= c <= length_m" + k + " = " + num(a.length[i]) + " m", a.com[i]);
        check(std::isfinite(a.mass[i]) && a.mass[i] >= 0, where, "mass_kg" + k, ">= 0 kg",
              a.mass[i]);
        check(std::isfinite(a.q_min[i]) && std::isfinite(a.q_max[i]) && a.q_min[i] < a.q_max[i],
              where, "q_min_deg" + k, "< q_max_deg" + k + " = " + num(a.q_max[i] * kDegPerRad),
              a.q_min[i] * kDegPerRad);
        check(std::isfinite(a.base[i]), where, "base_m" + k, "a finite number", a.base[i]);
    }
    auto positive = [&](double v, const char* f, const char* unit) {
        check(std::isfinite(v) && v > 0, where, f, std::string("> 0 ") + unit, v);
    };
    auto nonneg = [&](double v, const char* f, const char* unit) {
        check(std::isfinite(v) && v >= 0, where, f, std::string(">= 0 ") + unit, v);
    };
    positive(a.link_radius, "link_radius_m", "m");
    nonneg(a.gravity, "gravity_mps2", "m/s^2");
    nonneg(a.friction_kinetic, "friction_kinetic_nms", "N m s/rad");
    nonneg(a.friction_static, "friction_static_nm", "N m");
    positive(a.gear_ratio, "gear_ratio", "");
    positive(a.motor_ra, "motor_ra_ohm", "ohm");
    positive(a.motor_la, "motor_la_h", "H");
    positive(a.motor_km, "motor_km_nm_per_a", "N m/A");
    positive(a.motor_kb, "motor_kb_vs_per_rad", "V s/rad");
    nonneg(a.motor_jm, "motor_jm_kgm2", "kg m^2");
    positive(a.supply_v, "supply_v", "V");
    const int n = a.encoder_counts_per_rev;
    check(n >= 4 && n <= (1 << 30) && n % 2 == 0, where, "encoder_counts_per_rev",
          "an even integer in 4 .. 2^30", n);
    // Each joint needs inertia of its own or the mass matrix can be singular
    // (e.g. m3 = 0 and Jm = 0 leaves the elbow with nothing to accelerate).
    const double jr = a.gear_ratio * a.gear_ratio * a.motor_jm;
    for (int i = 0; i < 3; ++i) {
        const double inertia = a.mass[i] * a.com[i] * a.com[i] + jr;
        check(inertia > 0, where, "mass_kg[" + std::to_string(i) + "]",
              "m*c^2 + gear_ratio^2*motor_jm > 0 kg m^2 (joint " + std::to_string(i + 1) +
                  " needs inertia)",
              a.mass[i]);
    }
}

ArmModel arm_model_from_json(const nlohmann::json& j, const std::string& where) {
    using namespace jsonck;
    require_object(j, where);
    reject_unknown_keys(j, where,
                        {"length_m", "com_m", "mass_kg", "link_radius_m", "base_m", "gravity_mps2",
                         "q_min_deg", "q_max_deg", "friction_kinetic_nms", "friction_static_nm",
                         "gear_ratio", "motor_ra_ohm", "motor_la_h", "motor_km_nm_per_a",
                         "motor_kb_vs_per_rad", "motor_jm_kgm2", "supply_v",
                         "encoder_counts_per_rev"});
    ArmModel a;
    if (has(j, "length_m")) a.length = vec3(j, where, "length_m", 0, kInf, "> 0 (m)");
    if (has(j, "com_m")) a.com = vec3(j, where, "com_m", 0, kInf, ">= 0 (m)");
    if (has(j, "mass_kg")) a.mass = vec3(j, where, "mass_kg", 0, kInf, ">= 0 (kg)");
    if (has(j, "base_m")) a.base = vec3(j, where, "base_m", -kInf, kInf, "finite (m)");
    if (has(j, "q_min_deg"))
        a.q_min = vec3(j, where, "q_min_deg", -kInf, kInf, "finite (deg)", kRadPerDeg);
    if (has(j, "q_max_deg"))
        a.q_max = vec3(j, where, "q_max_deg", -kInf, kInf, "finite (deg)", kRadPerDeg);
    if (has(j, "link_radius_m"))
        a.link_radius = number_above(j, where, "link_radius_m", 0, kInf, "a number > 0 (m)");
    if (has(j, "gravity_mps2"))
        a.gravity = number(j, where, "gravity_mps2", 0, kInf, "a number >= 0 (m/s^2)");
    if (has(j, "friction_kinetic_nms"))
        a.friction_kinetic =
            number(j, where, "friction_kinetic_nms", 0, kInf, "a number >= 0 (N m s/rad)");
    if (has(j, "friction_static_nm"))
        a.friction_static = number(j, where, "friction_static_nm", 0, kInf, "a number >= 0 (N m)");
    if (has(j, "gear_ratio"))
        a.gear_ratio = number_above(j, where, "gear_ratio", 0, kInf, "a number > 0");
    if (has(j, "motor_ra_ohm"))
        a.motor_ra = number_above(j, where, "motor_ra_ohm", 0, kInf, "a number > 0 (ohm)");
    if (has(j, "motor_la_h"))
        a.motor_la = number_above(j, where, "motor_la_h", 0, kInf, "a number > 0 (H)");
    if (has(j, "motor_km_nm_per_a"))
        a.motor_km = number_above(j, where, "motor_km_nm_per_a", 0, kInf, "a number > 0 (N m/A)");
    if (has(j, "motor_kb_vs_per_rad"))
        a.motor_kb =
            number_above(j, where, "motor_kb_vs_per_rad", 0, kInf, "a number > 0 (V s/rad)");
    if (has(j, "motor_jm_kgm2"))
        a.motor_jm = number(j, where, "motor_jm_kgm2", 0, kInf, "a number >= 0 (kg m^2)");
    if (has(j, "supply_v"))
        a.supply_v = number_above(j, where, "supply_v", 0, kInf, "a number > 0 (V)");
    if (has(j, "encoder_counts_per_rev"))
        a.encoder_counts_per_rev = static_cast<int>(integer(
            j, where, "encoder_counts_per_rev", 4, 1LL << 30, "an even integer in 4 .. 2^30"));
    validate_arm_model(a, where);
    return a;
}

}  // namespace armsim
