/* dyn.c — planar SCARA dynamics in fixed point (see dyn.h). No gravity: the joint axes are
 * vertical, so g(q) ≡ 0 and no term for it exists here (dyn.h, docs/modes.md §2). */
#include "dyn.h"

#include <stddef.h>

/* Σ a_i·b_i (i = 0, 1) of two int64 products, saturating at ±INT64_MAX instead of overflowing
 * (only reachable when both products are near 2^62). */
static int64_t dot2_64(int32_t a0, int32_t b0, int32_t a1, int32_t b1)
{
    const int64_t p0 = (int64_t)a0 * b0;
    const int64_t p1 = (int64_t)a1 * b1;
    if (p0 > 0 && p1 > INT64_MAX - p0) {
        return INT64_MAX;
    }
    if (p0 < 0 && p1 < INT64_MIN + 1 - p0) {
        return INT64_MIN + 1;
    }
    return p0 + p1;
}

/* (a0 b0 + a1 b1) / 2^shift, rounded, saturated to int32. */
static int32_t dot2(int32_t a0, int32_t b0, int32_t a1, int32_t b1, unsigned shift)
{
    return fix_sat32(fix_rshift_round64(dot2_64(a0, b0, a1, b1), shift));
}

/* num / den rounded to nearest (ties away from zero), saturated to int32; den = 0 gives
 * ±INT32_MAX by the sign of num (callers never pass 0). Works on magnitudes so that the rounding
 * is symmetric. */
static int32_t div64_round_sat(int64_t num, int64_t den)
{
    const int neg = (num < 0) != (den < 0);
    const uint64_t un = (num < 0) ? (uint64_t)0 - (uint64_t)num : (uint64_t)num;
    const uint64_t ud = (den < 0) ? (uint64_t)0 - (uint64_t)den : (uint64_t)den;
    if (ud == 0U) {
        return (num < 0) ? -INT32_MAX : INT32_MAX;
    }
    uint64_t q = un / ud;
    const uint64_t r = un - q * ud;
    if (r >= ud - r) { /* r ≥ ud/2 without overflow */
        q += 1U;
    }
    if (neg) {
        return (q > (uint64_t)INT32_MAX + 1U) ? INT32_MIN : (int32_t)(0 - (int64_t)q);
    }
    return (q > (uint64_t)INT32_MAX) ? INT32_MAX : (int32_t)q;
}

int dyn_config_check(const dyn_config_t *cfg)
{
    if (cfg->l1 <= 0 || cfg->l1 > 2 * FIX_Q24_ONE) {
        return -1;
    }
    if (cfg->pi_a < 0 || cfg->pi_b < 0 || cfg->pi_e < 0 || cfg->pi_f1 < 0 || cfg->pi_f2 < 0) {
        return -2;
    }
    if (cfg->det_min <= 0) {
        return -3;
    }
    /* conservative positive-definiteness over all q2: with u = l1(c2 πC − s2 πD) ∈ [−m, m],
     * m ≤ l1(|πC| + |πD|): B11 ≥ a1 − 2m, B22 = b22, |B12| ≤ |πB + πEk| + m. */
    const int64_t a1 = (int64_t)cfg->pi_a + cfg->pi_b;
    const int64_t b22 = (int64_t)cfg->pi_b + cfg->pi_e;
    const int64_t mom = (int64_t)fix_abs_sat(cfg->pi_c) + fix_abs_sat(cfg->pi_d);
    const int64_t m = fix_rshift_round64(mom * cfg->l1, 24U);
    const int64_t b11_min = a1 - 2 * m;
    int64_t b12_max = (int64_t)cfg->pi_b + cfg->pi_ek;
    b12_max = (b12_max < 0 ? -b12_max : b12_max) + m;
    if (b11_min <= 0 || b22 <= 0 || b11_min > INT32_MAX || b22 > INT32_MAX || b12_max > INT32_MAX) {
        return -4;
    }
    if (b11_min * b22 <= b12_max * b12_max) {
        return -4;
    }
    return 0;
}

/* u = l1 (c2 πC − s2 πD) and h = l1 (s2 πC + c2 πD), Q24 [kg·m²] */
static void dyn_uh(const dyn_config_t *cfg, q30_t s2, q30_t c2, q24_t *u, q24_t *h)
{
    const q24_t cu = dot2(c2, cfg->pi_c, fix_neg_sat(s2), cfg->pi_d, 30U);
    const q24_t ch = dot2(s2, cfg->pi_c, c2, cfg->pi_d, 30U);
    *u = fix_mul(cfg->l1, cu, 24U);
    *h = fix_mul(cfg->l1, ch, 24U);
}

