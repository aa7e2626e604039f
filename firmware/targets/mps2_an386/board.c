/*
 * MPS2 AN386 implementation of firmware/targets/board.h: SysTick at the
 * control rate from the 25 MHz clock, CMSDK APB UART0 with an
 * interrupt-fed receive ring (the rest is the shared ../cortex_m.c).
 */
#include "../board.h"
#include "mps2_regs.h"

/* The fastest the CMSDK UART can go (BAUDDIV >= 16 at 25 MHz): a lockstep
 * tick moves 35 bytes in and about 185 out, 2.2 Mbit/s at 1 kHz, more than
 * this board's UART carries (docs/target.md, "Link budget").  QEMU does not
 * pace the UART, so PIL runs are not limited by it. */
#define BOARD_UART_BAUD (MPS2_SYSCLK_HZ / 16u)

void UART0RX_Handler(void);

void UART0RX_Handler(void)
{
    /* Acknowledge BEFORE draining: a byte that lands after the last RXFULL
     * check then raises the interrupt again.  Acknowledging after the drain
     * would clear that byte's interrupt too, and since the CMSDK UART holds
     * a single byte and (in QEMU) stops accepting input while it is full,
     * the link would stall for good. */
    UART_INTCLEAR(UART0_BASE) = UART_INT_RX;
    while (UART_STATE(UART0_BASE) & UART_STATE_RXFULL)
        cm_uart_rx_put((uint8_t)UART_DATA(UART0_BASE));
}

void board_init(void)
{
    cm_systick_start(MPS2_SYSCLK_HZ);
    UART_BAUDDIV(UART0_BASE) = MPS2_SYSCLK_HZ / BOARD_UART_BAUD;
    UART_CTRL(UART0_BASE) = UART_CTRL_TXEN | UART_CTRL_RXEN | UART_CTRL_RXIRQEN;
    NVIC_ICPR(UART0_RX_IRQn) = NVIC_BIT(UART0_RX_IRQn);
    NVIC_ISER(UART0_RX_IRQn) = NVIC_BIT(UART0_RX_IRQn);
}

void board_uart_write(const uint8_t *buf, size_t n)
{
    for (size_t i = 0; i < n; i++) {
        while (UART_STATE(UART0_BASE) & UART_STATE_TXFULL) {
        }
        UART_DATA(UART0_BASE) = buf[i];
    }
}
