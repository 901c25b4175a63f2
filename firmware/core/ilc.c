/*
 * ilc.c — the seed paper's §IV ILC in a bounded, double-buffered sparse store. See ilc.h for the
 * law, the representation and the API; docs/ilc.md for the figures. The front end (lead and
 * Q-filter): ilc_front.c; the configuration's check: ilc_config.c.
 */
#include "ilc.h"

#include <string.h>

#include "ilc_arith.h"

#define Q16_ONE 65536u

/* ---- the law's pieces ----------------------------------------------------------------------- */

void ilc_locate(const ilc_config_t *cfg, bang_t q2, bang_t thetar, ilc_where_t *out)
{
    /* eq. 7, q2 axis: clamp to [q2_min, q2_max], then scale to N1 intervals (Q16) */
    const int64_t span = (int64_t)cfg->q2_max - (int64_t)cfg->q2_min;
    int64_t num = (int64_t)fix_bang_diff(q2, 0u) - (int64_t)cfg->q2_min;
    if (num < 0) {
        num = 0;
    }
    if (num > span) {
        num = span;
    }
    const uint64_t qt = ((uint64_t)num * cfg->n1 * Q16_ONE) / (uint64_t)span; /* ≤ N1·2^16 */
    /* eq. 7, θr axis: one turn is 2^32 */
    const uint64_t tt = ((uint64_t)thetar * cfg->n2) >> 16; /* Q16, < N2·2^16 */
    /* eqs. 8–9 */
    out->i = (uint32_t)(qt >> 16);
    out->fx = (uint32_t)(qt & 0xFFFFu);
    out->j = (uint32_t)(tt >> 16);
    out->fy = (uint32_t)(tt & 0xFFFFu);
    const uint32_t j1 = (out->j + 1u < cfg->n2) ? out->j + 1u : 0u;

    uint32_t p[4];
    uint32_t psum = 0u;
    uint32_t best = 0u;
    for (uint32_t c = 0u; c < 4u; ++c) {
        const uint32_t di = c >> 1; /* 0: row ĩ, 1: row ĩ+1 */
        const uint32_t dj = c & 1u; /* 0: column j̃, 1: column j̃+1 */
        out->ci[c] = out->i + di;
        out->cj[c] = dj ? j1 : out->j;
        const int32_t dx = (int32_t)(di ? Q16_ONE - out->fx : out->fx);
        const int32_t dy = (int32_t)(dj ? Q16_ONE - out->fy : out->fy);
        /* eq. 10 (fix_hypot's rounding, by the 32-bit root: sq < 2^32); a corner at distance
         * ≥ 1 needs no square root: its p⁺ is 0 either way */
        const uint64_t sq = (uint64_t)((int64_t)dx * dx) + (uint64_t)((int64_t)dy * dy);
        out->d[c] = (sq >= ((uint64_t)1 << 32)) ? Q16_ONE : ilc_root_round32((uint32_t)sq);
        /* eq. 6: p⁺(1 − d) */
        p[c] = (out->d[c] < Q16_ONE) ? Q16_ONE - out->d[c] : 0u;
        psum += p[c];
        if (p[c] > p[best]) {
            best = c;
        }
    }
    /* eq. 11; psum ≥ 65536 − 46341 > 0 */
    uint32_t wsum = 0u;
    for (uint32_t c = 0u; c < 4u; ++c) {
        /* the 32-bit divide unless p = 1 (2^32 does not fit): the same quotient */
        out->w[c] =
            (p[c] < Q16_ONE) ? (p[c] << 16) / psum : (uint32_t)(((uint64_t)p[c] << 16) / psum);
        wsum += out->w[c];
    }
    out->w[best] += Q16_ONE - wsum;
}

bool ilc_cell_merge(ilc_cell_t *a, int32_t df, int32_t e, uint32_t w)
{
    if (w == 0u) {
        return false;
    }
    const uint64_t total = (uint64_t)a->w + w;
    const int64_t f = (int64_t)(((uint64_t)w << 30) / total); /* Q30, ≤ 2^30 */
    const int64_t ddf = (int64_t)df - a->df;
    const int64_t de = (int64_t)e - a->e;
    a->df = fix_sat32((int64_t)a->df + fix_rshift_round64(ddf * f, 30U));
    a->e = fix_sat32((int64_t)a->e + fix_rshift_round64(de * f, 30U));
    if (total > UINT32_MAX) {
        a->w = UINT32_MAX;
        return true;
    }
    a->w = (uint32_t)total;
    return false;
}

