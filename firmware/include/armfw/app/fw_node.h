/**
 * @file fw_node.h
 * @brief The firmware's in-the-loop application layer: the unchanged servo
 *        core (armfw/servo.h) plus the lockstep rules, independent of the
 *        transport.
 *
 * A transport (hal_lcm.c for SIL over LCM; a UART HAL on a target) decodes
 * wire messages into the plain structs below, calls the fw_node_on_*()
 * functions, and sends what they return.  Nothing here allocates, uses
 * floating point or calls the OS, so the same file can run on the
 * controller.  The messages mirror lcm_types/ field for field; the wire is
 * already Q16.16, so conversion is a copy.
 *
 * Rules (docs/runs.md, "Lockstep protocol"):
 *  - one sensor message = exactly one servo_step(); the tick number decides:
 *    the next tick steps, the tick just stepped is answered again from the
 *    cached reply (the plant re-sent it because a reply was lost), an older
 *    tick is ignored; a gap (ticks skipped) steps and counts the skipped
 *    ticks in missed_ticks; a tick beyond FW_NODE_TICK_WINDOW_TICKS ahead, or
 *    a negative one, is refused and counted (rejected_messages), nothing
 *    stepped or sent;
 *  - a plan that arrives before the first sensor message is kept and loaded
 *    right after the first step, so in a lockstep run a plan always takes
 *    effect between the same two ticks however the processes were scheduled;
 *  - a plan whose plan_id is already running is acknowledged and ignored
 *    (the planner re-sends until it sees the acknowledgement);
 *  - the planner's heartbeat carries the SIM time it was sent at; when the
 *    tick being stepped is more than heartbeat_timeout_ticks past the newest
 *    heartbeat, the servo faults (ARMFW_FAULT_HEARTBEAT) and holds its pose.
 */
#ifndef ARMSIL_FW_NODE_H
#define ARMSIL_FW_NODE_H

#include <stdint.h>

#include "armfw/servo.h"
#include "armfw/status_fields.h"

