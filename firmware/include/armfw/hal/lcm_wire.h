/**
 * @file lcm_wire.h
 * @brief The LCM wire as the firmware sees it, defined once: the channel
 *        names, the big-endian readers, and the checks on the raw bytes of
 *        the variable-length messages it receives (plan_t, plan_reply_t).
 *
 * Both sides that take LCM messages for the firmware use this module: the
 * SIL HAL (firmware/hal/lcm/hal_lcm.c) and the PIL bridge on the host
 * (pil_bridge.cpp), so a message one refuses the other refuses with the
 * same code, and a PIL run publishes the bytes a SIL run publishes.
 *
 * Why raw checks at all: the generated C decoders allocate (one block per
 * plan waypoint, the reply's message string) before they have checked the
 * lengths against the buffer, and a decode that fails part-way cannot be
 * cleaned up.  So the lengths are checked here, on the bytes, before the
 * decoder runs.
 *
 * LCM encoding (lcm_types/): an 8-byte fingerprint, then the fields in the
 * order of the .lcm file, big-endian two's complement, no padding; a string
 * is an int32 length that counts its NUL, then the bytes and the NUL.
 *
 * Pure C11: no LCM library, no heap, no floating point.  The fingerprints
 * come from the caller (the generated __armsil_*_get_hash()), so this module
 * does not depend on the generated code.  Result codes are enum armfw_status.
 */
#ifndef ARMFW_HAL_LCM_WIRE_H
#define ARMFW_HAL_LCM_WIRE_H

#include <stddef.h>
#include <stdint.h>

#include "armfw/msg_auth.h"
#include "armfw/status.h"
#include "armfw/status_fields.h"

#ifdef __cplusplus
extern "C" {
#endif

/** @name Channels (one message type each)
 * @{ */
#define LCM_WIRE_CH_SENSOR "ARM_SENSOR"             /**< sensor_t, plant -> firmware */
#define LCM_WIRE_CH_ACTUATOR "ARM_ACTUATOR"         /**< actuator_t, firmware -> plant */
#define LCM_WIRE_CH_PLAN "ARM_PLAN"                 /**< plan_t, planner -> firmware */
#define LCM_WIRE_CH_STATUS "ARM_STATUS"             /**< status_t, firmware -> all */
#define LCM_WIRE_CH_OBSTACLES "ARM_OBSTACLES"       /**< obstacles_t, plant -> planner */
#define LCM_WIRE_CH_PLAN_REQUEST "ARM_PLAN_REQUEST" /**< plan_request_t, any -> planner */
#define LCM_WIRE_CH_PLAN_REPLY "ARM_PLAN_REPLY"     /**< plan_reply_t, planner -> all (the
                                                         firmware reads it as the heartbeat) */
/** @} */

/** Bytes of the fingerprint every LCM message starts with. */
#define LCM_WIRE_FINGERPRINT_BYTES 8

/** @name plan_t layout
 * fingerprint 8, utime 8, plan_id 4, shaping 1, tolerance 4, tube 3x4,
 * velocity 3x4, accel 3x4, count 2, then count waypoints of 3x4 bytes, then the
 * authentication tail (MSG_AUTH_TAIL_BYTES, armfw/msg_auth.h).
 * @{ */
#define LCM_WIRE_PLAN_COUNT_OFFSET (LCM_WIRE_FINGERPRINT_BYTES + 8 + 4 + 1 + 4 + 12 + 12 + 12)
#define LCM_WIRE_PLAN_HEADER_BYTES (LCM_WIRE_PLAN_COUNT_OFFSET + 2)
#define LCM_WIRE_PLAN_WAYPOINT_BYTES 12
/** @} */

/** @name plan_reply_t layout
 * fingerprint 8, utime 8, request_id 4, plan_id 4, status 1, message
 * (int32 length incl. NUL, then the bytes), map_time 8, plan_time 8,
 * expanded_nodes 4, path_length 8, waypoint_count 2, the authentication
 * tail.
 * @{ */
