/*
 * g4_clock.c — clock tree to 170 MHz (see g4_clock.h).
 */
#include "g4_clock.h"

#include "g4_reg.h"

const char *g4_clock_status_str(g4_clock_status_t s)
{
    switch (s) {
    case G4_CLOCK_OK: return "ok";
    case G4_CLOCK_ERR_NULL: return "NULL pointer";
    case G4_CLOCK_ERR_HSE_FREQ: return "HSE frequency not a multiple of 4 MHz in 4..48 MHz";
    case G4_CLOCK_ERR_HSE_TIMEOUT: return "HSE did not start (RCC_CR.HSERDY)";
    case G4_CLOCK_ERR_LATENCY: return "FLASH_ACR.LATENCY did not read back 4 wait states";
    case G4_CLOCK_ERR_PLL_BUSY: return "PLL already running";
    case G4_CLOCK_ERR_PLL_TIMEOUT: return "PLL did not lock (RCC_CR.PLLRDY)";
    case G4_CLOCK_ERR_SWITCH_TIMEOUT: return "SYSCLK did not switch to the PLL (RCC_CFGR.SWS)";
    }
    return "unknown";
}

static int wait_bits(const volatile uint32_t *reg, uint32_t mask, uint32_t want)
{
    for (uint32_t i = 0U; i < G4_WAIT_READS; ++i) {
        if ((G4_RD(*reg) & mask) == want) {
            return 0;
        }
    }
    return -1;
}

g4_clock_status_t g4_clock_init(rcc_regs_t *rcc, pwr_regs_t *pwr, flash_regs_t *flash,
                                const g4_clock_config_t *cfg)
{
    if (rcc == 0 || pwr == 0 || flash == 0 || cfg == 0) {
        return G4_CLOCK_ERR_NULL;
    }
    const uint32_t src_hz = (cfg->hse_hz != 0U) ? cfg->hse_hz : G4_HSI16_HZ;
    if (cfg->hse_hz != 0U &&
        (cfg->hse_hz % 4000000U != 0U || cfg->hse_hz < 4000000U || cfg->hse_hz > 48000000U)) {
        return G4_CLOCK_ERR_HSE_FREQ;
    }
    if ((G4_RD(rcc->CR) & (RCC_CR_PLLON | RCC_CR_PLLRDY)) != 0U) {
        return G4_CLOCK_ERR_PLL_BUSY;
    }
    /* 1. power interface clock; the crystal */
    G4_SET(rcc->APB1ENR1, RCC_APB1ENR1_PWREN);
    if (cfg->hse_hz != 0U) {
        G4_SET(rcc->CR, RCC_CR_HSEON);
        if (wait_bits(&rcc->CR, RCC_CR_HSERDY, RCC_CR_HSERDY) != 0) {
            return G4_CLOCK_ERR_HSE_TIMEOUT;
        }
    }
    /* 2. HCLK = SYSCLK / 2 across the switch */
    G4_WR(rcc->CFGR, (G4_RD(rcc->CFGR) & ~RCC_CFGR_HPRE_MASK) | RCC_CFGR_HPRE_DIV2);
    /* 3. range 1 boost */
    G4_CLR(pwr->CR5, PWR_CR5_R1MODE);
    /* 4. wait states before the frequency goes up */
    G4_WR(flash->ACR, (G4_RD(flash->ACR) & ~FLASH_ACR_LATENCY_MASK) | FLASH_ACR_LATENCY(4U) |
                          FLASH_ACR_PRFTEN | FLASH_ACR_ICEN | FLASH_ACR_DCEN);
    if (wait_bits(&flash->ACR, FLASH_ACR_LATENCY_MASK, FLASH_ACR_LATENCY(4U)) != 0) {
        return G4_CLOCK_ERR_LATENCY;
    }
    /* 5. PLL: src / M = 4 MHz, × 85 = 340 MHz VCO, / 2 = 170 MHz on R */
    const uint32_t m = src_hz / 4000000U;
    const uint32_t pllsrc = (cfg->hse_hz != 0U) ? RCC_PLLCFGR_SRC_HSE : RCC_PLLCFGR_SRC_HSI16;
    G4_WR(rcc->PLLCFGR,
          pllsrc | RCC_PLLCFGR_M(m) | RCC_PLLCFGR_N(85U) | RCC_PLLCFGR_R_DIV2 | RCC_PLLCFGR_REN);
    G4_SET(rcc->CR, RCC_CR_PLLON);
    if (wait_bits(&rcc->CR, RCC_CR_PLLRDY, RCC_CR_PLLRDY) != 0) {
        return G4_CLOCK_ERR_PLL_TIMEOUT;
    }
    /* 6. switch, then ≥ 1 µs at HCLK 85 MHz */
    G4_WR(rcc->CFGR, (G4_RD(rcc->CFGR) & ~RCC_CFGR_SW_MASK) | RCC_CFGR_SW_PLL);
    for (uint32_t i = 0U; i < G4_WAIT_READS; ++i) {
        if (RCC_CFGR_SWS(G4_RD(rcc->CFGR)) == RCC_CFGR_SW_PLL) {
            break;
        }
        if (i + 1U == G4_WAIT_READS) {
            return G4_CLOCK_ERR_SWITCH_TIMEOUT;
        }
    }
    for (uint32_t i = 0U; i < G4_CLOCK_SETTLE_READS; ++i) {
        (void)G4_RD(rcc->CFGR);
    }
    /* 7. full speed on AHB and both APBs; FDCAN from PCLK1 */
    G4_WR(rcc->CFGR, G4_RD(rcc->CFGR) & ~(RCC_CFGR_HPRE_MASK | RCC_CFGR_PPRE_MASK));
    G4_WR(rcc->CCIPR, (G4_RD(rcc->CCIPR) & ~RCC_CCIPR_FDCANSEL_MASK) | RCC_CCIPR_FDCANSEL_PCLK1);
    return G4_CLOCK_OK;
}
