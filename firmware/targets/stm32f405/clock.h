/*
 * The STM32F405's clock tree (RM0090 chapter 7), set up once at boot by
 * board_init():
 *
 *   HSE 8 MHz crystal -> /M 4 -> 2 MHz -> xN 168 -> VCO 336 MHz -> /P 2 -> SYSCLK 168 MHz
 *                                                               -> /Q 7 -> 48 MHz (USB, SDIO)
 *   SYSCLK -> AHB /1 -> HCLK 168 MHz (core, SysTick) -> APB1 /4 -> 42 MHz
 *                                                    -> APB2 /2 -> 84 MHz (USART1)
 *   flash: 5 wait states, prefetch and the ART instruction and data caches on;
 *   regulator scale 1 (PWR_CR.VOS).
 *
 * Every wait for a ready flag is bounded (SysTick on the 16 MHz HSI counts
 * the milliseconds), so a board that lacks a part of the tree still boots,
 * on the best clock it has:
 *  - no crystal (HSE not ready within 100 ms): the PLL runs from HSI / 8,
 *    same 168 MHz, with the HSI's +-1 % accuracy;
 *  - the PLL does not lock, or the flash refuses its wait states, or the
 *    switch does not happen: the core stays on HSI at 16 MHz;
 *  - the RCC does not respond at all (HSIRDY, which silicon sets from reset,
 *    reads 0: QEMU's netduinoplus2 leaves the RCC unimplemented and runs the
 *    core at a fixed 168 MHz): nothing is changed and the nominal 168 MHz
 *    tree is assumed.
 */
#ifndef ARMSIL_STM32F405_CLOCK_H
#define ARMSIL_STM32F405_CLOCK_H

#include <stdint.h>

#define STM32_HSI_HZ 16000000u /* internal RC oscillator */
#define STM32_HSE_HZ 8000000u  /* the board's crystal */

/* The PLL (RM0090 7.3.2): VCO input 2 MHz (1 .. 2 MHz allowed; 2 for the
 * lowest jitter), VCO 336 MHz (100 .. 432), SYSCLK = VCO / P, USB = VCO / Q. */
#define STM32_PLL_IN_HZ 2000000u
#define STM32_PLL_N 168u
#define STM32_PLL_P 2u
#define STM32_PLL_Q 7u
#define STM32_SYSCLK_HZ (STM32_PLL_IN_HZ * STM32_PLL_N / STM32_PLL_P)
#define STM32_APB1_DIV 4u
#define STM32_APB2_DIV 2u
/* RM0090 table 10, 2.7 .. 3.6 V: one wait state per started 30 MHz of HCLK. */
#define STM32_FLASH_WS(hclk) (((hclk) - 1u) / 30000000u)

/* The limits of the datasheet (DS8626), checked for the numbers above. */
_Static_assert(STM32_HSE_HZ % STM32_PLL_IN_HZ == 0 && STM32_HSI_HZ % STM32_PLL_IN_HZ == 0,
               "PLL input divider M is an integer for both sources");
_Static_assert(STM32_PLL_IN_HZ >= 1000000u && STM32_PLL_IN_HZ <= 2000000u, "VCO input 1 .. 2 MHz");
_Static_assert(STM32_PLL_IN_HZ * STM32_PLL_N >= 100000000u && STM32_PLL_IN_HZ * STM32_PLL_N <= 432000000u,
               "VCO 100 .. 432 MHz");
_Static_assert(STM32_SYSCLK_HZ == 168000000u, "SYSCLK 168 MHz, the F405's maximum");
_Static_assert(STM32_PLL_IN_HZ * STM32_PLL_N / STM32_PLL_Q == 48000000u, "USB clock exactly 48 MHz");
_Static_assert(STM32_SYSCLK_HZ / STM32_APB1_DIV <= 42000000u, "APB1 at most 42 MHz");
_Static_assert(STM32_SYSCLK_HZ / STM32_APB2_DIV <= 84000000u, "APB2 at most 84 MHz");
_Static_assert(STM32_FLASH_WS(STM32_SYSCLK_HZ) == 5u, "5 wait states at 168 MHz");

/** What the core runs on after stm32_clock_init(). */
typedef enum {
    STM32_CLOCK_HSE_PLL, /**< the crystal and the PLL: 168 MHz */
    STM32_CLOCK_HSI_PLL, /**< no crystal: HSI and the PLL, 168 MHz */
    STM32_CLOCK_HSI,     /**< no PLL: HSI, 16 MHz */
    STM32_CLOCK_NO_RCC   /**< the RCC does not respond (emulator): nominal 168 MHz assumed */
} stm32_clock_source_t;

typedef struct {
    stm32_clock_source_t source;
    uint32_t hclk_hz;  /**< core, SysTick (AHB prescaler 1: = SYSCLK) */
    uint32_t pclk1_hz; /**< APB1 peripherals */
    uint32_t pclk2_hz; /**< APB2 peripherals (USART1) */
    uint32_t flash_wait_states;
} stm32_clocks_t;

/**
 * Set up the clock tree (header comment) from whatever state the chip is in
 * (reset, or a boot loader that left the PLL running) and report it in
 * @p out.  Uses SysTick for its timeouts and leaves it stopped.  Takes at
 * most about 110 ms (the crystal's start-up timeout).
 */
void stm32_clock_init(stm32_clocks_t *out);

/** One line naming the clock @p s and its frequencies (ASCII, no newline). */
const char *stm32_clock_describe(stm32_clock_source_t s);

#endif /* ARMSIL_STM32F405_CLOCK_H */