int32_t ilc_cell_read(const ilc_config_t *cfg, const ilc_cell_t *c)
{
    if (c->w == 0u) {
        return 0;
    }
    return fix_add_sat(c->df, fix_mul(cfg->gain, c->e, 16U));
}

uint32_t ilc_cell_scale_w(const ilc_config_t *cfg, uint32_t w)
{
    return (uint32_t)(((uint64_t)w * (uint64_t)(uint32_t)cfg->lambda + 32768u) >> 16);
}

/* ---- the store ------------------------------------------------------------------------------ */

uint32_t ilc_key(const ilc_config_t *cfg, uint32_t i, uint32_t j)
{
    return 1u + i * cfg->n2 + j;
}

uint32_t ilc_home(uint32_t key)
{
    return (uint32_t)(key * 2654435761u) >> (32u - ILC_HASH_BITS);
}

/* Robin Hood linear probing: an insertion takes the slot of any cell that is closer to its own
 * home than the new cell is (that cell moves on), so a lookup can stop as soon as it meets a
 * cell closer to its home than the probe distance. This keeps every displacement below
 * ILC_PROBE_MAX up to ~95 % load, where plain linear probing fails at ~60 % (docs/ilc.md). */
static uint32_t disp(uint32_t slot, uint32_t key)
{
    return slot - ilc_home(key);
}

int32_t ilc_find(const ilc_state_t *st, uint32_t key)
{
    const uint32_t h = ilc_home(key);
    for (uint32_t p = 0u; p < ILC_PROBE_MAX; ++p) {
        const uint32_t k = st->slot[h + p].key;
        if (k == key) {
            return (int32_t)(h + p);
        }
        if (k == 0u || disp(h + p, k) < p) {
            return -1; /* Robin Hood: key would have displaced this cell */
        }
    }
    return -1;
}

/* Whether inserting key (absent) succeeds: the same walk as store_insert, without moving. */
static bool insert_fits(const ilc_state_t *st, uint32_t key)
{
    uint32_t d = 0u;
    for (uint32_t pos = ilc_home(key); pos < ILC_SLOTS && d < ILC_PROBE_MAX; ++pos, ++d) {
        const uint32_t k = st->slot[pos].key;
        if (k == 0u) {
            return true;
        }
        const uint32_t dk = disp(pos, k);
        if (dk < d) {
            d = dk; /* the evicted cell travels on */
        }
    }
    return false;
}

/* Insert key (absent; insert_fits() true). Cells move towards the end of their chain, none is
 * lost or changed. Returns the new cell's slot. Bounded by ILC_SLOTS. */
static int32_t store_insert(ilc_state_t *st, uint32_t key)
{
    ilc_slot_t carried;
    memset(&carried, 0, sizeof carried);
    carried.key = key;
    int32_t placed = -1;
    uint32_t d = 0u;
    for (uint32_t pos = ilc_home(key); pos < ILC_SLOTS; ++pos, ++d) {
        ilc_slot_t *s = &st->slot[pos];
        if (s->key == 0u) {
            *s = carried;
            return (placed >= 0) ? placed : (int32_t)pos;
        }
        const uint32_t dk = disp(pos, s->key);
        if (dk < d) {
            const ilc_slot_t tmp = *s;
            *s = carried;
            carried = tmp;
            if (placed < 0) {
                placed = (int32_t)pos;
            }
            d = dk;
        }
    }
    return placed; /* not reached when insert_fits() held */
}

int32_t ilc_find_or_insert(ilc_state_t *st, uint32_t key)
{
    const int32_t s = ilc_find(st, key);
    if (s >= 0) {
        return s;
    }
    if (st->full || st->cells_used >= ILC_CELLS_MAX || !insert_fits(st, key)) {
        st->full = true;
        return -1;
    }
    const int32_t n = store_insert(st, key);
    st->cells_used++;
    if (st->cells_used > st->cells_peak) {
        st->cells_peak = st->cells_used;
    }
    return n;
}

/* Remove the cell in slot `hole` (Robin Hood backward-shift deletion): the following cells of
 * the chain that are not at home move back by one. Bounded by ILC_SLOTS. */
