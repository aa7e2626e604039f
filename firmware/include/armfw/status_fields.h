/**
 * @file status_fields.h
 * @brief The fields of the status message, listed once.
 *
 * The firmware's status travels through four structs: the servo's
 * servo_status_t (servo.h), the application layer's fw_status_msg_t
 * (app/fw_node.h), the serial link's pil_status_t (proto/pil_msg.h) and the
 * LCM status_t (lcm_types/status_t.lcm, generated).  The first three are
 * declared from the lists below, and every copy between any two of the four
 * is generated from them, so a field cannot be added to one and forgotten in
 * another.  On LCM the list is followed by the authentication tail
 * (auth_seq, auth_mac: armfw/msg_auth.h), which is not status and is filled
 * by the signer, never copied.  The users check the generated LCM type
 * against the list and the tail at compile time
 * (firmware/hal/lcm/hal_lcm.c, pil_bridge.cpp), and
 * tests/sil/test_lcm_wire.c checks the list's order and widths against the
 * LCM encoder.
 *
 * Each list calls F(name, bits) for a scalar field of type int<bits>_t and
 * A(name, bits) for an int<bits>_t name[ARM_NUM_JOINTS] (alpha, sigma, eta),
 * in the field order of status_t.lcm.
 */
#ifndef ARMFW_STATUS_FIELDS_H
#define ARMFW_STATUS_FIELDS_H

#include <stdint.h>

#include "armfw/arm_params.h"

/**
 * What the servo reports (servo_get_status()), in status_t order.
 *  - mode: enum tracker_mode (= status_t.MODE_*);
 *  - plan_id: plan being tracked, 0: none;
 *  - waypoint_index, waypoint_count: the current waypoint and the waypoints
 *    received for the plan (both saturated at INT16_MAX);
 *  - reference_q16: shaped reference, Q16.16 rad;
 *  - measured_q16: measured angle, Q16.16 rad;
 *  - error_q16: current waypoint - measured, Q16.16 rad;
 *  - voltage_q16: commanded voltage, Q16.16 V;
 *  - kp_q16, ki_q16, kd_q16: the gains in use, Q16.16 V/rad, V/(rad s), V s/rad;
 *  - fault_flags: ARMFW_FAULT_* bits;
 *  - last_error: last rejection code (negative), 0 if none;
 *  - rejected_plans: plans and appends refused;
 *  - rejected_messages: other inputs refused (tolerance, gain table,
 *    servo_reject_message());
 *  - tube_breaches: ticks a joint was outside the plan's tube
 *    (tracker_tube_breaches());
 *  - speed_scale_q16: fraction of the profile's speed the reference moved
 *    at, Q16.16 in [0, 1] (tracker_speed_scale()).
 * The servo's fields are two lists, because status_t carries missed_ticks
 * (added by the transport) between them.
 */
#define ARMFW_SERVO_STATUS_FIELDS(F, A) \
    ARMFW_SERVO_STATUS_CORE_FIELDS(F, A) \
    ARMFW_SERVO_STATUS_TUBE_FIELDS(F, A)

/** The servo's fields up to rejected_messages (see above). */
#define ARMFW_SERVO_STATUS_CORE_FIELDS(F, A) \
    F(mode, 8)                          \
    F(plan_id, 32)                      \
    F(waypoint_index, 16)               \
    F(waypoint_count, 16)               \
    A(reference_q16, 32)                \
    A(measured_q16, 32)                 \
    A(error_q16, 32)                    \
    A(voltage_q16, 32)                  \
    A(kp_q16, 32)                       \
    A(ki_q16, 32)                       \
    A(kd_q16, 32)                       \
    F(fault_flags, 32)                  \
    F(last_error, 32)                   \
    F(rejected_plans, 32)               \
    F(rejected_messages, 32)

/** The servo's tube fields (see above), after missed_ticks in status_t. */
#define ARMFW_SERVO_STATUS_TUBE_FIELDS(F, A) \
    F(tube_breaches, 32)                     \
    F(speed_scale_q16, 32)

/**
 * The whole status message (status_t without its fingerprint): the servo's
 * fields around what the transport adds, the sim time and tick of the step
 * reported (utime, us; tick) and the ticks that arrived out of order or were
 * skipped (missed_ticks).
 */
#define ARMFW_STATUS_MSG_FIELDS(F, A)      \
    F(utime, 64)                           \
    F(tick, 64)                            \
    ARMFW_SERVO_STATUS_CORE_FIELDS(F, A)   \
    F(missed_ticks, 32)                    \
    ARMFW_SERVO_STATUS_TUBE_FIELDS(F, A)

/** @name Helpers for the lists
 * @{ */
/** Declare a field (inside a struct). */
#define ARMFW_STATUS_DECLARE(name, bits) int##bits##_t name;
#define ARMFW_STATUS_DECLARE_ARRAY(name, bits) int##bits##_t name[ARM_NUM_JOINTS];
#define ARMFW_STATUS_IGNORE(name, bits)
#define ARMFW_STATUS_COPY(name, bits) dst->name = src->name;
#define ARMFW_STATUS_COPY_ELEMENT(name, bits) dst->name[armfw_j_] = src->name[armfw_j_];
/** Copy every field of LIST (one of the lists above) from `*src` to `*dst`,
 *  pointers the copying function names so; the arrays in one loop over the
 *  joints, as a hand-written copy would. */
#define ARMFW_STATUS_COPY_FIELDS(LIST)                                   \
    do {                                                                 \
        LIST(ARMFW_STATUS_COPY, ARMFW_STATUS_IGNORE)                     \
        for (int armfw_j_ = 0; armfw_j_ < ARM_NUM_JOINTS; ++armfw_j_) {  \
            LIST(ARMFW_STATUS_IGNORE, ARMFW_STATUS_COPY_ELEMENT)         \
        }                                                                \
    } while (0)
/** Bytes of a field on a packed wire (LCM, the serial link). */
#define ARMFW_STATUS_WIRE_BYTES(name, bits) +(bits) / 8
#define ARMFW_STATUS_WIRE_BYTES_ARRAY(name, bits) +ARM_NUM_JOINTS * (bits) / 8
/** @} */

/** Bytes of the status message on a packed wire (status_t without its
 *  fingerprint and authentication tail; the serial link's STATUS payload). */
#define ARMFW_STATUS_MSG_WIRE_BYTES \
    (0 ARMFW_STATUS_MSG_FIELDS(ARMFW_STATUS_WIRE_BYTES, ARMFW_STATUS_WIRE_BYTES_ARRAY))

#endif /* ARMFW_STATUS_FIELDS_H */
