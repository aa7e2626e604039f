/*
 * arm_firmware: the firmware core in the loop, its HAL on an LCM bus.
 *
 *   arm_firmware --lcm-url URL [--heartbeat-timeout-ticks N] [--tick-us N]
 *
 * Reads ARM_SENSOR, ARM_PLAN and ARM_PLAN_REPLY (the planner heartbeat),
 * publishes ARM_STATUS and ARM_ACTUATOR.  The run key comes from the
 * descriptor arm_sil hands down (armfw/hal/run_key.h).  Runs until SIGINT/SIGTERM; exit
 * status 0 then, 2 on bad arguments, 1 if the bus fails.
 */
#define _POSIX_C_SOURCE 200809L

#include <errno.h>
#include <lcm/lcm.h>
#include <signal.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/select.h>

#include "armfw/hal/hal_lcm.h"
#include "armfw/hal/lcm_wire.h"
#include "armfw/hal/run_key.h"

static volatile sig_atomic_t g_stop = 0;

static void on_signal(int sig)
{
    (void)sig;
    g_stop = 1;
}

static void publish(void *ctx, const char *channel, const void *data, int size)
{
    if (lcm_publish((lcm_t *)ctx, channel, data, (unsigned)size) != 0) {
        fprintf(stderr, "arm_firmware: publish on %s failed\n", channel);
    }
}

static void on_message(const lcm_recv_buf_t *rbuf, const char *channel, void *user)
{
    hal_lcm_receive((hal_lcm_t *)user, channel, rbuf->data, (int)rbuf->data_size);
}

static int parse_long(const char *flag, const char *v, long lo, long hi, long *out)
{
    char *end = 0;
    long x;
    errno = 0;
    x = strtol(v, &end, 10);
    if (errno != 0 || end == v || *end != '\0' || x < lo || x > hi) {
        fprintf(stderr, "arm_firmware: %s: expected an integer in [%ld, %ld], got '%s'\n", flag, lo,
                hi, v);
        return -1;
    }
    *out = x;
    return 0;
}

static void usage(void)
{
    fprintf(stderr,
            "usage: arm_firmware --lcm-url URL [--heartbeat-timeout-ticks N] [--tick-us N]\n"
            "  the firmware core behind an LCM HAL (see docs/runs.md)\n");
}

int main(int argc, char **argv)
{
    static hal_lcm_t hal; /* 7 KB: static, not on the stack */
    fw_node_cfg_t cfg;
    const char *url = 0;
    lcm_t *lcm;
    struct sigaction sa;
    int i;
    int rc;
    fw_status_msg_t st;
    uint8_t key[MSG_AUTH_KEY_BYTES];
    char why[128];

    fw_node_default_cfg(&cfg);
    for (i = 1; i < argc; ++i) {
        long v;
        if (strcmp(argv[i], "--lcm-url") == 0 && i + 1 < argc) {
            url = argv[++i];
        } else if (strcmp(argv[i], "--heartbeat-timeout-ticks") == 0 && i + 1 < argc) {
            if (parse_long(argv[i], argv[i + 1], 0, 100000000L, &v) != 0) {
                return 2;
            }
            cfg.heartbeat_timeout_ticks = (int32_t)v;
            ++i;
        } else if (strcmp(argv[i], "--tick-us") == 0 && i + 1 < argc) {
            if (parse_long(argv[i], argv[i + 1], 1, 1000000L, &v) != 0) {
                return 2;
            }
            cfg.servo.tick_us = (uint32_t)v;
            ++i;
        } else if (strcmp(argv[i], "--help") == 0 || strcmp(argv[i], "-h") == 0) {
            usage();
            return 0;
        } else {
            fprintf(stderr, "arm_firmware: unknown or incomplete argument '%s'\n", argv[i]);
            usage();
            return 2;
        }
    }
    if (url == 0) {
        fprintf(stderr, "arm_firmware: --lcm-url is required\n");
        usage();
        return 2;
    }
    if (run_key_take(key, why) != 0) {
        fprintf(stderr, "arm_firmware: no run key: %s\n", why);
        return 2;
    }
    lcm = lcm_create(url);
    if (lcm == 0) {
        fprintf(stderr, "arm_firmware: cannot open LCM bus %s\n", url);
        return 1;
    }
    rc = hal_lcm_init(&hal, &cfg, key, publish, lcm);
    memset(key, 0, sizeof key);
    if (rc != ARMFW_OK) {
        fprintf(stderr, "arm_firmware: firmware init failed (code %d)\n", rc);
        lcm_destroy(lcm);
        return 2;
    }
    memset(&sa, 0, sizeof sa);
    sa.sa_handler = on_signal;
    sigemptyset(&sa.sa_mask);
    sigaction(SIGINT, &sa, 0);
    sigaction(SIGTERM, &sa, 0);

    /* LCM drops messages beyond 30 queued per subscription by default. */
    lcm_subscription_set_queue_capacity(lcm_subscribe(lcm, LCM_WIRE_CH_SENSOR, on_message, &hal), 100000);
    lcm_subscription_set_queue_capacity(lcm_subscribe(lcm, LCM_WIRE_CH_PLAN, on_message, &hal), 100000);
    lcm_subscription_set_queue_capacity(lcm_subscribe(lcm, LCM_WIRE_CH_PLAN_REPLY, on_message, &hal), 100000);

    rc = 0;
    while (!g_stop) {
        const int fd = lcm_get_fileno(lcm);
        fd_set fds;
        struct timeval tv;
        int r;
        FD_ZERO(&fds);
        FD_SET(fd, &fds);
        tv.tv_sec = 0;
        tv.tv_usec = 100000; /* wake to see a stop request */
        r = select(fd + 1, &fds, 0, 0, &tv);
        if (r < 0 && errno != EINTR) {
            perror("arm_firmware: select");
            rc = 1;
            break;
        }
        if (r > 0 && lcm_handle(lcm) != 0) {
            fprintf(stderr, "arm_firmware: lcm_handle failed\n");
            rc = 1;
            break;
        }
    }
    fw_node_status(&hal.node, &st);
    fprintf(stderr,
            "arm_firmware: stopped at tick %lld: mode %d, plan %d, rejected plans %d, rejected "
            "messages %d (%llu unauthenticated), missed ticks %d, fault flags 0x%x; %llu messages in, "
            "%llu out\n",
            (long long)st.tick, st.mode, (int)st.plan_id, (int)st.rejected_plans,
            (int)st.rejected_messages, (unsigned long long)hal.rejected_auth, (int)st.missed_ticks, (unsigned)st.fault_flags,
            (unsigned long long)hal.received, (unsigned long long)hal.published);
    /* One line in the form arm_sil reads into result.json's rejected_auth. */
    fprintf(stderr, "arm_firmware: rejected_auth %llu\n", (unsigned long long)hal.rejected_auth);
    lcm_destroy(lcm);
    return rc;
}
