/*
 * g4_tim.h — the control tick on TIM2 of the STM32G474 (RM0440 chapter 29, general-purpose
 * timers TIM2/3/4/5; TIM2 is 32-bit). No vendor HAL.
 *
 * One timer gives both events of a tick (docs/target-stm32g474.md "The tick"):
 *   update (UIF)     every tick_us: the start of tick k (the node sends SYNC k);
 *   compare 1 (CC1IF) deadline_us after it: the sensors' answers are in, run the step.
 * The counter runs at 1 MHz (PSC = timer clock / 1 MHz − 1), ARR = tick_us − 1, CCR1 =
 * deadline_us; both interrupts share TIM2_IRQn (28).
 */
#ifndef SCARA_G4_TIM_H
#define SCARA_G4_TIM_H

#include <stdint.h>

/* TIM2..TIM5 registers (RM0440 29.6.30 register map), up to AF2 */
typedef struct {
    volatile uint32_t CR1;   /* 0x00 */
    volatile uint32_t CR2;   /* 0x04 */
    volatile uint32_t SMCR;  /* 0x08 */
    volatile uint32_t DIER;  /* 0x0C */
    volatile uint32_t SR;    /* 0x10 status: rc_w0 (write 0 clears, 1 leaves) */
    volatile uint32_t EGR;   /* 0x14 */
    volatile uint32_t CCMR1; /* 0x18 */
    volatile uint32_t CCMR2; /* 0x1C */
    volatile uint32_t CCER;  /* 0x20 */
    volatile uint32_t CNT;   /* 0x24 */
    volatile uint32_t PSC;   /* 0x28 prescaler (preloaded: takes effect at the next update) */
    volatile uint32_t ARR;   /* 0x2C auto-reload */
    uint32_t reserved0;      /* 0x30 */
    volatile uint32_t CCR1;  /* 0x34 */
    volatile uint32_t CCR2;  /* 0x38 */
    volatile uint32_t CCR3;  /* 0x3C */
    volatile uint32_t CCR4;  /* 0x40 */
    uint32_t reserved1[5];   /* 0x44 */
    volatile uint32_t ECR;   /* 0x58 */
    volatile uint32_t TISEL; /* 0x5C */
    volatile uint32_t AF1;   /* 0x60 */
    volatile uint32_t AF2;   /* 0x64 */
} tim_regs_t;

#define TIM2_BASE 0x40000000U
#define TIM2_IRQN 28U

#define TIM_CR1_CEN (1U << 0)
#define TIM_CR1_URS (1U << 2) /* only counter overflow sets UIF (not the UG of the set-up) */
#define TIM_CR1_ARPE (1U << 7)
#define TIM_DIER_UIE (1U << 0)
#define TIM_DIER_CC1IE (1U << 1)
#define TIM_SR_UIF (1U << 0)
#define TIM_SR_CC1IF (1U << 1)
#define TIM_EGR_UG (1U << 0)

typedef enum {
    TIM_OK = 0,
    TIM_ERR_NULL,
    TIM_ERR_CLOCK,    /* timer clock not a multiple of 1 MHz (or 0) */
    TIM_ERR_TICK,     /* tick_us outside 2..65536 */
    TIM_ERR_DEADLINE, /* deadline_us not in 1 .. tick_us − 1 */
} tim_status_t;

const char *tim_status_str(tim_status_t s);

/*
 * Start the tick (RM0440 29.3 "time-base unit": PSC and ARR are preloaded; an update event,
 * here UG with URS = 1 so that it raises no interrupt, loads them):
 *   CR1 = 0 (stopped) → PSC, ARR, CCR1 → CR1 = URS | ARPE → EGR = UG → SR cleared →
 *   DIER = UIE | CC1IE → CR1 |= CEN (last: the first tick is a full period).
 * The NVIC is the caller's (g4_main.c).
 */
tim_status_t tim_tick_start(tim_regs_t *r, uint32_t timer_hz, uint32_t tick_us,
                            uint32_t deadline_us);

/* Events of a tick interrupt */
#define TIM_EV_TICK 0x1U     /* update: start of a tick */
#define TIM_EV_DEADLINE 0x2U /* compare 1: the step's deadline */

/* In TIM2_IRQHandler: read SR, clear exactly the flags read (SR is rc_w0: the write has 0 at
 * those bits and 1 elsewhere, so a flag raised between the read and the write is kept), and
 * return them as TIM_EV_* bits. */
uint32_t tim_tick_events(tim_regs_t *r);

/* Stop the counter and its interrupts (DIER = 0, CR1 = 0). */
void tim_tick_stop(tim_regs_t *r);

#endif /* SCARA_G4_TIM_H */
