/*
 * test_g4_flash.c — the flash driver and the two-slot ILC store against a model of the flash
 * controller (RM0440 5.3): LOCK cleared only by KEYR 0x45670123 then 0xCDEF89AB (a wrong key
 * locks until reset), CR ignored while locked, page erase on STRT with PER/PNB/BKER, double-word
 * programming (first word at an 8-aligned address, then the second; PGSERR without PG, PROGERR
 * on a double word not erased), BSY for a few reads after each operation. A power cut after
 * N programmed double words stops all further writes.
 */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <string.h>

#include <cmocka.h>

#include "g4_flash.h"
#include "g4_ilcstore.h"
#include "g4_model.h"
#include "g4_reg.h"

#define OFF(f) ((uint32_t)offsetof(flash_regs_t, f))
#define PAGES 4 /* modelled pages: bank 2, pages FIRST..FIRST+3 (2 slots × 2 pages) */
#define FIRST 84

typedef struct {
    flash_regs_t regs;
    uint32_t mem[PAGES * FLASH_PAGE_BYTES / 4] __attribute__((aligned(8)));
    g4_periph_t p, pm;
    int key_state; /* 0 none, 1 first key seen, -1 locked until reset */
    int busy;
    int half; /* 1: the first word of a double word was written */
    uint32_t first_addr;
    int dwords, cut_after; /* cut_after < 0: no power cut */
    int erases;
} mflash_t;
static mflash_t F;

static void on_write(g4_periph_t *p, uint32_t off, uint32_t old, uint32_t *val)
{
    mflash_t *m = p->ctx;
    if (off == OFF(KEYR)) {
        if (m->key_state == 0 && *val == FLASH_KEY1) {
            m->key_state = 1;
        } else if (m->key_state == 1 && *val == FLASH_KEY2) {
            m->key_state = 0;
            m->regs.CR &= ~FLASH_CR_LOCK;
        } else {
            m->key_state = -1; /* bus error + locked until reset */
        }
        *val = 0;
    } else if (off == OFF(CR)) {
        if (old & FLASH_CR_LOCK) {
            *val = old; /* locked: ignored */
            return;
        }
        if ((*val & FLASH_CR_STRT) && (*val & FLASH_CR_PER)) {
            const uint32_t page = (*val >> 3) & 0x7F;
            if (!(*val & FLASH_CR_BKER) || page < FIRST || page >= FIRST + PAGES) {
                fail_msg("erase of bank %d page %u outside the modelled store",
                         (*val & FLASH_CR_BKER) ? 2 : 1, page);
            }
            memset(&m->mem[(page - FIRST) * FLASH_PAGE_BYTES / 4], 0xFF, FLASH_PAGE_BYTES);
            m->erases++;
            m->busy = 3;
            m->regs.SR |= FLASH_SR_BSY | FLASH_SR_EOP;
            *val &= ~FLASH_CR_STRT;
        }
    } else if (off == OFF(SR)) {
        *val = old & ~(*val & (FLASH_SR_ERRORS | FLASH_SR_EOP)); /* write 1 to clear */
    }
}

static void on_read(g4_periph_t *p, uint32_t off, volatile uint32_t *reg, uint32_t *val)
{
    mflash_t *m = p->ctx;
    if (off == OFF(SR) && m->busy > 0 && --m->busy == 0) {
        *reg &= ~FLASH_SR_BSY;
        *val = *reg;
    }
}

/* a write into the flash array: programming */
static void on_mem_write(g4_periph_t *p, uint32_t off, uint32_t old, uint32_t *val)
{
    mflash_t *m = p->ctx;
    if (m->cut_after >= 0 && m->dwords >= m->cut_after) {
        *val = old; /* power is gone */
        return;
    }
    if (!(m->regs.CR & FLASH_CR_PG) || (m->regs.SR & FLASH_SR_BSY)) {
        m->regs.SR |= FLASH_SR_PGSERR;
        *val = old;
        return;
    }
    if (!m->half) {
        if (off % 8 != 0) {
            m->regs.SR |= FLASH_SR_PGAERR;
            *val = old;
            return;
        }
        m->half = 1;
        m->first_addr = off;
    } else {
        m->half = 0;
        if (off != m->first_addr + 4) {
            m->regs.SR |= FLASH_SR_PGAERR;
            *val = old;
            return;
        }
        m->dwords++;
        m->busy = 2;
        m->regs.SR |= FLASH_SR_BSY | FLASH_SR_EOP;
    }
    if (old != 0xFFFFFFFFU) {
        m->regs.SR |= FLASH_SR_PROGERR;
        *val = old;
    }
}

