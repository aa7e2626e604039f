/**
 * @file pil_msg.h
 * @brief The messages of the serial link (processor-in-the-loop and a real
 *        board): ids, payload layouts, pack and unpack.
 *
 * Each message is the payload of one frame (frame.h).  The fields mirror
 * lcm_types/ (sensor_t, actuator_t, status_t, plan_t) in the same
 * fixed-point formats, so the host bridge converts by copying; all
 * multi-byte fields are little-endian two's complement, packed without
 * padding.  A plan is longer than one frame, so it travels as one
 * ::PIL_MSG_PLAN_BEGIN (the plan_t header) followed by ::PIL_MSG_PLAN_POINTS
 * frames of up to ::PIL_POINTS_PER_FRAME waypoints, in order; the target
 * hands the plan to the firmware only once every waypoint has arrived.
 *
 * Host -> target (every one is answered by zero or more frames and then
 * exactly one ::PIL_MSG_DONE naming its sequence number, so the host can run
 * the link in lockstep):
 *
 * | id   | name          | payload (bytes)                                      | LEN     |
 * |------|---------------|------------------------------------------------------|---------|
 * | 0x01 | SENSOR        | utime i64, tick i64, encoder_counts[3] i32           | 28      |
 * | 0x02 | PLAN_BEGIN    | utime i64, plan_id i32, shaping i8, tolerance i32,   | 55      |
 * |      |               | tube[3] i32, max_velocity[3] i32, max_accel[3] i32,  |         |
 * |      |               | count u16                                            |         |
 * | 0x03 | PLAN_POINTS   | plan_id i32, first u16, k x (alpha, sigma, eta) i32  | 6 + 12k |
 * | 0x04 | HEARTBEAT     | utime i64 (planner heartbeat, sim time)              | 8       |
 * | 0x05 | REJECT        | code i32 (an input the host refused, armfw_status)   | 4       |
 * | 0x06 | STATS_REQUEST | (empty)                                              | 0       |
 * | 0x07 | CONFIG        | tick_us u32, heartbeat timeout ticks i32, tick       | 9       |
 * |      |               | source u8 (restarts the firmware with this           |         |
 * |      |               | configuration)                                       |         |
 *
 * Target -> host:
 *
 * | id   | name       | payload (bytes)                                          | LEN |
 * |------|------------|----------------------------------------------------------|-----|
 * | 0x81 | HELLO      | protocol u16, queue capacity u16, points/frame u8,       | 13  |
 * |      |            | tick_us u32, heartbeat timeout ticks i32                 |     |
 * | 0x82 | ACTUATOR   | utime i64, tick i64, voltage[3] i32, mode i8             | 29  |
 * | 0x83 | STATUS     | status_t without the fingerprint, field order of the     | 137 |
 * |      |            | .lcm file: utime i64, tick i64, mode i8, plan_id i32,    |     |
 * |      |            | waypoint_index i16, waypoint_count i16, reference[3],    |     |
 * |      |            | measured[3], error[3], voltage[3], kp[3], ki[3], kd[3],  |     |
 * |      |            | fault_flags, last_error, rejected_plans,                 |     |
 * |      |            | rejected_messages, missed_ticks, tube_breaches,          |     |
 * |      |            | speed_scale (all i32)                                    |     |
 * | 0x84 | DONE       | seq u8 of the request, result i32                        | 5   |
 * | 0x85 | LINK_STATS | frames, dropped bad CRC / length / truncated / unknown   | 40  |
 * |      |            | id, seq gaps, skipped bytes, UART overruns, plans        |     |
 * |      |            | abandoned, deepest stack use in bytes (all u32)          |     |
 */
#ifndef ARMFW_PIL_MSG_H
#define ARMFW_PIL_MSG_H

#include <stddef.h>
#include <stdint.h>

#include "armfw/frame.h"

