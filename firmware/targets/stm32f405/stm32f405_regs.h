/*
 * Registers of the STM32F405 used by this port (the core's are in
 * ../cortex_m.h).  Source: ST RM0090 (STM32F405/415, F407/417, F427/437,
 * F429/439 reference manual): memory map 2.3, flash interface 3.5 and 3.9,
 * PWR 5.4, RCC 7.3, GPIO 8.4, USART 30.6; interrupt numbers from the vector
 * table, RM0090 table 61.  Cross-checked against QEMU 7.2
 * hw/arm/stm32f405_soc.c (USART addresses and interrupts) and
 * hw/char/stm32f2xx_usart.c.
 */
#ifndef ARMSIL_STM32F405_REGS_H
#define ARMSIL_STM32F405_REGS_H

#include "../cortex_m.h"

/* ---- interrupts ------------------------------------------------------------ */
#define STM32_IRQ_COUNT 82u  /* external interrupts 0 .. 81 (FPU is the last) */
#define USART1_IRQn     37u

/* ---- flash interface (FLASH_ACR) -------------------------------------------- */
#define FLASH_ACR CM_MMIO32(0x40023C00u)
#define FLASH_ACR_LATENCY_MASK 0x7u        /* wait states, 0 .. 7 */
#define FLASH_ACR_PRFTEN       (1u << 8)   /* prefetch */
#define FLASH_ACR_ICEN         (1u << 9)   /* instruction cache (ART) */
#define FLASH_ACR_DCEN         (1u << 10)  /* data cache (ART) */
#define FLASH_ACR_ICRST        (1u << 11)  /* reset, only while disabled */
#define FLASH_ACR_DCRST        (1u << 12)

/* ---- power control (PWR_CR) --------------------------------------------------- */
#define PWR_CR CM_MMIO32(0x40007000u)
#define PWR_CR_VOS (1u << 14)  /* regulator scale 1: needed above 144 MHz (reset: 1) */

/* ---- reset and clock control ------------------------------------------------ */
#define RCC_BASE    0x40023800u
#define RCC_CR      CM_MMIO32(RCC_BASE + 0x00u)
#define RCC_PLLCFGR CM_MMIO32(RCC_BASE + 0x04u)
#define RCC_CFGR    CM_MMIO32(RCC_BASE + 0x08u)
#define RCC_AHB1ENR CM_MMIO32(RCC_BASE + 0x30u)
#define RCC_APB1ENR CM_MMIO32(RCC_BASE + 0x40u)
#define RCC_APB2ENR CM_MMIO32(RCC_BASE + 0x44u)

#define RCC_CR_HSION   (1u << 0)
#define RCC_CR_HSIRDY  (1u << 1)
#define RCC_CR_HSEON   (1u << 16)
#define RCC_CR_HSERDY  (1u << 17)
#define RCC_CR_HSEBYP  (1u << 18)
#define RCC_CR_PLLON   (1u << 24)
#define RCC_CR_PLLRDY  (1u << 25)

#define RCC_PLLCFGR_M(m)   ((uint32_t)(m) << 0)          /* 2 .. 63 */
#define RCC_PLLCFGR_N(n)   ((uint32_t)(n) << 6)          /* 50 .. 432 */
#define RCC_PLLCFGR_P(p)   ((uint32_t)((p) / 2u - 1u) << 16) /* 2, 4, 6, 8 */
#define RCC_PLLCFGR_SRC_HSE (1u << 22)
#define RCC_PLLCFGR_Q(q)   ((uint32_t)(q) << 24)         /* 2 .. 15 */
/* The fields above; the other bits are reserved and keep their reset value. */
#define RCC_PLLCFGR_FIELDS (0x3Fu | (0x1FFu << 6) | (0x3u << 16) | (1u << 22) | (0xFu << 24))

#define RCC_CFGR_SW_MASK   0x3u
#define RCC_CFGR_SW_HSI    0x0u
#define RCC_CFGR_SW_HSE    0x1u
#define RCC_CFGR_SW_PLL    0x2u
#define RCC_CFGR_SWS_SHIFT 2u
#define RCC_CFGR_SWS_MASK  (0x3u << RCC_CFGR_SWS_SHIFT)
#define RCC_CFGR_HPRE_MASK  (0xFu << 4)
#define RCC_CFGR_HPRE_DIV1  (0x0u << 4)
#define RCC_CFGR_PPRE1_MASK (0x7u << 10)
#define RCC_CFGR_PPRE1_DIV4 (0x5u << 10)
#define RCC_CFGR_PPRE2_MASK (0x7u << 13)
#define RCC_CFGR_PPRE2_DIV2 (0x4u << 13)
#define RCC_CFGR_PRESCALERS (RCC_CFGR_HPRE_MASK | RCC_CFGR_PPRE1_MASK | RCC_CFGR_PPRE2_MASK)

#define RCC_AHB1ENR_GPIOAEN  (1u << 0)
#define RCC_APB1ENR_PWREN    (1u << 28)
#define RCC_APB2ENR_USART1EN (1u << 4)

/* ---- GPIO port A ------------------------------------------------------------- */
#define GPIOA_BASE    0x40020000u
#define GPIOA_MODER   CM_MMIO32(GPIOA_BASE + 0x00u)
#define GPIOA_OSPEEDR CM_MMIO32(GPIOA_BASE + 0x08u)
#define GPIOA_PUPDR   CM_MMIO32(GPIOA_BASE + 0x0Cu)
#define GPIOA_AFRH    CM_MMIO32(GPIOA_BASE + 0x24u)  /* pins 8 .. 15 */
#define GPIO_MODER_AF     0x2u  /* 2 bits a pin */
#define GPIO_OSPEED_HIGH  0x2u  /* 2 bits a pin: up to 50 MHz at 3.3 V */
#define GPIO_PUPD_UP      0x1u  /* 2 bits a pin */
#define GPIO_AF7_USART1   0x7u  /* 4 bits a pin */

/* ---- USART1 (APB2) ---------------------------------------------------------- */
#define USART1_BASE 0x40011000u
#define USART_SR(b)  CM_MMIO32((b) + 0x00u)
#define USART_DR(b)  CM_MMIO32((b) + 0x04u)
#define USART_BRR(b) CM_MMIO32((b) + 0x08u)
#define USART_CR1(b) CM_MMIO32((b) + 0x0Cu)
#define USART_CR2(b) CM_MMIO32((b) + 0x10u)
#define USART_CR3(b) CM_MMIO32((b) + 0x14u)
#define USART_SR_ORE    (1u << 3)  /* overrun: cleared by reading SR then DR */
#define USART_SR_RXNE   (1u << 5)
#define USART_SR_TXE    (1u << 7)
#define USART_CR1_RE     (1u << 2)
#define USART_CR1_TE     (1u << 3)
#define USART_CR1_RXNEIE (1u << 5)  /* also raised by ORE */
#define USART_CR1_TXEIE  (1u << 7)
#define USART_CR1_UE     (1u << 13)

#endif /* ARMSIL_STM32F405_REGS_H */