void dyn_mass(const dyn_config_t *cfg, q30_t s2, q30_t c2, q24_t b[2][2])
{
    q24_t u;
    q24_t h;
    dyn_uh(cfg, s2, c2, &u, &h);
    const int64_t b11 = (int64_t)cfg->pi_a + cfg->pi_b + 2 * (int64_t)u;
    const int64_t b12 = (int64_t)cfg->pi_b + u + cfg->pi_ek;
    b[0][0] = fix_sat32(b11);
    b[0][1] = fix_sat32(b12);
    b[1][0] = b[0][1];
    b[1][1] = fix_add_sat(cfg->pi_b, cfg->pi_e);
}

void dyn_coriolis(const dyn_config_t *cfg, q30_t s2, q30_t c2, const q16_t v[2], q24_t c[2][2])
{
    q24_t u;
    q24_t h;
    dyn_uh(cfg, s2, c2, &u, &h);
    const q16_t v12 = fix_add_sat(v[0], v[1]);
    c[0][0] = fix_neg_sat(fix_mul(h, v[1], 16U));
    c[0][1] = fix_neg_sat(fix_mul(h, v12, 16U));
    c[1][0] = fix_mul(h, v[0], 16U);
    c[1][1] = 0;
}

void dyn_coriolis_mul(const dyn_config_t *cfg, q30_t s2, q30_t c2, const q16_t v[2],
                      const q16_t w[2], q16_t out[2])
{
    q24_t u;
    q24_t h;
    dyn_uh(cfg, s2, c2, &u, &h);
    const q16_t v12 = fix_add_sat(v[0], v[1]);
    /* velocity products [rad²/s²] in Q16 */
    const q16_t s0 = dot2(v[1], w[0], v12, w[1], 16U);
    const q16_t s1 = fix_mul(v[0], w[0], 16U);
    out[0] = fix_neg_sat(fix_mul(h, s0, 24U));
    out[1] = fix_mul(h, s1, 24U);
}

void dyn_viscous(const dyn_config_t *cfg, const q16_t v[2], q16_t out[2])
{
    out[0] = fix_mul(cfg->pi_f1, v[0], 24U);
    out[1] = fix_mul(cfg->pi_f2, v[1], 24U);
}

void dyn_jdot_mul(const q24_t j[2][2], const q16_t v[2], const q16_t w[2], q16_t out[2])
{
    const q24_t l1c1 = fix_sub_sat(j[1][0], j[1][1]);
    const q24_t l1s1 = fix_sub_sat(j[0][1], j[0][0]);
    const q16_t p11 = fix_mul(v[0], w[0], 16U);                                       /* v1 w1 */
    const q16_t pss = fix_mul(fix_add_sat(v[0], v[1]), fix_add_sat(w[0], w[1]), 16U); /* Σv Σw */
    out[0] = fix_neg_sat(dot2(l1c1, p11, j[1][1], pss, 24U));
    out[1] = dot2(fix_neg_sat(l1s1), p11, j[0][1], pss, 24U);
}

uint32_t dyn_jsolve(const q24_t j[2][2], q24_t det_min, const int32_t b[2], int32_t x[2])
{
    const int64_t det48 = dot2_64(j[0][0], j[1][1], fix_neg_sat(j[0][1]), j[1][0]);
    int64_t det = fix_rshift_round64(det48, 24U); /* Q24 */
    uint32_t st = DYN_OK;
    const int64_t dmin = (det_min > 0) ? det_min : 1;
    if (det < dmin && det > -dmin) {
        det = (det < 0) ? -dmin : dmin;
        st = DYN_NEAR_SINGULAR;
    }
    /* J⁻¹ = adj(J)/det, adj = [J11 −J01; −J10 J00] */
    const int64_t n0 = dot2_64(j[1][1], b[0], fix_neg_sat(j[0][1]), b[1]);
    const int64_t n1 = dot2_64(fix_neg_sat(j[1][0]), b[0], j[0][0], b[1]);
    x[0] = div64_round_sat(n0, det);
    x[1] = div64_round_sat(n1, det);
    for (unsigned i = 0; i < 2U; ++i) {
        if (x[i] == INT32_MAX || x[i] == INT32_MIN) {
            st |= DYN_SATURATED;
        }
    }
    return st;
}