static void store_delete(ilc_state_t *st, uint32_t hole)
{
    memset(&st->slot[hole], 0, sizeof st->slot[hole]);
    st->cells_used--;
    for (uint32_t k = hole + 1u; k < ILC_SLOTS; ++k) {
        if (st->slot[k].key == 0u || disp(k, st->slot[k].key) == 0u) {
            return;
        }
        st->slot[k - 1u] = st->slot[k];
        memset(&st->slot[k], 0, sizeof st->slot[k]);
    }
}

/* ---- API ------------------------------------------------------------------------------------ */

ilc_status_t ilc_init(const ilc_config_t *cfg, ilc_state_t *st)
{
    if (cfg == NULL || st == NULL) {
        return ILC_ERR_NULL;
    }
    memset(st, 0, sizeof *st);
    return ILC_OK;
}

/* ---- one tick ------------------------------------------------------------------------------- */

/* eq. 15 for one sample (averages df24, e24 in Q24) at the cells of wh */
static void learn_at(const ilc_config_t *cfg, ilc_state_t *st, const ilc_where_t *wh, int32_t df24,
                     int32_t e24)
{
    for (uint32_t c = 0u; c < 4u; ++c) {
        if (wh->w[c] != 0u) { /* p⁺ = 0: this cell is outside the 2×2 portion (eq. 6) */
            (void)ilc_find_or_insert(st, ilc_key(cfg, wh->ci[c], wh->cj[c]));
        }
    }
    /* found after every insertion: an insertion may move other cells (Robin Hood) */
    for (uint32_t c = 0u; c < 4u; ++c) {
        if (wh->w[c] == 0u) {
            continue;
        }
        const int32_t s = ilc_find(st, ilc_key(cfg, wh->ci[c], wh->cj[c]));
        if (s < 0) {
            st->samples_dropped++;
            st->dropped_total++;
            continue;
        }
        if (ilc_cell_merge(&st->slot[s].cur, df24, e24, wh->w[c])) {
            st->w_saturations++;
        }
    }
    st->ticks_learned++;
}

ilc_status_t ilc_step(const ilc_config_t *cfg, ilc_state_t *st, bang_t q2, bang_t thetar,
                      q16_t fn_meas, bool learn_enable, q16_t *delta_fn)
{
    if (cfg == NULL || st == NULL || delta_fn == NULL) {
        return ILC_ERR_NULL;
    }
    if (st->commit_phase != 0u) {
        *delta_fn = 0; /* the tables are being merged: no correction, nothing learned */
        st->last_learned = false;
        return ILC_ERR_BUSY;
    }
    ilc_where_t wh;
    ilc_locate(cfg, q2, thetar, &wh);

    /* eqs. 12–13 from the (k−1)-th tables (a cell not in the store reads 0) */
    int64_t acc = 0;
    uint8_t hits = 0u;
    for (uint32_t c = 0u; c < 4u; ++c) {
        if (wh.w[c] == 0u) {
            continue;
        }
        const int32_t s = ilc_find(st, ilc_key(cfg, wh.ci[c], wh.cj[c]));
        if (s >= 0 && st->slot[s].prev.w != 0u) {
            acc += (int64_t)wh.w[c] * ilc_cell_read(cfg, &st->slot[s].prev);
            hits++;
        }
    }
    int32_t delta = fix_shift_sat(fix_sat32(fix_rshift_round64(acc, 16U)), -8);
    if (delta > cfg->corr_limit) {
        delta = cfg->corr_limit;
    }
    if (delta < -cfg->corr_limit) {
        delta = -cfg->corr_limit;
    }
    const q16_t err = fix_sub_sat(cfg->fn_nominal, fn_meas); /* eq. 14, nominal set-point */
    const bool learnable = learn_enable && fn_meas >= cfg->fn_contact_min;

    /* eq. 15 into the k-th tables: this tick's pair (paper), or the front end's sample */
    bool learned = false;
    if (!ilc_front_active(cfg)) {
        if (learnable) {
            learn_at(cfg, st, &wh, fix_shift_sat(delta, 8), fix_shift_sat(err, 8));
            learned = true;
        }
    } else {
        ilc_sample_t smp;
        if (ilc_front_push(cfg, &st->front, q2, thetar, delta, err, learnable, &smp)) {
            ilc_where_t ws;
            ilc_locate(cfg, smp.q2, smp.thetar, &ws);
            learn_at(cfg, st, &ws, fix_shift_sat(smp.df, 8), fix_shift_sat(smp.e, 8));
            learned = true;
        }
    }

    st->last_i = (uint16_t)wh.i;
    st->last_j = (uint16_t)wh.j;
    for (uint32_t c = 0u; c < 4u; ++c) {
        st->last_w[c] = wh.w[c];
    }
    st->last_hits = hits;
    st->last_learned = learned;
    st->last_delta = delta;
    st->last_err = err;
    *delta_fn = delta;
    return ILC_OK;
}

