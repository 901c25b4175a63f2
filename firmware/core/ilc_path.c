/*
 * ilc_path.c — ILC indexed by the position along the traced contour. See ilc_path.h; where the
 * probe is on the path (ilc_path_locate): ilc_path_search.c.
 */
#include "ilc_path.h"

#include <string.h>

#define E_Q12_MAX 4095u           /* samples summed per cell and repetition */
#define E_Q16_LIM ((1 << 23) - 1) /* |e| ≤ 128 N in Q16 */

static int32_t clamp32(int32_t v, int32_t lo, int32_t hi)
{
    return (v < lo) ? lo : ((v > hi) ? hi : v);
}

static int64_t abs64(int64_t v)
{
    return (v < 0) ? -v : v;
}

static ilc_status_t fail(ilc_path_cfg_error_t *err, const char *f, int64_t v, int64_t lo,
                         int64_t hi)
{
    if (err != NULL) {
        err->field = f;
        err->value = v;
        err->min = lo;
        err->max = hi;
    }
    return ILC_ERR_RANGE;
}

ilc_status_t ilc_path_config_check(const ilc_path_config_t *cfg, ilc_path_cfg_error_t *err)
{
    if (cfg == NULL) {
        return ILC_ERR_NULL;
    }
    const int64_t one = 65536;
    if (cfg->gain < 0 || cfg->gain > 2 * one) {
        return fail(err, "gain", cfg->gain, 0, 2 * one);
    }
    if (cfg->fn_nominal <= 0 || cfg->fn_nominal > 1000 * one) {
        return fail(err, "fn_nominal", cfg->fn_nominal, 1, 1000 * one);
    }
    if (cfg->fn_contact_min < 0 || cfg->fn_contact_min > cfg->fn_nominal) {
        return fail(err, "fn_contact_min", cfg->fn_contact_min, 0, cfg->fn_nominal);
    }
    if (cfg->corr_limit <= 0 || cfg->corr_limit > 100 * one) {
        return fail(err, "corr_limit", cfg->corr_limit, 1, 100 * one);
    }
    const int64_t cmin = 168;   /* 1e-5 m in Q24 */
    const int64_t cmax = 33554; /* 2e-3 m */
    if (cfg->cell_m < cmin || cfg->cell_m > cmax) {
        return fail(err, "cell_m", cfg->cell_m, cmin, cmax);
    }
    if (cfg->tol_m < cfg->cell_m || cfg->tol_m > 838861) { /* 0.05 m */
        return fail(err, "tol_m", cfg->tol_m, cfg->cell_m, 838861);
    }
    if (cfg->lead_q8 > ILC_PATH_LEAD_MAX * 256u) {
        return fail(err, "lead_q8", cfg->lead_q8, 0, (int64_t)ILC_PATH_LEAD_MAX * 256);
    }
    if (cfg->qf_m < 1u || cfg->qf_m > ILC_PATH_QF_MAX) {
        return fail(err, "qf_m", cfg->qf_m, 1, ILC_PATH_QF_MAX);
    }
    if (cfg->rep_floor < 0 || cfg->rep_floor > 100 * one) {
        return fail(err, "rep_floor", cfg->rep_floor, 0, 100 * one);
    }
    if (cfg->link1_m <= 0 || cfg->link2_m <= 0) {
        return fail(err, cfg->link1_m <= 0 ? "link1_m" : "link2_m",
                    cfg->link1_m <= 0 ? cfg->link1_m : cfg->link2_m, 1, INT32_MAX);
    }
    if (err != NULL) {
        err->field = NULL;
        err->value = 0;
        err->min = 0;
        err->max = 0;
    }
    return ILC_OK;
}

uint16_t ilc_path_qf_m_from_cut(q16_t fc_per_mm, q24_t cell_m)
{
    if (fc_per_mm <= 0 || cell_m <= 0) {
        return 1u;
    }
    const int64_t den = (int64_t)fc_per_mm * cell_m * 1000;
    const int64_t m = fix_div_round64(ILC_PATH_HALF_GAIN_Q40, den);
    if (m < 1) {
        return 1u;
    }
    return (m > (int64_t)ILC_PATH_QF_MAX) ? (uint16_t)ILC_PATH_QF_MAX : (uint16_t)m;
}

uint32_t ilc_path_lead_q8(uint32_t delay_ms, q24_t speed, q24_t cell_m)
{
    if (cell_m <= 0) {
        return 0u;
    }
    const int64_t v = abs64(speed);
    const int64_t l = fix_div_round64((int64_t)delay_ms * v * 256, (int64_t)1000 * cell_m);
    return (l > (int64_t)ILC_PATH_LEAD_MAX * 256) ? ILC_PATH_LEAD_MAX * 256u : (uint32_t)l;
}

