/**
 * @file hal_lcm.h
 * @brief The firmware's LCM HAL: LCM-encoded bytes in, fw_node calls,
 *        LCM-encoded bytes out.
 *
 * It does not own the bus: the caller hands it each received message
 * (channel + raw bytes) and gives it a publish callback.  arm_firmware
 * (main_lcm.c) connects it to a real LCM bus; the single-process batch mode
 * connects it to the in-process bus, so both run exactly this code on
 * exactly the same bytes.
 *
 * Authentication (armfw/msg_auth.h, docs/security.md): every sensor_t,
 * plan_t and plan_reply_t must carry a correct HMAC-SHA256 tag under the
 * run key and a sequence number newer than the last accepted on its
 * channel; anything else is refused with ::ARMFW_E_AUTH (counted in
 * rejected_messages and in hal_lcm_t::rejected_auth) and changes nothing:
 * a forged sensor_t gets no answer (the plant's lost-reply rules apply), a
 * forged plan_t leaves the current plan running, a forged plan_reply_t is
 * no heartbeat.  Every actuator_t and status_t it publishes is signed
 * (the plant's lockstep and the planner's pose and heartbeat stamps read
 * the status).
 *
 * Input checks before anything reaches the servo (the raw ones are those of
 * armfw/hal/lcm_wire.h; each refusal is counted through fw_node_reject(),
 * i.e. in status_t.rejected_messages, and answered with a status_t):
 *  - wrong fingerprint (the message is not the type the channel carries);
 *  - truncated or over-long buffer (its length does not match its count
 *    fields), checked before the generated decoder runs;
 *  - a plan longer than the waypoint queue (ARMFW_E_PLAN_TOO_LONG).
 * Plans that decode are validated by the servo itself (angles, tolerance,
 * shaping, limits; counted in rejected_plans).  The arm keeps its motion in
 * every case.
 */
#ifndef ARMSIL_HAL_LCM_H
#define ARMSIL_HAL_LCM_H

#include <stdint.h>

#include "armfw/app/fw_node.h"
#include "armfw/msg_auth.h"

#ifdef __cplusplus
extern "C" {
#endif

/** Send one encoded message on `channel`. */
typedef void (*hal_lcm_publish_fn)(void *ctx, const char *channel, const void *data, int size);

/** Largest encoded status_t / actuator_t (fixed-size messages). */
#define HAL_LCM_MAX_FIXED_MSG 256

typedef struct {
    fw_node_t node;
    hal_lcm_publish_fn publish;
    void *ctx;
    fw_plan_msg_t plan; /* decode buffer (3 KB: kept off the stack) */
    uint8_t act_buf[HAL_LCM_MAX_FIXED_MSG];
    uint8_t st_buf[HAL_LCM_MAX_FIXED_MSG];
    hmac_sha256_key_t key;          /* the run key, prepared */
    msg_auth_channel_t rx_sensor;   /* ARM_SENSOR: last accepted number, refusals */
    msg_auth_channel_t rx_plan;     /* ARM_PLAN */
    msg_auth_channel_t rx_reply;    /* ARM_PLAN_REPLY */
    int64_t actuator_seq;           /* last number signed on ARM_ACTUATOR */
    int64_t status_seq;             /* last number signed on ARM_STATUS */
    uint64_t rejected_auth;         /* messages refused by authentication */
    uint64_t received;  /* messages handed in */
    uint64_t published; /* messages sent */
} hal_lcm_t;

/**
 * @param key the run key (MSG_AUTH_KEY_BYTES; copied as prepared pad states)
 * @return the codes of fw_node_init(); ::ARMFW_E_NULL for a NULL argument.
 */
int hal_lcm_init(hal_lcm_t *h, const fw_node_cfg_t *cfg, const uint8_t key[MSG_AUTH_KEY_BYTES],
                 hal_lcm_publish_fn publish, void *ctx);

/** One received message (any channel; those the firmware does not read are ignored). */
void hal_lcm_receive(hal_lcm_t *h, const char *channel, const void *data, int size);

#ifdef __cplusplus
}
#endif

#endif /* ARMSIL_HAL_LCM_H */