#ifdef __cplusplus
extern "C" {
#endif

/** Default heartbeat timeout: 1000 ticks (1 s at 1 kHz); the SIL plant's
 *  heartbeat gate (every 250 ticks) keeps the newest heartbeat within 500. */
#define FW_NODE_HEARTBEAT_TIMEOUT_TICKS_DEFAULT 1000

/** A sensor tick more than this far ahead of the last stepped tick (of tick 0
 *  before the first step), or a negative one, is refused and counted: the
 *  lockstep plant never skips a tick, a free-running one skips only the
 *  ticks lost on the way (1 s of them at 1 kHz is a dead link anyway). */
#define FW_NODE_TICK_WINDOW_TICKS 1000

/** A heartbeat stamped more than this many ticks ahead of the last stepped
 *  tick, or before sim time 0, is refused and counted: the planner stamps
 *  it with the time of a status the firmware sent. */
#define FW_NODE_HEARTBEAT_LEAD_TICKS 1

/** Own-clock mode (fw_node_on_own_tick()): the oldest encoder sample the
 *  servo may step on, in own ticks since it arrived.  The gains are tuned
 *  for a 1 ms zero-order-hold loop with one tick of delay; every own tick on
 *  the same sample adds one more.  0 and 1 are the jitter of a healthy line
 *  (a sample landing just after a SysTick edge); at 2 the delay is 3 ticks,
 *  and the free-running QEMU runs (a sample every 2.3 ms, 4.7 ms to the
 *  target and back) went bang-bang at the supply limit and left the tube.
 *  Older than this, the servo faults (ARMFW_FAULT_SAMPLE_LATE) and holds. */
#define FW_NODE_SAMPLE_AGE_MAX_TICKS 2

/** sensor_t */
typedef struct {
    int64_t utime;
    int64_t tick;
    int32_t encoder_counts[ARM_NUM_JOINTS];
} fw_sensor_msg_t;

/** actuator_t */
typedef struct {
    int64_t utime;
    int64_t tick;
    int32_t voltage_q16[ARM_NUM_JOINTS];
    int8_t mode;
} fw_actuator_msg_t;

/** status_t: the fields of ARMFW_STATUS_MSG_FIELDS (armfw/status_fields.h). */
typedef struct {
    ARMFW_STATUS_MSG_FIELDS(ARMFW_STATUS_DECLARE, ARMFW_STATUS_DECLARE_ARRAY)
} fw_status_msg_t;

/** plan_t, with room for a full waypoint queue. */
typedef struct {
    int64_t utime;
    int32_t plan_id;
    int8_t shaping;
    int32_t tolerance_q16;
    int32_t tube_q16[ARM_NUM_JOINTS];
    int32_t max_velocity_q16[ARM_NUM_JOINTS];
    int32_t max_accel_q16[ARM_NUM_JOINTS];
    uint32_t count; /**< [1, TRACKER_CAPACITY]; longer plans never get this far */
    int32_t waypoints_q16[TRACKER_CAPACITY][ARM_NUM_JOINTS];
} fw_plan_msg_t;

/** Configuration. */
typedef struct {
    servo_cfg_t servo;
    int32_t heartbeat_timeout_ticks; /**< > 0; 0 disables the heartbeat watchdog */
} fw_node_cfg_t;

/** Node state (caller-owned; fields private). */
typedef struct {
    servo_t servo;
    uint32_t tick_us;
    int32_t heartbeat_timeout_ticks;
    int64_t last_tick;       /* -1 before the first sensor message */
    int64_t last_utime;
    int64_t heartbeat_tick;  /* sim tick of the newest heartbeat */
    int32_t missed_ticks;
    int64_t sample_tick;     /* own-clock mode: the tick the newest sample arrived by */
    int32_t late_sample_ticks; /* own-clock mode: ticks stepped on a too-old sample */
    uint8_t have_pending;
    fw_plan_msg_t pending;
    fw_actuator_msg_t last_act;
    fw_status_msg_t last_status;
} fw_node_t;

/** What fw_node_on_sensor() did. */
enum fw_sensor_result {
    FW_SENSOR_STEPPED = 0, /**< one servo step; *act and *st are the new reply */
    FW_SENSOR_REPEAT = 1,  /**< the tick just stepped, again: *act and *st are the cached reply */
    FW_SENSOR_STALE = 2,   /**< an older tick: ignored, nothing to send */
    FW_SENSOR_REJECTED = 3 /**< outside the tick window: counted, nothing to send */
};

/** What fw_node_on_plan() did (or a negative armfw_status code: refused). */
enum fw_plan_result {
    FW_PLAN_LOADED = 0,    /**< now running; *ack to be sent */
    FW_PLAN_DEFERRED = 1,  /**< kept until the first sensor message; nothing to send */
    FW_PLAN_DUPLICATE = 2  /**< already running; *ack to be sent */
};

/**
 * Own-clock (SysTick) mode: step tick @p in->tick on the encoder counts of
 * @p in, @p fresh if they arrived since the last call (the first call must
 * be fresh).  As fw_node_on_sensor(), plus the sample-freshness guard: when
 * the sample is more than FW_NODE_SAMPLE_AGE_MAX_TICKS ticks old and a plan
 * has run (idle, before the first plan, the host is still starting), the servo
 * faults (ARMFW_FAULT_SAMPLE_LATE, latching: it holds the measured pose and
 * refuses plans until cleared) before the step, so that step already holds;
 * every such tick is counted (fw_node_late_sample_ticks()).  Lockstep never
 * calls this, so lockstep runs are unchanged.
 */
int fw_node_on_own_tick(fw_node_t *n, const fw_sensor_msg_t *in, int fresh,
                        fw_actuator_msg_t *act, fw_status_msg_t *st);

/** Ticks fw_node_on_own_tick() stepped on a too-old sample (saturating). */
int32_t fw_node_late_sample_ticks(const fw_node_t *n);

/** Defaults: servo_default_cfg() and FW_NODE_HEARTBEAT_TIMEOUT_TICKS_DEFAULT. */
void fw_node_default_cfg(fw_node_cfg_t *cfg);

/**
 * @retval ARMFW_OK       done
 * @retval ARMFW_E_NULL   a pointer is NULL
 * @retval ARMFW_E_CONFIG heartbeat_timeout_ticks < 0
 * @return otherwise the codes of servo_init()
 */
int fw_node_init(fw_node_t *n, const fw_node_cfg_t *cfg);

/**
 * A sensor message (see the file comment).  Returns enum fw_sensor_result.
 * After FW_SENSOR_STEPPED the caller sends *st and *act, then calls
 * fw_node_take_pending_plan().
 */
int fw_node_on_sensor(fw_node_t *n, const fw_sensor_msg_t *in, fw_actuator_msg_t *act,
                      fw_status_msg_t *st);

/**
 * After a step: load a plan that arrived before the first sensor message.
 * @return 1 and *ack filled (to be sent) if there was one, else 0.
 */
int fw_node_take_pending_plan(fw_node_t *n, fw_status_msg_t *ack);

/**
 * A decoded plan.  @return enum fw_plan_result, or the negative code of
 * servo_load_plan() (counted in rejected_plans, motion unchanged; *ack
 * filled to be sent).  *ack is filled except for FW_PLAN_DEFERRED.
 */
int fw_node_on_plan(fw_node_t *n, const fw_plan_msg_t *plan, fw_status_msg_t *ack);

/** A planner heartbeat stamped with sim time `utime` (us).
 *  @retval ARMFW_OK        taken
 *  @retval ARMFW_E_MESSAGE negative, or ahead of the firmware's clock (see
 *          FW_NODE_HEARTBEAT_LEAD_TICKS): counted, the watchdog unchanged */
int fw_node_on_heartbeat(fw_node_t *n, int64_t utime);

/** An input the transport refused (undecodable, truncated, too long): counted
 *  via servo_reject_message(); *ack filled with the status to send.
 *  @return 1 if *ack should be sent (a tick has been stepped), else 0. */
int fw_node_reject(fw_node_t *n, int code, fw_status_msg_t *ack);

/** Status as of the last step (utime/tick of that step; -1 before any). */
void fw_node_status(const fw_node_t *n, fw_status_msg_t *st);

#ifdef __cplusplus
}
#endif

#endif /* ARMSIL_FW_NODE_H */
