/*
 * ilc_persist.c — ILC table image: serialize, validate, load. Format in ilc_persist.h.
 */
#include "ilc_persist.h"

#include <string.h>

static const uint8_t magic[4] = {'I', 'L', 'C', 'T'};
static const uint8_t magic_path[4] = {'I', 'L', 'C', 'P'};

/* CRC-32 nibble table for the reflected polynomial 0xEDB88320 */
static const uint32_t crc_nib[16] = {
    0x00000000u, 0x1DB71064u, 0x3B6E20C8u, 0x26D930ACu, 0x76DC4190u, 0x6B6B51F4u,
    0x4DB26158u, 0x5005713Cu, 0xEDB88320u, 0xF00F9344u, 0xD6D6A3E8u, 0xCB61B38Cu,
    0x9B64C2B0u, 0x86D3D2D4u, 0xA00AE278u, 0xBDBDF21Cu,
};

uint32_t ilc_crc32(const uint8_t *buf, size_t len)
{
    uint32_t c = 0xFFFFFFFFu;
    for (size_t k = 0; k < len; ++k) {
        c ^= buf[k];
        c = (c >> 4) ^ crc_nib[c & 15u];
        c = (c >> 4) ^ crc_nib[c & 15u];
    }
    return c ^ 0xFFFFFFFFu;
}

const char *ilc_persist_code_str(ilc_persist_code_t code)
{
    switch (code) {
    case ILC_PERSIST_OK: return "ok";
    case ILC_PERSIST_NULL: return "NULL argument";
    case ILC_PERSIST_BUFFER_SMALL: return "buffer too small";
    case ILC_PERSIST_TRUNCATED: return "truncated";
    case ILC_PERSIST_TRAILING: return "size does not match its cell count";
    case ILC_PERSIST_BAD_MAGIC: return "not an ILC table (bad magic)";
    case ILC_PERSIST_BAD_VERSION: return "unsupported format version";
    case ILC_PERSIST_BAD_HEADER: return "bad header size";
    case ILC_PERSIST_TOO_MANY_CELLS: return "more cells than this store holds";
    case ILC_PERSIST_BAD_CRC: return "CRC-32 mismatch (corrupted)";
    case ILC_PERSIST_GRID_MISMATCH: return "learned on another grid";
    case ILC_PERSIST_GEOMETRY_MISMATCH: return "learned for another robot geometry";
    case ILC_PERSIST_BAD_CELL: return "invalid cell";
    case ILC_PERSIST_DUPLICATE_CELL: return "duplicate cell";
    case ILC_PERSIST_BUSY: return "end of repetition still being merged";
    case ILC_PERSIST_DOES_NOT_FIT: return "cell does not fit the store";
    case ILC_PERSIST_LEARNER_MISMATCH: return "learned with another phase lead or Q-filter";
    case ILC_PERSIST_INDEX_MISMATCH: return "learned on another ILC index";
    default: return "unknown error";
    }
}

/* the Q-filter length as stored: 0 and 1 both mean no filter */
static uint32_t learner_m(const ilc_config_t *cfg)
{
    return (cfg->qf_len > 1u) ? cfg->qf_len : 1u;
}

/* ---- little-endian helpers ---- */
static void put16(uint8_t *p, uint32_t v)
{
    p[0] = (uint8_t)(v & 0xFFu);
    p[1] = (uint8_t)((v >> 8) & 0xFFu);
}
static void put32(uint8_t *p, uint32_t v)
{
    for (unsigned k = 0; k < 4u; ++k) {
        p[k] = (uint8_t)((v >> (8u * k)) & 0xFFu);
    }
}
static uint32_t get16(const uint8_t *p)
{
    return (uint32_t)p[0] | ((uint32_t)p[1] << 8);
}
static uint32_t get32(const uint8_t *p)
{
    return (uint32_t)p[0] | ((uint32_t)p[1] << 8) | ((uint32_t)p[2] << 16) | ((uint32_t)p[3] << 24);
}
/* two's complement without implementation-defined conversions */
static uint32_t from_s32(int32_t v)
{
    return (uint32_t)v; /* well defined: modulo 2^32 */
}
static int32_t to_s32(uint32_t u)
{
    if (u <= (uint32_t)INT32_MAX) {
        return (int32_t)u;
    }
    return -(int32_t)(UINT32_MAX - u) - 1;
}

