/*
 * Registers of the MPS2 AN386 FPGA image used by this port (the core's are
 * in ../cortex_m.h).  Sources: Arm Application Note AN386 and the CMSDK TRM
 * (DDI0479, APB UART), cross-checked against QEMU hw/arm/mps2.c.
 */
#ifndef ARMSIL_MPS2_REGS_H
#define ARMSIL_MPS2_REGS_H

#include "../cortex_m.h"

/* MPS2 FPGA images run the core and the APB peripherals from one 25 MHz
 * clock (QEMU: SYSCLK_FRQ). */
#define MPS2_SYSCLK_HZ 25000000u

/* CMSDK APB UART0 (AN386): RX interrupt 0, TX interrupt 1. */
#define UART0_BASE 0x40004000u
#define UART0_RX_IRQn 0u
#define UART_DATA(b)     CM_MMIO32((b) + 0x00u)
#define UART_STATE(b)    CM_MMIO32((b) + 0x04u)
#define UART_CTRL(b)     CM_MMIO32((b) + 0x08u)
#define UART_INTCLEAR(b) CM_MMIO32((b) + 0x0Cu)
#define UART_BAUDDIV(b)  CM_MMIO32((b) + 0x10u)
#define UART_STATE_TXFULL  (1u << 0)
#define UART_STATE_RXFULL  (1u << 1)
#define UART_CTRL_TXEN     (1u << 0)
#define UART_CTRL_RXEN     (1u << 1)
#define UART_CTRL_RXIRQEN  (1u << 3)
#define UART_INT_RX        (1u << 1)

#endif /* ARMSIL_MPS2_REGS_H */
