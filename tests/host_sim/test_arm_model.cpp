// ArmModel: defaults from arm_params.h, JSON overrides and their validation.
#include <stdexcept>
#include <string>

#include <nlohmann/json.hpp>

#include "armsim/arm_model_json.hpp"
#include "armsim/plant.hpp"
// CMocka last: its fail() macro would break <ios> member std::ios::fail().
#include "armsil_test.h"

using namespace armsim;
using nlohmann::json;

namespace {
// The message of the runtime_error arm_model_from_json throws, or "".
std::string error_of(const json& j) {
    try {
        (void)arm_model_from_json(j, "f.json: arm");
    } catch (const std::runtime_error& e) {
        return e.what();
    }
    return "";
}

bool contains(const std::string& s, const char* part) { return s.find(part) != std::string::npos; }
}  // namespace

static void test_empty_override_keeps_arm_params_defaults(void** state) {
    (void)state;
    const ArmModel a = arm_model_from_json(json::object(), "f.json: arm");
    assert_true(a.length[1] == ARM_L2_M && a.mass[2] == ARM_M3_KG && a.motor_jm == ARM_MOTOR_JM_KGM2);
    assert_true(a.supply_v == ARM_SUPPLY_V && a.encoder_counts_per_rev == ARM_ENCODER_COUNTS_PER_REV);
}

static void test_fields_are_overridden_in_their_units(void** state) {
    (void)state;
    const ArmModel a = arm_model_from_json(
        json{{"mass_kg", {0.2, 0.7, 1.1}}, {"q_max_deg", {180, 90, 100}}, {"supply_v", 24},
             {"encoder_counts_per_rev", 4096}},
        "f.json: arm");
    assert_true(a.mass[1] == 0.7 && a.supply_v == 24.0 && a.encoder_counts_per_rev == 4096);
    assert_true(std::fabs(a.q_max[1] - kPi / 2) < 1e-15);
    assert_true(a.length[0] == ARM_L1_M);  // untouched fields keep their defaults
}

static void test_bad_values_name_the_file_field_and_expectation(void** state) {
    (void)state;
    std::string e = error_of(json{{"mass_kg", {0.2, -0.5, 1.0}}});
    assert_true(contains(e, "f.json: arm.mass_kg[1]") && contains(e, ">= 0") && contains(e, "-0.5"));
    e = error_of(json{{"mass_kg", {0.2, 0.5}}});
    assert_true(contains(e, "arm.mass_kg") && contains(e, "array of 3"));
    e = error_of(json{{"masses", {1, 2, 3}}});
    assert_true(contains(e, "arm.masses") && contains(e, "unknown field"));
    e = error_of(json{{"motor_ra_ohm", "1.75"}});
    assert_true(contains(e, "arm.motor_ra_ohm") && contains(e, "> 0"));
    e = error_of(json{{"com_m", {0.045, 0.5, 0.269}}});
    assert_true(contains(e, "arm.com_m[1]") && contains(e, "length_m[1]"));
    e = error_of(json{{"q_min_deg", {-180, 100, -180}}, {"q_max_deg", {180, 90, 140}}});
    assert_true(contains(e, "arm.q_min_deg[1]"));
    e = error_of(json{{"encoder_counts_per_rev", 1001}});
    assert_true(contains(e, "encoder_counts_per_rev") && contains(e, "even"));
    // Whole-model rule: no mass and no rotor leaves joint 3 without inertia.
    e = error_of(json{{"mass_kg", {0.2, 0.6, 0.0}}, {"motor_jm_kgm2", 0.0}});
    assert_true(contains(e, "mass_kg[2]") && contains(e, "inertia"));
    e = error_of(json::array());
    assert_true(contains(e, "f.json: arm") && contains(e, "object"));
}

static void test_plant_rejects_an_invalid_model_built_in_code(void** state) {
    (void)state;
    ArmModel a;
    a.motor_la = -1.0;
    bool threw = false;
    try {
        Plant p(a);
    } catch (const std::runtime_error& e) {
        threw = contains(e.what(), "motor_la_h");
    }
    assert_true(threw);
}

int main(void) {
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_empty_override_keeps_arm_params_defaults),
        cmocka_unit_test(test_fields_are_overridden_in_their_units),
        cmocka_unit_test(test_bad_values_name_the_file_field_and_expectation),
        cmocka_unit_test(test_plant_rejects_an_invalid_model_built_in_code),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