static ilc_persist_result_t res(ilc_persist_code_t code, const char *field, int64_t got,
                                int64_t expected, uint32_t index)
{
    ilc_persist_result_t r;
    r.code = code;
    r.field = field;
    r.got = got;
    r.expected = expected;
    r.index = index;
    return r;
}

size_t ilc_persist_size(const ilc_state_t *st)
{
    return ILC_PERSIST_HEADER + ILC_PERSIST_CELL * (size_t)st->cells_used + 4u;
}

ilc_persist_result_t ilc_persist_save(const ilc_config_t *cfg, const ilc_state_t *st, uint8_t *buf,
                                      size_t cap, size_t *len)
{
    if (cfg == NULL || st == NULL || buf == NULL || len == NULL) {
        return res(ILC_PERSIST_NULL, NULL, 0, 0, 0);
    }
    *len = 0;
    if (ilc_committing(st)) {
        return res(ILC_PERSIST_BUSY, NULL, 0, 0, 0);
    }
    const size_t need = ilc_persist_size(st);
    if (cap < need) {
        return res(ILC_PERSIST_BUFFER_SMALL, NULL, (int64_t)cap, (int64_t)need, 0);
    }
    memset(buf, 0, ILC_PERSIST_HEADER);
    memcpy(buf, magic, 4);
    put16(buf + 4, ILC_PERSIST_VERSION);
    put16(buf + 6, ILC_PERSIST_HEADER);
    put16(buf + 8, cfg->n1);
    put16(buf + 10, cfg->n2);
    put32(buf + 12, from_s32(cfg->q2_min));
    put32(buf + 16, from_s32(cfg->q2_max));
    put32(buf + 20, from_s32(cfg->link1_m));
    put32(buf + 24, from_s32(cfg->link2_m));
    put32(buf + 32, st->reps_learned);
    put32(buf + 36, st->reps_faulted);
    put32(buf + 40, from_s32(cfg->lambda));
    put16(buf + 44, cfg->lead);
    put16(buf + 46, learner_m(cfg));
    uint32_t n = 0;
    uint8_t *p = buf + ILC_PERSIST_HEADER;
    for (uint32_t s = 0; s < ILC_SLOTS && n < st->cells_used; ++s) {
        const ilc_slot_t *sl = &st->slot[s];
        if (sl->key == 0u) {
            continue;
        }
        put32(p, sl->key);
        put32(p + 4, from_s32(sl->prev.df));
        put32(p + 8, from_s32(sl->prev.e));
        put32(p + 12, sl->prev.w);
        p += ILC_PERSIST_CELL;
        n++;
    }
    put32(buf + 28, n);
    const size_t body = ILC_PERSIST_HEADER + ILC_PERSIST_CELL * (size_t)n;
    put32(buf + body, ilc_crc32(buf, body));
    *len = body + 4u;
    return res(ILC_PERSIST_OK, NULL, 0, 0, 0);
}

