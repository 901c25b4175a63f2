/* mode_impedance.c — book S1 / S10 / S11 (see mode_impedance.h). No gravity term (g ≡ 0). */
#include "mode_impedance.h"

#include <string.h>

int mode_impedance_config_check(const mode_impedance_config_t *cfg)
{
    const int a = mode_arm_check(&cfg->arm);
    if (a != 0) {
        return a;
    }
    if (cfg->variant != MODE_IMP_S1 && cfg->variant != MODE_IMP_S10 &&
        cfg->variant != MODE_IMP_S11) {
        return -20;
    }
    if (cfg->variant != MODE_IMP_S1 && (cfg->mp[0] <= 0 || cfg->mp[1] <= 0)) {
        return -21;
    }
    if (cfg->variant != MODE_IMP_S10 &&
        (cfg->kpp[0] <= 0 || cfg->kpp[1] <= 0 || cfg->kdp[0] <= 0 || cfg->kdp[1] <= 0)) {
        return -22;
    }
    return 0;
}

void mode_impedance_init(const mode_impedance_config_t *cfg, mode_impedance_state_t *st)
{
    (void)cfg;
    memset(st, 0, sizeof(*st));
}

void mode_impedance_reset(const mode_impedance_config_t *cfg, mode_impedance_state_t *st,
                          const q24_t pc0[2], const q24_t pcd0[2])
{
    mode_impedance_init(cfg, st);
    for (unsigned i = 0; i < 2U; ++i) {
        st->pc[i] = (int64_t)pc0[i] * ((int64_t)1 << 24); /* Q24 → Q48, exact */
        st->pcd[i] = (int64_t)pcd0[i] * ((int64_t)1 << 24);
    }
}

/* p̈ = p̈_d + M_p⁻¹ (D_p (ṗ_d − v) + K_p (p_d − p) − f) [m/s²] Q16, for p = p_c (S11) or p_e (S10) */
static void impedance_accel(const mode_impedance_config_t *cfg, const mode_in_t *in,
                            const q24_t p[2], const q24_t v[2], q24_t dpos[2], q16_t out[2])
{
    q24_t dvel[2];
    for (unsigned i = 0; i < 2U; ++i) {
        dpos[i] = fix_sub_sat(in->pd[i], p[i]);
        dvel[i] = fix_sub_sat(in->pd_d[i], v[i]);
    }
    int32_t fd[2];
    int32_t fk[2];
    mode_kx(cfg->dp, 12U, dvel, 24U, 16U, fd);
    mode_kx(cfg->kp, 12U, dpos, 24U, 16U, fk);
    for (unsigned i = 0; i < 2U; ++i) {
        const int32_t net = fix_sat32((int64_t)fd[i] + fk[i] - in->f[i]); /* [N] Q16 */
        out[i] = fix_add_sat(in->pd_dd[i], fix_div(net, cfg->mp[i], 16U));
    }
}

uint32_t mode_impedance_step(const mode_impedance_config_t *cfg, mode_impedance_state_t *st,
                             const mode_in_t *in, q16_t tau[2])
{
    mode_sense_t s;
    mode_tm_t *tm = &st->tm;
    uint32_t status = mode_sense(&cfg->arm, in, &s);
    for (unsigned i = 0; i < 2U; ++i) {
        tm->pe[i] = s.pe[i];
        tm->ve[i] = s.ve[i];
    }
    q16_t ap[2];
    bool with_f = true;
    if (cfg->variant == MODE_IMP_S1) {
        mode_inner_accel(cfg->kpp, cfg->kdp, in->pd, in->pd_d, in->pd_dd, &s, tm->dp, ap);
        with_f = false;
    } else if (cfg->variant == MODE_IMP_S10) {
        impedance_accel(cfg, in, s.pe, s.ve, tm->dp, ap);
    } else {
        q24_t pc[2];
        q24_t pcd[2];
        q24_t dpc[2];
        for (unsigned i = 0; i < 2U; ++i) {
            pc[i] = mode_acc_to(st->pc[i], 24U);
            pcd[i] = mode_acc_to(st->pcd[i], 24U);
        }
        impedance_accel(cfg, in, pc, pcd, dpc, tm->pcdd);
        mode_inner_accel(cfg->kpp, cfg->kdp, pc, pcd, tm->pcdd, &s, tm->dp, ap);
        /* semi-implicit Euler: ṗ_c += T p̈_c, then p_c += T ṗ_c(new) */
        for (unsigned i = 0; i < 2U; ++i) {
            tm->pc[i] = pc[i];
            tm->pcd[i] = pcd[i];
            bool sat = mode_integ(&st->pcd[i], tm->pcdd[i], 16U, cfg->arm.dt_q32, MODE_ACC_LIM);
            sat = mode_integ(&st->pc[i], mode_acc_to(st->pcd[i], 24U), 24U, cfg->arm.dt_q32,
                             MODE_ACC_LIM) ||
                  sat;
            if (sat) {
                status |= MODE_ST_INT_SAT;
            }
        }
    }
    tm->ucmd[0] = ap[0];
    tm->ucmd[1] = ap[1];
    status |= mode_idyn(&cfg->arm, &s, in, ap, with_f, tm, tau);
    tm->status = status;
    return status;
}
