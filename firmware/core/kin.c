/* kin.c — SCARA kinematics (see kin.h). */
#include "kin.h"

void kin_fk(const kin_config_t *cfg, bang_t q1, bang_t q2, kin_pose_t *out)
{
    fix_sincos(q1, &out->s1, &out->c1);
    fix_sincos(q1 + q2, &out->s12, &out->c12); /* bang_t sum wraps: exact */
    fix_sincos(q2, &out->s2, &out->c2);
    const q24_t l1s1 = fix_mul(cfg->l1, out->s1, 30U);
    const q24_t l1c1 = fix_mul(cfg->l1, out->c1, 30U);
    const q24_t l2s12 = fix_mul(cfg->l2, out->s12, 30U);
    const q24_t l2c12 = fix_mul(cfg->l2, out->c12, 30U);
    out->x = fix_add_sat(l1c1, l2c12);
    out->y = fix_add_sat(l1s1, l2s12);
    out->j[0][0] = fix_neg_sat(out->y);
    out->j[0][1] = fix_neg_sat(l2s12);
    out->j[1][0] = out->x;
    out->j[1][1] = l2c12;
    out->status = (fix_abs_sat(out->s2) < cfg->sing_s2) ? KIN_NEAR_SINGULAR : KIN_OK;
}

void kin_jt(const kin_pose_t *k, const q16_t f[2], q16_t tau[2])
{
    tau[0] =
        fix_sat32(fix_rshift_round64((int64_t)k->j[0][0] * f[0] + (int64_t)k->j[1][0] * f[1], 24U));
    tau[1] =
        fix_sat32(fix_rshift_round64((int64_t)k->j[0][1] * f[0] + (int64_t)k->j[1][1] * f[1], 24U));
}

void kin_jv(const kin_pose_t *k, const int32_t qd_q24[2], q24_t v[2])
{
    const int32_t *qd = qd_q24;
    v[0] = fix_sat32(
        fix_rshift_round64((int64_t)k->j[0][0] * qd[0] + (int64_t)k->j[0][1] * qd[1], 24U));
    v[1] = fix_sat32(
        fix_rshift_round64((int64_t)k->j[1][0] * qd[0] + (int64_t)k->j[1][1] * qd[1], 24U));
}

kin_status_t kin_ik(const kin_config_t *cfg, q24_t x, q24_t y, int32_t elbow, bang_t *q1,
                    bang_t *q2)
{
    const int64_t r2 = (int64_t)x * x + (int64_t)y * y; /* Q48 */
    const int64_t l1l1 = (int64_t)cfg->l1 * cfg->l1;
    const int64_t l2l2 = (int64_t)cfg->l2 * cfg->l2;
    const int64_t l1l2 = (int64_t)cfg->l1 * cfg->l2;
    /* c2 = (r² − l1² − l2²) / (2 l1 l2) with both in Q32 (exact products of Q24 values,
     * rounded once); |num| is clamped to 2^33 (|c2| > 1 there anyway), so num · 2^30 < 2^63 */
    int64_t num = fix_rshift_round64(r2 - l1l1 - l2l2, 16U);
    const int64_t lim = (int64_t)1 << 33;
    num = (num > lim) ? lim : ((num < -lim) ? -lim : num);
    const int64_t den = fix_rshift_round64(2 * l1l2, 16U); /* > 0 */
    const uint64_t mag = (num < 0) ? (uint64_t)(-num) : (uint64_t)num;
    const uint64_t qmag = ((mag << 30) + (uint64_t)den / 2U) / (uint64_t)den;
    const int64_t c2w = (num < 0) ? -(int64_t)qmag : (int64_t)qmag; /* Q30, |c2w| ≤ 2^36 */
    /* within 2^-20 of ±1 is the stretched/folded pose itself (rounding), beyond is out of reach */
    const int64_t tol = (int64_t)1 << 10;
    kin_status_t st = KIN_OK;
    int32_t c2;
    if (c2w > FIX_Q30_ONE) {
        c2 = FIX_Q30_ONE;
        st = (c2w > FIX_Q30_ONE + tol) ? KIN_UNREACHABLE : KIN_OK;
    } else if (c2w < -FIX_Q30_ONE) {
        c2 = -FIX_Q30_ONE;
        st = (c2w < -FIX_Q30_ONE - tol) ? KIN_UNREACHABLE : KIN_OK;
    } else {
        c2 = (int32_t)c2w;
    }
    const uint64_t one60 = (uint64_t)1 << 60;
    const uint64_t c2sq = (uint64_t)((int64_t)c2 * c2); /* ≤ 2^60 */
    int32_t s2 = (int32_t)fix_isqrt64(one60 - c2sq);    /* Q30, ≤ 2^30 */
    if (elbow < 0) {
        s2 = -s2;
    }
    *q2 = fix_atan2(s2, c2);
    const int32_t k1 = fix_add_sat(cfg->l1, fix_mul(cfg->l2, c2, 30U)); /* Q24 */
    const int32_t k2 = fix_mul(cfg->l2, s2, 30U);                       /* Q24 */
    *q1 = fix_atan2(y, x) - fix_atan2(k2, k1);                          /* wraps */
    if (st == KIN_OK && fix_abs_sat(s2) < cfg->sing_s2) {
        st = KIN_NEAR_SINGULAR;
    }
    return st;
}
