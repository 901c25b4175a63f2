/* mode_contour.c — contour-following reference for the book's modes (see mode_contour.h). */
#include "mode_contour.h"

int mode_contour_config(mode_contour_config_t *cfg, int32_t k_npm, q24_t lead_max)
{
    cfg->inv_k = 0;
    cfg->lead_max = 0;
    if (k_npm < 513) {
        return -1; /* 1/k must fit Q40 in int32 */
    }
    if (lead_max <= 0) {
        return -2;
    }
    cfg->inv_k = (int32_t)fix_div_round64((int64_t)1 << 40, (int64_t)k_npm);
    cfg->lead_max = lead_max;
    return 0;
}

/* f/k [m] Q24 for f ≥ 0 [N] Q16: Q16 × Q40 = Q56 → Q24 */
static q24_t ct_press(const mode_contour_config_t *cfg, q16_t f)
{
    if (f <= 0) {
        return 0;
    }
    return fix_sat32(fix_rshift_round64((int64_t)f * cfg->inv_k, 32U));
}

q24_t mode_contour_depth(const mode_contour_config_t *cfg, q16_t f, int32_t k_law_q12, q24_t cap)
{
    if (f <= 0) {
        return 0;
    }
    q24_t d = ct_press(cfg, f);
    if (k_law_q12 > 0) {
        /* Q16 · 2^20 / Q12 → Q24 */
        d = fix_add_sat(d, fix_sat32(fix_div_round64((int64_t)f << 20, (int64_t)k_law_q12)));
    }
    return (d > cap) ? cap : d;
}

/* a·u for a length a (Q24) along a unit-vector component u (Q30) → Q24 */
static q24_t ct_along(q24_t a, q30_t u)
{
    return fix_mul(a, u, 30U);
}

/* p_s = p_e − (f_n/k) n */
static void ct_surface(const mode_contour_config_t *cfg, const q24_t pe[2], q16_t fn, q30_t cn,
                       q30_t sn, q24_t ps[2])
{
    const q24_t delta = ct_press(cfg, fn);
    ps[0] = fix_sub_sat(pe[0], ct_along(delta, cn));
    ps[1] = fix_sub_sat(pe[1], ct_along(delta, sn));
}

void mode_contour_reset(const mode_contour_config_t *cfg, mode_contour_state_t *st,
                        const q24_t pe[2], q16_t fn, q30_t cn, q30_t sn)
{
    ct_surface(cfg, pe, fn, cn, sn, st->ps);
    st->c[0] = st->ps[0];
    st->c[1] = st->ps[1];
    st->lead = 0;
    st->path = 0;
    st->lost = 0U;
    st->st = 0U;
}

q24_t mode_contour_step(const mode_contour_config_t *cfg, mode_contour_state_t *st,
                        const mode_contour_in_t *in, q24_t pd[2])
{
    q24_t accepted = 0;
    st->st = 0U;
    if (in->contact) {
        st->lost = 0U;
        ct_surface(cfg, in->pe, in->fn, in->cn, in->sn, st->ps);
        /* t = (sn, −cn): ℓ0 = tᵀ(c − p_s) of the held reference, then the advance */
        const q24_t e0 = fix_sub_sat(st->c[0], st->ps[0]);
        const q24_t e1 = fix_sub_sat(st->c[1], st->ps[1]);
        const q24_t l0 =
            fix_sat32(fix_rshift_round64((int64_t)e0 * in->sn - (int64_t)e1 * in->cn, 30U));
        q24_t l = fix_add_sat(l0, in->ds);
        if (l > cfg->lead_max) {
            l = cfg->lead_max;
            st->st |= MODE_CT_LEAD_LIM;
        } else if (l < -cfg->lead_max) {
            l = -cfg->lead_max;
            st->st |= MODE_CT_LEAD_LIM;
        }
        /* the advance that was accepted, within 0 .. Δs */
        accepted = fix_sub_sat(l, l0);
        const q24_t lo = (in->ds < 0) ? in->ds : 0;
        const q24_t hi = (in->ds > 0) ? in->ds : 0;
        accepted = (accepted < lo) ? lo : ((accepted > hi) ? hi : accepted);
        st->lead = l;
        st->c[0] = fix_add_sat(st->ps[0], ct_along(l, in->sn));
        st->c[1] = fix_sub_sat(st->ps[1], ct_along(l, in->cn));
        const int64_t inc = (int64_t)accepted * ((int64_t)1 << 24); /* Q24 → Q48 */
        const int64_t lim = (int64_t)1 << 62;
        st->path = (inc > 0 && st->path > lim - inc)    ? lim
                   : (inc < 0 && st->path < -lim - inc) ? -lim
                                                        : st->path + inc;
    } else {
        if (st->lost < UINT32_MAX) {
            st->lost++;
        }
        st->st |= MODE_CT_LOST;
    }
    pd[0] = fix_add_sat(st->c[0], ct_along(in->depth, in->cn));
    pd[1] = fix_add_sat(st->c[1], ct_along(in->depth, in->sn));
    return accepted;
}
