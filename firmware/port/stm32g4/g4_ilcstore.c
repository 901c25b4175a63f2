/*
 * g4_ilcstore.c — two-slot ILC table store in flash (see g4_ilcstore.h).
 */
#include "g4_ilcstore.h"

#include <string.h>

#include "g4_reg.h"
#include "ilc_persist.h"

const char *ilcstore_status_str(ilcstore_status_t s)
{
    switch (s) {
    case ILCSTORE_OK: return "ok";
    case ILCSTORE_EMPTY: return "no valid ILC table in flash";
    case ILCSTORE_ERR_NULL: return "NULL pointer";
    case ILCSTORE_ERR_TOO_BIG: return "image longer than a flash slot";
    case ILCSTORE_ERR_FLASH: return "flash operation failed";
    case ILCSTORE_ERR_VERIFY: return "the written slot does not read back";
    }
    return "unknown";
}

static uint32_t rd32(const uint8_t *p)
{
    return (uint32_t)p[0] | ((uint32_t)p[1] << 8) | ((uint32_t)p[2] << 16) | ((uint32_t)p[3] << 24);
}

static void wr32(uint8_t *p, uint32_t v)
{
    p[0] = (uint8_t)v;
    p[1] = (uint8_t)(v >> 8);
    p[2] = (uint8_t)(v >> 16);
    p[3] = (uint8_t)(v >> 24);
}

uint32_t ilcstore_capacity(const ilcstore_t *s)
{
    return s->pages * FLASH_PAGE_BYTES - ILCSTORE_HEADER;
}

int ilcstore_slot_valid(const ilcstore_t *s, int i, uint32_t *seq, uint32_t *len)
{
    const uint8_t *h = s->slot[i];
    if (rd32(h) != ILCSTORE_MAGIC || (rd32(h + 4) & 0xFFFFU) != ILCSTORE_VERSION ||
        (rd32(h + 4) >> 16) != ILCSTORE_HEADER || rd32(h + 20) != ilc_crc32(h, 20U)) {
        return 0;
    }
    const uint32_t n = rd32(h + 12);
    if (n > ilcstore_capacity(s) || rd32(h + 16) != ilc_crc32(h + ILCSTORE_HEADER, n)) {
        return 0;
    }
    if (seq != 0) {
        *seq = rd32(h + 8);
    }
    if (len != 0) {
        *len = n;
    }
    return 1;
}

ilcstore_result_t ilcstore_find(const ilcstore_t *s)
{
    ilcstore_result_t r = {ILCSTORE_EMPTY, {G4_FLASH_OK, 0U}, -1, 0U, 0U, 0};
    if (s == 0) {
        r.code = ILCSTORE_ERR_NULL;
        return r;
    }
    for (int i = 0; i < 2; ++i) {
        uint32_t seq = 0U;
        uint32_t len = 0U;
        if (!ilcstore_slot_valid(s, i, &seq, &len)) {
            continue;
        }
        /* newer = larger modulo 2^32 */
        if (r.slot < 0 || (int32_t)(seq - r.seq) > 0) {
            r.code = ILCSTORE_OK;
            r.slot = i;
            r.seq = seq;
            r.len = len;
            r.image = s->slot[i] + ILCSTORE_HEADER;
        }
    }
    return r;
}

static g4_flash_result_t program_bytes(const ilcstore_t *s, uint8_t *dst, const uint8_t *src,
                                       uint32_t len)
{
    g4_flash_result_t fr = {G4_FLASH_OK, 0U};
    for (uint32_t off = 0U; off < len && fr.code == G4_FLASH_OK; off += 8U) {
        uint8_t b[8];
        const uint32_t n = (len - off < 8U) ? (len - off) : 8U;
        memset(b, 0xFF, sizeof b);
        memcpy(b, src + off, n);
        uint32_t w[2];
        memcpy(w, b, sizeof w);
        fr = g4_flash_program(s->regs, (volatile uint32_t *)(void *)(dst + off), w, 1U);
    }
    return fr;
}

ilcstore_result_t ilcstore_save(const ilcstore_t *s, const uint8_t *image, uint32_t len)
{
    ilcstore_result_t r = {ILCSTORE_OK, {G4_FLASH_OK, 0U}, -1, 0U, len, 0};
    if (s == 0 || image == 0) {
        r.code = ILCSTORE_ERR_NULL;
        return r;
    }
    if (len > ilcstore_capacity(s)) {
        r.code = ILCSTORE_ERR_TOO_BIG;
        return r;
    }
    const ilcstore_result_t cur = ilcstore_find(s);
    const int t = (cur.code == ILCSTORE_OK) ? 1 - cur.slot : 0;
    const uint32_t seq = (cur.code == ILCSTORE_OK) ? cur.seq + 1U : 1U;
    r.slot = t;
    r.seq = seq;
    uint8_t h[ILCSTORE_HEADER];
    memset(h, 0, sizeof h);
    wr32(h, ILCSTORE_MAGIC);
    wr32(h + 4, ILCSTORE_VERSION | (ILCSTORE_HEADER << 16));
    wr32(h + 8, seq);
    wr32(h + 12, len);
    wr32(h + 16, ilc_crc32(image, len));
    wr32(h + 20, ilc_crc32(h, 20U));

    g4_flash_result_t fr = g4_flash_unlock(s->regs);
    for (uint32_t p = 0U; p < s->pages && fr.code == G4_FLASH_OK; ++p) {
        fr = g4_flash_erase_page(s->regs, s->bank, s->first_page[t] + p);
    }
    if (fr.code == G4_FLASH_OK) {
        fr = program_bytes(s, s->slot[t] + ILCSTORE_HEADER, image, len);
    }
    if (fr.code == G4_FLASH_OK) {
        fr = program_bytes(s, s->slot[t], h, ILCSTORE_HEADER); /* the commit */
    }
    g4_flash_lock(s->regs);
    g4_flash_dcache_flush(s->regs);
    if (fr.code != G4_FLASH_OK) {
        r.code = ILCSTORE_ERR_FLASH;
        r.flash = fr;
        return r;
    }
    uint32_t rseq = 0U;
    uint32_t rlen = 0U;
    if (!ilcstore_slot_valid(s, t, &rseq, &rlen) || rseq != seq || rlen != len ||
        memcmp(s->slot[t] + ILCSTORE_HEADER, image, len) != 0) {
        r.code = ILCSTORE_ERR_VERIFY;
        return r;
    }
    r.image = s->slot[t] + ILCSTORE_HEADER;
    return r;
}
