/*
 * g4_tim.c — the control tick on TIM2 (see g4_tim.h).
 */
#include "g4_tim.h"

#include "g4_reg.h"

const char *tim_status_str(tim_status_t s)
{
    switch (s) {
    case TIM_OK: return "ok";
    case TIM_ERR_NULL: return "NULL pointer";
    case TIM_ERR_CLOCK: return "timer clock is not a non-zero multiple of 1 MHz";
    case TIM_ERR_TICK: return "tick_us outside 2..65536";
    case TIM_ERR_DEADLINE: return "deadline_us not in 1 .. tick_us - 1";
    }
    return "unknown";
}

tim_status_t tim_tick_start(tim_regs_t *r, uint32_t timer_hz, uint32_t tick_us,
                            uint32_t deadline_us)
{
    if (r == 0) {
        return TIM_ERR_NULL;
    }
    if (timer_hz == 0U || timer_hz % 1000000U != 0U || timer_hz / 1000000U > 65536U) {
        return TIM_ERR_CLOCK;
    }
    if (tick_us < 2U || tick_us > 65536U) {
        return TIM_ERR_TICK;
    }
    if (deadline_us == 0U || deadline_us >= tick_us) {
        return TIM_ERR_DEADLINE;
    }
    G4_WR(r->CR1, 0U);
    G4_WR(r->DIER, 0U);
    G4_WR(r->PSC, timer_hz / 1000000U - 1U);
    G4_WR(r->ARR, tick_us - 1U);
    G4_WR(r->CCR1, deadline_us);
    G4_WR(r->CR1, TIM_CR1_URS | TIM_CR1_ARPE);
    G4_WR(r->EGR, TIM_EGR_UG);
    G4_WR(r->SR, 0U);
    G4_WR(r->DIER, TIM_DIER_UIE | TIM_DIER_CC1IE);
    G4_WR(r->CR1, TIM_CR1_URS | TIM_CR1_ARPE | TIM_CR1_CEN);
    return TIM_OK;
}

uint32_t tim_tick_events(tim_regs_t *r)
{
    const uint32_t sr = G4_RD(r->SR) & (TIM_SR_UIF | TIM_SR_CC1IF);
    if (sr != 0U) {
        G4_WR(r->SR, ~sr);
    }
    uint32_t ev = 0U;
    if ((sr & TIM_SR_UIF) != 0U) {
        ev |= TIM_EV_TICK;
    }
    if ((sr & TIM_SR_CC1IF) != 0U) {
        ev |= TIM_EV_DEADLINE;
    }
    return ev;
}

void tim_tick_stop(tim_regs_t *r)
{
    G4_WR(r->DIER, 0U);
    G4_WR(r->CR1, 0U);
}