#ifdef __cplusplus
extern "C" {
#define PIL_STATIC_ASSERT static_assert
#else
#define PIL_STATIC_ASSERT _Static_assert
#endif

/** Protocol version carried by HELLO; bump on any layout change. */
#define PIL_PROTOCOL_VERSION 2u

/** Message ids. */
enum pil_msg_id {
    PIL_MSG_SENSOR = 0x01,
    PIL_MSG_PLAN_BEGIN = 0x02,
    PIL_MSG_PLAN_POINTS = 0x03,
    PIL_MSG_HEARTBEAT = 0x04,
    PIL_MSG_REJECT = 0x05,
    PIL_MSG_STATS_REQUEST = 0x06,
    PIL_MSG_CONFIG = 0x07,
    PIL_MSG_HELLO = 0x81,
    PIL_MSG_ACTUATOR = 0x82,
    PIL_MSG_STATUS = 0x83,
    PIL_MSG_DONE = 0x84,
    PIL_MSG_LINK_STATS = 0x85
};

/** Payload lengths. */
#define PIL_LEN_SENSOR 28u
#define PIL_LEN_PLAN_BEGIN 55u
#define PIL_LEN_POINTS_HEADER 6u
#define PIL_LEN_WAYPOINT 12u
/** Waypoints in one PLAN_POINTS frame, at most. */
#define PIL_POINTS_PER_FRAME 20u
#define PIL_LEN_HEARTBEAT 8u
#define PIL_LEN_REJECT 4u
#define PIL_LEN_CONFIG 9u
#define PIL_LEN_HELLO 13u
#define PIL_LEN_ACTUATOR 29u
#define PIL_LEN_STATUS 137u
#define PIL_LEN_DONE 5u
#define PIL_LEN_LINK_STATS 40u

PIL_STATIC_ASSERT(PIL_LEN_POINTS_HEADER + PIL_POINTS_PER_FRAME * PIL_LEN_WAYPOINT <= FRAME_MAX_PAYLOAD,
               "a PLAN_POINTS frame must fit in one frame");
PIL_STATIC_ASSERT(PIL_LEN_STATUS <= FRAME_MAX_PAYLOAD, "STATUS must fit in one frame");

/** Frame rules (ids and lengths) of the host -> target direction. */
extern const frame_rule_t pil_rules_to_target[];
/** Number of entries in pil_rules_to_target. */
extern const size_t pil_rules_to_target_count;
/** Frame rules of the target -> host direction. */
extern const frame_rule_t pil_rules_to_host[];
/** Number of entries in pil_rules_to_host. */
extern const size_t pil_rules_to_host_count;

/** sensor_t. */
typedef struct {
    int64_t utime;
    int64_t tick;
    int32_t encoder_counts[3];
} pil_sensor_t;

/** The plan_t header (everything but the waypoints). */
typedef struct {
    int64_t utime;
    int32_t plan_id;
    int8_t shaping;
    int32_t tolerance_q16;
    int32_t tube_q16[3];
    int32_t max_velocity_q16[3];
    int32_t max_accel_q16[3];
    uint16_t count;
} pil_plan_begin_t;

/** A run of waypoints of plan @p plan_id starting at index @p first. */
typedef struct {
    int32_t plan_id;
    uint16_t first;
    uint8_t count;                                   /**< 1 .. PIL_POINTS_PER_FRAME */
    int32_t waypoints_q16[PIL_POINTS_PER_FRAME][3];  /**< Q16.16 rad */
} pil_plan_points_t;

/** actuator_t. */
typedef struct {
    int64_t utime;
    int64_t tick;
    int32_t voltage_q16[3];
    int8_t mode;
} pil_actuator_t;

/** status_t (same fields, same order). */
typedef struct {
    int64_t utime;
    int64_t tick;
    int8_t mode;
    int32_t plan_id;
    int16_t waypoint_index;
    int16_t waypoint_count;
    int32_t reference_q16[3];
    int32_t measured_q16[3];
    int32_t error_q16[3];
    int32_t voltage_q16[3];
    int32_t kp_q16[3];
    int32_t ki_q16[3];
    int32_t kd_q16[3];
    int32_t fault_flags;
    int32_t last_error;
    int32_t rejected_plans;
    int32_t rejected_messages;
    int32_t missed_ticks;
    int32_t tube_breaches;
    int32_t speed_scale_q16;
} pil_status_t;

/** What starts a control tick on the target. */
enum pil_tick_source {
    PIL_TICK_LOCKSTEP = 0,  /**< each SENSOR frame is one tick (the plant is the time master) */
    PIL_TICK_SYSTICK = 1    /**< the target's SysTick starts each tick with the latest SENSOR
                                 sample (free-running, as on a board with its own encoders) */
};

/** CONFIG: the firmware configuration the host asks for. */
typedef struct {
    uint32_t tick_us;
    int32_t heartbeat_timeout_ticks;  /**< 0: watchdog off */
    uint8_t tick_source;              /**< enum pil_tick_source */
} pil_config_t;

/** HELLO: what the target runs. */
typedef struct {
    uint16_t protocol;                /**< PIL_PROTOCOL_VERSION */
    uint16_t queue_capacity;          /**< waypoints the target can hold */
    uint8_t points_per_frame;         /**< PIL_POINTS_PER_FRAME */
    uint32_t tick_us;                 /**< control tick */
    int32_t heartbeat_timeout_ticks;  /**< 0: watchdog off */
} pil_hello_t;

/** DONE: the request with sequence number @p seq has been handled. */
typedef struct {
    uint8_t seq;
    int32_t result;  /**< what the firmware returned (e.g. enum fw_sensor_result), or a
                          negative armfw_status code */
} pil_done_t;

/** LINK_STATS: the target's view of the link. */
typedef struct {
    uint32_t frames;
    uint32_t dropped[FRAME_DROP_COUNT];  /**< per enum frame_drop */
    uint32_t seq_gaps;
    uint32_t skipped_bytes;
    uint32_t uart_overruns;
    uint32_t plans_abandoned;           /**< plans whose waypoints stopped arriving */
    uint32_t stack_used;                /**< deepest stack use since reset, bytes */
} pil_link_stats_t;

/**
 * @name Pack: write the payload into @p p (room for its PIL_LEN_* bytes).
 * @return the payload length.
 * @{
 */
size_t pil_pack_sensor(uint8_t *p, const pil_sensor_t *m);
size_t pil_pack_plan_begin(uint8_t *p, const pil_plan_begin_t *m);
/** @p m->count must be 1 .. PIL_POINTS_PER_FRAME (clamped otherwise). */
size_t pil_pack_plan_points(uint8_t *p, const pil_plan_points_t *m);
size_t pil_pack_heartbeat(uint8_t *p, int64_t utime);
size_t pil_pack_reject(uint8_t *p, int32_t code);
size_t pil_pack_config(uint8_t *p, const pil_config_t *m);
size_t pil_pack_hello(uint8_t *p, const pil_hello_t *m);
size_t pil_pack_actuator(uint8_t *p, const pil_actuator_t *m);
size_t pil_pack_status(uint8_t *p, const pil_status_t *m);
size_t pil_pack_done(uint8_t *p, const pil_done_t *m);
size_t pil_pack_link_stats(uint8_t *p, const pil_link_stats_t *m);
/** @} */

/**
 * @name Unpack: read a payload of @p len bytes.
 * @retval 0   done
 * @retval -1  @p len is not a valid length for the message (nothing written)
 * @{
 */
int pil_unpack_sensor(const uint8_t *p, size_t len, pil_sensor_t *m);
int pil_unpack_plan_begin(const uint8_t *p, size_t len, pil_plan_begin_t *m);
int pil_unpack_plan_points(const uint8_t *p, size_t len, pil_plan_points_t *m);
int pil_unpack_heartbeat(const uint8_t *p, size_t len, int64_t *utime);
int pil_unpack_reject(const uint8_t *p, size_t len, int32_t *code);
int pil_unpack_config(const uint8_t *p, size_t len, pil_config_t *m);
int pil_unpack_hello(const uint8_t *p, size_t len, pil_hello_t *m);
int pil_unpack_actuator(const uint8_t *p, size_t len, pil_actuator_t *m);
int pil_unpack_status(const uint8_t *p, size_t len, pil_status_t *m);
int pil_unpack_done(const uint8_t *p, size_t len, pil_done_t *m);
int pil_unpack_link_stats(const uint8_t *p, size_t len, pil_link_stats_t *m);
/** @} */

#ifdef __cplusplus
}
#endif

#endif /* ARMFW_PIL_MSG_H */
