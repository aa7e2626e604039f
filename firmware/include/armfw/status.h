/**
 * @file status.h
 * @brief Status codes and fault flags of the firmware core.
 *
 * Every firmware function that can fail returns an int: ::ARMFW_OK (0) on
 * success or one of the negative codes below, one per reason, so that the
 * caller (the SIL adapter, a test, a supervisor) can tell *why* an input was
 * refused.  A function that fails leaves its object exactly as it was.
 * Per-tick functions (servo_step(), pid_step(), tracker_step(), ...) never
 * fail and return values, not codes.
 *
 * The codes are small consecutive negatives so a status report can keep one
 * counter per reason: counter index = -code (see servo_status_t).
 */
#ifndef ARMFW_STATUS_H
#define ARMFW_STATUS_H

#ifdef __cplusplus
extern "C" {
#endif

/** Status codes (negative = refused; the object is unchanged). */
enum armfw_status {
    ARMFW_OK = 0,                 /**< success */
    ARMFW_E_NULL = -1,            /**< a required pointer argument is NULL */
    ARMFW_E_ANGLE_RANGE = -2,     /**< a waypoint angle lies outside its joint range
                                       (arm_params.h ARM_*_MIN_DEG/ARM_*_MAX_DEG) */
    ARMFW_E_TOLERANCE = -3,       /**< switch tolerance <= 0 or above TRACKER_TOL_MAX */
    ARMFW_E_PLAN_TOO_LONG = -4,   /**< plan count above the queue capacity */
    ARMFW_E_PLAN_EMPTY = -5,      /**< plan or append with no waypoint */
    ARMFW_E_SHAPING = -6,         /**< unknown reference shaping mode */
    ARMFW_E_LIMITS = -7,          /**< velocity/acceleration limit outside its range
                                       (straight-line shaping) */
    ARMFW_E_GAIN_TABLE = -8,      /**< gain table dimensions, origin or step invalid */
    ARMFW_E_GAIN_VALUE = -9,      /**< a gain in the table is negative or above its maximum */
    ARMFW_E_QUEUE_FULL = -10,     /**< appending would overflow the waypoint queue */
    ARMFW_E_PLAN_ID = -11,        /**< plan id <= 0, equal to the current plan's id, or
                                       (append) not the id of the current plan */
    ARMFW_E_CONFIG = -12,         /**< configuration out of range (tick period, encoder
                                       resolution, limits) */
    ARMFW_E_FAULT = -13,          /**< refused because the servo is in fault mode */
    ARMFW_E_MESSAGE = -14,        /**< malformed message (reported by a transport adapter) */
    ARMFW_E_AUTH = -15,           /**< a command message whose MAC is wrong or whose sequence
                                       number is not newer than the last accepted one
                                       (armfw/msg_auth.h, docs/security.md) */
    ARMFW_E_TUBE = -16            /**< a plan's tube half-width is missing (0), negative or
                                       above TRACKER_TOL_MAX */
};

/** Number of distinct codes including ARMFW_OK: size of a per-code counter array. */
#define ARMFW_STATUS_COUNT 17

/**
 * @name Fault flags
 * Bits of servo_status_t::fault_flags.  Any set flag except
 * ::ARMFW_FAULT_TUBE puts the servo in fault mode: it holds the measured pose
 * at the moment of the fault and refuses plans (::ARMFW_E_FAULT) until
 * servo_clear_fault().
 * @{
 */
#define ARMFW_FAULT_HEARTBEAT (1u << 0) /**< the planner's heartbeat was lost */
#define ARMFW_FAULT_ENCODER (1u << 1)   /**< an encoder reading was implausible (sigma or eta
                                             more than one turn from zero); the reading is
                                             clamped to +/-2 pi */
#define ARMFW_FAULT_ESTOP (1u << 2)     /**< stop requested by a supervisor */
#define ARMFW_FAULT_TIMING (1u << 3)    /**< control ticks missed or out of order */
#define ARMFW_FAULT_TUBE (1u << 4)      /**< a joint is outside the plan's certified tube: the
                                             reference is held where it is (tracker.h).  Live,
                                             not latching: set at every tick the arm is outside,
                                             clear once it is back; no fault mode */
#define ARMFW_FAULT_SAMPLE_LATE (1u << 5) /**< own-clock (SysTick) mode: the servo stepped on
                                               an encoder sample older than
                                               FW_NODE_SAMPLE_AGE_MAX_TICKS (fw_node.h): the
                                               loop's timing assumption is broken */
#define ARMFW_FAULT_USER (1u << 31)     /**< reserved for integrators */
/** @} */

#ifdef __cplusplus
}
#endif

#endif /* ARMFW_STATUS_H */
