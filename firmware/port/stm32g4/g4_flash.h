/*
 * g4_flash.h — the STM32G474's embedded flash controller (RM0440 chapter 5 (3 in older
 * revisions) "Embedded flash memory"), for the ILC store (g4_ilcstore.h). No vendor HAL.
 *
 * The G474RE has 512 KB in two banks of 256 KB when OPTR.DBANK = 1 (the factory setting):
 * 128 pages of 2 KB per bank, bank 1 at 0x08000000, bank 2 at 0x08040000. The code runs from
 * bank 1 and the ILC store lives in bank 2, so erasing and programming it never stalls the
 * instruction fetches of the 1 kHz tick (read-while-write between banks).
 *
 * Programming is by double word (64 bits, 8-byte aligned; the flash keeps an ECC per double
 * word, so a double word is written once between erases): the first word, then the second word
 * at address + 4, then wait for BSY = 0.
 */
#ifndef SCARA_G4_FLASH_H
#define SCARA_G4_FLASH_H

#include <stdint.h>

typedef struct {
    volatile uint32_t ACR;     /* 0x00 access control */
    volatile uint32_t PDKEYR;  /* 0x04 */
    volatile uint32_t KEYR;    /* 0x08 */
    volatile uint32_t OPTKEYR; /* 0x0C */
    volatile uint32_t SR;      /* 0x10 status (error flags write 1 to clear) */
    volatile uint32_t CR;      /* 0x14 control */
    volatile uint32_t ECCR;    /* 0x18 */
    uint32_t reserved0;        /* 0x1C */
    volatile uint32_t OPTR;    /* 0x20 option register (DBANK bit 22) */
} flash_regs_t;

#define FLASH_R_BASE 0x40022000U
#define FLASH_BANK2_BASE 0x08040000U
#define FLASH_PAGE_BYTES 2048U
#define FLASH_PAGES_PER_BANK 128U

#define FLASH_ACR_LATENCY_MASK 0xFU
#define FLASH_ACR_LATENCY(ws) ((uint32_t)(ws)&0xFU)
#define FLASH_ACR_PRFTEN (1U << 8)
#define FLASH_ACR_ICEN (1U << 9)
#define FLASH_ACR_DCEN (1U << 10)
#define FLASH_ACR_ICRST (1U << 11)
#define FLASH_ACR_DCRST (1U << 12)

#define FLASH_KEY1 0x45670123U
#define FLASH_KEY2 0xCDEF89ABU

#define FLASH_SR_EOP (1U << 0)
#define FLASH_SR_OPERR (1U << 1)
#define FLASH_SR_PROGERR (1U << 3)
#define FLASH_SR_WRPERR (1U << 4)
#define FLASH_SR_PGAERR (1U << 5)
#define FLASH_SR_SIZERR (1U << 6)
#define FLASH_SR_PGSERR (1U << 7)
#define FLASH_SR_MISSERR (1U << 8)
#define FLASH_SR_FASTERR (1U << 9)
#define FLASH_SR_RDERR (1U << 14)
#define FLASH_SR_OPTVERR (1U << 15)
#define FLASH_SR_BSY (1U << 16)
#define FLASH_SR_ERRORS                                                                            \
    (FLASH_SR_OPERR | FLASH_SR_PROGERR | FLASH_SR_WRPERR | FLASH_SR_PGAERR | FLASH_SR_SIZERR |     \
     FLASH_SR_PGSERR | FLASH_SR_MISSERR | FLASH_SR_FASTERR | FLASH_SR_RDERR | FLASH_SR_OPTVERR)

#define FLASH_CR_PG (1U << 0)
#define FLASH_CR_PER (1U << 1)
#define FLASH_CR_PNB(p) (((uint32_t)(p)&0x7FU) << 3)
#define FLASH_CR_BKER (1U << 11)
#define FLASH_CR_STRT (1U << 16)
#define FLASH_CR_LOCK (1U << 31)
#define FLASH_OPTR_DBANK (1U << 22)

typedef enum {
    G4_FLASH_OK = 0,
    G4_FLASH_ERR_NULL,
    G4_FLASH_ERR_LOCKED,      /* LOCK still set after the key sequence (locked until reset) */
    G4_FLASH_ERR_BUSY,        /* BSY never cleared */
    G4_FLASH_ERR_SR,          /* an error flag after the operation: see the sr field */
    G4_FLASH_ERR_ALIGN,       /* destination not 8-byte aligned */
    G4_FLASH_ERR_PAGE,        /* bank not 1/2 or page ≥ 128 */
    G4_FLASH_ERR_SINGLE_BANK, /* OPTR.DBANK = 0: 4 KB pages, the store's layout does not apply */
} g4_flash_status_t;

typedef struct {
    g4_flash_status_t code;
    uint32_t sr; /* FLASH_SR at the failure (error flags) */
} g4_flash_result_t;

const char *g4_flash_status_str(g4_flash_status_t s);

/* KEYR = 0x45670123 then 0xCDEF89AB (only if CR.LOCK), check LOCK = 0. A wrong key locks the
 * controller until the next reset (RM0440 5.3.5). */
g4_flash_result_t g4_flash_unlock(flash_regs_t *r);
/* CR.LOCK = 1 */
void g4_flash_lock(flash_regs_t *r);

/* Page erase, RM0440 5.3.7: BSY = 0 → clear error flags → CR = PER | PNB | BKER (bank 2) →
 * CR |= STRT → BSY = 0 → error flags → PER cleared. */
g4_flash_result_t g4_flash_erase_page(flash_regs_t *r, uint32_t bank, uint32_t page);

/* Program n double words (RM0440 5.3.8): BSY = 0 → clear error flags → CR.PG → per double word:
 * first word, second word, BSY = 0, error flags, EOP cleared → PG cleared. dst (flash, 8-byte
 * aligned, erased) and src are the addresses of 2·n words. */
g4_flash_result_t g4_flash_program(flash_regs_t *r, volatile uint32_t *dst, const uint32_t *src,
                                   uint32_t n_dwords);

/* After erase/program, reads through the data cache may return old lines: DCEN = 0, DCRST = 1,
 * DCRST = 0, DCEN = 1 (RM0440 5.3.2, the cache may be reset only while disabled). */
void g4_flash_dcache_flush(flash_regs_t *r);

#endif /* SCARA_G4_FLASH_H */
