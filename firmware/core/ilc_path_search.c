/*
 * ilc_path_search.c — where the probe is on the path ILC's stored path: the ±ILC_PATH_WINDOW
 * search, the full re-search, laying new cells and the projection on the segment (ilc_path_locate
 * in ilc_path.h; docs/ilc-path.md §2 and §6).
 *
 * Cost (issue 17: ≤ 10 000 Cortex-M4 instructions per tick for the whole ctl_step). The same
 * bits as the straightforward code, with three things a Cortex-M4 does slowly avoided on the
 * common path (each falls back to the general code when its operands do not fit):
 *   - the squared distances are two 32 × 32 → 64 multiplies (SMULL, SMLAL), the offsets having
 *     been saturated to ±2^30 first, instead of 64 × 64-bit ones;
 *   - the distances (a rounded square root) take a 32-bit digit-by-digit root when the sum of
 *     squares fits 32 bits (offsets below 2.76 mm in Q24), instead of fix_hypot's 64-bit one;
 *   - the fractions and the laid cells' offsets take the M4's 32-bit divide or a 16-step
 *     shift-subtract division instead of the 64-bit division library call (__aeabi_ldivmod).
 * Both square roots and all divisions are exact integer operations, so any algorithm gives the
 * same result (the helpers: ilc_arith.h, checked against the general ones by tests/unit/test_ilc_path.c).
 */
#include "ilc_arith.h"
#include "ilc_path.h"

#define D_LIM (1 << 30)      /* position offsets saturate at 64 m (Q24) */
#define SMALL_LIM (1u << 29) /* |v| below this: v − w fits int32, unsaturated */

/* p − q per axis, saturated to ±2^30 so that squares and dot products fit int64 */
static int64_t delta(q24_t p, q24_t q)
{
    const int64_t d = (int64_t)p - q;
    return (d > D_LIM) ? D_LIM : ((d < -D_LIM) ? -D_LIM : d);
}

/* |c − (x, y)|²: the offsets are within ±2^30, so int32 holds them and each square is one
 * 32 × 32 → 64-bit multiply */
static int64_t dist2(const ilc_path_cell_t *c, q24_t x, q24_t y)
{
    const int32_t dx = (int32_t)delta(x, c->x);
    const int32_t dy = (int32_t)delta(y, c->y);
    return (int64_t)dx * dx + (int64_t)dy * dy;
}

/* (p − A)·(B − A) */
static int64_t dot_seg(const ilc_path_cell_t *a, const ilc_path_cell_t *b, q24_t x, q24_t y)
{
    return (int64_t)(int32_t)delta(x, a->x) * (int32_t)delta(b->x, a->x) +
           (int64_t)(int32_t)delta(y, a->y) * (int32_t)delta(b->y, a->y);
}

/* |v| < 2^29 (32 m in Q24): the offset of two such values fits int32 and needs no saturation */
static uint32_t small_lim(q24_t v)
{
    return (uint32_t)v + SMALL_LIM;
}

/* the nearest point of cells lo … hi (the first of equals), *best_d2 its squared distance. With
 * the probe and the point within ±32 m (always, for a real arm) the offsets are plain 32-bit
 * differences: ≈ 16 instructions a cell on the M4 instead of ≈ 50 */
