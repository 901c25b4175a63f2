/*
 * g4_flash.c — flash controller: unlock, page erase, double-word programming (see g4_flash.h).
 */
#include "g4_flash.h"

#include "g4_reg.h"

const char *g4_flash_status_str(g4_flash_status_t s)
{
    switch (s) {
    case G4_FLASH_OK: return "ok";
    case G4_FLASH_ERR_NULL: return "NULL pointer";
    case G4_FLASH_ERR_LOCKED: return "FLASH_CR.LOCK still set after the key sequence";
    case G4_FLASH_ERR_BUSY: return "FLASH_SR.BSY did not clear";
    case G4_FLASH_ERR_SR: return "flash error flag set (FLASH_SR)";
    case G4_FLASH_ERR_ALIGN: return "destination not 8-byte aligned";
    case G4_FLASH_ERR_PAGE: return "bank not 1 or 2, or page not below 128";
    case G4_FLASH_ERR_SINGLE_BANK: return "OPTR.DBANK = 0 (single bank, 4 KB pages)";
    }
    return "unknown";
}

static g4_flash_result_t result(g4_flash_status_t code, uint32_t sr)
{
    g4_flash_result_t r = {code, sr};
    return r;
}

static int wait_idle(const flash_regs_t *r)
{
    for (uint32_t i = 0U; i < G4_FLASH_WAIT_READS; ++i) {
        if ((G4_RD(r->SR) & FLASH_SR_BSY) == 0U) {
            return 0;
        }
    }
    return -1;
}

/* BSY = 0, then every error flag of an earlier operation cleared (write 1 to clear) */
static g4_flash_result_t prepare(flash_regs_t *r)
{
    if (wait_idle(r) != 0) {
        return result(G4_FLASH_ERR_BUSY, G4_RD(r->SR));
    }
    const uint32_t sr = G4_RD(r->SR) & (FLASH_SR_ERRORS | FLASH_SR_EOP);
    if (sr != 0U) {
        G4_WR(r->SR, sr);
    }
    return result(G4_FLASH_OK, 0U);
}

/* after an operation: BSY = 0 and no error flag */
static g4_flash_result_t finish(flash_regs_t *r)
{
    if (wait_idle(r) != 0) {
        return result(G4_FLASH_ERR_BUSY, G4_RD(r->SR));
    }
    const uint32_t sr = G4_RD(r->SR);
    if ((sr & FLASH_SR_ERRORS) != 0U) {
        G4_WR(r->SR, sr & FLASH_SR_ERRORS);
        return result(G4_FLASH_ERR_SR, sr);
    }
    if ((sr & FLASH_SR_EOP) != 0U) {
        G4_WR(r->SR, FLASH_SR_EOP);
    }
    return result(G4_FLASH_OK, 0U);
}

g4_flash_result_t g4_flash_unlock(flash_regs_t *r)
{
    if (r == 0) {
        return result(G4_FLASH_ERR_NULL, 0U);
    }
    if ((G4_RD(r->CR) & FLASH_CR_LOCK) != 0U) {
        G4_WR(r->KEYR, FLASH_KEY1);
        G4_WR(r->KEYR, FLASH_KEY2);
    }
    if ((G4_RD(r->CR) & FLASH_CR_LOCK) != 0U) {
        return result(G4_FLASH_ERR_LOCKED, G4_RD(r->SR));
    }
    return result(G4_FLASH_OK, 0U);
}

void g4_flash_lock(flash_regs_t *r)
{
    G4_SET(r->CR, FLASH_CR_LOCK);
}

g4_flash_result_t g4_flash_erase_page(flash_regs_t *r, uint32_t bank, uint32_t page)
{
    if (r == 0) {
        return result(G4_FLASH_ERR_NULL, 0U);
    }
    if ((bank != 1U && bank != 2U) || page >= FLASH_PAGES_PER_BANK) {
        return result(G4_FLASH_ERR_PAGE, 0U);
    }
    if ((G4_RD(r->OPTR) & FLASH_OPTR_DBANK) == 0U) {
        return result(G4_FLASH_ERR_SINGLE_BANK, 0U);
    }
    g4_flash_result_t res = prepare(r);
    if (res.code != G4_FLASH_OK) {
        return res;
    }
    const uint32_t cr = FLASH_CR_PER | FLASH_CR_PNB(page) | ((bank == 2U) ? FLASH_CR_BKER : 0U);
    G4_WR(r->CR, cr);
    G4_WR(r->CR, cr | FLASH_CR_STRT);
    res = finish(r);
    G4_WR(r->CR, 0U);
    return res;
}

g4_flash_result_t g4_flash_program(flash_regs_t *r, volatile uint32_t *dst, const uint32_t *src,
                                   uint32_t n_dwords)
{
    if (r == 0 || dst == 0 || src == 0) {
        return result(G4_FLASH_ERR_NULL, 0U);
    }
    if (((uintptr_t)dst & 7U) != 0U) {
        return result(G4_FLASH_ERR_ALIGN, 0U);
    }
    g4_flash_result_t res = prepare(r);
    if (res.code != G4_FLASH_OK) {
        return res;
    }
    G4_WR(r->CR, FLASH_CR_PG);
    for (uint32_t i = 0U; i < n_dwords; ++i) {
        G4_FLASH_WR(&dst[2U * i], src[2U * i]);
        G4_FLASH_WR(&dst[2U * i + 1U], src[2U * i + 1U]);
        res = finish(r);
        if (res.code != G4_FLASH_OK) {
            break;
        }
    }
    G4_WR(r->CR, 0U);
    return res;
}

void g4_flash_dcache_flush(flash_regs_t *r)
{
    G4_CLR(r->ACR, FLASH_ACR_DCEN);
    G4_SET(r->ACR, FLASH_ACR_DCRST);
    G4_CLR(r->ACR, FLASH_ACR_DCRST);
    G4_SET(r->ACR, FLASH_ACR_DCEN);
}
