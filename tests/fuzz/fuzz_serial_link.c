/* Harness: the target's side of the serial link (frame decoder, pil_msg
 * unpacking, fw_node) fed arbitrary bytes as the UART stream, exactly as the
 * board's main loop feeds it (armfw/proto/pil_link.h).
 *
 * Input: byte 0 chooses how the rest is cut into reads (low 6 bits + 1:
 * bytes per read) and whether the line goes idle after each read (bit 6);
 * after each read one SysTick period passes (pil_link_tick).  Everything the
 * target writes back is decoded by the host's decoder: a frame the target
 * sends that the host would drop is a defect too (abort). */
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>

#include "armfw/proto/pil_link.h"

static pil_link_t link_;
static frame_decoder_t host_;

static void host_frame(void *ctx, const frame_t *f)
{
    (void)ctx;
    (void)f;
}

static void host_drop(void *ctx, int reason)
{
    (void)ctx;
    fprintf(stderr, "fuzz_serial_link: the target wrote a frame the host drops (reason %d)\n", reason);
    abort();
}

static void target_write(void *ctx, const uint8_t *bytes, size_t n)
{
    (void)ctx;
    frame_decoder_feed(&host_, bytes, n);
}

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size);
int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    fw_node_cfg_t cfg;
    size_t chunk;
    int idle_each;
    if (size < 1) {
        return 0;
    }
    chunk = (size_t)(data[0] & 0x3Fu) + 1u;
    idle_each = (data[0] & 0x40u) != 0;
    ++data;
    --size;
    frame_decoder_init(&host_, pil_rules_to_host, pil_rules_to_host_count, host_frame, host_drop,
                       NULL);
    fw_node_default_cfg(&cfg);
    if (pil_link_init(&link_, &cfg, target_write, NULL) != 0) {
        abort();
    }
    pil_link_hello(&link_);
    while (size > 0) {
        size_t n = size < chunk ? size : chunk;
        /* An exact-size copy: a read past the bytes received is caught. */
        uint8_t *buf = malloc(n);
        if (buf == NULL) {
            abort();
        }
        for (size_t i = 0; i < n; ++i) {
            buf[i] = data[i];
        }
        pil_link_rx(&link_, buf, n);
        free(buf);
        data += n;
        size -= n;
        if (idle_each) {
            pil_link_idle(&link_);
        }
        pil_link_tick(&link_, 1);
    }
    pil_link_idle(&link_);
    return 0;
}