void ilc_path_init(ilc_path_state_t *st)
{
    if (st == NULL) {
        return;
    }
    memset(st, 0, sizeof *st);
    st->last_s = -1;
}

void ilc_path_run_start(ilc_path_state_t *st)
{
    if (st == NULL) {
        return;
    }
    st->cur = 0u;
    st->scanning = false;
}

q16_t ilc_path_cell_mean(const ilc_path_cell_t *c)
{
    if (c->cnt == 0u) {
        return 0;
    }
    /* round(16·esum / cnt) in 32 bits (no 64-bit division: a library call on the M4):
     * esum = q·cnt + r, |r| < cnt ≤ 4095, so 16·q + round(16·r / cnt) is exactly the same */
    const int32_t d = (int32_t)c->cnt;
    const int32_t q = c->esum / d;
    const int32_t r = c->esum % d;
    const int32_t f = (r >= 0) ? (16 * r + d / 2) / d : -((-16 * r + d / 2) / d);
    return fix_add_sat(fix_sat32((int64_t)q * 16), f);
}

ilc_status_t ilc_path_step(const ilc_path_config_t *cfg, ilc_path_state_t *st, q24_t x, q24_t y,
                           q16_t fn_meas, bool learn, q16_t *delta_fn)
{
    if (cfg == NULL || st == NULL || delta_fn == NULL) {
        return ILC_ERR_NULL;
    }
    *delta_fn = 0;
    st->last_learned = false;
    if (st->commit_phase != 0u) {
        return ILC_ERR_BUSY;
    }
    int32_t s = -1;
    const ilc_path_where_t w = ilc_path_locate(cfg, st, x, y, &s);
    st->last_where = (uint8_t)w;
    st->last_s = s;
    const q16_t err = fix_sub_sat(cfg->fn_nominal, fn_meas);
    st->last_err = err;
    if (w != ILC_PATH_ON) {
        if (w == ILC_PATH_BEYOND) {
            st->ticks_beyond++;
        } else {
            st->ticks_off++;
        }
        st->last_delta = 0;
        return ILC_OK;
    }
    const uint32_t j = (uint32_t)s >> 16;
    const int64_t f = s & 0xFFFF;
    int32_t dfn = 0;
    if (j < st->n_committed) {
        const int64_t a0 = st->cell[j].a;
        const int64_t a1 = (j + 1u < st->n_committed) ? st->cell[j + 1u].a : a0;
        dfn = fix_sat32(a0 + fix_rshift_round64((a1 - a0) * f, 16U));
        dfn = clamp32(dfn, -cfg->corr_limit, cfg->corr_limit);
    }
    if (learn && fn_meas >= cfg->fn_contact_min) {
        ilc_path_cell_t *c = &st->cell[j];
        if (c->cnt < E_Q12_MAX) {
            const int32_t e = clamp32(err, -E_Q16_LIM, E_Q16_LIM);
            c->esum += (int32_t)fix_rshift_round64(e, 4U);
            c->cnt++;
        }
        st->ticks_learned++;
        st->last_learned = true;
    }
    st->last_delta = dfn;
    *delta_fn = dfn;
    return ILC_OK;
}

ilc_status_t ilc_path_end_begin(const ilc_path_config_t *cfg, ilc_path_state_t *st, bool faulted)
{
    if (cfg == NULL || st == NULL) {
        return ILC_ERR_NULL;
    }
    if (st->commit_phase != 0u) {
        return ILC_ERR_BUSY;
    }
    st->commit_faulted = faulted;
    st->commit_cursor = 0u;
    st->commit_n = st->n_cells;
    if (faulted) {
        st->n_cells = st->n_committed; /* the cells it laid are dropped */
        st->commit_phase = 3u;
    } else {
        st->commit_phase = 1u;
    }
    return ILC_OK;
}

/* ē_L(i): the mean error at i + L, interpolated (Q8); false when neither cell has data */
static bool mean_at_lead(const ilc_path_config_t *cfg, const ilc_path_state_t *st, uint32_t i,
                         int32_t *out)
{
    const uint32_t li = cfg->lead_q8 >> 8;
    const int64_t fr = (int64_t)(cfg->lead_q8 & 255u);
    const uint32_t n = st->n_cells;
    int64_t acc = 0;
    int64_t wsum = 0;
    const uint32_t i0 = i + li;
    if (i0 < n && st->cell[i0].cnt > 0u && fr < 256) {
        acc += (256 - fr) * ilc_path_cell_mean(&st->cell[i0]);
        wsum += 256 - fr;
    }
    if (fr > 0 && i0 + 1u < n && st->cell[i0 + 1u].cnt > 0u) {
        acc += fr * ilc_path_cell_mean(&st->cell[i0 + 1u]);
        wsum += fr;
    }
    if (wsum == 0) {
        return false;
    }
    *out = fix_sat32(fix_div_round64(acc, wsum));
    return true;
}

