/*
 * The flashable firmware: the unchanged firmware core and its in-the-loop
 * application layer (fw_node) behind the serial link (pil_link), on any
 * board that implements board.h.
 *
 * Two tick sources (chosen by the host's CONFIG frame, pil_msg.h):
 *  - lockstep (default, processor-in-the-loop runs): the plant is the time
 *    master, as in SIL, and each SENSOR frame is one control tick;
 *  - SysTick: the SysTick interrupt at the control rate starts each tick on
 *    the latest encoder counts received, the loop a board with its own
 *    encoders and motor drives runs (docs/target.md, "Porting").
 * SysTick also gives the link its time base: a frame left incomplete for
 * LINK_IDLE_MS is dropped as truncated.
 */
#include "board.h"

#include "armfw/proto/pil_link.h"

/* Far above the 0.2 ms a 35-byte frame takes on the line, so that a host
 * that stalls for a moment (QEMU on a loaded machine: its virtual clock
 * keeps running while the process waits for a CPU) does not cut a frame
 * that is still arriving.  Recovery does not depend on it: the next frame
 * makes a cut one fail its CRC, and the rescan finds the next frame. */
#define LINK_IDLE_MS 100u

static pil_link_t s_link;

static void uart_write(void *ctx, const uint8_t *bytes, size_t n)
{
    (void)ctx;
    board_uart_write(bytes, n);
}

static void board_counters(uint32_t *uart_overruns, uint32_t *stack_used)
{
    *uart_overruns = board_uart_overruns();
    *stack_used = board_stack_used();
}

int main(void)
{
    fw_node_cfg_t cfg;
    fw_node_default_cfg(&cfg);
    board_init();
    if (pil_link_init(&s_link, &cfg, uart_write, 0) != ARMFW_OK) {
        for (;;) /* the default configuration is fixed: unreachable */
            board_wait_for_interrupt();
    }
    pil_link_set_counters(&s_link, board_counters);
    pil_link_hello(&s_link);

    uint32_t last_rx = board_millis();
    for (;;) {
        /* SysTick tick source (CONFIG): one control tick per SysTick period,
         * checked first so that a busy line cannot delay it. */
        const uint32_t ticks = board_take_tick();
        if (ticks > 0u)
            (void)pil_link_tick(&s_link, ticks);
        uint8_t buf[32];
        const size_t n = board_uart_read(buf, sizeof buf);
        if (n > 0u) {
            pil_link_rx(&s_link, buf, n);
            last_rx = board_millis();
            continue;
        }
        if (pil_link_busy(&s_link) && board_millis() - last_rx >= LINK_IDLE_MS)
            pil_link_idle(&s_link);
        board_wait_for_interrupt();
    }
}
