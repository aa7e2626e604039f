/**
 * @file arm_params.h
 * @brief The arm's physical parameters: the one source of truth.
 *
 * Every program in armsil takes the arm's numbers from here: the firmware
 * (gravity feed-forward, encoder scaling, supply limit, joint ranges, converted
 * to fixed point at compile time), the host plant and planner (as the defaults
 * of armsim::ArmModel, which a scenario file may override), the tuner and the
 * renderer.  Values are SI unless the name says otherwise.  Source: thesis
 * Tables 3-1/3-2/4-1/4-3 with the corrections of docs/arm_model.md section 9
 * (motor inertia 4.38e-5 kg m^2, not 0.00438); its section 1 explains each value.
 *
 * Plain macros so that the same header serves freestanding C11 and C++17;
 * the literals are only ever folded at compile time in the firmware.
 */
#ifndef ARMFW_ARM_PARAMS_H
#define ARMFW_ARM_PARAMS_H

/* Link lengths l_i, centres of mass c_i (from the joint), lumped masses m_i. */
#define ARM_L1_M 0.090
#define ARM_L2_M 0.332
#define ARM_L3_M 0.538
#define ARM_C1_M 0.045
#define ARM_C2_M 0.166
#define ARM_C3_M 0.269
#define ARM_M1_KG 0.184
#define ARM_M2_KG 0.637
#define ARM_M3_KG 1.021

/* Links are steel tubes: 0.02 m outer diameter, 0.002 m wall. */
#define ARM_LINK_RADIUS_M 0.010

#define ARM_GRAVITY_MPS2 9.81

/* Joint friction (thesis eqs. 4.3-4.5): kinetic b*qd plus static
 * s*exp(-|qd|), opposing the net torque and never exceeding it. */
#define ARM_FRICTION_KINETIC_NMS 0.4
#define ARM_FRICTION_STATIC_NM 0.6

/* Armature-controlled DC servo per joint (thesis Table 4-3). */
#define ARM_GEAR_RATIO 6.0           /* joint torque = N * km * i */
#define ARM_MOTOR_RA_OHM 1.75
#define ARM_MOTOR_LA_H 0.005
#define ARM_MOTOR_KM_NM_PER_A 0.105
#define ARM_MOTOR_KB_VS_PER_RAD 0.105
#define ARM_MOTOR_JM_KGM2 4.38e-5    /* thesis "0.00438" is off by 100 */
#define ARM_SUPPLY_V 55.0            /* motor voltage clamp, +/- */

/* Absolute encoder per joint, counts per revolution (14 bit). */
#define ARM_ENCODER_BITS 14
#define ARM_ENCODER_COUNTS_PER_REV 16384

/* Operating ranges = C-space bounds, degrees (thesis ch. 5.3.1).
 * alpha wraps: [-180, 180). */
#define ARM_ALPHA_MIN_DEG (-180)
#define ARM_ALPHA_MAX_DEG 180
#define ARM_SIGMA_MIN_DEG (-40)
#define ARM_SIGMA_MAX_DEG 180
#define ARM_ETA_MIN_DEG (-180)
#define ARM_ETA_MAX_DEG 140

/* Control tick. */
#define ARM_TICK_HZ 1000

/* Thesis reference shaping (ch. 7.3): waypoint steps pass through
 * F(s) = p/(s + p), a time constant 10 % longer than the 1/(s + 1) response
 * the joints are tuned for. */
#define ARM_SHAPING_POLE_PER_S 0.9091

#define ARM_NUM_JOINTS 3

#endif /* ARMFW_ARM_PARAMS_H */