/* pass 1 on cell i: r(i) into esum, the repeatability memory d */
static void commit_r(const ilc_path_config_t *cfg, ilc_path_state_t *st, uint32_t i)
{
    ilc_path_cell_t *c = &st->cell[i];
    int32_t el = 0;
    int32_t r = c->a;
    if (mean_at_lead(cfg, st, i, &el)) {
        const int64_t d = (int64_t)el + c->a;
        int64_t rho = 65536;
        if (c->dprev != ILC_PATH_D_NONE && cfg->rep_floor > 0) {
            const int64_t dp = (int64_t)c->dprev * 256;
            const int64_t num = abs64(d - dp);
            int64_t den = abs64(d) + abs64(dp);
            if (den < cfg->rep_floor) {
                den = cfg->rep_floor;
            }
            rho = (num >= den) ? 0 : 65536 - (num << 16) / den;
        }
        const int32_t g = (int32_t)fix_rshift_round64((int64_t)cfg->gain * rho, 16U);
        r = fix_add_sat(c->a, fix_mul(g, el, 16U));
        c->dprev = (int16_t)clamp32((int32_t)fix_sat32(fix_rshift_round64(d, 8U)), -32767, 32767);
    }
    c->esum = r; /* ē of cell i is no longer needed: only cells ≤ i read it */
}

/* pass 2 on cell i: the zero-phase triangular Q filter of r */
static void commit_filter(const ilc_path_config_t *cfg, ilc_path_state_t *st, uint32_t i)
{
    const int32_t m = (int32_t)cfg->qf_m;
    const int32_t n = (int32_t)st->n_cells;
    int64_t acc = 0;
    int64_t hs = 0;
    for (int32_t k = 1 - m; k < m; ++k) {
        const int32_t idx = (int32_t)i + k;
        if (idx < 0 || idx >= n) {
            continue;
        }
        const int64_t h = m - ((k < 0) ? -k : k);
        acc += h * st->cell[idx].esum;
        hs += h;
    }
    st->cell[i].a = clamp32(fix_sat32(fix_div_round64(acc, hs)), -cfg->corr_limit, cfg->corr_limit);
}

bool ilc_path_commit_step(const ilc_path_config_t *cfg, ilc_path_state_t *st, uint32_t max_cells)
{
    if (cfg == NULL || st == NULL) {
        return false;
    }
    uint32_t budget = max_cells;
    uint32_t cur = st->commit_cursor;
    for (uint32_t guard = 0u; guard < 6u && budget > 0u && st->commit_phase != 0u; ++guard) {
        const uint32_t n = (st->commit_phase == 3u) ? st->commit_n : st->n_cells;
        if (cur >= n) {
            budget--;
            cur = 0u;
            if (st->commit_phase < 3u) {
                st->commit_phase++;
                continue;
            }
            if (st->commit_faulted) {
                st->reps_faulted++;
            } else {
                st->n_committed = st->n_cells;
                st->reps_learned++;
            }
            st->ticks_learned = 0u;
            st->ticks_off = 0u;
            st->ticks_beyond = 0u;
            st->commit_phase = 0u;
            break;
        }
        const uint32_t end = (budget < n - cur) ? cur + budget : n;
        for (uint32_t i = cur; i < end; ++i) {
            if (st->commit_phase == 1u) {
                commit_r(cfg, st, i);
            } else if (st->commit_phase == 2u) {
                commit_filter(cfg, st, i);
            } else {
                st->cell[i].esum = 0;
                st->cell[i].cnt = 0u;
            }
        }
        budget -= end - cur;
        cur = end;
    }
    st->commit_cursor = cur;
    return st->commit_phase == 0u;
}

ilc_status_t ilc_path_end_discard(ilc_path_state_t *st)
{
    if (st == NULL) {
        return ILC_ERR_NULL;
    }
    if (st->commit_phase == 0u || st->commit_faulted) {
        return ILC_OK; /* nothing pending, or already discarded */
    }
    if (st->commit_phase != 1u || st->commit_cursor != 0u) {
        return ILC_ERR_BUSY; /* pass 1 has begun: the repeatability memory has changed */
    }
    st->commit_faulted = true;
    st->n_cells = st->n_committed; /* the cells it laid are dropped */
    st->commit_phase = 3u;
    return ILC_OK;
}

bool ilc_path_committing(const ilc_path_state_t *st)
{
    return st != NULL && st->commit_phase != 0u;
}

ilc_status_t ilc_path_end_repetition(const ilc_path_config_t *cfg, ilc_path_state_t *st,
                                     bool faulted)
{
    const ilc_status_t s = ilc_path_end_begin(cfg, st, faulted);
    if (s != ILC_OK) {
        return s;
    }
    (void)ilc_path_commit_step(cfg, st, 4u * ILC_PATH_CELLS + 8u);
    return ILC_OK;
}
