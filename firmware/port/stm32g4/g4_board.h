/*
 * g4_board.h — the board around the STM32G474RE (pin-out assumptions; docs/target-stm32g474.md
 * "Pin-out"): a NUCLEO-G474RE-like board with a 24 MHz HSE crystal, a CAN FD transceiver on
 * FDCAN1 (PA11 = FDCAN1_RX, PA12 = FDCAN1_TX, alternate function 9), and one digital output
 * that enables both drives' power stages (PB0, push-pull, active high, with an external
 * pull-down so that the drives are disabled while the pin is an input: at reset, in the
 * bootloader, with the part unpowered).
 */
#ifndef SCARA_G4_BOARD_H
#define SCARA_G4_BOARD_H

#include <stdint.h>

#include "g4_reg.h"

#ifndef G4_HSE_HZ
#define G4_HSE_HZ 24000000U
#endif
#define G4_LSI_HZ 32000U
/* the step's deadline after SYNC, as a share of the tick (600 µs of 1000: the posix port's
 * --rt-deadline-us default) */
#define G4_DEADLINE_PERMILLE 600U
/* the watchdog: 5 ticks without a completed step → reset */
#define G4_IWDG_TICKS 5U

/* GPIO registers (RM0440 9.4.12) */
typedef struct {
    volatile uint32_t MODER;   /* 0x00: 2 bits per pin: 00 in, 01 out, 10 AF, 11 analog */
    volatile uint32_t OTYPER;  /* 0x04 */
    volatile uint32_t OSPEEDR; /* 0x08 */
    volatile uint32_t PUPDR;   /* 0x0C */
    volatile uint32_t IDR;     /* 0x10 */
    volatile uint32_t ODR;     /* 0x14 */
    volatile uint32_t BSRR;    /* 0x18: set 15:0, reset 31:16 (atomic) */
    volatile uint32_t LCKR;    /* 0x1C */
    volatile uint32_t AFR[2];  /* 0x20, 0x24: 4 bits per pin */
    volatile uint32_t BRR;     /* 0x28 */
} gpio_regs_t;

#define GPIOA_BASE 0x48000000U
#define GPIOB_BASE 0x48000400U
#define G4_CAN_RX_PIN 11U /* PA11 */
#define G4_CAN_TX_PIN 12U /* PA12 */
#define G4_CAN_AF 9U
#define G4_DRV_EN_PIN 0U /* PB0 */

static inline void gpio_set_af(gpio_regs_t *g, uint32_t pin, uint32_t af)
{
    const uint32_t sh = (pin % 8U) * 4U;
    G4_WR(g->AFR[pin / 8U], (G4_RD(g->AFR[pin / 8U]) & ~(0xFU << sh)) | (af << sh));
    G4_WR(g->OSPEEDR, G4_RD(g->OSPEEDR) | (3U << (2U * pin)));
    G4_WR(g->MODER, (G4_RD(g->MODER) & ~(3U << (2U * pin))) | (2U << (2U * pin)));
}

/* output, driven low first (BSRR reset half), then switched to output mode */
static inline void gpio_output_low(gpio_regs_t *g, uint32_t pin)
{
    G4_WR(g->BSRR, 1U << (pin + 16U));
    G4_WR(g->MODER, (G4_RD(g->MODER) & ~(3U << (2U * pin))) | (1U << (2U * pin)));
}

static inline void gpio_write(gpio_regs_t *g, uint32_t pin, int high)
{
    G4_WR(g->BSRR, high ? (1U << pin) : (1U << (pin + 16U)));
}

#endif /* SCARA_G4_BOARD_H */
