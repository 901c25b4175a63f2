/* mode5_regulator.c — book S21 / S25 (see mode5_regulator.h). No gravity term (g ≡ 0). */
#include "mode5_regulator.h"

#include <string.h>

int mode5_reg_config_check(const mode5_reg_config_t *cfg)
{
    const int a = mode_arm_check(&cfg->arm);
    if (a != 0) {
        return a;
    }
    if (cfg->variant != MODE5_S21 && cfg->variant != MODE5_S25) {
        return -20;
    }
    if (cfg->kpp <= 0 || cfg->kdp <= 0) {
        return -21;
    }
    if (cfg->kfp < 0 || cfg->kip < 0 || cfg->int_max <= 0) {
        return -22;
    }
    if (cfg->variant == MODE5_S25) {
        /* α1·T < 1: α1 [Q16] · dt [Q32] < 2^48 */
        const uint64_t a1t =
            (uint64_t)(uint32_t)(cfg->alpha1 > 0 ? cfg->alpha1 : 0) * cfg->arm.dt_q32;
        if (cfg->alpha1 <= 0 || cfg->alpha2 <= 0 || a1t >= ((uint64_t)1 << 48)) {
            return -23;
        }
    }
    return 0;
}

void mode5_reg_init(const mode5_reg_config_t *cfg, mode5_reg_state_t *st)
{
    (void)cfg;
    memset(st, 0, sizeof(*st));
}

/* α2·p (Q16 × Q24 → Q40) as a Q48 accumulator value, exact (|α2 p| < 2^62 for any inputs). */
static int64_t a2p_q48(q16_t alpha2, q24_t p)
{
    return (int64_t)alpha2 * (int64_t)p * 256;
}

void mode5_reg_reset(const mode5_reg_config_t *cfg, mode5_reg_state_t *st, const mode_in_t *in0)
{
    mode5_reg_init(cfg, st);
    if (cfg->variant != MODE5_S25) {
        return;
    }
    mode_sense_t s;
    (void)mode_sense(&cfg->arm, in0, false, &s, NULL); /* S25: positions only */
    q16_t df[2];
    mode_force_error(in0, cfg->along_n, df);
    for (unsigned i = 0; i < 2U; ++i) {
        st->wth[i] = -a2p_q48(cfg->alpha2, s.pe[i]);
        const q16_t c0 = fix_div(fix_mul(cfg->alpha2, df[i], 16U), cfg->alpha1, 16U);
        st->chi[i] = (int64_t)c0 * ((int64_t)1 << 32);
    }
}

uint32_t mode5_reg_step(const mode5_reg_config_t *cfg, mode5_reg_state_t *st, const mode_in_t *in,
                        q16_t tau[2])
{
    mode_sense_t s;
    mode_tm_t *tm = &st->tm;
    mode5_reg_tm_t *t5 = &st->t5;
    const bool s25 = (cfg->variant == MODE5_S25);
    /* S25: no velocity measurement, so ṗ_e is never formed from in->qd */
    uint32_t status = mode_sense(&cfg->arm, in, !s25, &s, tm);
    const kin_pose_t *pose = &s.pose;
    mode_force_error(in, cfg->along_n, tm->df);
    const int64_t lim = (int64_t)cfg->int_max * ((int64_t)1 << 32); /* Q16 → Q48 */
    /* k_χ = k_Dp k_Ip / k_Pp: (Q16·Q16 → Q16) / Q12 with shift 12 → Q16 */
    t5->kchi = s25 ? fix_div(fix_mul(cfg->kdp, cfg->kip, 16U), cfg->kpp, 12U) : 0;
    int64_t u[2];
    for (unsigned i = 0; i < 2U; ++i) {
        if (mode_integ(&st->fint[i], tm->df[i], 16U, cfg->arm.dt_q32, lim)) {
            status |= MODE_ST_INT_SAT;
        }
        tm->fi[i] = fix_mul(cfg->kip, mode_acc_to(st->fint[i], 20U), 20U); /* k_Ip ∫Δf [N] */
        tm->dp[i] = fix_sub_sat(in->pd[i], s.pe[i]);
        const q16_t kp_dp = fix_mul(cfg->kpp, tm->dp[i], 20U); /* Q12·Q24 → Q16 [N] */
        u[i] = (int64_t)kp_dp + tm->fi[i] + in->fd[i] + fix_mul(cfg->kfp, tm->df[i], 16U);
        if (s25) {
            /* ρ = Δp + k_Ip ∫Δf / k_Pp [m] (telemetry): Q16 / Q12, shift 20 → Q24 */
            t5->rho[i] = fix_add_sat(tm->dp[i], fix_div(tm->fi[i], cfg->kpp, 20U));
            const int64_t th = st->wth[i] + a2p_q48(cfg->alpha2, s.pe[i]);
            t5->theta[i] = mode_acc_to(th, 24U);
            t5->chi[i] = mode_acc_to(st->chi[i], 16U);
            u[i] -= (int64_t)fix_mul(cfg->kdp, t5->theta[i], 24U);
            u[i] -= (int64_t)fix_mul(t5->kchi, t5->chi[i], 16U);
        } else {
            u[i] -= (int64_t)fix_mul(cfg->kdp, s.ve[i], 24U);
        }
        tm->ucmd[i] = fix_sat32(u[i]);
    }
    dyn_jt(pose->j, tm->ucmd, tau);
    for (unsigned i = 0; i < 2U; ++i) {
        tm->tau[i] = tau[i];
    }
    if (s25) {
        for (unsigned i = 0; i < 2U; ++i) {
            /* ẇ_θ = −α1 θ [m/s²], χ̇ = α2 Δf − α1 χ [N/s] */
            const q16_t wdot = fix_neg_sat(fix_mul(cfg->alpha1, t5->theta[i], 24U));
            const q16_t cdot = fix_sub_sat(fix_mul(cfg->alpha2, tm->df[i], 16U),
                                           fix_mul(cfg->alpha1, t5->chi[i], 16U));
            bool sat = mode_integ(&st->wth[i], wdot, 16U, cfg->arm.dt_q32, MODE_ACC_LIM);
            sat = mode_integ(&st->chi[i], cdot, 16U, cfg->arm.dt_q32, MODE_ACC_LIM) || sat;
            if (sat) {
                status |= MODE_ST_INT_SAT;
            }
        }
    }
    tm->status = status;
    return status;
}
