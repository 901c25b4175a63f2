/*
 * ilc_path.c — ILC indexed by the position along the traced contour. See ilc_path.h.
 */
#include "ilc_path.h"

#include <string.h>

#define E_Q12_MAX 4095u           /* samples summed per cell and repetition */
#define E_Q16_LIM ((1 << 23) - 1) /* |e| ≤ 128 N in Q16 */
#define D_LIM (1 << 30)           /* position offsets saturate at 64 m (Q24) */

static int32_t clamp32(int32_t v, int32_t lo, int32_t hi)
{
    return (v < lo) ? lo : ((v > hi) ? hi : v);
}

static int64_t abs64(int64_t v)
{
    return (v < 0) ? -v : v;
}

/* p − q per axis, saturated to ±2^30 so that squares and dot products fit int64 */
static int64_t delta(q24_t p, q24_t q)
{
    const int64_t d = (int64_t)p - q;
    return (d > D_LIM) ? D_LIM : ((d < -D_LIM) ? -D_LIM : d);
}

static int64_t dist2(const ilc_path_cell_t *c, q24_t x, q24_t y)
{
    const int64_t dx = delta(x, c->x);
    const int64_t dy = delta(y, c->y);
    return dx * dx + dy * dy;
}

/* (p − A)·(B − A) */
static int64_t dot_seg(const ilc_path_cell_t *a, const ilc_path_cell_t *b, q24_t x, q24_t y)
{
    return delta(x, a->x) * delta(b->x, a->x) + delta(y, a->y) * delta(b->y, a->y);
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

static void lay_cell(ilc_path_state_t *st, q24_t x, q24_t y)
{
    ilc_path_cell_t *c = &st->cell[st->n_cells];
    c->x = x;
    c->y = y;
    c->a = 0;
    c->esum = 0;
    c->cnt = 0u;
    c->dprev = ILC_PATH_D_NONE;
    st->n_cells++;
}

/* one tick of the full re-search */
static ilc_path_where_t scan_step(const ilc_path_config_t *cfg, ilc_path_state_t *st, q24_t x,
                                  q24_t y)
{
    const uint32_t n = st->n_cells;
    const uint32_t end = (n - st->scan_pos > ILC_PATH_SCAN) ? st->scan_pos + ILC_PATH_SCAN : n;
    for (uint32_t i = st->scan_pos; i < end; ++i) {
        const int64_t d2 = dist2(&st->cell[i], x, y);
        if (d2 < st->scan_best_d2) {
            st->scan_best_d2 = d2;
            st->scan_best = i;
        }
    }
    st->scan_pos = end;
    if (end >= n) {
        const int64_t tol2 = (int64_t)cfg->tol_m * cfg->tol_m;
        if (st->scan_best_d2 <= tol2) {
            st->cur = st->scan_best;
            st->scanning = false;
        } else {
            st->scan_pos = 0u;
            st->scan_best_d2 = INT64_MAX;
        }
    }
    return ILC_PATH_SCANNING;
}

ilc_path_where_t ilc_path_locate(const ilc_path_config_t *cfg, ilc_path_state_t *st, q24_t x,
                                 q24_t y, int32_t *s_q16)
{
    *s_q16 = -1;
    if (st->n_cells == 0u) {
        lay_cell(st, x, y); /* the contact start */
        st->cur = 0u;
        *s_q16 = 0;
        return ILC_PATH_ON;
    }
    if (st->scanning) {
        return scan_step(cfg, st, x, y);
    }
    uint32_t n = st->n_cells;
    if (st->cur >= n) {
        st->cur = n - 1u;
    }
    const uint32_t lo = (st->cur > ILC_PATH_WINDOW) ? st->cur - ILC_PATH_WINDOW : 0u;
    const uint32_t hi = (st->cur + ILC_PATH_WINDOW < n) ? st->cur + ILC_PATH_WINDOW : n - 1u;
    uint32_t best = lo;
    int64_t best_d2 = INT64_MAX;
    for (uint32_t i = lo; i <= hi; ++i) {
        const int64_t d2 = dist2(&st->cell[i], x, y);
        if (d2 < best_d2) {
            best_d2 = d2;
            best = i;
        }
    }
    const int64_t tol2 = (int64_t)cfg->tol_m * cfg->tol_m;
    /* the nearest point at an edge of the window that is not an end of the path: the probe is
     * farther along than the window reaches (a start a few mm late). Within tol_m: move the
     * window there, off path this tick; farther: lost (the full re-search below) */
    if ((best == lo && lo > 0u) || (best == hi && hi < n - 1u)) {
        if (best_d2 <= tol2) {
            st->cur = best;
            return ILC_PATH_SEEKING;
        }
        st->scanning = true;
        st->scan_pos = 0u;
        st->scan_best = 0u;
        st->scan_best_d2 = INT64_MAX;
        return ILC_PATH_LOST;
    }
    /* past the stored end: extend the path (laying), or the rest is uncorrected */
    if (best == n - 1u &&
        (n == 1u || dot_seg(&st->cell[n - 2u], &st->cell[n - 1u], x, y) -
                            dist2(&st->cell[n - 1u], st->cell[n - 2u].x, st->cell[n - 2u].y) >=
                        0)) {
        /* one cell a tick (vt_set ≤ 0.2 m/s moves less than a 0.25 mm cell a tick) */
        for (uint32_t k = 0u; k < 1u; ++k) {
            const ilc_path_cell_t *last = &st->cell[st->n_cells - 1u];
            const int32_t dx = (int32_t)delta(x, last->x);
            const int32_t dy = (int32_t)delta(y, last->y);
            const int32_t d = fix_hypot(dx, dy);
            if (d < cfg->cell_m) {
                break;
            }
            if (st->n_cells >= ILC_PATH_CELLS) {
                st->cur = st->n_cells - 1u;
                return ILC_PATH_BEYOND;
            }
            const q24_t nx =
                fix_sat32((int64_t)last->x + fix_div_round64((int64_t)dx * cfg->cell_m, d));
            const q24_t ny =
                fix_sat32((int64_t)last->y + fix_div_round64((int64_t)dy * cfg->cell_m, d));
            lay_cell(st, nx, ny);
        }
        n = st->n_cells;
        const ilc_path_cell_t *last = &st->cell[n - 1u];
        const int32_t d = fix_hypot((int32_t)delta(x, last->x), (int32_t)delta(y, last->y));
        const int64_t f = ((int64_t)d << 16) / cfg->cell_m;
        st->cur = n - 1u;
        *s_q16 = fix_sat32(((int64_t)(n - 1u) << 16) + ((f > 65535) ? 65535 : f));
        return ILC_PATH_ON;
    }
    if (best_d2 > tol2) {
        if (best == 0u) {
            return ILC_PATH_BEFORE; /* approaching the start from afar: wait for it */
        }
        st->scanning = true;
        st->scan_pos = 0u;
        st->scan_best = 0u;
        st->scan_best_d2 = INT64_MAX;
        return ILC_PATH_LOST;
    }
    /* the segment that holds the probe: (best, best+1) or (best−1, best) */
    uint32_t j = best;
    int64_t dot = dot_seg(&st->cell[best], &st->cell[best + 1u], x, y);
    if (dot < 0) {
        if (best == 0u) {
            return ILC_PATH_BEFORE;
        }
        j = best - 1u;
        dot = dot_seg(&st->cell[j], &st->cell[best], x, y);
    }
    const int64_t seg2 = dist2(&st->cell[j + 1u], st->cell[j].x, st->cell[j].y);
    int64_t f = 0;
    if (dot >= seg2) {
        f = 65535;
    } else if (dot > 0 && seg2 > 0) {
        f = (dot << 16) / seg2;
    }
    st->cur = best;
    *s_q16 = fix_sat32(((int64_t)j << 16) + f);
    return ILC_PATH_ON;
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