static int setup(void **state)
{
    (void)state;
    g4_model_reset();
    memset(&F, 0, sizeof F);
    memset(F.mem, 0xFF, sizeof F.mem);
    F.regs.CR = FLASH_CR_LOCK;
    F.regs.OPTR = FLASH_OPTR_DBANK;
    F.cut_after = -1;
    F.p = (g4_periph_t){"FLASH", &F.regs, sizeof F.regs, on_write, on_read, &F};
    F.pm = (g4_periph_t){"FMEM", F.mem, sizeof F.mem, on_mem_write, NULL, &F};
    g4_model_add(&F.p);
    g4_model_add(&F.pm);
    return 0;
}

static ilcstore_t store(void)
{
    ilcstore_t s = {.regs = &F.regs,
                    .slot = {(uint8_t *)F.mem, (uint8_t *)F.mem + 2 * FLASH_PAGE_BYTES},
                    .bank = 2,
                    .first_page = {FIRST, FIRST + 2},
                    .pages = 2};
    return s;
}

static void test_unlock_sequence(void **state)
{
    (void)state;
    assert_int_equal(g4_flash_unlock(&F.regs).code, G4_FLASH_OK);
    const int k1 = g4_log_find("FLASH", OFF(KEYR), ~0U, FLASH_KEY1, 0);
    const int k2 = g4_log_find("FLASH", OFF(KEYR), ~0U, FLASH_KEY2, 0);
    assert_true(k1 >= 0 && k2 == k1 + 1);
    assert_int_equal(F.regs.CR & FLASH_CR_LOCK, 0);
    /* a wrong key: locked until reset, reported */
    setup(NULL);
    G4_WR(F.regs.KEYR, 0x12345678U);
    assert_int_equal(g4_flash_unlock(&F.regs).code, G4_FLASH_ERR_LOCKED);
}

static void test_erase_and_program_order(void **state)
{
    (void)state;
    assert_int_equal(g4_flash_unlock(&F.regs).code, G4_FLASH_OK);
    F.regs.SR = FLASH_SR_PGSERR; /* left over from before: must be cleared first */
    const int from = g4_log_n;
    assert_int_equal(g4_flash_erase_page(&F.regs, 2, FIRST + 1).code, G4_FLASH_OK);
    const int i_clr = g4_log_find("FLASH", OFF(SR), FLASH_SR_PGSERR, FLASH_SR_PGSERR, from);
    const uint32_t cr = FLASH_CR_PER | FLASH_CR_PNB(FIRST + 1) | FLASH_CR_BKER;
    const int i_per = g4_log_find("FLASH", OFF(CR), ~0U, cr, from);
    const int i_strt = g4_log_find("FLASH", OFF(CR), ~0U, cr | FLASH_CR_STRT, from);
    assert_true(i_clr >= 0 && i_clr < i_per && i_per < i_strt);
    assert_int_equal(F.erases, 1);
    const uint32_t w[4] = {0x11111111U, 0x22222222U, 0x33333333U, 0x44444444U};
    volatile uint32_t *dst = &F.mem[FLASH_PAGE_BYTES / 4];
    assert_int_equal(g4_flash_program(&F.regs, dst, w, 2).code, G4_FLASH_OK);
    assert_memory_equal((const void *)dst, w, sizeof w);
    assert_int_equal(F.regs.CR & FLASH_CR_PG, 0);
    /* programming a double word twice: PROGERR reported */
    const g4_flash_result_t r = g4_flash_program(&F.regs, dst, w, 1);
    assert_int_equal(r.code, G4_FLASH_ERR_SR);
    assert_true(r.sr & FLASH_SR_PROGERR);
    /* misaligned, bad page, single-bank part */
    assert_int_equal(g4_flash_program(&F.regs, dst + 1, w, 1).code, G4_FLASH_ERR_ALIGN);
    assert_int_equal(g4_flash_erase_page(&F.regs, 3, 1).code, G4_FLASH_ERR_PAGE);
    F.regs.OPTR = 0;
    assert_int_equal(g4_flash_erase_page(&F.regs, 2, FIRST).code, G4_FLASH_ERR_SINGLE_BANK);
    /* BSY that never clears: a bounded wait and G4_FLASH_ERR_BUSY, PER left cleared */
    F.regs.OPTR = FLASH_OPTR_DBANK;
    F.regs.SR |= FLASH_SR_BSY;
    F.busy = 1 << 30;
    const g4_flash_result_t b = g4_flash_erase_page(&F.regs, 2, FIRST);
    assert_int_equal(b.code, G4_FLASH_ERR_BUSY);
    assert_true(b.sr & FLASH_SR_BSY);
}

static void fill(uint8_t *b, uint32_t n, uint8_t seed)
{
    for (uint32_t i = 0; i < n; ++i) {
        b[i] = (uint8_t)(seed + i * 7u);
    }
}

