/**
 * @file pil_link.h
 * @brief The target's side of the serial link: bytes in, the firmware's
 *        in-the-loop application layer (armfw/app/fw_node.h, the same
 *        code the SIL firmware runs), bytes out.
 *
 * The board's main loop hands every received byte to pil_link_rx() and calls
 * pil_link_idle() when the line has been quiet for a few milliseconds; the
 * link writes its answers through the board's UART write function.  Each
 * request frame (pil_msg.h) is handled exactly as firmware/hal/lcm/hal_lcm.c
 * handles the LCM message it stands for, so that a PIL run publishes the
 * same messages as a SIL run:
 *  - SENSOR: fw_node_on_sensor(); STATUS then ACTUATOR unless the tick was
 *    stale; then the status acknowledging a plan deferred to the first tick;
 *  - PLAN_BEGIN + PLAN_POINTS: assembled into one plan, then
 *    fw_node_on_plan(); its status acknowledgement unless deferred.  A plan
 *    whose waypoints stop arriving (a missing, out-of-order or foreign
 *    PLAN_POINTS, or any other request before the last waypoint) is
 *    abandoned and counted as a refused message (ARMFW_E_MESSAGE);
 *  - HEARTBEAT: fw_node_on_heartbeat();
 *  - REJECT: fw_node_reject() (the host refused an LCM message);
 *  - CONFIG: restart the firmware with the tick period, heartbeat timeout
 *    and tick source given (accepted only before the first sensor frame);
 *  - STATS_REQUEST: LINK_STATS.
 * With the SysTick tick source (PIL_TICK_SYSTICK) a SENSOR frame only stores
 * its encoder counts, and the board calls pil_link_tick() from its SysTick:
 * each call is one control tick on the latest counts, numbered by the
 * target itself, answered by STATUS and ACTUATOR frames.  This is the loop
 * of a board that reads its own encoders (pil_link_tick() with a local
 * encoder read instead of the stored sample).
 * Every request ends with a DONE frame carrying its sequence number and the
 * firmware's result.  A frame the decoder drops (bad CRC, bad length,
 * truncated, unknown id) is counted by the firmware like an undecodable
 * message (fw_node_reject(ARMFW_E_MESSAGE), answered by a STATUS once a tick
 * has run); the servo's output is untouched.
 *
 * No heap: the caller owns the pil_link_t (11,088 bytes on the Cortex-M4:
 * the firmware node, 7,040, with its 3 KB waypoint queue and 3 KB deferred
 * plan; a 3 KB plan being assembled; the frame decoder; one transmit frame).
 */
#ifndef ARMSIL_PIL_LINK_H
#define ARMSIL_PIL_LINK_H

#include <stddef.h>
#include <stdint.h>

#include "armfw/app/fw_node.h"
#include "armfw/proto/frame.h"
#include "armfw/proto/pil_msg.h"

#ifdef __cplusplus
extern "C" {
#endif

/** DONE result of a PLAN_BEGIN / PLAN_POINTS that leaves waypoints to come. */
#define PIL_LINK_MORE_POINTS 100
/** DONE result of a SENSOR frame stored for the next SysTick tick. */
#define PIL_LINK_SAMPLED 101
/** DONE result of a request the link itself did not pass to the firmware
 *  (e.g. CONFIG after the first tick). */
#define PIL_LINK_REFUSED (-100)

/** Write @p n bytes to the serial line (blocking). */
typedef void (*pil_link_write_fn)(void *ctx, const uint8_t *bytes, size_t n);

/** Board counters for LINK_STATS, read when a STATS_REQUEST arrives: the
 *  received bytes the board lost and the deepest stack use so far (bytes). */
typedef void (*pil_link_counters_fn)(uint32_t *uart_overruns, uint32_t *stack_used);

/** Link state (caller-owned; fields private). */
typedef struct {
    fw_node_t node;
    fw_node_cfg_t cfg;
    frame_decoder_t dec;
    pil_link_write_fn write;
    void *ctx;
    uint8_t tx_seq;
    uint8_t assembling;       /* a PLAN_BEGIN is waiting for its waypoints */
    uint8_t stepped;          /* a sensor frame has been handled */
    uint8_t tick_source;      /* enum pil_tick_source */
    uint8_t have_sample;      /* SysTick mode: a SENSOR sample has arrived */
    uint8_t sample_fresh;     /* SysTick mode: it arrived since the last own tick */
    int32_t sample[ARM_NUM_JOINTS]; /* SysTick mode: the latest encoder counts */
    int64_t own_tick;         /* SysTick mode: the target's tick number */
    uint32_t plan_received;   /* waypoints of the plan being assembled so far */
    uint32_t plans_abandoned;
    pil_link_counters_fn counters;
    uint8_t format;           /* enum pil_link_format */
    uint8_t done_sent;        /* the request's TICK was its DONE */
    uint8_t st_valid;         /* a status has been sent (the TICK base) */
    uint8_t st_seq;           /* frame SEQ of the last status sent */
    pil_status_t st_prev;     /* the last two statuses sent: TICK's base */
    pil_status_t st_prev2;
    fw_plan_msg_t plan;       /* the plan being assembled */
    uint8_t tx[FRAME_MAX_SIZE];
    uint8_t payload[FRAME_MAX_PAYLOAD];
} pil_link_t;

/**
 * Initialise the firmware node from @p cfg and the decoder.
 * @return the codes of fw_node_init() (ARMFW_E_NULL if @p write is NULL)
 */
int pil_link_init(pil_link_t *l, const fw_node_cfg_t *cfg, pil_link_write_fn write, void *ctx);

/** Send HELLO (the board does it once after reset). */
void pil_link_hello(pil_link_t *l);

/** Received bytes: decode and handle every complete frame. */
void pil_link_rx(pil_link_t *l, const uint8_t *bytes, size_t n);

/**
 * SysTick tick source (its period is 1 / ARM_TICK_HZ; CONFIG refuses another
 * tick_us with it): @p elapsed SysTick periods have passed since the last
 * call (more than 1 if the loop fell behind; fw_node counts the skipped
 * ticks as missed).  Steps once on the latest sample and sends STATUS and
 * ACTUATOR.  Does nothing in lockstep mode or before the first sample.
 * A sample older than FW_NODE_SAMPLE_AGE_MAX_TICKS faults the servo
 * (fw_node_on_own_tick(), ARMFW_FAULT_SAMPLE_LATE).
 * @return 1 if a tick was stepped, else 0.
 */
int pil_link_tick(pil_link_t *l, uint32_t elapsed);

/** The line has been idle: a partial frame is dropped as truncated. */
void pil_link_idle(pil_link_t *l);

/** 1 while part of a frame is buffered (the board then watches for idle). */
int pil_link_busy(const pil_link_t *l);

/** Install the board counter callback (none: both reported as 0). */
void pil_link_set_counters(pil_link_t *l, pil_link_counters_fn fn);

/** The link counters as LINK_STATS reports them. */
void pil_link_stats(const pil_link_t *l, pil_link_stats_t *out);

#ifdef __cplusplus
}
#endif

#endif /* ARMSIL_PIL_LINK_H */