ilc_persist_result_t ilc_persist_check(const ilc_config_t *cfg, const uint8_t *buf, size_t len)
{
    if (cfg == NULL || buf == NULL) {
        return res(ILC_PERSIST_NULL, NULL, 0, 0, 0);
    }
    if (len < ILC_PERSIST_HEADER + 4u) {
        return res(ILC_PERSIST_TRUNCATED, NULL, (int64_t)len, ILC_PERSIST_HEADER + 4, 0);
    }
    if (memcmp(buf, magic_path, 4) == 0) {
        return res(ILC_PERSIST_INDEX_MISMATCH, "index", ILC_PERSIST_INDEX_PATH,
                   ILC_PERSIST_INDEX_PAPER, 0);
    }
    if (memcmp(buf, magic, 4) != 0) {
        return res(ILC_PERSIST_BAD_MAGIC, "magic", get32(buf), get32(magic), 0);
    }
    if (get16(buf + 4) != ILC_PERSIST_VERSION) {
        return res(ILC_PERSIST_BAD_VERSION, "version", get16(buf + 4), ILC_PERSIST_VERSION, 0);
    }
    if (get16(buf + 6) != ILC_PERSIST_HEADER) {
        return res(ILC_PERSIST_BAD_HEADER, "header size", get16(buf + 6), ILC_PERSIST_HEADER, 0);
    }
    const uint32_t n = get32(buf + 28);
    if (n > ILC_CELLS_MAX) {
        return res(ILC_PERSIST_TOO_MANY_CELLS, "cells", n, (int64_t)ILC_CELLS_MAX, 0);
    }
    const size_t body = ILC_PERSIST_HEADER + ILC_PERSIST_CELL * (size_t)n;
    if (len < body + 4u) {
        return res(ILC_PERSIST_TRUNCATED, NULL, (int64_t)len, (int64_t)(body + 4u), 0);
    }
    if (len > body + 4u) {
        return res(ILC_PERSIST_TRAILING, NULL, (int64_t)len, (int64_t)(body + 4u), 0);
    }
    const uint32_t stored = get32(buf + body);
    const uint32_t computed = ilc_crc32(buf, body);
    if (stored != computed) {
        return res(ILC_PERSIST_BAD_CRC, "crc32", stored, computed, 0);
    }
    if (get16(buf + 8) != cfg->n1) {
        return res(ILC_PERSIST_GRID_MISMATCH, "n1", get16(buf + 8), cfg->n1, 0);
    }
    if (get16(buf + 10) != cfg->n2) {
        return res(ILC_PERSIST_GRID_MISMATCH, "n2", get16(buf + 10), cfg->n2, 0);
    }
    if (to_s32(get32(buf + 12)) != cfg->q2_min) {
        return res(ILC_PERSIST_GRID_MISMATCH, "q2_min", to_s32(get32(buf + 12)), cfg->q2_min, 0);
    }
    if (to_s32(get32(buf + 16)) != cfg->q2_max) {
        return res(ILC_PERSIST_GRID_MISMATCH, "q2_max", to_s32(get32(buf + 16)), cfg->q2_max, 0);
    }
    if (to_s32(get32(buf + 20)) != cfg->link1_m) {
        return res(ILC_PERSIST_GEOMETRY_MISMATCH, "link1_m", to_s32(get32(buf + 20)), cfg->link1_m,
                   0);
    }
    if (to_s32(get32(buf + 24)) != cfg->link2_m) {
        return res(ILC_PERSIST_GEOMETRY_MISMATCH, "link2_m", to_s32(get32(buf + 24)), cfg->link2_m,
                   0);
    }
    /* the cells hold what this learner stores (error L ticks later, filtered over M): a table
     * of another learner would be read with the wrong timing */
    if (get16(buf + 44) != cfg->lead) {
        return res(ILC_PERSIST_LEARNER_MISMATCH, "lead", get16(buf + 44), cfg->lead, 0);
    }
    if (get16(buf + 46) != learner_m(cfg)) {
        return res(ILC_PERSIST_LEARNER_MISMATCH, "qf_len", get16(buf + 46), learner_m(cfg), 0);
    }
    const uint32_t keymax = (uint32_t)(cfg->n1 + 2u) * cfg->n2; /* 1 + (N1+1)·N2 + N2 − 1 */
    for (uint32_t k = 0; k < n; ++k) {
        const uint8_t *p = buf + ILC_PERSIST_HEADER + ILC_PERSIST_CELL * (size_t)k;
        const uint32_t key = get32(p);
        if (key == 0u || key > keymax) {
            return res(ILC_PERSIST_BAD_CELL, "key", key, keymax, k);
        }
        if (get32(p + 12) == 0u) {
            return res(ILC_PERSIST_BAD_CELL, "weight", 0, UINT32_MAX, k);
        }
    }
    return res(ILC_PERSIST_OK, NULL, 0, 0, 0);
}

ilc_persist_result_t ilc_persist_load(const ilc_config_t *cfg, ilc_state_t *st, const uint8_t *buf,
                                      size_t len)
{
    if (st == NULL) {
        return res(ILC_PERSIST_NULL, NULL, 0, 0, 0);
    }
    ilc_persist_result_t r = ilc_persist_check(cfg, buf, len);
    (void)ilc_init(cfg, st);
    if (r.code != ILC_PERSIST_OK) {
        return r;
    }
    const uint32_t n = get32(buf + 28);
    for (uint32_t k = 0; k < n; ++k) {
        const uint8_t *p = buf + ILC_PERSIST_HEADER + ILC_PERSIST_CELL * (size_t)k;
        const uint32_t key = get32(p);
        if (ilc_find(st, key) >= 0) {
            r = res(ILC_PERSIST_DUPLICATE_CELL, "key", key, 0, k);
            break;
        }
        const int32_t s = ilc_find_or_insert(st, key);
        if (s < 0) {
            r = res(ILC_PERSIST_DOES_NOT_FIT, "key", key, 0, k);
            break;
        }
        st->slot[s].prev.df = to_s32(get32(p + 4));
        st->slot[s].prev.e = to_s32(get32(p + 8));
        st->slot[s].prev.w = get32(p + 12);
    }
    if (r.code != ILC_PERSIST_OK) {
        (void)ilc_init(cfg, st);
        return r;
    }
    st->reps_learned = get32(buf + 32);
    st->reps_faulted = get32(buf + 36);
    st->full = false;
    return r;
}

