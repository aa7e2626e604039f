/* Tests of the STM32F405 clock set-up (firmware/targets/stm32f405/clock.c)
 * against a model of the chip's RCC, flash interface, PWR and SysTick: the
 * register code is compiled here with every register access routed to the
 * model, which reacts as RM0090 describes (an oscillator becomes ready some
 * time after it is switched on if the board has it, SWS follows SW once the
 * chosen clock is ready, a running PLL cannot be stopped while it clocks the
 * core) and checks, at every access, the rules the silicon would punish:
 * never run the core faster than the flash wait states, the regulator and
 * the bus limits allow, never reconfigure the PLL while it runs.
 *
 * QEMU cannot test these paths: its netduinoplus2 leaves the RCC
 * unimplemented (the one case it shows is the silent RCC, last test). */
#include "armsil_test.h"

#include <stdbool.h>
#include <stdint.h>
#include <stdio.h>
#include <string.h>

/* clock.c is linked in built for the host with CM_MMIO_HOST_MODEL (the
 * Makefile's rule in firmware/targets/target.mk): its register accesses
 * call cm_mmio_model() below. */
#define CM_MMIO_HOST_MODEL
#include "../../firmware/targets/stm32f405/clock.h"
#include "../../firmware/targets/stm32f405/stm32f405_regs.h"

/* ---- the model --------------------------------------------------------------- */

typedef struct {
    /* what the board and chip have */
    bool rcc_present;     /* false: reads 0, ignores writes (QEMU) */
    bool crystal;         /* an 8 MHz crystal on OSC_IN/OSC_OUT */
    bool pll_locks;
    bool flash_takes_ws;  /* FLASH_ACR.LATENCY holds what is written */
    bool switch_works;    /* SWS follows SW */
    /* the registers */
    uint32_t cr, pllcfgr, cfgr, ahb1enr, apb1enr, apb2enr, pwr_cr, flash_acr;
    uint32_t syst_csr, syst_rvr, syst_cvr;
    /* what the model saw */
    uint32_t ms;             /* SysTick periods that passed (one per COUNTFLAG poll) */
    uint32_t pllcfgr_seen;   /* PLLCFGR at the previous access */
    uint32_t max_hz;         /* fastest core clock ever run */
    char violation[160];     /* the first rule broken, "" if none */
    uintptr_t unknown_addr;  /* an access outside the model, 0 if none */
} chip_t;

static chip_t g;
static volatile uint32_t g_dummy;

#define RESET_CR 0x00000083u /* HSITRIM 16, HSIRDY, HSION */
#define RESET_PLLCFGR 0x24003010u

static void chip_reset(void)
{
    memset(&g, 0, sizeof g);
    g.rcc_present = g.crystal = g.pll_locks = g.flash_takes_ws = g.switch_works = true;
    g.cr = RESET_CR;
    g.pllcfgr = g.pllcfgr_seen = RESET_PLLCFGR;
    g.pwr_cr = PWR_CR_VOS;
}

static void violate(const char *what)
{
    if (g.violation[0] == '\0')
        snprintf(g.violation, sizeof g.violation, "%s (CR %08x PLLCFGR %08x CFGR %08x ACR %08x)", what, g.cr,
                 g.pllcfgr, g.cfgr, g.flash_acr);
}

/* RM0090 7.3.2: f(VCO clock) = f(PLL clock input) x (PLLN / PLLM), f(PLL general
 * clock output) = f(VCO clock) / PLLP; PLLP field 0..3 means 2, 4, 6, 8. */
static uint32_t pll_in_hz(uint32_t pllcfgr)
{
    const uint32_t src = (pllcfgr & (1u << 22)) ? STM32_HSE_HZ : STM32_HSI_HZ;
    const uint32_t m = pllcfgr & 0x3Fu;
    return m ? src / m : 0u;
}
static uint64_t vco_hz(uint32_t pllcfgr) { return (uint64_t)pll_in_hz(pllcfgr) * ((pllcfgr >> 6) & 0x1FFu); }
static uint32_t pll_p(uint32_t pllcfgr) { return 2u * (((pllcfgr >> 16) & 3u) + 1u); }
static uint32_t pll_q(uint32_t pllcfgr) { return (pllcfgr >> 24) & 0xFu; }
static uint32_t pll_out_hz(uint32_t pllcfgr) { return (uint32_t)(vco_hz(pllcfgr) / pll_p(pllcfgr)); }