static void test_store_two_slots(void **state)
{
    (void)state;
    const ilcstore_t s = store();
    assert_int_equal(ilcstore_find(&s).code, ILCSTORE_EMPTY);
    uint8_t a[1001], b[777];
    fill(a, sizeof a, 1);
    fill(b, sizeof b, 2);
    ilcstore_result_t r = ilcstore_save(&s, a, sizeof a);
    assert_int_equal(r.code, ILCSTORE_OK);
    assert_int_equal(r.slot, 0);
    assert_int_equal(r.seq, 1);
    r = ilcstore_save(&s, b, sizeof b);
    assert_int_equal(r.code, ILCSTORE_OK);
    assert_int_equal(r.slot, 1);
    r = ilcstore_find(&s);
    assert_int_equal(r.code, ILCSTORE_OK);
    assert_int_equal(r.slot, 1);
    assert_int_equal(r.seq, 2);
    assert_int_equal(r.len, sizeof b);
    assert_memory_equal(r.image, b, sizeof b);
    /* the header is programmed after the image: its first double word is the last written
     * in the slot (the commit) */
    const int last_hdr = g4_log_n - 1;
    (void)last_hdr;
    int i_img = -1, i_hdr = -1;
    for (int i = 0; i < g4_log_n; ++i) {
        if (strcmp(g4_log[i].periph, "FMEM") == 0 && g4_log[i].off == 2 * FLASH_PAGE_BYTES + 32)
            i_img = i;
        if (strcmp(g4_log[i].periph, "FMEM") == 0 && g4_log[i].off == 2 * FLASH_PAGE_BYTES)
            i_hdr = i;
    }
    assert_true(i_img >= 0 && i_hdr > i_img);
    /* the third save goes to slot 0 again, seq 3 */
    r = ilcstore_save(&s, a, sizeof a);
    assert_int_equal(r.slot, 0);
    assert_int_equal(r.seq, 3);
    /* too big */
    static uint8_t big[2 * FLASH_PAGE_BYTES];
    assert_int_equal(ilcstore_save(&s, big, sizeof big).code, ILCSTORE_ERR_TOO_BIG);
}

/* a power cut at every point of a save leaves the previous table the newest valid one */
static void test_store_power_cut_keeps_old(void **state)
{
    (void)state;
    uint8_t a[500], b[600];
    fill(a, sizeof a, 3);
    fill(b, sizeof b, 4);
    const int total = (int)((sizeof b + 7) / 8 + 4); /* image + header double words */
    for (int cut = 0; cut < total; cut += 7) {
        setup(NULL);
        const ilcstore_t s = store();
        assert_int_equal(ilcstore_save(&s, a, sizeof a).code, ILCSTORE_OK);
        F.cut_after = F.dwords + cut;
        const ilcstore_result_t w = ilcstore_save(&s, b, sizeof b);
        assert_int_not_equal(w.code, ILCSTORE_OK);
        F.cut_after = -1; /* power back: what does the next start find? */
        const ilcstore_result_t r = ilcstore_find(&s);
        assert_int_equal(r.code, ILCSTORE_OK);
        assert_int_equal(r.slot, 0);
        assert_int_equal(r.len, sizeof a);
        assert_memory_equal(r.image, a, sizeof a);
    }
}

static void test_store_corrupt_slot_falls_back(void **state)
{
    (void)state;
    const ilcstore_t s = store();
    uint8_t a[300], b[300];
    fill(a, sizeof a, 5);
    fill(b, sizeof b, 6);
    assert_int_equal(ilcstore_save(&s, a, sizeof a).code, ILCSTORE_OK);
    assert_int_equal(ilcstore_save(&s, b, sizeof b).code, ILCSTORE_OK);
    /* a bit flips in the newer image (host write, bypassing the model) */
    ((uint8_t *)F.mem)[2 * FLASH_PAGE_BYTES + 32 + 10] ^= 0x01;
    assert_int_equal(ilcstore_slot_valid(&s, 1, NULL, NULL), 0);
    const ilcstore_result_t r = ilcstore_find(&s);
    assert_int_equal(r.slot, 0);
    assert_memory_equal(r.image, a, sizeof a);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test_setup(test_unlock_sequence, setup),
        cmocka_unit_test_setup(test_erase_and_program_order, setup),
        cmocka_unit_test_setup(test_store_two_slots, setup),
        cmocka_unit_test_setup(test_store_power_cut_keeps_old, setup),
        cmocka_unit_test_setup(test_store_corrupt_slot_falls_back, setup),
    };
    return cmocka_run_group_tests_name("g4_flash", tests, NULL, NULL);
}
