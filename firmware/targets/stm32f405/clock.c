/*
 * The STM32F405 clock tree set-up (clock.h), in the order RM0090 asks for:
 * start the oscillator, configure and lock the PLL while it is off, raise
 * the flash wait states and set the bus prescalers BEFORE the core switches
 * to the faster clock, and confirm each step from its status bit.
 */
#include "clock.h"

#include <stdbool.h>

#include "stm32f405_regs.h"

/* Timeouts, ms.  HSI starts in 4 us at most and the PLL locks in 200 us
 * (DS8626); a crystal may take a few ms, and ST's own start-up code gives it
 * 100 ms (HSE_STARTUP_TIMEOUT).  A clock switch takes a few cycles of both
 * clocks. */
#define HSI_TIMEOUT_MS 2u
#define HSE_TIMEOUT_MS 100u
#define PLL_TIMEOUT_MS 2u
#define SWITCH_TIMEOUT_MS 2u

/* The millisecond time base of the waits: SysTick from the processor clock,
 * which is HSI (16 MHz) whenever a wait runs, except for the first HSI wait
 * after a boot loader left a faster clock on (that wait is then shorter,
 * and HSI is long since ready). */
static void ms_timer_start(void)
{
    SYST_CSR = 0;
    SYST_RVR = STM32_HSI_HZ / 1000u - 1u;
    SYST_CVR = 0;
    SYST_CSR = SYST_CSR_CLKSOURCE | SYST_CSR_ENABLE;
}

/* True once a millisecond has passed since the last call (COUNTFLAG clears
 * on read). */
static bool ms_elapsed(void) { return (SYST_CSR & SYST_CSR_COUNTFLAG) != 0u; }

static bool wait_rcc_cr(uint32_t mask, uint32_t want, uint32_t timeout_ms)
{
    for (uint32_t ms = 0;;) {
        if ((RCC_CR & mask) == want)
            return true;
        if (ms_elapsed() && ++ms > timeout_ms)
            return false;
    }
}

static bool switch_sysclk(uint32_t sw)
{
    RCC_CFGR = (RCC_CFGR & ~RCC_CFGR_SW_MASK) | sw;
    for (uint32_t ms = 0;;) {
        if ((RCC_CFGR & RCC_CFGR_SWS_MASK) == sw << RCC_CFGR_SWS_SHIFT)
            return true;
        if (ms_elapsed() && ++ms > SWITCH_TIMEOUT_MS)
            return false;
    }
}

static void report(stm32_clocks_t *out, stm32_clock_source_t source)
{
    const bool pll = source != STM32_CLOCK_HSI;
    out->source = source;
    out->hclk_hz = pll ? STM32_SYSCLK_HZ : STM32_HSI_HZ;
    out->pclk1_hz = pll ? STM32_SYSCLK_HZ / STM32_APB1_DIV : STM32_HSI_HZ;
    out->pclk2_hz = pll ? STM32_SYSCLK_HZ / STM32_APB2_DIV : STM32_HSI_HZ;
    out->flash_wait_states = source == STM32_CLOCK_NO_RCC ? STM32_FLASH_WS(STM32_SYSCLK_HZ)
                                                          : FLASH_ACR & FLASH_ACR_LATENCY_MASK;
    SYST_CSR = 0;
}

/* Back to the reset clock: HSI, PLL and crystal off, buses undivided (the
 * flash keeps its wait states: more than needed is only slower). */
static void fall_back_to_hsi(stm32_clocks_t *out)
{
    (void)switch_sysclk(RCC_CFGR_SW_HSI);
    RCC_CFGR &= ~RCC_CFGR_PRESCALERS;
    RCC_CR &= ~(RCC_CR_PLLON | RCC_CR_HSEON);
    report(out, STM32_CLOCK_HSI);
}

