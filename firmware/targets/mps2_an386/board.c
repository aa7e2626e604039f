/*
 * MPS2 AN386 implementation of firmware/targets/board.h: SysTick at the
 * control rate, CMSDK APB UART0 with an interrupt-fed receive ring.
 */
#include "../board.h"
#include "mps2_regs.h"

#include "armfw/arm_params.h"

/* The fastest the CMSDK UART can go (BAUDDIV >= 16 at 25 MHz): a lockstep
 * tick moves 35 bytes in and about 185 out, 2.2 Mbit/s at 1 kHz, more than
 * this board's UART carries (docs/target.md, "Link budget").  QEMU does not
 * pace the UART, so PIL runs are not limited by it. */
#define BOARD_UART_BAUD (MPS2_SYSCLK_HZ / 16u)

/* Power of two so the indices can run free and wrap with a mask.  One ring
 * holds a few control ticks of traffic; the CMSDK UART itself buffers only
 * one byte. */
#define RX_RING_SIZE 256u
_Static_assert((RX_RING_SIZE & (RX_RING_SIZE - 1u)) == 0, "power of two");

static volatile uint32_t s_millis;
static volatile uint32_t s_pending_ticks;
static volatile uint32_t s_rx_overruns;
static volatile uint32_t s_rx_head; /* written by the ISR only */
static volatile uint32_t s_rx_tail; /* written by the main loop only */
static uint8_t s_rx_ring[RX_RING_SIZE];

void SysTick_Handler(void);
void UART0RX_Handler(void);

void SysTick_Handler(void)
{
    s_millis++;
    s_pending_ticks++;
}

void UART0RX_Handler(void)
{
    /* Acknowledge BEFORE draining: a byte that lands after the last RXFULL
     * check then raises the interrupt again.  Acknowledging after the drain
     * would clear that byte's interrupt too, and since the CMSDK UART holds
     * a single byte and (in QEMU) stops accepting input while it is full,
     * the link would stall for good.
     * Single producer / single consumer: the ISR owns head, the main loop
     * owns tail, each a 32-bit aligned word (atomic on Cortex-M). */
    UART_INTCLEAR(UART0_BASE) = UART_INT_RX;
    while (UART_STATE(UART0_BASE) & UART_STATE_RXFULL) {
        uint8_t b = (uint8_t)UART_DATA(UART0_BASE);
        uint32_t head = s_rx_head;
        if (head - s_rx_tail < RX_RING_SIZE) {
            s_rx_ring[head & (RX_RING_SIZE - 1u)] = b;
            s_rx_head = head + 1u;
        } else {
            s_rx_overruns++;
        }
    }
}

void board_init(void)
{
    /* SysTick from the processor clock at the control rate. */
    SYST_RVR = MPS2_SYSCLK_HZ / ARM_TICK_HZ - 1u;
    SYST_CVR = 0;
    SYST_CSR = SYST_CSR_CLKSOURCE | SYST_CSR_TICKINT | SYST_CSR_ENABLE;

    UART_BAUDDIV(UART0_BASE) = MPS2_SYSCLK_HZ / BOARD_UART_BAUD;
    UART_CTRL(UART0_BASE) = UART_CTRL_TXEN | UART_CTRL_RXEN | UART_CTRL_RXIRQEN;
    NVIC_ICPR0 = 1u << UART0_RX_IRQn;
    NVIC_ISER0 = 1u << UART0_RX_IRQn;
}

uint32_t board_millis(void) { return s_millis; }

extern uint32_t __stack_limit__, __stack_top__;

uint32_t board_stack_used(void)
{
    const uint32_t *p = &__stack_limit__;
    while (p < &__stack_top__ && *p == STACK_PAINT)
        p++;
    return (uint32_t)((uintptr_t)&__stack_top__ - (uintptr_t)p);
}

uint32_t board_take_tick(void)
{
    __asm volatile("cpsid i" ::: "memory");
    uint32_t n = s_pending_ticks;
    s_pending_ticks = 0;
    __asm volatile("cpsie i" ::: "memory");
    return n;
}

uint32_t board_cycle_counter(void) { return SYST_CVR; }

void board_cycle_counter_free_run(void)
{
    SYST_CSR = 0;
    SYST_RVR = 0x00FFFFFFu;
    SYST_CVR = 0;
    SYST_CSR = SYST_CSR_CLKSOURCE | SYST_CSR_ENABLE;
}

void board_exit(int code)
{
    /* Arm semihosting SYS_EXIT_EXTENDED (0x20): r1 points at
     * {ADP_Stopped_ApplicationExit, status}. */
    static volatile uint32_t block[2];
    block[0] = 0x20026u;
    block[1] = (uint32_t)code;
    register uint32_t r0 __asm("r0") = 0x20u;
    register volatile uint32_t *r1 __asm("r1") = block;
    __asm volatile("bkpt 0xab" : "+r"(r0) : "r"(r1) : "memory");
    for (;;) {
    }
}

size_t board_uart_read(uint8_t *buf, size_t cap)
{
    size_t n = 0;
    uint32_t tail = s_rx_tail;
    uint32_t head = s_rx_head;
    while (n < cap && tail != head) {
        buf[n++] = s_rx_ring[tail & (RX_RING_SIZE - 1u)];
        tail++;
    }
    s_rx_tail = tail;
    return n;
}

uint32_t board_uart_overruns(void) { return s_rx_overruns; }

void board_uart_write(const uint8_t *buf, size_t n)
{
    for (size_t i = 0; i < n; i++) {
        while (UART_STATE(UART0_BASE) & UART_STATE_TXFULL) {
        }
        UART_DATA(UART0_BASE) = buf[i];
    }
}

void board_wait_for_interrupt(void)
{
    /* WFI with interrupts masked closes the race between "ring is empty" and
     * sleeping: a byte arriving in between still wakes the core, and its
     * handler runs as soon as interrupts are unmasked again. */
    __asm volatile("cpsid i" ::: "memory");
    if (s_rx_head == s_rx_tail && s_pending_ticks == 0)
        __asm volatile("wfi" ::: "memory");
    __asm volatile("cpsie i" ::: "memory");
}