#define LCM_WIRE_REPLY_STRING_OFFSET (LCM_WIRE_FINGERPRINT_BYTES + 8 + 4 + 4 + 1)
#define LCM_WIRE_REPLY_FIXED_BYTES \
    (LCM_WIRE_REPLY_STRING_OFFSET + 4 + 8 + 8 + 4 + 8 + 2 + MSG_AUTH_TAIL_BYTES)
/** @} */

/** @name status_t layout
 * Fixed size: the fingerprint, then the fields of ARMFW_STATUS_MSG_FIELDS
 * (armfw/status_fields.h), utime and tick first, then the authentication
 * tail (MSG_AUTH_TAIL_BYTES, armfw/msg_auth.h).
 * @{ */
#define LCM_WIRE_STATUS_BYTES \
    (LCM_WIRE_FINGERPRINT_BYTES + ARMFW_STATUS_MSG_WIRE_BYTES + MSG_AUTH_TAIL_BYTES)
#define LCM_WIRE_STATUS_UTIME_OFFSET LCM_WIRE_FINGERPRINT_BYTES
#define LCM_WIRE_STATUS_TICK_OFFSET (LCM_WIRE_FINGERPRINT_BYTES + 8)
/** @} */

/** The big-endian uint32 at @p p (4 bytes readable). */
uint32_t lcm_wire_be32(const uint8_t *p);

/** The big-endian int64 at @p p (8 bytes readable), two's complement. */
int64_t lcm_wire_be64(const uint8_t *p);

/**
 * Check an encoded plan_t before it is decoded, in this order:
 *  - at least a fingerprint, equal to @p fingerprint (else it is not a plan_t);
 *  - the whole header (through count);
 *  - count >= 0 and @p size exactly the header plus count waypoints plus
 *    the authentication tail (nothing missing, nothing after the message);
 *  - count <= @p capacity (the waypoints the firmware can hold).
 * @param data        @p size bytes as received (may be NULL if @p size is 0)
 * @param fingerprint the plan_t fingerprint (__armsil_plan_t_get_hash())
 * @param capacity    longest plan accepted
 * @param count       if not NULL, the waypoint count, written when the
 *                    size checks pass (ARMFW_OK or ::ARMFW_E_PLAN_TOO_LONG)
 * @retval ARMFW_OK              the generated decoder can run on it
 * @retval ARMFW_E_MESSAGE       wrong fingerprint, truncated, or bytes after it
 * @retval ARMFW_E_PLAN_TOO_LONG a well-formed plan longer than @p capacity
 */
int lcm_wire_check_plan(const void *data, size_t size, int64_t fingerprint, uint32_t capacity,
                        int *count);

/**
 * Check an encoded plan_reply_t before it is decoded: a fingerprint equal to
 * @p fingerprint, the string length field present, a length of at least 1
 * (the NUL), and @p size exactly the fixed fields plus that length.
 * @retval ARMFW_OK        the generated decoder can run on it
 * @retval ARMFW_E_MESSAGE anything else
 */
int lcm_wire_check_plan_reply(const void *data, size_t size, int64_t fingerprint);

/**
 * The sim time and tick of an encoded status_t, read without decoding the
 * rest (the planner reads the status of every tick but needs the rest
 * rarely).
 * @param fingerprint the status_t fingerprint (__armsil_status_t_get_hash())
 * @retval ARMFW_OK        *utime and *tick written
 * @retval ARMFW_E_MESSAGE not LCM_WIRE_STATUS_BYTES long, or another
 *                         fingerprint (nothing written)
 */
int lcm_wire_status_clock(const void *data, size_t size, int64_t fingerprint, int64_t *utime,
                          int64_t *tick);

#ifdef __cplusplus
}
#endif

#endif /* ARMFW_HAL_LCM_WIRE_H */
