/*
 * g4_iwdg.c — the independent watchdog (see g4_iwdg.h).
 */
#include "g4_iwdg.h"

#include "g4_reg.h"

const char *iwdg_status_str(iwdg_status_t s)
{
    switch (s) {
    case IWDG_OK: return "ok";
    case IWDG_ERR_NULL: return "NULL pointer";
    case IWDG_ERR_TIMEOUT_RANGE: return "timeout outside what PR/RLR can express";
    case IWDG_ERR_SR_TIMEOUT: return "IWDG_SR did not clear (PR/RLR update not taken)";
    }
    return "unknown";
}

int iwdg_divider(uint32_t lsi_hz, uint32_t timeout_us, uint32_t *pr, uint32_t *rlr)
{
    for (uint32_t p = 0U; p <= 6U; ++p) {
        const uint64_t div = 4ULL << p;
        /* counts = timeout · lsi / div; the watchdog fires after RLR + 1 counts */
        const uint64_t counts = ((uint64_t)timeout_us * lsi_hz) / (div * 1000000ULL);
        if (counts >= 2U && counts <= 4096U) {
            *pr = p;
            *rlr = (uint32_t)counts - 1U;
            return 0;
        }
    }
    return -1;
}

iwdg_status_t iwdg_start(iwdg_regs_t *r, uint32_t lsi_hz, uint32_t timeout_us)
{
    if (r == 0) {
        return IWDG_ERR_NULL;
    }
    uint32_t pr = 0U;
    uint32_t rlr = 0U;
    if (iwdg_divider(lsi_hz, timeout_us, &pr, &rlr) != 0) {
        return IWDG_ERR_TIMEOUT_RANGE;
    }
    G4_WR(r->KR, IWDG_KEY_START);
    G4_WR(r->KR, IWDG_KEY_UNLOCK);
    G4_WR(r->PR, pr);
    G4_WR(r->RLR, rlr);
    uint32_t i = 0U;
    while ((G4_RD(r->SR) & IWDG_SR_BUSY) != 0U) {
        if (++i >= G4_WAIT_READS) {
            return IWDG_ERR_SR_TIMEOUT;
        }
    }
    G4_WR(r->KR, IWDG_KEY_REFRESH);
    return IWDG_OK;
}
