/**
 * @file arm_model_json.hpp
 * @brief Override ArmModel's defaults from a JSON object, with validation.
 *
 * The object may contain any of these keys (all optional; units in the name,
 * degrees for angles because the files are for people):
 *
 * | key                      | ArmModel field          | constraint            |
 * |--------------------------|-------------------------|-----------------------|
 * | `length_m` [3]           | length                  | each > 0              |
 * | `com_m` [3]              | com                     | 0 <= c_i <= l_i       |
 * | `mass_kg` [3]            | mass                    | each >= 0             |
 * | `link_radius_m`          | link_radius             | > 0                   |
 * | `base_m` [3]             | base                    | finite                |
 * | `gravity_mps2`           | gravity                 | >= 0                  |
 * | `q_min_deg` [3]          | q_min                   | q_min < q_max         |
 * | `q_max_deg` [3]          | q_max                   |                       |
 * | `friction_kinetic_nms`   | friction_kinetic        | >= 0                  |
 * | `friction_static_nm`     | friction_static         | >= 0                  |
 * | `gear_ratio`             | gear_ratio              | > 0                   |
 * | `motor_ra_ohm`           | motor_ra                | > 0                   |
 * | `motor_la_h`             | motor_la                | > 0                   |
 * | `motor_km_nm_per_a`      | motor_km                | > 0                   |
 * | `motor_kb_vs_per_rad`    | motor_kb                | > 0                   |
 * | `motor_jm_kgm2`          | motor_jm                | >= 0                  |
 * | `supply_v`               | supply_v                | > 0                   |
 * | `encoder_counts_per_rev` | encoder_counts_per_rev  | even, 4 .. 2^30       |
 *
 * plus the whole-model rule that every joint has inertia:
 * m_i c_i^2 + N^2 Jm > 0 for i = 1..3 (else the mass matrix can be singular).
 */
#pragma once

#include <string>

#include <nlohmann/json.hpp>

#include "armsim/arm_model.hpp"

namespace armsim {

/**
 * The default ArmModel with the fields present in `j` replaced.
 * @param j      a JSON object with keys from the table above
 * @param where  names the object for error messages, e.g. "s01.json: arm"
 * @throws std::runtime_error "<where>.<field>: expected <what>, got <value>"
 *         on an unknown key, a wrong type, a value out of range or a
 *         violated whole-model rule.
 */
ArmModel arm_model_from_json(const nlohmann::json& j, const std::string& where);

/**
 * Checks the constraints of the table above on an ArmModel built in code.
 * @throws std::runtime_error "<where>: <field> ..." naming the first bad field.
 */
void validate_arm_model(const ArmModel& arm, const std::string& where);

}  // namespace armsim
