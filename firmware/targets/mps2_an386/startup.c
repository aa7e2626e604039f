/*
 * Reset and vector table for the Cortex-M4 on the MPS2 AN386.
 *
 * C only (no assembly file): on Armv7-M the hardware loads SP from vector 0
 * and jumps to vector 1 with a C-compatible stack, so Reset_Handler can be a
 * plain function that copies .data, clears .bss and calls main().  The FPU is
 * deliberately left disabled (CPACR untouched): the image is built
 * -mfloat-abi=soft and must not contain a single floating-point instruction;
 * if one slipped in, it would fault (UsageFault/NOCP -> HardFault) instead of
 * silently computing.
 */
#include <stdint.h>

#include "mps2_regs.h"

extern uint32_t __data_start__, __data_end__, __data_load__;
extern uint32_t __bss_start__, __bss_end__;
extern uint32_t __stack_limit__, __stack_top__;

int main(void);
void Reset_Handler(void);
void Default_Handler(void);
void HardFault_Handler(void);
void SysTick_Handler(void);
void UART0RX_Handler(void);

void Reset_Handler(void)
{
    /* Word copies: the linker script aligns all four symbols to 4. */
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
        *p = STACK_PAINT;
    (void)main();
    for (;;) {
    }
}

/* An unexpected exception parks the core where a debugger can see it; the
 * host side notices the silence (PIL bridge timeout) and reports it. */
void Default_Handler(void)
{
    for (;;) {
    }
}

void HardFault_Handler(void) __attribute__((weak, alias("Default_Handler")));
void SysTick_Handler(void) __attribute__((weak, alias("Default_Handler")));
void UART0RX_Handler(void) __attribute__((weak, alias("Default_Handler")));

typedef void (*vector_t)(void);

/* 16 system exceptions + the AN386's 32 external interrupts. */
__attribute__((section(".isr_vector"), used))
static const vector_t vectors[16 + 32] = {
    [0] = (vector_t)(uintptr_t)&__stack_top__,
    [1] = Reset_Handler,
    [2] = Default_Handler,   /* NMI */
    [3] = HardFault_Handler,
    [4] = Default_Handler,   /* MemManage */
    [5] = Default_Handler,   /* BusFault */
    [6] = Default_Handler,   /* UsageFault */
    [11] = Default_Handler,  /* SVCall */
    [12] = Default_Handler,  /* DebugMonitor */
    [14] = Default_Handler,  /* PendSV */
    [15] = SysTick_Handler,
    /* External interrupts: only UART0 RX is used; the rest stay on the
     * default handler so a stray enable is caught rather than jumping to 0. */
    [16 + 0] = UART0RX_Handler,
    [16 + 1] = Default_Handler,  [16 + 2] = Default_Handler,
    [16 + 3] = Default_Handler,  [16 + 4] = Default_Handler,
    [16 + 5] = Default_Handler,  [16 + 6] = Default_Handler,
    [16 + 7] = Default_Handler,  [16 + 8] = Default_Handler,
    [16 + 9] = Default_Handler,  [16 + 10] = Default_Handler,
    [16 + 11] = Default_Handler, [16 + 12] = Default_Handler,
    [16 + 13] = Default_Handler, [16 + 14] = Default_Handler,
    [16 + 15] = Default_Handler, [16 + 16] = Default_Handler,
    [16 + 17] = Default_Handler, [16 + 18] = Default_Handler,
    [16 + 19] = Default_Handler, [16 + 20] = Default_Handler,
    [16 + 21] = Default_Handler, [16 + 22] = Default_Handler,
    [16 + 23] = Default_Handler, [16 + 24] = Default_Handler,
    [16 + 25] = Default_Handler, [16 + 26] = Default_Handler,
    [16 + 27] = Default_Handler, [16 + 28] = Default_Handler,
    [16 + 29] = Default_Handler, [16 + 30] = Default_Handler,
    [16 + 31] = Default_Handler,
};
