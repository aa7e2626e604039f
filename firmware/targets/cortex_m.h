/*
 * What every armsil board on an Armv7-M core shares (MPS2 AN386, STM32F405):
 * the core's SysTick, NVIC and SCB registers, a byte ring for interrupt-fed
 * UARTs, and the board.h functions that do not depend on the board
 * (firmware/targets/cortex_m.c).  Sources: Armv7-M Architecture Reference
 * Manual (SysTick B3.3, NVIC B3.4, SCB B3.2).
 *
 * A board provides: its vector table as cm_vector_table (the reset vector
 * is cm_reset_handler, SysTick is cm_systick_handler), board_init() (clocks,
 * cm_systick_start(), its UART), the UART interrupt that feeds
 * cm_uart_rx_put(), and board_uart_write().
 */
#ifndef ARMSIL_CORTEX_M_H
#define ARMSIL_CORTEX_M_H

#include <stdbool.h>
#include <stdint.h>

/* Every register access goes through this macro, so that a host test can
 * compile the board code against a model of the registers: built with
 * CM_MMIO_HOST_MODEL defined, each access asks cm_mmio_model() (which the
 * test provides) for the register behind the address. */
#ifdef CM_MMIO_HOST_MODEL
volatile uint32_t *cm_mmio_model(uintptr_t addr);
#define CM_MMIO32(addr) (*cm_mmio_model((uintptr_t)(addr)))
#else
#define CM_MMIO32(addr) (*(volatile uint32_t *)(uintptr_t)(addr))
#endif

/* Fill pattern of the unused stack (cm_reset_handler, board_stack_used()). */
#define CM_STACK_PAINT 0xC0FFEE55u

/* SysTick. */
#define SYST_CSR CM_MMIO32(0xE000E010u)
#define SYST_RVR CM_MMIO32(0xE000E014u)
#define SYST_CVR CM_MMIO32(0xE000E018u)
#define SYST_CSR_ENABLE    (1u << 0)
#define SYST_CSR_TICKINT   (1u << 1)
#define SYST_CSR_CLKSOURCE (1u << 2)  /* 1: processor clock */
#define SYST_CSR_COUNTFLAG (1u << 16) /* counted to 0 since last read; read clears */
#define SYST_RVR_MAX       0x00FFFFFFu

/* NVIC: external interrupt n is bit n % 32 of word n / 32. */
#define NVIC_ISER(n) CM_MMIO32(0xE000E100u + 4u * ((n) / 32u))
#define NVIC_ISPR(n) CM_MMIO32(0xE000E200u + 4u * ((n) / 32u))
#define NVIC_ICPR(n) CM_MMIO32(0xE000E280u + 4u * ((n) / 32u))
#define NVIC_BIT(n)  (1u << ((n) % 32u))
#define NVIC_IPR_BYTE(n) (*(volatile uint8_t *)(uintptr_t)(0xE000E400u + (n)))

/* System control block. */
#define SCB_VTOR  CM_MMIO32(0xE000ED08u)
#define SCB_SHPR3 CM_MMIO32(0xE000ED20u) /* [31:24] SysTick priority */

typedef void (*cm_vector_t)(void);

/* From the board's linker script: the main stack (vector 0 is its top). */
extern uint32_t __stack_limit__, __stack_top__;

/** The board's vector table (its startup.c); the reset handler points
 *  VTOR at it, wherever the board's boot alias put it. */
extern const cm_vector_t cm_vector_table[];

/* Its first 16 entries, the same on every board: the initial stack pointer,
 * reset, SysTick, and every other system exception on the default handler
 * (the reserved entries stay 0). */
#define CM_SYSTEM_VECTORS                           \
    [0] = (cm_vector_t)(uintptr_t)&__stack_top__,   \
    [1] = cm_reset_handler,                         \
    [2] = cm_default_handler,  /* NMI */            \
    [3] = cm_default_handler,  /* HardFault */      \
    [4] = cm_default_handler,  /* MemManage */      \
    [5] = cm_default_handler,  /* BusFault */       \
    [6] = cm_default_handler,  /* UsageFault */     \
    [11] = cm_default_handler, /* SVCall */         \
    [12] = cm_default_handler, /* DebugMonitor */   \
    [14] = cm_default_handler, /* PendSV */         \
    [15] = cm_systick_handler

/** Reset: copy .data, clear .bss, paint the stack, set VTOR, call main(). */
void cm_reset_handler(void);
/** An unexpected exception: park the core where a debugger sees it (the
 *  host notices the silence: the PIL bridge times out and says so). */
void cm_default_handler(void);
/** SysTick interrupt: the millisecond clock and the pending control ticks. */
void cm_systick_handler(void);

/** SysTick from the processor clock (@p core_hz) at ARM_TICK_HZ, interrupt on. */
void cm_systick_start(uint32_t core_hz);

/** From the UART receive interrupt: queue @p b for board_uart_read(), or
 *  count it as lost if the ring is full. */
void cm_uart_rx_put(uint8_t b);
/** From the UART receive interrupt: a byte the UART itself lost (hardware
 *  overrun), counted with the ring's losses in board_uart_overruns(). */
void cm_uart_rx_lost(void);

/* ---- byte ring: one producer, one consumer (an ISR and the main loop) --- */

/* A power of two, so that the indices can run free and wrap with a mask.
 * One ring holds a lockstep tick's traffic in either direction (35 bytes in,
 * 184 out, docs/target.md "Link budget"). */
#define CM_RING_SIZE 256u
_Static_assert((CM_RING_SIZE & (CM_RING_SIZE - 1u)) == 0, "power of two");

typedef struct {
    volatile uint32_t head; /* bytes ever put: written by the producer only */
    volatile uint32_t tail; /* bytes ever taken: written by the consumer only */
    uint8_t data[CM_RING_SIZE];
} cm_ring_t;

/* Each index is one aligned word (a single, atomic store on Cortex-M); the
 * compiler barrier keeps the data access on the right side of it. */
static inline bool cm_ring_put(cm_ring_t *r, uint8_t b)
{
    const uint32_t head = r->head;
    if (head - r->tail >= CM_RING_SIZE)
        return false;
    r->data[head & (CM_RING_SIZE - 1u)] = b;
    __asm volatile("" ::: "memory");
    r->head = head + 1u;
    return true;
}

static inline bool cm_ring_get(cm_ring_t *r, uint8_t *b)
{
    const uint32_t tail = r->tail;
    if (tail == r->head)
        return false;
    *b = r->data[tail & (CM_RING_SIZE - 1u)];
    __asm volatile("" ::: "memory");
    r->tail = tail + 1u;
    return true;
}

static inline bool cm_ring_empty(const cm_ring_t *r) { return r->head == r->tail; }

static inline void cm_irq_disable(void) { __asm volatile("cpsid i" ::: "memory"); }
static inline void cm_irq_enable(void) { __asm volatile("cpsie i" ::: "memory"); }

#endif /* ARMSIL_CORTEX_M_H */
