/* fric.c — friction compensation (see fric.h). */
#include "fric.h"

void fric_config_init(fric_config_t *cfg, q16_t fc, q16_t fv, q16_t eps)
{
    cfg->fc = fc;
    cfg->fv = fv;
    cfg->inv_eps = fix_div(FIX_Q16_ONE, (eps > 0) ? eps : 1, 16U);
    cfg->fh = 0;
    cfg->inv_vs = FIX_Q16_ONE;
}

void fric_config_stribeck(fric_config_t *cfg, q16_t fh, q16_t vs)
{
    cfg->fh = (fh > 0) ? fh : 0;
    cfg->inv_vs = fix_div(FIX_Q16_ONE, (vs > 0) ? vs : 1, 16U);
}

q16_t fric_torque(const fric_config_t *cfg, int32_t qd_q24)
{
    int32_t r = fix_mul(qd_q24, cfg->inv_eps, 16U); /* Q24 */
    if (r > FIX_Q24_ONE) {
        r = FIX_Q24_ONE;
    } else if (r < -FIX_Q24_ONE) {
        r = -FIX_Q24_ONE;
    }
    q16_t level = cfg->fc;
    if (cfg->fh > 0) {
        const int32_t x = fix_mul(qd_q24, cfg->inv_vs, 16U); /* qd / vs, Q24 */
        if (x < 6 * FIX_Q24_ONE && x > -6 * FIX_Q24_ONE) {
            const q16_t x2 = (q16_t)fix_rshift_round64((int64_t)x * x, 32U); /* Q16, < 36 */
            level = fix_add_sat(level, fix_mul(cfg->fh, fix_exp_neg(x2), 30U));
        }
    }
    return fix_add_sat(fix_mul(level, r, 24U), fix_mul(cfg->fv, qd_q24, 24U));
}

/* num / den for den ≠ 0, |num| < 2^62: rounded to nearest (ties away from zero) when num and den
 * have the same sign; with opposite signs the half is added toward zero, so e.g. −5/4 gives 0,
 * not −1 (not fix_div_round64: changing it changes the friction compensation's bits; issue 16
 * keeps them: docs/facts.md). */
static int64_t div_round(int64_t num, int64_t den)
{
    const int64_t half = ((den < 0) ? -den : den) / 2;
    return ((num < 0) == (den < 0)) ? (num + ((num < 0) ? -half : half)) / den
                                    : (num - ((num < 0) ? -half : half)) / den;
}

void fric_qd_from_task(const kin_pose_t *kp, const q24_t v[2], int32_t qd[2])
{
    const int64_t j11 = kp->j[0][0];
    const int64_t j12 = kp->j[0][1];
    const int64_t j21 = kp->j[1][0];
    const int64_t j22 = kp->j[1][1];
    int64_t det = fix_rshift_round64(j11 * j22 - j12 * j21, 24U); /* Q24 [m²] */
    if (det >= 0 && det < FRIC_DET_MIN_Q24) {
        det = FRIC_DET_MIN_Q24;
    } else if (det < 0 && det > -FRIC_DET_MIN_Q24) {
        det = -FRIC_DET_MIN_Q24;
    }
    const int64_t n1 = j22 * v[0] - j12 * v[1]; /* Q48 [m²/s] */
    const int64_t n2 = j11 * v[1] - j21 * v[0];
    qd[0] = fix_sat32(div_round(n1, det));
    qd[1] = fix_sat32(div_round(n2, det));
}
