/* mode_stiffadapt.c — book S20 with the corrected (4.57) (see mode_stiffadapt.h). g ≡ 0. */
#include "mode_stiffadapt.h"

#include <string.h>

int mode_stiffadapt_config_check(const mode_stiffadapt_config_t *cfg)
{
    const int a = mode_arm_check(&cfg->arm);
    if (a != 0) {
        return a;
    }
    if (cfg->kpp[0] <= 0 || cfg->kpp[1] <= 0 || cfg->kdp[0] <= 0 || cfg->kdp[1] <= 0) {
        return -22;
    }
    if (cfg->kap <= 0 || cfg->kvp < 0) {
        return -24;
    }
    if (cfg->lambda <= 0 || cfg->gamma < 0) {
        return -25;
    }
    if (cfg->eps_min <= 0 || cfg->eps0 < cfg->eps_min || cfg->eps0 > cfg->eps_max) {
        return -26;
    }
    return 0;
}

void mode_stiffadapt_init(const mode_stiffadapt_config_t *cfg, mode_stiffadapt_state_t *st)
{
    memset(st, 0, sizeof(*st));
    st->eps = (int64_t)cfg->eps0 * 256; /* Q40 → Q48 */
}

uint32_t mode_stiffadapt_step(const mode_stiffadapt_config_t *cfg, mode_stiffadapt_state_t *st,
                              const mode_in_t *in, q16_t tau[2])
{
    mode_sense_t s;
    mode_tm_t *tm = &st->tm;
    uint32_t status = mode_sense(&cfg->arm, in, true, &s, tm);
    mode_force_error(in, cfg->along_n, tm->df);
    int64_t sdot = 0; /* ψᵀΔf, Q32 */
    for (unsigned i = 0; i < 2U; ++i) {
        tm->psi[i] = mode_acc_to(st->psi[i], 16U);
        const int64_t fc = (int64_t)fix_mul(cfg->kap, in->fd_dd[i], 24U) +
                           fix_mul(cfg->kvp, in->fd_d[i], 24U) + tm->df[i];
        tm->fc[i] = fix_sat32(fc);
        sdot += (int64_t)tm->psi[i] * tm->df[i]; /* each term ≤ 2^62 in magnitude... */
    }
    const q16_t s16 = fix_sat32(fix_rshift_round64(sdot, 16U));
    const int32_t eps_dot = cfg->adapt ? fix_mul(cfg->gamma, s16, 16U) : 0; /* Q36 */
    tm->eps_hat = fix_sat32(fix_rshift_round64(st->eps, 8U));               /* Q40 */

    q24_t pr[2];
    q24_t prd[2];
    q16_t prdd[2];
    for (unsigned i = 0; i < 2U; ++i) {
        const int64_t phi = fix_rshift_round64((int64_t)tm->eps_hat * tm->fc[i], 32U) +
                            fix_rshift_round64((int64_t)eps_dot * tm->psi[i], 28U);
        tm->phi[i] = fix_sat32(phi);
        tm->pc[i] = mode_acc_to(st->pc[i], 24U);
        tm->pcd[i] = mode_acc_to(st->pcd[i], 24U);
        const int32_t net = fix_sub_sat(tm->phi[i], fix_mul(cfg->kvp, tm->pcd[i], 24U)); /* [m] */
        tm->pcdd[i] = fix_div(net, cfg->kap, 16U); /* Q24/Q24·2^16 → Q16 [m/s²] */
        pr[i] = fix_add_sat(tm->pc[i], in->pd[i]);
        prd[i] = fix_add_sat(tm->pcd[i], in->pd_d[i]);
        prdd[i] = fix_add_sat(tm->pcdd[i], in->pd_dd[i]);
    }
    q16_t ap[2];
    mode_inner_accel(cfg->kpp, cfg->kdp, pr, prd, prdd, &s, tm->dp, ap);
    tm->ucmd[0] = ap[0];
    tm->ucmd[1] = ap[1];
    status |= mode_idyn(&cfg->arm, &s, in, ap, true, tm, tau);

    const uint32_t dt = cfg->arm.dt_q32;
    for (unsigned i = 0; i < 2U; ++i) {
        bool sat = mode_integ(&st->pcd[i], tm->pcdd[i], 16U, dt, MODE_ACC_LIM);
        sat = mode_integ(&st->pc[i], mode_acc_to(st->pcd[i], 24U), 24U, dt, MODE_ACC_LIM) || sat;
        const int32_t psi_rate = fix_sub_sat(tm->fc[i], fix_mul(cfg->lambda, tm->psi[i], 16U));
        sat = mode_integ(&st->psi[i], psi_rate, 16U, dt, MODE_ACC_LIM) || sat;
        if (sat) {
            status |= MODE_ST_INT_SAT;
        }
    }
    (void)mode_integ(&st->eps, eps_dot, 36U, dt, MODE_ACC_LIM);
    const int64_t emin = (int64_t)cfg->eps_min * 256;
    const int64_t emax = (int64_t)cfg->eps_max * 256;
    if (st->eps < emin) {
        st->eps = emin;
        status |= MODE_ST_EPS_CLAMP;
    } else if (st->eps > emax) {
        st->eps = emax;
        status |= MODE_ST_EPS_CLAMP;
    }
    tm->status = status;
    return status;
}
