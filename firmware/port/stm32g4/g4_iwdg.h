/*
 * g4_iwdg.h — the independent watchdog of the STM32G474 (RM0440 chapter 42), clocked by the
 * LSI (32 kHz typical; RM0440/datasheet: 29.5..34 kHz over voltage and temperature). No HAL.
 *
 * Once started it cannot be stopped except by a reset. The node refreshes it once per
 * completed tick (g4_main.c), so a tick interrupt that stops, a step that overruns, or a fault
 * handler that spins ends in a reset, and the reset state of the pins (drive enable low) is the
 * safe state.
 */
#ifndef SCARA_G4_IWDG_H
#define SCARA_G4_IWDG_H

#include <stdint.h>

#include "g4_reg.h"

typedef struct {
    volatile uint32_t KR;   /* 0x00 key */
    volatile uint32_t PR;   /* 0x04 prescaler: /4 << PR (0..6) */
    volatile uint32_t RLR;  /* 0x08 reload, 12 bits */
    volatile uint32_t SR;   /* 0x0C PVU 0, RVU 1, WVU 2: an update is in progress */
    volatile uint32_t WINR; /* 0x10 window */
} iwdg_regs_t;

#define IWDG_BASE 0x40003000U
#define IWDG_KEY_START 0xCCCCU
#define IWDG_KEY_UNLOCK 0x5555U
#define IWDG_KEY_REFRESH 0xAAAAU
#define IWDG_SR_BUSY 0x7U

typedef enum {
    IWDG_OK = 0,
    IWDG_ERR_NULL,
    IWDG_ERR_TIMEOUT_RANGE, /* timeout_us gives a reload outside 1..4095 at every prescaler */
    IWDG_ERR_SR_TIMEOUT,    /* SR never cleared: PR/RLR not taken (LSI not running?) */
} iwdg_status_t;

const char *iwdg_status_str(iwdg_status_t s);

/* Prescaler index and reload for timeout_us at lsi_hz: the smallest prescaler whose reload
 * fits 12 bits (finest resolution). -1 if none (timeout too long, or below one LSI/4 count). */
int iwdg_divider(uint32_t lsi_hz, uint32_t timeout_us, uint32_t *pr, uint32_t *rlr);

/* RM0440 42.3.6 "Configuring the IWDG": KR = 0xCCCC (start), KR = 0x5555 (unlock PR/RLR),
 * PR, RLR, wait SR = 0, KR = 0xAAAA (reload, locks PR/RLR again). */
iwdg_status_t iwdg_start(iwdg_regs_t *r, uint32_t lsi_hz, uint32_t timeout_us);

/* Reload the counter (KR = 0xAAAA). */
static inline void iwdg_refresh(iwdg_regs_t *r)
{
    G4_WR(r->KR, IWDG_KEY_REFRESH);
}

#endif /* SCARA_G4_IWDG_H */