/* ---- the contour-position table ---------------------------------------------------------- */

size_t ilc_path_persist_size(const ilc_path_state_t *st)
{
    return ILC_PATH_PERSIST_HEADER + ILC_PATH_PERSIST_CELL * (size_t)st->n_committed + 4u;
}

ilc_persist_result_t ilc_path_persist_save(const ilc_path_config_t *cfg, const ilc_path_state_t *st,
                                           uint8_t *buf, size_t cap, size_t *len)
{
    if (cfg == NULL || st == NULL || buf == NULL || len == NULL) {
        return res(ILC_PERSIST_NULL, NULL, 0, 0, 0);
    }
    *len = 0;
    if (ilc_path_committing(st)) {
        return res(ILC_PERSIST_BUSY, NULL, 0, 0, 0);
    }
    const uint32_t n = (st->n_committed <= ILC_PATH_CELLS) ? st->n_committed : ILC_PATH_CELLS;
    const size_t need = ILC_PATH_PERSIST_HEADER + ILC_PATH_PERSIST_CELL * (size_t)n + 4u;
    if (cap < need) {
        return res(ILC_PERSIST_BUFFER_SMALL, NULL, (int64_t)cap, (int64_t)need, 0);
    }
    memset(buf, 0, ILC_PATH_PERSIST_HEADER);
    memcpy(buf, magic_path, 4);
    put16(buf + 4, ILC_PATH_PERSIST_VERSION);
    put16(buf + 6, ILC_PATH_PERSIST_HEADER);
    put16(buf + 8, ILC_PERSIST_INDEX_PATH);
    put16(buf + 10, cfg->qf_m);
    put32(buf + 12, from_s32(cfg->cell_m));
    put32(buf + 16, cfg->lead_q8);
    put32(buf + 20, from_s32(cfg->link1_m));
    put32(buf + 24, from_s32(cfg->link2_m));
    put32(buf + 28, n);
    put32(buf + 32, st->reps_learned);
    put32(buf + 36, st->reps_faulted);
    put32(buf + 40, from_s32(cfg->tol_m));
    put32(buf + 44, from_s32(cfg->rep_floor));
    uint8_t *p = buf + ILC_PATH_PERSIST_HEADER;
    for (uint32_t i = 0; i < ILC_PATH_CELLS; ++i) { /* bounded by the table; n ≤ it (above) */
        if (i == n) {
            break;
        }
        const ilc_path_cell_t *c = &st->cell[i];
        put32(p, from_s32(c->x));
        put32(p + 4, from_s32(c->y));
        put32(p + 8, from_s32(c->a));
        put16(p + 12, (uint32_t)(uint16_t)c->dprev);
        p += ILC_PATH_PERSIST_CELL;
    }
    const size_t body = ILC_PATH_PERSIST_HEADER + ILC_PATH_PERSIST_CELL * (size_t)n;
    put32(buf + body, ilc_crc32(buf, body));
    *len = body + 4u;
    return res(ILC_PERSIST_OK, NULL, 0, 0, 0);
}

