/*
 * g4_clock.h — the STM32G474's clock tree to 170 MHz (RM0440 chapter 7 "Reset and clock control",
 * 6.1.5 "Dynamic voltage scaling management", 5.3.3 "Read access latency"). No vendor HAL.
 *
 *   HSE (crystal, hse_hz) or HSI16 ─► /M ─► 4 MHz ─► ×N = 85 ─► VCO 340 MHz ─► /R = 2 ─► SYSCLK
 *   170 MHz = HCLK = PCLK1 = PCLK2 (AHB, APB1, APB2 prescalers 1); FDCAN kernel = PCLK1.
 *
 * 170 MHz needs range 1 boost mode (PWR_CR5.R1MODE = 0) and 4 flash wait states (RM0440 table
 * 9: 136 < HCLK ≤ 170 MHz in boost mode → 4 WS), and the reference manual's order when going
 * above 80 MHz: HCLK divided by 2 first, boost on, wait states, switch, ≥ 1 µs, then HCLK /1.
 */
#ifndef SCARA_G4_CLOCK_H
#define SCARA_G4_CLOCK_H

#include <stdint.h>

#include "g4_flash.h"

/* RCC registers (RM0440 7.4.29 register map), up to CCIPR2 */
typedef struct {
    volatile uint32_t CR;        /* 0x00 */
    volatile uint32_t ICSCR;     /* 0x04 */
    volatile uint32_t CFGR;      /* 0x08 */
    volatile uint32_t PLLCFGR;   /* 0x0C */
    uint32_t reserved0[2];       /* 0x10 */
    volatile uint32_t CIER;      /* 0x18 */
    volatile uint32_t CIFR;      /* 0x1C */
    volatile uint32_t CICR;      /* 0x20 */
    uint32_t reserved1;          /* 0x24 */
    volatile uint32_t AHB1RSTR;  /* 0x28 */
    volatile uint32_t AHB2RSTR;  /* 0x2C */
    volatile uint32_t AHB3RSTR;  /* 0x30 */
    uint32_t reserved2;          /* 0x34 */
    volatile uint32_t APB1RSTR1; /* 0x38 */
    volatile uint32_t APB1RSTR2; /* 0x3C */
    volatile uint32_t APB2RSTR;  /* 0x40 */
    uint32_t reserved3;          /* 0x44 */
    volatile uint32_t AHB1ENR;   /* 0x48 */
    volatile uint32_t AHB2ENR;   /* 0x4C */
    volatile uint32_t AHB3ENR;   /* 0x50 */
    uint32_t reserved4;          /* 0x54 */
    volatile uint32_t APB1ENR1;  /* 0x58 */
    volatile uint32_t APB1ENR2;  /* 0x5C */
    volatile uint32_t APB2ENR;   /* 0x60 */
    uint32_t reserved5[9];       /* 0x64 */
    volatile uint32_t CCIPR;     /* 0x88 */
    uint32_t reserved6;          /* 0x8C */
    volatile uint32_t BDCR;      /* 0x90 */
    volatile uint32_t CSR;       /* 0x94 LSION 0, LSIRDY 1, reset flags 31:25 */
    volatile uint32_t CRRCR;     /* 0x98 */
    volatile uint32_t CCIPR2;    /* 0x9C */
} rcc_regs_t;

/* PWR registers (RM0440 6.4.22), up to CR5 */
typedef struct {
    volatile uint32_t CR1;  /* 0x00 */
    volatile uint32_t CR2;  /* 0x04 */
    volatile uint32_t CR3;  /* 0x08 */
    volatile uint32_t CR4;  /* 0x0C */
    volatile uint32_t SR1;  /* 0x10 */
    volatile uint32_t SR2;  /* 0x14 */
    volatile uint32_t SCR;  /* 0x18 */
    uint32_t reserved0[25]; /* 0x1C */
    volatile uint32_t CR5;  /* 0x80 R1MODE bit 8: 1 = range 1 normal, 0 = boost */
} pwr_regs_t;

#define RCC_BASE 0x40021000U
#define PWR_BASE 0x40007000U