/* APB prescaler field (3 bits): 0xx = 1, 100 = 2, 101 = 4, 110 = 8, 111 = 16. */
static uint32_t apb_div(uint32_t field) { return field < 4u ? 1u : 2u << (field - 4u); }

static uint32_t core_hz(void)
{
    switch ((g.cfgr >> 2) & 3u) {
    case 0: return STM32_HSI_HZ;
    case 1: return STM32_HSE_HZ;
    default: return pll_out_hz(g.pllcfgr);
    }
}

/* The hardware between two accesses. */
static void chip_step(void)
{
    if (!g.rcc_present) {
        g.cr = g.pllcfgr = g.cfgr = g.ahb1enr = g.apb1enr = g.apb2enr = g.flash_acr = 0;
        return;
    }
    if (g.pllcfgr != g.pllcfgr_seen && (g.cr & (RCC_CR_PLLON | RCC_CR_PLLRDY)))
        violate("PLLCFGR written while the PLL runs");
    g.pllcfgr_seen = g.pllcfgr;
    const uint32_t sws = (g.cfgr >> 2) & 3u;
    if (sws == RCC_CFGR_SW_PLL)
        g.cr |= RCC_CR_PLLON; /* the clock of the core cannot be stopped */
    if (sws == RCC_CFGR_SW_HSI)
        g.cr |= RCC_CR_HSION;
    g.cr = (g.cr & ~RCC_CR_HSIRDY) | ((g.cr & RCC_CR_HSION) ? RCC_CR_HSIRDY : 0u);
    g.cr = (g.cr & ~RCC_CR_HSERDY) | ((g.cr & RCC_CR_HSEON) && g.crystal ? RCC_CR_HSERDY : 0u);
    const bool pll_src_ready = (g.pllcfgr & (1u << 22)) ? (g.cr & RCC_CR_HSERDY) : (g.cr & RCC_CR_HSIRDY);
    g.cr = (g.cr & ~RCC_CR_PLLRDY) | ((g.cr & RCC_CR_PLLON) && g.pll_locks && pll_src_ready ? RCC_CR_PLLRDY : 0u);
    if (!g.flash_takes_ws)
        g.flash_acr &= ~FLASH_ACR_LATENCY_MASK;
    const uint32_t sw = g.cfgr & 3u;
    const bool ready = (sw == 0u && (g.cr & RCC_CR_HSIRDY)) || (sw == 1u && (g.cr & RCC_CR_HSERDY)) ||
                       (sw == 2u && (g.cr & RCC_CR_PLLRDY));
    if (g.switch_works && ready)
        g.cfgr = (g.cfgr & ~RCC_CFGR_SWS_MASK) | (sw << 2);

    /* the rules, for the clock the core now runs on (datasheet DS8626) */
    const uint32_t hz = core_hz();
    if (hz > g.max_hz)
        g.max_hz = hz;
    if (hz > 168000000u)
        violate("core clock above 168 MHz");
    if ((g.flash_acr & FLASH_ACR_LATENCY_MASK) < (hz - 1u) / 30000000u)
        violate("too few flash wait states for the core clock");
    if (hz > 144000000u && !(g.pwr_cr & PWR_CR_VOS))
        violate("above 144 MHz with the regulator in scale 2");
    if (hz / apb_div((g.cfgr >> 10) & 7u) > 42000000u)
        violate("APB1 above 42 MHz");
    if (hz / apb_div((g.cfgr >> 13) & 7u) > 84000000u)
        violate("APB2 above 84 MHz");
    if (((g.cfgr >> 2) & 3u) == 2u &&
        (pll_in_hz(g.pllcfgr) < 1000000u || pll_in_hz(g.pllcfgr) > 2000000u ||
         vco_hz(g.pllcfgr) < 100000000u || vco_hz(g.pllcfgr) > 432000000u))
        violate("PLL input or VCO out of range");
}