int dyn_minv(const q24_t b[2][2], q24_t binv[2][2])
{
    const int64_t det48 = dot2_64(b[0][0], b[1][1], fix_neg_sat(b[0][1]), b[1][0]);
    const int64_t det = fix_rshift_round64(det48, 24U);
    if (det <= 0) {
        binv[0][0] = 0;
        binv[0][1] = 0;
        binv[1][0] = 0;
        binv[1][1] = 0;
        return -1;
    }
    /* entries adj/det: Q24·2^24 / Q24 → Q24 */
    binv[0][0] = div64_round_sat((int64_t)b[1][1] * FIX_Q24_ONE, det);
    binv[0][1] = div64_round_sat(-(int64_t)b[0][1] * FIX_Q24_ONE, det);
    binv[1][0] = div64_round_sat(-(int64_t)b[1][0] * FIX_Q24_ONE, det);
    binv[1][1] = div64_round_sat((int64_t)b[0][0] * FIX_Q24_ONE, det);
    return 0;
}

void dyn_bp_inv(const q24_t j[2][2], const q24_t binv[2][2], q24_t out[2][2])
{
    q24_t m[2][2]; /* J B⁻¹ [m/(kg·m²)·…] Q24 */
    for (unsigned r = 0; r < 2U; ++r) {
        for (unsigned c = 0; c < 2U; ++c) {
            m[r][c] = dot2(j[r][0], binv[0][c], j[r][1], binv[1][c], 24U);
        }
    }
    for (unsigned r = 0; r < 2U; ++r) {
        for (unsigned c = 0; c < 2U; ++c) {
            out[r][c] = dot2(m[r][0], j[c][0], m[r][1], j[c][1], 24U); /* (J B⁻¹) Jᵀ */
        }
    }
}

uint32_t dyn_bp(const q24_t j[2][2], const q24_t b[2][2], q24_t det_min, q16_t out[2][2])
{
    /* columns of J⁻¹: J⁻¹ e_k in Q24 */
    q24_t ji[2][2];
    uint32_t st = DYN_OK;
    for (unsigned k = 0; k < 2U; ++k) {
        const int32_t e[2] = {(k == 0U) ? FIX_Q24_ONE : 0, (k == 1U) ? FIX_Q24_ONE : 0};
        int32_t col[2];
        st |= dyn_jsolve(j, det_min, e, col);
        ji[0][k] = col[0];
        ji[1][k] = col[1];
    }
    q24_t m[2][2]; /* B J⁻¹, Q24 */
    for (unsigned r = 0; r < 2U; ++r) {
        for (unsigned c = 0; c < 2U; ++c) {
            m[r][c] = dot2(b[r][0], ji[0][c], b[r][1], ji[1][c], 24U);
        }
    }
    for (unsigned r = 0; r < 2U; ++r) {
        for (unsigned c = 0; c < 2U; ++c) {
            out[r][c] = dot2(ji[0][r], m[0][c], ji[1][r], m[1][c], 32U); /* J⁻ᵀ (B J⁻¹), Q16 */
        }
    }
    return st;
}

void dyn_jt(const q24_t j[2][2], const q16_t f[2], q16_t tau[2])
{
    tau[0] = dot2(j[0][0], f[0], j[1][0], f[1], 24U);
    tau[1] = dot2(j[0][1], f[0], j[1][1], f[1], 24U);
}

void dyn_jv(const q24_t j[2][2], const q16_t qd[2], q24_t v[2])
{
    v[0] = dot2(j[0][0], qd[0], j[0][1], qd[1], 16U);
    v[1] = dot2(j[1][0], qd[0], j[1][1], qd[1], 16U);
}

uint32_t dyn_invdyn(const dyn_config_t *cfg, q30_t s2, q30_t c2, const q24_t j[2][2],
                    const q16_t qd[2], const q16_t a[2], const q16_t *f, dyn_id_terms_t *terms,
                    q16_t tau[2])
{
    dyn_jdot_mul(j, qd, qd, terms->jdqd);
    const int32_t acc[2] = {fix_sub_sat(a[0], terms->jdqd[0]), fix_sub_sat(a[1], terms->jdqd[1])};
    const uint32_t st = dyn_jsolve(j, cfg->det_min, acc, terms->alpha);
    q24_t b[2][2];
    dyn_mass(cfg, s2, c2, b);
    terms->t_b[0] = dot2(b[0][0], terms->alpha[0], b[0][1], terms->alpha[1], 24U);
    terms->t_b[1] = dot2(b[1][0], terms->alpha[0], b[1][1], terms->alpha[1], 24U);
    dyn_coriolis_mul(cfg, s2, c2, qd, qd, terms->t_c);
    dyn_viscous(cfg, qd, terms->t_f);
    if (f != NULL) {
        dyn_jt(j, f, terms->t_jtf);
    } else {
        terms->t_jtf[0] = 0;
        terms->t_jtf[1] = 0;
    }
    for (unsigned i = 0; i < 2U; ++i) {
        const int64_t t = (int64_t)terms->t_b[i] + terms->t_c[i] + terms->t_f[i] + terms->t_jtf[i];
        tau[i] = fix_sat32(t);
    }
    return st;
}
