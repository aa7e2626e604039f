/* Harness: the firmware's LCM HAL (firmware/hal/lcm/hal_lcm.c) fed arbitrary
 * bytes as the raw LCM payloads of each channel it is handed, in any order:
 * the receive path arm_firmware's LCM callback and the single-process bus
 * both call (hal_lcm_receive).  Input: records of fuzz_input.h; channel 3
 * is one the firmware does not read (it must be ignored).  Every payload long
 * enough for the authentication tail is signed with the harness's key and a
 * rising sequence number, as a trusted sender would, so the fuzzer reaches
 * the decoders and value checks behind the authentication; the tail's bytes
 * themselves are covered by the short payloads and by test_msg_auth. */
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "armfw/hal/hal_lcm.h"
#include "armfw/hal/lcm_wire.h"
#include "armfw/msg_auth.h"
#include "fuzz/fuzz_input.h"

static const char *const kChannels[] = {LCM_WIRE_CH_SENSOR, LCM_WIRE_CH_PLAN,
                                        LCM_WIRE_CH_PLAN_REPLY, LCM_WIRE_CH_STATUS};
static hal_lcm_t hal_;
static const uint8_t kKey[MSG_AUTH_KEY_BYTES] = {1, 2, 3, 4, 5, 6, 7, 8};

static void publish(void *ctx, const char *channel, const void *bytes, int size)
{
    (void)ctx;
    (void)bytes;
    if (size <= 0 || size > HAL_LCM_MAX_FIXED_MSG ||
        (strcmp(channel, LCM_WIRE_CH_STATUS) != 0 && strcmp(channel, LCM_WIRE_CH_ACTUATOR) != 0)) {
        fprintf(stderr, "fuzz_hal_lcm: published %d bytes on %s\n", size, channel);
        abort();
    }
}

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size);
int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    fw_node_cfg_t cfg;
    fuzz_input_t in = {data, size};
    unsigned ch;
    const uint8_t *payload;
    size_t len;
    hmac_sha256_key_t key;
    int64_t seq = 0;
    fw_node_default_cfg(&cfg);
    hmac_sha256_init(&key, kKey, sizeof kKey);
    if (hal_lcm_init(&hal_, &cfg, kKey, publish, NULL) != 0) {
        abort();
    }
    while (fuzz_next_record(&in, sizeof kChannels / sizeof kChannels[0], &ch, &payload, &len)) {
        uint8_t *buf = malloc(len);
        if (buf == NULL && len > 0) {
            abort();
        }
        memcpy(buf, payload, len);
        if (len >= MSG_AUTH_TAIL_BYTES) {
            (void)msg_auth_sign(&key, buf, len, ++seq);
        }
        hal_lcm_receive(&hal_, kChannels[ch], buf, (int)len);
        free(buf);
    }
    return 0;
}