volatile uint32_t *cm_mmio_model(uintptr_t addr)
{
    chip_step();
    switch (addr) {
    case RCC_BASE + 0x00u: return &g.cr;
    case RCC_BASE + 0x04u: return &g.pllcfgr;
    case RCC_BASE + 0x08u: return &g.cfgr;
    case RCC_BASE + 0x30u: return &g.ahb1enr;
    case RCC_BASE + 0x40u: return &g.apb1enr;
    case RCC_BASE + 0x44u: return &g.apb2enr;
    case 0x40007000u: return &g.pwr_cr;
    case 0x40023C00u: return &g.flash_acr;
    case 0xE000E010u:
        /* each poll of a running SysTick finds one more period passed */
        if (g.syst_csr & SYST_CSR_ENABLE) {
            g.syst_csr |= SYST_CSR_COUNTFLAG;
            g.ms++;
        }
        return &g.syst_csr;
    case 0xE000E014u: return &g.syst_rvr;
    case 0xE000E018u: return &g.syst_cvr;
    default:
        g.unknown_addr = addr;
        return &g_dummy;
    }
}

static stm32_clocks_t run_init(void)
{
    stm32_clocks_t c;
    memset(&c, 0xA5, sizeof c);
    stm32_clock_init(&c);
    chip_step();
    assert_int_equal(g.unknown_addr, 0);
    if (g.violation[0] != '\0')
        fail_msg("the clock set-up broke a rule of the chip: %s", g.violation);
    /* the time base of the waits is left stopped; board_init restarts SysTick */
    assert_int_equal(g.syst_csr & SYST_CSR_ENABLE, 0);
    /* nothing waits forever: at most about 110 ms (clock.h), the slowest
     * path being a missing crystal */
    assert_true(g.ms <= 112u);
    return c;
}

static void assert_core_runs_pll_at_168_mhz(const stm32_clocks_t *c)
{
    assert_int_equal((g.cfgr >> 2) & 3u, RCC_CFGR_SW_PLL);
    assert_int_equal(core_hz(), 168000000u);
    assert_int_equal(c->hclk_hz, 168000000u);
    assert_int_equal(c->pclk1_hz, 42000000u);
    assert_int_equal(c->pclk2_hz, 84000000u);
    assert_int_equal(c->flash_wait_states, 5u);
}

/* ---- tests ------------------------------------------------------------------------ */

static void test_board_with_crystal_runs_168_mhz_from_hse_and_pll(void **state)
{
    (void)state;
    chip_reset();
    const stm32_clocks_t c = run_init();
    assert_int_equal(c.source, STM32_CLOCK_HSE_PLL);
    assert_core_runs_pll_at_168_mhz(&c);
    assert_true(g.pllcfgr & (1u << 22)); /* PLL from HSE */
    assert_int_equal(pll_in_hz(g.pllcfgr), 2000000u);
    assert_int_equal(vco_hz(g.pllcfgr) / pll_q(g.pllcfgr), 48000000u); /* USB */
    assert_int_equal(g.pllcfgr & ~RCC_PLLCFGR_FIELDS, RESET_PLLCFGR & ~RCC_PLLCFGR_FIELDS);
    assert_int_equal(g.flash_acr & (FLASH_ACR_PRFTEN | FLASH_ACR_ICEN | FLASH_ACR_DCEN),
                     FLASH_ACR_PRFTEN | FLASH_ACR_ICEN | FLASH_ACR_DCEN);
    assert_int_equal(g.flash_acr & (FLASH_ACR_ICRST | FLASH_ACR_DCRST), 0);
    assert_true(g.pwr_cr & PWR_CR_VOS);
    assert_true(g.apb1enr & RCC_APB1ENR_PWREN);
    assert_true(g.cr & RCC_CR_HSEON);
}

static void test_board_without_crystal_runs_168_mhz_from_hsi_after_100_ms(void **state)
{
    (void)state;
    chip_reset();
    g.crystal = false;
    const stm32_clocks_t c = run_init();
    assert_int_equal(c.source, STM32_CLOCK_HSI_PLL);
    assert_core_runs_pll_at_168_mhz(&c);
    assert_false(g.pllcfgr & (1u << 22)); /* PLL from HSI */
    assert_int_equal(pll_in_hz(g.pllcfgr), 2000000u);
    assert_false(g.cr & RCC_CR_HSEON);     /* the oscillator that never started is off */
    assert_in_range(g.ms, 100u, 110u);
}

static void assert_core_on_hsi_at_16_mhz(const stm32_clocks_t *c)
{
    assert_int_equal(c->source, STM32_CLOCK_HSI);
    assert_int_equal(c->hclk_hz, STM32_HSI_HZ);
    assert_int_equal(c->pclk1_hz, STM32_HSI_HZ);
    assert_int_equal(c->pclk2_hz, STM32_HSI_HZ);
    assert_int_equal((g.cfgr >> 2) & 3u, RCC_CFGR_SW_HSI);
    assert_int_equal(g.cfgr & RCC_CFGR_PRESCALERS, 0);
    assert_false(g.cr & (RCC_CR_PLLON | RCC_CR_HSEON));
}