/* pass 1 on one slot: merge (or discard) this repetition's tables */
static void commit_merge(const ilc_config_t *cfg, ilc_state_t *st, uint32_t s)
{
    ilc_slot_t *sl = &st->slot[s];
    if (sl->key == 0u) {
        return;
    }
    if (!st->commit_faulted) {
        ilc_cell_t next = sl->prev;
        next.w = ilc_cell_scale_w(cfg, sl->prev.w);
        if (ilc_cell_merge(&next, sl->cur.df, sl->cur.e, sl->cur.w)) {
            st->w_saturations++;
        }
        if (next.w == 0u) {
            next.df = 0;
            next.e = 0;
        }
        sl->prev = next;
    }
    memset(&sl->cur, 0, sizeof sl->cur);
}

/* pass 2 on one slot: remove an empty cell; the cell moved into s is examined again */
static void commit_compact(ilc_state_t *st, uint32_t s)
{
    for (uint32_t guard = 0u; guard < ILC_SLOTS; ++guard) {
        if (st->slot[s].key == 0u || st->slot[s].prev.w != 0u) {
            return;
        }
        store_delete(st, s);
    }
}

ilc_status_t ilc_end_repetition_begin(const ilc_config_t *cfg, ilc_state_t *st, bool faulted)
{
    if (cfg == NULL || st == NULL) {
        return ILC_ERR_NULL;
    }
    if (st->commit_phase != 0u) {
        return ILC_ERR_BUSY;
    }
    st->commit_phase = 1u;
    st->commit_faulted = faulted;
    ilc_front_reset(st); /* ticks not yet learned (the last L + M − 1) end with the run */
    st->commit_cursor = 0u;
    return ILC_OK;
}

bool ilc_commit_step(const ilc_config_t *cfg, ilc_state_t *st, uint32_t max_slots)
{
    if (cfg == NULL || st == NULL) {
        return false;
    }
    /* one step per slot, plus one per pass transition; a run of slots in a tight loop */
    uint32_t budget = max_slots;
    uint32_t cur = st->commit_cursor;
    for (uint32_t guard = 0u; guard < 4u && budget > 0u && st->commit_phase != 0u; ++guard) {
        if (cur >= ILC_SLOTS) {
            budget--;
            cur = 0u;
            if (st->commit_phase == 1u) {
                st->commit_phase = 2u;
                continue;
            }
            if (st->commit_faulted) {
                st->reps_faulted++;
            } else {
                st->reps_learned++;
            }
            st->full = false;
            st->samples_dropped = 0u;
            st->ticks_learned = 0u;
            st->commit_phase = 0u;
            break;
        }
        const uint32_t end = (budget < ILC_SLOTS - cur) ? cur + budget : ILC_SLOTS;
        if (st->commit_phase == 1u) {
            for (uint32_t s = cur; s < end; ++s) {
                commit_merge(cfg, st, s);
            }
        } else {
            for (uint32_t s = cur; s < end; ++s) {
                commit_compact(st, s);
            }
        }
        budget -= end - cur;
        cur = end;
    }
    st->commit_cursor = cur;
    return st->commit_phase == 0u;
}

ilc_status_t ilc_end_discard(ilc_state_t *st)
{
    if (st == NULL) {
        return ILC_ERR_NULL;
    }
    if (st->commit_phase == 0u || st->commit_faulted) {
        return ILC_OK;
    }
    if (st->commit_phase != 1u || st->commit_cursor != 0u) {
        return ILC_ERR_BUSY; /* slots already merged: too late */
    }
    st->commit_faulted = true;
    return ILC_OK;
}

bool ilc_committing(const ilc_state_t *st)
{
    return st != NULL && st->commit_phase != 0u;
}

ilc_status_t ilc_end_repetition(const ilc_config_t *cfg, ilc_state_t *st, bool faulted)
{
    const ilc_status_t r = ilc_end_repetition_begin(cfg, st, faulted);
    if (r != ILC_OK) {
        return r;
    }
    /* 2 passes of ILC_SLOTS slots and the final step */
    (void)ilc_commit_step(cfg, st, 2u * ILC_SLOTS + 2u);
    return ILC_OK;
}