void stm32_clock_init(stm32_clocks_t *out)
{
    ms_timer_start();
    RCC_CR |= RCC_CR_HSION;
    if (!wait_rcc_cr(RCC_CR_HSIRDY, RCC_CR_HSIRDY, HSI_TIMEOUT_MS)) {
        /* Silicon runs from HSI out of reset with HSIRDY set; an RCC that
         * reads 0 is not there.  Touch nothing more. */
        report(out, STM32_CLOCK_NO_RCC);
        return;
    }
    /* From here on the core runs on HSI with the PLL off: the reset state,
     * also when a boot loader handed over on its own PLL. */
    if ((RCC_CFGR & RCC_CFGR_SWS_MASK) != RCC_CFGR_SW_HSI << RCC_CFGR_SWS_SHIFT &&
        !switch_sysclk(RCC_CFGR_SW_HSI)) {
        report(out, STM32_CLOCK_NO_RCC);
        return;
    }
    RCC_CFGR &= ~RCC_CFGR_PRESCALERS;
    RCC_CR &= ~RCC_CR_PLLON;
    if (!wait_rcc_cr(RCC_CR_PLLRDY, 0u, PLL_TIMEOUT_MS)) {
        fall_back_to_hsi(out);
        return;
    }
    /* Regulator scale 1 (the reset value on the F405, set anyway: a boot
     * loader may have lowered it).  The read back is the delay RM0090 asks
     * for after a peripheral clock is enabled. */
    RCC_APB1ENR |= RCC_APB1ENR_PWREN;
    (void)RCC_APB1ENR;
    PWR_CR |= PWR_CR_VOS;

    RCC_CR |= RCC_CR_HSEON;
    const bool crystal = wait_rcc_cr(RCC_CR_HSERDY, RCC_CR_HSERDY, HSE_TIMEOUT_MS);
    if (!crystal)
        RCC_CR &= ~RCC_CR_HSEON;
    const uint32_t m = (crystal ? STM32_HSE_HZ : STM32_HSI_HZ) / STM32_PLL_IN_HZ;
    RCC_PLLCFGR = (RCC_PLLCFGR & ~RCC_PLLCFGR_FIELDS) | RCC_PLLCFGR_M(m) | RCC_PLLCFGR_N(STM32_PLL_N) |
                  RCC_PLLCFGR_P(STM32_PLL_P) | RCC_PLLCFGR_Q(STM32_PLL_Q) |
                  (crystal ? RCC_PLLCFGR_SRC_HSE : 0u);
    RCC_CR |= RCC_CR_PLLON;
    if (!wait_rcc_cr(RCC_CR_PLLRDY, RCC_CR_PLLRDY, PLL_TIMEOUT_MS)) {
        fall_back_to_hsi(out);
        return;
    }

    /* Flash first: the caches may be reset only while disabled; the new wait
     * states count only once FLASH_ACR reads them back. */
    const uint32_t ws = STM32_FLASH_WS(STM32_SYSCLK_HZ);
    FLASH_ACR &= ~(FLASH_ACR_ICEN | FLASH_ACR_DCEN);
    FLASH_ACR |= FLASH_ACR_ICRST | FLASH_ACR_DCRST;
    FLASH_ACR &= ~(FLASH_ACR_ICRST | FLASH_ACR_DCRST);
    FLASH_ACR = (FLASH_ACR & ~FLASH_ACR_LATENCY_MASK) | ws | FLASH_ACR_PRFTEN | FLASH_ACR_ICEN |
                FLASH_ACR_DCEN;
    if ((FLASH_ACR & FLASH_ACR_LATENCY_MASK) != ws) {
        fall_back_to_hsi(out);
        return;
    }
    RCC_CFGR = (RCC_CFGR & ~RCC_CFGR_PRESCALERS) | RCC_CFGR_HPRE_DIV1 | RCC_CFGR_PPRE1_DIV4 |
               RCC_CFGR_PPRE2_DIV2;
    if (!switch_sysclk(RCC_CFGR_SW_PLL)) {
        fall_back_to_hsi(out);
        return;
    }
    report(out, crystal ? STM32_CLOCK_HSE_PLL : STM32_CLOCK_HSI_PLL);
}

const char *stm32_clock_describe(stm32_clock_source_t s)
{
    switch (s) {
    case STM32_CLOCK_HSE_PLL:
        return "HSE 8 MHz crystal + PLL: SYSCLK 168 MHz, APB1 42 MHz, APB2 84 MHz, flash 5 WS";
    case STM32_CLOCK_HSI_PLL:
        return "no HSE crystal (100 ms timeout), HSI 16 MHz + PLL: SYSCLK 168 MHz, APB1 42 MHz, "
               "APB2 84 MHz, flash 5 WS";
    case STM32_CLOCK_HSI:
        return "PLL not running, HSI only: SYSCLK 16 MHz";
    case STM32_CLOCK_NO_RCC:
        break;
    }
    return "RCC does not respond (emulator): nominal 168 MHz assumed";
}
