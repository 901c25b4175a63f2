/*
 * test_g4_clock.c — the clock tree against a model of RCC, PWR and FLASH_ACR: HSERDY, PLLRDY
 * and SWS follow their control bits after a few reads; the model records a violation when
 * SYSCLK switches to the 170 MHz PLL with fewer than 4 wait states, outside boost mode or with
 * HCLK undivided, and when HCLK goes back to /1 less than ~1 µs (64 reads) after the switch.
 */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <string.h>

#include <cmocka.h>

#include "g4_clock.h"
#include "g4_model.h"

#define ROFF(f) ((uint32_t)offsetof(rcc_regs_t, f))

typedef struct {
    rcc_regs_t rcc;
    pwr_regs_t pwr;
    flash_regs_t flash;
    g4_periph_t pr, pp, pf;
    int hse_dead;
    int hse_wait, pll_wait, sw_wait;
    int on_pll;
    unsigned long reads_at_switch;
    char violation[160];
} mclk_t;
static mclk_t C;

static void violation(const char *what)
{
    if (C.violation[0] == '\0') {
        strncpy(C.violation, what, sizeof C.violation - 1);
    }
}

static void rcc_write(g4_periph_t *p, uint32_t off, uint32_t old, uint32_t *val)
{
    mclk_t *m = p->ctx;
    (void)old;
    if (off == ROFF(CR)) {
        if ((*val & RCC_CR_HSEON) && !(old & RCC_CR_HSEON)) {
            m->hse_wait = 5;
        }
        if ((*val & RCC_CR_PLLON) && !(old & RCC_CR_PLLON)) {
            m->pll_wait = 5;
        }
        *val = (*val & ~(RCC_CR_HSERDY | RCC_CR_PLLRDY)) | (old & (RCC_CR_HSERDY | RCC_CR_PLLRDY));
    } else if (off == ROFF(CFGR)) {
        if ((*val & RCC_CFGR_SW_MASK) == RCC_CFGR_SW_PLL &&
            (old & RCC_CFGR_SW_MASK) != RCC_CFGR_SW_PLL) {
            if ((m->flash.ACR & FLASH_ACR_LATENCY_MASK) < 4U)
                violation("switched to 170 MHz with fewer than 4 flash wait states");
            if (m->pwr.CR5 & PWR_CR5_R1MODE)
                violation("switched to 170 MHz outside range 1 boost (R1MODE = 1)");
            if ((*val & RCC_CFGR_HPRE_MASK) != RCC_CFGR_HPRE_DIV2)
                violation("switched to the PLL without HCLK divided by 2");
            if (!(m->rcc.CR & RCC_CR_PLLRDY))
                violation("switched to the PLL before PLLRDY");
            m->sw_wait = 2;
            m->reads_at_switch = g4_model_reads;
        }
        if (m->on_pll && (*val & RCC_CFGR_HPRE_MASK) == 0 && (old & RCC_CFGR_HPRE_MASK) != 0 &&
            g4_model_reads - m->reads_at_switch < G4_CLOCK_SETTLE_READS)
            violation("HCLK /1 less than 1 us after the switch");
        *val = (*val & ~(3U << 2)) | (old & (3U << 2)); /* SWS read-only */
    } else if (off == ROFF(PLLCFGR)) {
        if (m->rcc.CR & RCC_CR_PLLON)
            violation("PLLCFGR written while the PLL runs");
    }
}

static void rcc_read(g4_periph_t *p, uint32_t off, volatile uint32_t *reg, uint32_t *val)
{
    mclk_t *m = p->ctx;
    if (off == ROFF(CR)) {
        if (m->hse_wait > 0 && --m->hse_wait == 0 && !m->hse_dead)
            *reg |= RCC_CR_HSERDY;
        if (m->pll_wait > 0 && --m->pll_wait == 0)
            *reg |= RCC_CR_PLLRDY;
        *val = *reg;
    } else if (off == ROFF(CFGR)) {
        if (m->sw_wait > 0 && --m->sw_wait == 0) {
            *reg |= RCC_CFGR_SW_PLL << 2;
            m->on_pll = 1;
        }
        *val = *reg;
    }
}

