/**
 * @file arm_model.hpp
 * @brief Every physical parameter of the arm in one structure.
 *
 * The defaults come from firmware/include/armfw/arm_params.h (the single
 * source of truth, shared with the firmware); a scenario or plant file may
 * override any field (see arm_model_from_json in arm_model_json.hpp).
 */
#pragma once

#include "armfw/arm_params.h"
#include "armsim/eigen_types.hpp"

namespace armsim {

/** Lumped-mass arm, DC servo drives and encoders. SI units, angles in rad. */
struct ArmModel {
    // Geometry (link i from joint i; centre of mass at c_i along the link).
    JointVec length{ARM_L1_M, ARM_L2_M, ARM_L3_M};        ///< l1, l2, l3 (m)
    JointVec com{ARM_C1_M, ARM_C2_M, ARM_C3_M};           ///< c1, c2, c3 (m)
    JointVec mass{ARM_M1_KG, ARM_M2_KG, ARM_M3_KG};       ///< m1, m2, m3 (kg)
    double link_radius = ARM_LINK_RADIUS_M;               ///< capsule radius (m)
    Vec3 base{0.0, 0.0, 0.0};                             ///< P0 in the world (m)
    double gravity = ARM_GRAVITY_MPS2;                    ///< m/s^2

    // Joint ranges (rad). alpha wraps on [-pi, pi).
    JointVec q_min{ARM_ALPHA_MIN_DEG * kRadPerDeg, ARM_SIGMA_MIN_DEG * kRadPerDeg,
                   ARM_ETA_MIN_DEG * kRadPerDeg};
    JointVec q_max{ARM_ALPHA_MAX_DEG * kRadPerDeg, ARM_SIGMA_MAX_DEG * kRadPerDeg,
                   ARM_ETA_MAX_DEG * kRadPerDeg};

    // Friction per joint (thesis eqs. 4.3-4.5).
    double friction_kinetic = ARM_FRICTION_KINETIC_NMS;   ///< N m s/rad
    double friction_static = ARM_FRICTION_STATIC_NM;      ///< N m

    // Servo drive per joint (thesis Table 4-3, docs/arm_model.md section 5).
    double gear_ratio = ARM_GEAR_RATIO;                   ///< N
    double motor_ra = ARM_MOTOR_RA_OHM;                   ///< ohm
    double motor_la = ARM_MOTOR_LA_H;                     ///< H
    double motor_km = ARM_MOTOR_KM_NM_PER_A;              ///< N m/A
    double motor_kb = ARM_MOTOR_KB_VS_PER_RAD;            ///< V s/rad
    double motor_jm = ARM_MOTOR_JM_KGM2;                  ///< kg m^2
    double supply_v = ARM_SUPPLY_V;                       ///< +/- V clamp

    // Encoders.
    int encoder_counts_per_rev = ARM_ENCODER_COUNTS_PER_REV;
};

}  // namespace armsim