ilc_persist_result_t ilc_path_persist_check(const ilc_path_config_t *cfg, const uint8_t *buf,
                                            size_t len)
{
    if (cfg == NULL || buf == NULL) {
        return res(ILC_PERSIST_NULL, NULL, 0, 0, 0);
    }
    if (len < ILC_PATH_PERSIST_HEADER + 4u) {
        return res(ILC_PERSIST_TRUNCATED, NULL, (int64_t)len, ILC_PATH_PERSIST_HEADER + 4, 0);
    }
    if (memcmp(buf, magic, 4) == 0) {
        return res(ILC_PERSIST_INDEX_MISMATCH, "index", ILC_PERSIST_INDEX_PAPER,
                   ILC_PERSIST_INDEX_PATH, 0);
    }
    if (memcmp(buf, magic_path, 4) != 0) {
        return res(ILC_PERSIST_BAD_MAGIC, "magic", get32(buf), get32(magic_path), 0);
    }
    if (get16(buf + 4) != ILC_PATH_PERSIST_VERSION) {
        return res(ILC_PERSIST_BAD_VERSION, "version", get16(buf + 4), ILC_PATH_PERSIST_VERSION, 0);
    }
    if (get16(buf + 6) != ILC_PATH_PERSIST_HEADER) {
        return res(ILC_PERSIST_BAD_HEADER, "header size", get16(buf + 6), ILC_PATH_PERSIST_HEADER,
                   0);
    }
    const uint32_t n = get32(buf + 28);
    if (n > ILC_PATH_CELLS) {
        return res(ILC_PERSIST_TOO_MANY_CELLS, "cells", n, (int64_t)ILC_PATH_CELLS, 0);
    }
    const size_t body = ILC_PATH_PERSIST_HEADER + ILC_PATH_PERSIST_CELL * (size_t)n;
    if (len < body + 4u) {
        return res(ILC_PERSIST_TRUNCATED, NULL, (int64_t)len, (int64_t)(body + 4u), 0);
    }
    if (len > body + 4u) {
        return res(ILC_PERSIST_TRAILING, NULL, (int64_t)len, (int64_t)(body + 4u), 0);
    }
    const uint32_t stored = get32(buf + body);
    const uint32_t computed = ilc_crc32(buf, body);
    if (stored != computed) {
        return res(ILC_PERSIST_BAD_CRC, "crc32", stored, computed, 0);
    }
    if (get16(buf + 8) != ILC_PERSIST_INDEX_PATH) {
        return res(ILC_PERSIST_INDEX_MISMATCH, "index", get16(buf + 8), ILC_PERSIST_INDEX_PATH, 0);
    }
    if (to_s32(get32(buf + 20)) != cfg->link1_m) {
        return res(ILC_PERSIST_GEOMETRY_MISMATCH, "link1_m", to_s32(get32(buf + 20)), cfg->link1_m,
                   0);
    }
    if (to_s32(get32(buf + 24)) != cfg->link2_m) {
        return res(ILC_PERSIST_GEOMETRY_MISMATCH, "link2_m", to_s32(get32(buf + 24)), cfg->link2_m,
                   0);
    }
    if (to_s32(get32(buf + 12)) != cfg->cell_m) {
        return res(ILC_PERSIST_LEARNER_MISMATCH, "cell_m", to_s32(get32(buf + 12)), cfg->cell_m, 0);
    }
    if (get32(buf + 16) != cfg->lead_q8) {
        return res(ILC_PERSIST_LEARNER_MISMATCH, "lead_q8", get32(buf + 16), cfg->lead_q8, 0);
    }
    if (get16(buf + 10) != cfg->qf_m) {
        return res(ILC_PERSIST_LEARNER_MISMATCH, "qf_m", get16(buf + 10), cfg->qf_m, 0);
    }
    for (uint32_t k = 0; k < n; ++k) {
        const uint8_t *p = buf + ILC_PATH_PERSIST_HEADER + ILC_PATH_PERSIST_CELL * (size_t)k;
        const int32_t a = to_s32(get32(p + 8));
        if (a > cfg->corr_limit || a < -cfg->corr_limit) {
            return res(ILC_PERSIST_BAD_CELL, "a", a, cfg->corr_limit, k);
        }
    }
    return res(ILC_PERSIST_OK, NULL, 0, 0, 0);
}

ilc_persist_result_t ilc_path_persist_load(const ilc_path_config_t *cfg, ilc_path_state_t *st,
                                           const uint8_t *buf, size_t len)
{
    if (st == NULL) {
        return res(ILC_PERSIST_NULL, NULL, 0, 0, 0);
    }
    const ilc_persist_result_t r = ilc_path_persist_check(cfg, buf, len);
    ilc_path_init(st);
    if (r.code != ILC_PERSIST_OK) {
        return r;
    }
    const uint32_t n = get32(buf + 28);
    for (uint32_t k = 0; k < n; ++k) {
        const uint8_t *p = buf + ILC_PATH_PERSIST_HEADER + ILC_PATH_PERSIST_CELL * (size_t)k;
        ilc_path_cell_t *c = &st->cell[k];
        c->x = to_s32(get32(p));
        c->y = to_s32(get32(p + 4));
        c->a = to_s32(get32(p + 8));
        const uint32_t d = get16(p + 12);
        if (d >= 32768u) {
            c->dprev = (int16_t)((int32_t)d - 65536); /* two's complement, without ?: promotion */
        } else {
            c->dprev = (int16_t)d;
        }
    }
    st->n_cells = n;
    st->n_committed = n;
    st->reps_learned = get32(buf + 32);
    st->reps_faulted = get32(buf + 36);
    return r;
}