static int setup(void **state)
{
    (void)state;
    g4_model_reset();
    memset(&C, 0, sizeof C);
    C.rcc.CR = RCC_CR_HSION | RCC_CR_HSIRDY;
    C.rcc.CFGR = 0x5; /* HSI16 selected and shown */
    C.pwr.CR5 = PWR_CR5_R1MODE;
    C.flash.ACR = 0x600; /* reset: 0 WS, ICEN, DCEN */
    C.pr = (g4_periph_t){"RCC", &C.rcc, sizeof C.rcc, rcc_write, rcc_read, &C};
    C.pp = (g4_periph_t){"PWR", &C.pwr, sizeof C.pwr, NULL, NULL, &C};
    C.pf = (g4_periph_t){"FLASH", &C.flash, sizeof C.flash, NULL, NULL, &C};
    g4_model_add(&C.pr);
    g4_model_add(&C.pp);
    g4_model_add(&C.pf);
    return 0;
}

static void test_170mhz_from_hse(void **state)
{
    (void)state;
    const g4_clock_config_t cfg = {.hse_hz = 24000000U};
    assert_int_equal(g4_clock_init(&C.rcc, &C.pwr, &C.flash, &cfg), G4_CLOCK_OK);
    if (C.violation[0] != '\0') {
        g4_log_dump(0, g4_log_n);
        fail_msg("clock model: %s", C.violation);
    }
    /* 24 MHz / 6 × 85 / 2 = 170 MHz */
    assert_int_equal(C.rcc.PLLCFGR,
                     RCC_PLLCFGR_SRC_HSE | RCC_PLLCFGR_M(6) | RCC_PLLCFGR_N(85) | RCC_PLLCFGR_REN);
    assert_int_equal(C.flash.ACR & FLASH_ACR_LATENCY_MASK, 4);
    assert_int_equal(C.pwr.CR5 & PWR_CR5_R1MODE, 0);
    assert_int_equal(RCC_CFGR_SWS(C.rcc.CFGR), 3);
    assert_int_equal(C.rcc.CFGR & (RCC_CFGR_HPRE_MASK | RCC_CFGR_PPRE_MASK), 0);
    assert_int_equal(C.rcc.CCIPR & RCC_CCIPR_FDCANSEL_MASK, RCC_CCIPR_FDCANSEL_PCLK1);
    assert_true(C.on_pll);
}

static void test_hsi16_and_refusals(void **state)
{
    (void)state;
    const g4_clock_config_t hsi = {.hse_hz = 0};
    assert_int_equal(g4_clock_init(&C.rcc, &C.pwr, &C.flash, &hsi), G4_CLOCK_OK);
    assert_int_equal(C.violation[0], '\0');
    assert_int_equal(C.rcc.PLLCFGR & 0xF3, RCC_PLLCFGR_SRC_HSI16 | RCC_PLLCFGR_M(4));
    /* no crystal: stops before touching the clock source, names the flag */
    setup(NULL);
    C.hse_dead = 1;
    const g4_clock_config_t hse = {.hse_hz = 8000000U};
    assert_int_equal(g4_clock_init(&C.rcc, &C.pwr, &C.flash, &hse), G4_CLOCK_ERR_HSE_TIMEOUT);
    assert_int_equal(g4_log_find("RCC", ROFF(CFGR), 0, 0, 0), -1);
    assert_string_equal(g4_clock_status_str(G4_CLOCK_ERR_HSE_TIMEOUT),
                        "HSE did not start (RCC_CR.HSERDY)");
    setup(NULL);
    const g4_clock_config_t odd = {.hse_hz = 25000000U};
    assert_int_equal(g4_clock_init(&C.rcc, &C.pwr, &C.flash, &odd), G4_CLOCK_ERR_HSE_FREQ);
    assert_int_equal(g4_log_n, 0);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test_setup(test_170mhz_from_hse, setup),
        cmocka_unit_test_setup(test_hsi16_and_refusals, setup),
    };
    return cmocka_run_group_tests_name("g4_clock", tests, NULL, NULL);
}
