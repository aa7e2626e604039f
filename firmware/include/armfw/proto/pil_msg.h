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
 * | 0x07 | CONFIG        | tick_us u32, heartbeat timeout ticks i32, tick       | 10      |
 * |      |               | source u8, link format u8 (restarts the firmware     |         |
 * |      |               | with this configuration)                             |         |
 * | 0x08 | RESYNC        | (empty; answered by STATUS_BASE)                     | 0       |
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
 * | 0x86 | TICK       | request seq u8, result i8, flags u8, base seq u8, field  | 12..|
 * |      |            | mask u64, then one varint per field in the mask          | 255 |
 * | 0x87 | STATUS_BASE| as STATUS: the base of the next TICK, not a message      | 137 |
 *
 * The compact link format (CONFIG link format PIL_FORMAT_COMPACT; the host
 * bridge always asks for it): a stepped tick is answered by one TICK frame
 * instead of STATUS + ACTUATOR + DONE (184 bytes on the line).  TICK holds
 * the tick's status as second differences: for each of the status's 34
 * scalars (arrays per joint, status_t order) the prediction is
 * 2 prev - prev2 (prev, prev2: the last two statuses sent, STATUS or TICK;
 * after a full STATUS both are it), wrapping in the field's width; a mask
 * bit is set for each field that differs from its prediction, and its
 * difference follows as a zigzag LEB128 varint (0, -1, 1, -2 -> 0, 1, 2, 3;
 * 7 bits a byte, low first).  Smoothly changing fields (utime, tick, a
 * shaped reference, interpolated gains) cost little or nothing; the
 * reconstruction is exact, so the host publishes the same status_t bytes
 * as with full frames.  The tick's actuator is (utime, tick, voltage, mode)
 * of that status (fw_node builds it so; the target sends the full frames
 * whenever it is not, or when a TICK would not fit in a frame).  The TICK is
 * also the request's DONE unless PIL_TICK_DONE_FOLLOWS (a plan
 * acknowledgement STATUS and the DONE follow) or PIL_TICK_OWN (a SysTick
 * tick, no request).  base seq is the frame SEQ of the status it follows: a
 * host that lost that frame (or cannot decode the TICK) drops the tick,
 * counts it, and sends RESYNC, answered by STATUS_BASE (the target's prev,
 * which restarts both sides) before its next request.
 */
#ifndef ARMFW_PIL_MSG_H
#define ARMFW_PIL_MSG_H

#include <stddef.h>
#include <stdint.h>

#include "armfw/proto/frame.h"
#include "armfw/status_fields.h"

#ifdef __cplusplus
extern "C" {
#define PIL_STATIC_ASSERT static_assert
#else
#define PIL_STATIC_ASSERT _Static_assert
#endif

/** Protocol version carried by HELLO; bump on any layout change. */
#define PIL_PROTOCOL_VERSION 3u

/** Message ids. */
enum pil_msg_id {
    PIL_MSG_SENSOR = 0x01,
    PIL_MSG_PLAN_BEGIN = 0x02,
    PIL_MSG_PLAN_POINTS = 0x03,
    PIL_MSG_HEARTBEAT = 0x04,
    PIL_MSG_REJECT = 0x05,
    PIL_MSG_STATS_REQUEST = 0x06,
    PIL_MSG_CONFIG = 0x07,
    PIL_MSG_RESYNC = 0x08,
    PIL_MSG_HELLO = 0x81,
    PIL_MSG_ACTUATOR = 0x82,
    PIL_MSG_STATUS = 0x83,
    PIL_MSG_DONE = 0x84,
    PIL_MSG_LINK_STATS = 0x85,
    PIL_MSG_TICK = 0x86,
    PIL_MSG_STATUS_BASE = 0x87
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
#define PIL_LEN_CONFIG 10u
#define PIL_LEN_HELLO 13u
#define PIL_LEN_ACTUATOR 29u
#define PIL_LEN_STATUS 137u
#define PIL_LEN_DONE 5u
#define PIL_LEN_LINK_STATS 40u
/** TICK: seq, result, flags, base seq, field mask; then the fields' varints. */
#define PIL_LEN_TICK_HEADER 12u
/** Scalars in a status (arrays counted per joint): one bit each in a TICK mask. */
#define PIL_STATUS_FIELDS 34u
PIL_STATIC_ASSERT(PIL_STATUS_FIELDS <= 64u, "a TICK mask (u64) has a bit per status scalar");

PIL_STATIC_ASSERT(PIL_LEN_POINTS_HEADER + PIL_POINTS_PER_FRAME * PIL_LEN_WAYPOINT <= FRAME_MAX_PAYLOAD,
               "a PLAN_POINTS frame must fit in one frame");
PIL_STATIC_ASSERT(PIL_LEN_STATUS <= FRAME_MAX_PAYLOAD, "STATUS must fit in one frame");
PIL_STATIC_ASSERT(PIL_LEN_STATUS == ARMFW_STATUS_MSG_WIRE_BYTES,
                  "STATUS carries exactly the fields of ARMFW_STATUS_MSG_FIELDS");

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

/** status_t: the fields of ARMFW_STATUS_MSG_FIELDS (armfw/status_fields.h),
 *  which also drive pil_pack_status() and pil_unpack_status(). */
typedef struct {
    ARMFW_STATUS_MSG_FIELDS(ARMFW_STATUS_DECLARE, ARMFW_STATUS_DECLARE_ARRAY)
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
    uint8_t link_format;              /**< enum pil_link_format */
} pil_config_t;

/** How the target answers a tick (CONFIG). */
enum pil_link_format {
    PIL_FORMAT_FULL = 0,    /**< STATUS, ACTUATOR and DONE frames (184 bytes a tick) */
    PIL_FORMAT_COMPACT = 1  /**< one TICK frame (status as second differences) */
};

/** TICK flags. */
#define PIL_TICK_DONE_FOLLOWS 0x01u /**< the request's DONE comes later (a STATUS first) */
#define PIL_TICK_OWN 0x02u          /**< a tick of the target's SysTick: answers no request */

/** TICK header: the tick's answer to SENSOR request @p seq.  The frame
 *  carries the tick's status; its actuator is (utime, tick, voltage, mode)
 *  of that status; unless PIL_TICK_DONE_FOLLOWS, it is also the DONE of the
 *  request, with @p result. */
typedef struct {
    uint8_t seq;       /**< of the SENSOR request */
    int8_t result;     /**< as DONE's */
    uint8_t flags;     /**< PIL_TICK_* */
    uint8_t base_seq;  /**< frame SEQ of the status this one follows */
} pil_tick_t;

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
/** TICK of status @p s after @p prev and @p prev2 (the two statuses sent
 *  before it, both = the last if only one, full STATUS or TICK): a field
 *  that changed by as much as last time costs nothing.
 *  @return the payload length, 0 if it would not fit in a frame (send the
 *          full frames instead). */
size_t pil_pack_tick(uint8_t *p, const pil_tick_t *h, const pil_status_t *s,
                     const pil_status_t *prev, const pil_status_t *prev2);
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
/** TICK, with the same @p prev and @p prev2 the target packed it against
 *  (-1 also for a cut-short or over-long field, or bytes after the last). */
int pil_unpack_tick(const uint8_t *p, size_t len, pil_tick_t *h, pil_status_t *s,
                    const pil_status_t *prev, const pil_status_t *prev2);
/** @} */

#ifdef __cplusplus
}
#endif

#endif /* ARMFW_PIL_MSG_H */