static uint32_t nearest(const ilc_path_state_t *st, uint32_t lo, uint32_t hi, q24_t x, q24_t y,
                        int64_t *best_d2)
{
    const uint32_t probe = small_lim(x) | small_lim(y);
    uint32_t best = lo;
    int64_t bd2 = INT64_MAX;
    for (uint32_t i = lo; i <= hi; ++i) {
        const ilc_path_cell_t *c = &st->cell[i];
        int64_t d2;
        if ((probe | small_lim(c->x) | small_lim(c->y)) < 2u * SMALL_LIM) {
            const int32_t dx = x - c->x;
            const int32_t dy = y - c->y;
            d2 = (int64_t)dx * dx + (int64_t)dy * dy;
        } else {
            d2 = dist2(c, x, y);
        }
        if (d2 < bd2) {
            bd2 = d2;
            best = i;
        }
    }
    *best_d2 = bd2;
    return best;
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

static ilc_path_where_t start_scan(ilc_path_state_t *st)
{
    st->scanning = true;
    st->scan_pos = 0u;
    st->scan_best = 0u;
    st->scan_best_d2 = INT64_MAX;
    return ILC_PATH_LOST;
}

/* one tick of the full re-search */
static ilc_path_where_t scan_step(const ilc_path_config_t *cfg, ilc_path_state_t *st, q24_t x,
                                  q24_t y)
{
    const uint32_t n = st->n_cells;
    const uint32_t end = (n - st->scan_pos > ILC_PATH_SCAN) ? st->scan_pos + ILC_PATH_SCAN : n;
    if (end > st->scan_pos) { /* the nearest of this slice, then the first of equals overall */
        int64_t d2 = INT64_MAX;
        const uint32_t i = nearest(st, st->scan_pos, end - 1u, x, y, &d2);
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

/* past the stored end (the probe beyond the last point, along the last segment): lay the next
 * cell if the probe is a cell_m from the last point (one a tick: vt_set ≤ 0.2 m/s moves less
 * than a 0.25 mm cell a tick; a probe that runs ahead is caught up on the next ticks), then
 * s = the last cell + the distance to it / cell_m; or the rest is uncorrected (store full) */
static ilc_path_where_t extend(const ilc_path_config_t *cfg, ilc_path_state_t *st, q24_t x, q24_t y,
                               int32_t *s_q16)
{
    const ilc_path_cell_t *last = &st->cell[st->n_cells - 1u];
    const int32_t dx = (int32_t)delta(x, last->x);
    const int32_t dy = (int32_t)delta(y, last->y);
    int32_t d = ilc_hypot(dx, dy);
    if (d >= cfg->cell_m) {
        if (st->n_cells >= ILC_PATH_CELLS) {
            st->cur = st->n_cells - 1u;
            return ILC_PATH_BEYOND;
        }
        const q24_t nx = fix_sat32((int64_t)last->x + ilc_div_round((int64_t)dx * cfg->cell_m, d));
        const q24_t ny = fix_sat32((int64_t)last->y + ilc_div_round((int64_t)dy * cfg->cell_m, d));
        lay_cell(st, nx, ny);
        last = &st->cell[st->n_cells - 1u];
        d = ilc_hypot((int32_t)delta(x, last->x), (int32_t)delta(y, last->y));
    }
    const uint32_t n = st->n_cells;
    /* ⌊d·2^16 / cell_m⌋, at most 65535 */
    const int64_t f =
        (d >= cfg->cell_m) ? 65535 : ilc_frac((uint32_t)d, (uint32_t)cfg->cell_m, 16u);
    st->cur = n - 1u;
    *s_q16 = fix_sat32(((int64_t)(n - 1u) << 16) + f);
    return ILC_PATH_ON;
}

/* on the path near cell best: s on the segment (best, best+1) or (best−1, best) */
static ilc_path_where_t project(const ilc_path_state_t *st, uint32_t best, q24_t x, q24_t y,
                                int32_t *s_q16)
{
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
        f = ilc_frac((uint64_t)dot, (uint64_t)seg2, 16u); /* ⌊dot·2^16 / seg2⌋ */
    }
    *s_q16 = fix_sat32(((int64_t)j << 16) + f);
    return ILC_PATH_ON;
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
    const uint32_t n = st->n_cells;
    if (st->cur >= n) {
        st->cur = n - 1u;
    }
    const uint32_t lo = (st->cur > ILC_PATH_WINDOW) ? st->cur - ILC_PATH_WINDOW : 0u;
    const uint32_t hi = (st->cur + ILC_PATH_WINDOW < n) ? st->cur + ILC_PATH_WINDOW : n - 1u;
    int64_t best_d2 = INT64_MAX;
    const uint32_t best = nearest(st, lo, hi, x, y, &best_d2);
    const int64_t tol2 = (int64_t)cfg->tol_m * cfg->tol_m;
    /* the nearest point at an edge of the window that is not an end of the path: the probe is
     * farther along than the window reaches (a start a few mm late). Within tol_m: move the
     * window there, off path this tick; farther: lost (the full re-search) */
    if ((best == lo && lo > 0u) || (best == hi && hi < n - 1u)) {
        if (best_d2 <= tol2) {
            st->cur = best;
            return ILC_PATH_SEEKING;
        }
        return start_scan(st);
    }
    /* past the stored end: extend the path (laying), or the rest is uncorrected */
    if (best == n - 1u &&
        (n == 1u || dot_seg(&st->cell[n - 2u], &st->cell[n - 1u], x, y) -
                            dist2(&st->cell[n - 1u], st->cell[n - 2u].x, st->cell[n - 2u].y) >=
                        0)) {
        return extend(cfg, st, x, y, s_q16);
    }
    if (best_d2 > tol2) {
        if (best == 0u) {
            return ILC_PATH_BEFORE; /* approaching the start from afar: wait for it */
        }
        return start_scan(st);
    }
    const ilc_path_where_t w = project(st, best, x, y, s_q16);
    if (w == ILC_PATH_ON) {
        st->cur = best;
    }
    return w;
}