static void test_pll_that_does_not_lock_leaves_the_core_on_hsi_at_16_mhz(void **state)
{
    (void)state;
    chip_reset();
    g.pll_locks = false;
    const stm32_clocks_t c = run_init();
    assert_core_on_hsi_at_16_mhz(&c);
    assert_int_equal(g.max_hz, STM32_HSI_HZ);
}

static void test_flash_without_its_wait_states_is_never_clocked_at_168_mhz(void **state)
{
    (void)state;
    chip_reset();
    g.flash_takes_ws = false;
    const stm32_clocks_t c = run_init();
    assert_core_on_hsi_at_16_mhz(&c);
    assert_int_equal(c.flash_wait_states, 0);
    assert_int_equal(g.max_hz, STM32_HSI_HZ);
}

static void test_clock_switch_that_never_happens_falls_back_to_hsi(void **state)
{
    (void)state;
    chip_reset();
    g.switch_works = false;
    const stm32_clocks_t c = run_init();
    assert_core_on_hsi_at_16_mhz(&c);
}

static void test_handover_from_a_boot_loader_on_its_pll_reconfigures_safely(void **state)
{
    (void)state;
    chip_reset();
    /* a boot loader left: PLL from HSI / 16 x 192 / 4 = 48 MHz running the
     * core, APB1 / 2, one wait state, HSE off */
    g.pllcfgr = g.pllcfgr_seen = (RESET_PLLCFGR & ~RCC_PLLCFGR_FIELDS) | 16u | (192u << 6) | (1u << 16) | (4u << 24);
    g.cr |= RCC_CR_PLLON | RCC_CR_PLLRDY;
    g.cfgr = RCC_CFGR_SW_PLL | (RCC_CFGR_SW_PLL << 2) | (4u << 10);
    g.flash_acr = 1u;
    const stm32_clocks_t c = run_init();
    assert_int_equal(c.source, STM32_CLOCK_HSE_PLL);
    assert_core_runs_pll_at_168_mhz(&c);
}

static void test_silent_rcc_of_an_emulator_is_left_alone_and_168_mhz_assumed(void **state)
{
    (void)state;
    chip_reset();
    g.rcc_present = false;
    const stm32_clocks_t c = run_init();
    assert_int_equal(c.source, STM32_CLOCK_NO_RCC);
    assert_int_equal(c.hclk_hz, 168000000u);
    assert_int_equal(c.pclk2_hz, 84000000u);
    assert_in_range(g.ms, 1u, 4u); /* gave up after the few ms of the HSI wait */
    assert_true(strstr(stm32_clock_describe(c.source), "RCC does not respond") != NULL);
}

static void test_every_source_has_its_own_description(void **state)
{
    (void)state;
    const stm32_clock_source_t all[] = {STM32_CLOCK_HSE_PLL, STM32_CLOCK_HSI_PLL, STM32_CLOCK_HSI,
                                        STM32_CLOCK_NO_RCC};
    for (size_t i = 0; i < 4; i++) {
        const char *d = stm32_clock_describe(all[i]);
        assert_true(strlen(d) > 10 && strchr(d, '\n') == NULL && strchr(d, 0xA5) == NULL);
        for (size_t j = 0; j < i; j++)
            assert_string_not_equal(d, stm32_clock_describe(all[j]));
    }
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_board_with_crystal_runs_168_mhz_from_hse_and_pll),
        cmocka_unit_test(test_board_without_crystal_runs_168_mhz_from_hsi_after_100_ms),
        cmocka_unit_test(test_pll_that_does_not_lock_leaves_the_core_on_hsi_at_16_mhz),
        cmocka_unit_test(test_flash_without_its_wait_states_is_never_clocked_at_168_mhz),
        cmocka_unit_test(test_clock_switch_that_never_happens_falls_back_to_hsi),
        cmocka_unit_test(test_handover_from_a_boot_loader_on_its_pll_reconfigures_safely),
        cmocka_unit_test(test_silent_rcc_of_an_emulator_is_left_alone_and_168_mhz_assumed),
        cmocka_unit_test(test_every_source_has_its_own_description),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
