/*
 * Vector table of the STM32F405 (reset and the handlers every board shares
 * are in ../cortex_m.c).  Linked at the start of flash, 0x08000000, which
 * the chip aliases at 0 when it boots from flash (BOOT0 low).
 */
#include "../cortex_m.h"
#include "stm32f405_regs.h"

void USART1_IRQHandler(void);

#define DH cm_default_handler
#define DH4 DH, DH, DH, DH
#define DH8 DH4, DH4

/* 16 system exceptions + the F405's 82 external interrupts.  Only USART1 is
 * used; the rest stay on the default handler so a stray enable is caught
 * rather than jumping to 0. */
__attribute__((section(".isr_vector"), used))
const cm_vector_t cm_vector_table[16 + STM32_IRQ_COUNT] = {
    CM_SYSTEM_VECTORS,
    DH8, DH8, DH8, DH8, DH4, DH, /* IRQ 0 .. 36 */
    USART1_IRQHandler,           /* IRQ 37 */
    DH8, DH8, DH8, DH8, DH8, DH4, /* IRQ 38 .. 81 */
};
_Static_assert(USART1_IRQn == 37u, "the table above places USART1 at IRQ 37");
