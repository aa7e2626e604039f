/*
 * Registers of the Cortex-M4 core peripherals and of the MPS2 AN386 FPGA
 * image used by this port.  Sources: Armv7-M Architecture Reference Manual
 * (SysTick B3.3, NVIC B3.4, SCB B3.2), Arm Application Note AN386 and the
 * CMSDK TRM (DDI0479, APB UART), cross-checked against QEMU hw/arm/mps2.c.
 */
#ifndef ARMSIL_MPS2_REGS_H
#define ARMSIL_MPS2_REGS_H

#include <stdint.h>

/* Fill pattern of the unused stack (startup.c, board_stack_used()). */
#define STACK_PAINT 0xC0FFEE55u

#define REG32(addr) (*(volatile uint32_t *)(uintptr_t)(addr))

/* MPS2 FPGA images run the core and the APB peripherals from one 25 MHz
 * clock (QEMU: SYSCLK_FRQ). */
#define MPS2_SYSCLK_HZ 25000000u

/* SysTick (core). */
#define SYST_CSR REG32(0xE000E010u)
#define SYST_RVR REG32(0xE000E014u)
#define SYST_CVR REG32(0xE000E018u)
#define SYST_CSR_ENABLE    (1u << 0)
#define SYST_CSR_TICKINT   (1u << 1)
#define SYST_CSR_CLKSOURCE (1u << 2) /* 1: processor clock */

/* NVIC (core). */
#define NVIC_ISER0 REG32(0xE000E100u)
#define NVIC_ICPR0 REG32(0xE000E280u)
#define NVIC_IPR_BYTE(n) (*(volatile uint8_t *)(uintptr_t)(0xE000E400u + (n)))

/* System control block (core). */
#define SCB_VTOR  REG32(0xE000ED08u)
#define SCB_AIRCR REG32(0xE000ED0Cu)
#define SCB_SHPR3 REG32(0xE000ED20u)

/* CMSDK APB UART0 (AN386): RX interrupt 0, TX interrupt 1. */
#define UART0_BASE 0x40004000u
#define UART0_RX_IRQn 0u
#define UART_DATA(b)     REG32((b) + 0x00u)
#define UART_STATE(b)    REG32((b) + 0x04u)
#define UART_CTRL(b)     REG32((b) + 0x08u)
#define UART_INTCLEAR(b) REG32((b) + 0x0Cu)
#define UART_BAUDDIV(b)  REG32((b) + 0x10u)
#define UART_STATE_TXFULL  (1u << 0)
#define UART_STATE_RXFULL  (1u << 1)
#define UART_CTRL_TXEN     (1u << 0)
#define UART_CTRL_RXEN     (1u << 1)
#define UART_CTRL_RXIRQEN  (1u << 3)
#define UART_INT_RX        (1u << 1)

#endif /* ARMSIL_MPS2_REGS_H */
