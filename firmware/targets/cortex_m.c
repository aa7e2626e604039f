/*
 * The board.h functions every Armv7-M board shares (cortex_m.h): reset,
 * SysTick millisecond clock and control ticks, stack high-water mark,
 * semihosting exit, the receive ring, sleep.
 *
 * C only (no assembly file): on Armv7-M the hardware loads SP from vector 0
 * and jumps to vector 1 with a C-compatible stack, so the reset handler can
 * be a plain function.  The FPU is deliberately left disabled (CPACR
 * untouched): the image is built -mfloat-abi=soft and must not contain a
 * single floating-point instruction; if one slipped in, it would fault
 * (UsageFault/NOCP -> HardFault) instead of silently computing.
 */
#include "cortex_m.h"

#include "armfw/arm_params.h"
#include "board.h"

extern uint32_t __data_start__, __data_end__, __data_load__;
extern uint32_t __bss_start__, __bss_end__;

int main(void);

static volatile uint32_t s_millis;
static volatile uint32_t s_pending_ticks;
static volatile uint32_t s_rx_lost;
static cm_ring_t s_rx;

void cm_reset_handler(void)
{
    /* Word copies: the linker scripts align all four symbols to 4. */
    const uint32_t *src = &__data_load__;
    for (uint32_t *dst = &__data_start__; dst < &__data_end__;)
        *dst++ = *src++;
    for (uint32_t *dst = &__bss_start__; dst < &__bss_end__;)
        *dst++ = 0;
    /* Paint the unused stack so board_stack_used() can find the deepest
     * point it ever reached (the 64 bytes below SP cover this frame). */
    uint32_t *sp;
    __asm volatile("mov %0, sp" : "=r"(sp));
    for (uint32_t *p = &__stack_limit__; p < sp - 16; p++)
        *p = CM_STACK_PAINT;
    /* The table is wherever the board links it; the core fetched the first
     * two vectors through the boot alias at 0 (STM32: flash at 0x08000000). */
    SCB_VTOR = (uint32_t)(uintptr_t)cm_vector_table;
    (void)main();
    for (;;) {
    }
}

void cm_default_handler(void)
{
    for (;;) {
    }
}

void cm_systick_handler(void)
{
    s_millis++;
    s_pending_ticks++;
}

void cm_systick_start(uint32_t core_hz)
{
    SYST_CSR = 0;
    SYST_RVR = core_hz / ARM_TICK_HZ - 1u;
    SYST_CVR = 0;
    SYST_CSR = SYST_CSR_CLKSOURCE | SYST_CSR_TICKINT | SYST_CSR_ENABLE;
}

void cm_uart_rx_put(uint8_t b)
{
    if (!cm_ring_put(&s_rx, b))
        s_rx_lost++;
}

void cm_uart_rx_lost(void) { s_rx_lost++; }

uint32_t board_millis(void) { return s_millis; }

uint32_t board_stack_used(void)
{
    const uint32_t *p = &__stack_limit__;
    while (p < &__stack_top__ && *p == CM_STACK_PAINT)
        p++;
    return (uint32_t)((uintptr_t)&__stack_top__ - (uintptr_t)p);
}

uint32_t board_take_tick(void)
{
    cm_irq_disable();
    const uint32_t n = s_pending_ticks;
    s_pending_ticks = 0;
    cm_irq_enable();
    return n;
}

uint32_t board_cycle_counter(void) { return SYST_CVR; }

void board_cycle_counter_free_run(void)
{
    SYST_CSR = 0;
    SYST_RVR = SYST_RVR_MAX;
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
    while (n < cap && cm_ring_get(&s_rx, &buf[n]))
        n++;
    return n;
}

uint32_t board_uart_overruns(void) { return s_rx_lost; }

void board_wait_for_interrupt(void)
{
    /* WFI with interrupts masked closes the race between "ring is empty" and
     * sleeping: a byte arriving in between still wakes the core, and its
     * handler runs as soon as interrupts are unmasked again. */
    cm_irq_disable();
    if (cm_ring_empty(&s_rx) && s_pending_ticks == 0)
        __asm volatile("wfi" ::: "memory");
    cm_irq_enable();
}
