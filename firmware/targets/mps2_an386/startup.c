/*
 * Vector table of the Cortex-M4 on the MPS2 AN386 (reset and the handlers
 * every board shares are in ../cortex_m.c).
 */
#include "../cortex_m.h"

void UART0RX_Handler(void);

#define DH cm_default_handler

/* 16 system exceptions + the AN386's 32 external interrupts.  Only UART0 RX
 * is used; the rest stay on the default handler so a stray enable is caught
 * rather than jumping to 0. */
__attribute__((section(".isr_vector"), used))
const cm_vector_t cm_vector_table[16 + 32] = {
    CM_SYSTEM_VECTORS,
    [16 + 0] = UART0RX_Handler,
    DH, DH, DH, DH, DH, DH, DH, DH, DH, DH, DH, DH, DH, DH, DH, /* IRQ 1..15 */
    DH, DH, DH, DH, DH, DH, DH, DH, DH, DH, DH, DH, DH, DH, DH, DH, /* IRQ 16..31 */
};