#define RCC_CR_HSION (1U << 8)
#define RCC_CR_HSIRDY (1U << 10)
#define RCC_CR_HSEON (1U << 16)
#define RCC_CR_HSERDY (1U << 17)
#define RCC_CR_PLLON (1U << 24)
#define RCC_CR_PLLRDY (1U << 25)
#define RCC_CFGR_SW_MASK 0x3U
#define RCC_CFGR_SW_PLL 0x3U
#define RCC_CFGR_SWS(c) (((c) >> 2) & 0x3U)
#define RCC_CFGR_HPRE_MASK (0xFU << 4)
#define RCC_CFGR_HPRE_DIV2 (0x8U << 4)
#define RCC_CFGR_PPRE_MASK (0x3FU << 8) /* PPRE1 10:8, PPRE2 13:11 */
#define RCC_PLLCFGR_SRC_HSI16 0x2U
#define RCC_PLLCFGR_SRC_HSE 0x3U
#define RCC_PLLCFGR_M(m) (((uint32_t)(m)-1U) << 4)
#define RCC_PLLCFGR_N(n) ((uint32_t)(n) << 8)
#define RCC_PLLCFGR_REN (1U << 24)
#define RCC_PLLCFGR_R_DIV2 (0U << 25)
#define RCC_APB1ENR1_TIM2EN (1U << 0)
#define RCC_APB1ENR1_FDCANEN (1U << 25)
#define RCC_APB1ENR1_PWREN (1U << 28)
#define RCC_AHB2ENR_GPIOAEN (1U << 0)
#define RCC_AHB2ENR_GPIOBEN (1U << 1)
#define RCC_CCIPR_FDCANSEL_MASK (3U << 24)
#define RCC_CCIPR_FDCANSEL_PCLK1 (2U << 24)
#define RCC_CSR_LSION (1U << 0)
#define RCC_CSR_LSIRDY (1U << 1)
#define PWR_CR5_R1MODE (1U << 8)

#define G4_SYSCLK_HZ 170000000U
#define G4_HSI16_HZ 16000000U
/* reads of RCC_CFGR between the switch and HCLK /1: ≥ 2 AHB cycles each at 85 MHz is
 * ≥ 1.5 µs (RM0440 6.1.5 asks for ≥ 1 µs) */
#define G4_CLOCK_SETTLE_READS 64U

typedef struct {
    uint32_t hse_hz; /* crystal frequency [Hz], a multiple of 4 MHz up to 48 MHz; 0 = HSI16 */
} g4_clock_config_t;

typedef enum {
    G4_CLOCK_OK = 0,
    G4_CLOCK_ERR_NULL,
    G4_CLOCK_ERR_HSE_FREQ,      /* hse_hz not a multiple of 4 MHz in 4..48 MHz */
    G4_CLOCK_ERR_HSE_TIMEOUT,   /* HSERDY never set (no crystal?) */
    G4_CLOCK_ERR_LATENCY,       /* FLASH_ACR.LATENCY did not read back 4 */
    G4_CLOCK_ERR_PLL_BUSY,      /* PLL already on at entry (clock_init runs once, after reset) */
    G4_CLOCK_ERR_PLL_TIMEOUT,   /* PLLRDY never set */
    G4_CLOCK_ERR_SWITCH_TIMEOUT /* CFGR.SWS never showed the PLL */
} g4_clock_status_t;

const char *g4_clock_status_str(g4_clock_status_t s);

/* The clock tree above, in RM0440's order:
 *   1. APB1ENR1.PWREN; HSEON → wait HSERDY (if hse_hz ≠ 0);
 *   2. CFGR.HPRE = /2 (HCLK 8 MHz until the switch);
 *   3. PWR_CR5.R1MODE = 0 (range 1 boost);
 *   4. FLASH_ACR = 4 WS | PRFTEN | ICEN | DCEN, read back;
 *   5. PLLCFGR (PLL off), PLLON → wait PLLRDY;
 *   6. CFGR.SW = PLL → wait SWS = PLL; ≥ 1 µs (G4_CLOCK_SETTLE_READS reads);
 *   7. CFGR.HPRE = /1, PPRE1 = PPRE2 = /1; CCIPR.FDCANSEL = PCLK1.
 * On an error the part stays on its reset clock (HSI16, 0 WS is still valid there). */
g4_clock_status_t g4_clock_init(rcc_regs_t *rcc, pwr_regs_t *pwr, flash_regs_t *flash,
                                const g4_clock_config_t *cfg);

#endif /* SCARA_G4_CLOCK_H */
