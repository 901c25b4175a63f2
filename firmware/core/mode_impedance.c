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
                          const q24_t e0[2], const q24_t ed0[2])
{
    mode_impedance_init(cfg, st);
    for (unsigned i = 0; i < 2U; ++i) {
        st->e[i] = (int64_t)e0[i] * ((int64_t)1 << 24); /* Q24 → Q48, exact */
        st->ed[i] = (int64_t)ed0[i] * ((int64_t)1 << 24);
    }
}

/* M_p⁻¹ (D_p dvel + K_p dpos − f) [m/s²] Q16 */
static void impedance_accel(const mode_impedance_config_t *cfg, const mode_in_t *in,
                            const q24_t dpos[2], const q24_t dvel[2], q16_t out[2])
{
    int32_t fd[2];
    int32_t fk[2];
    mode_kx(cfg->dp, 12U, dvel, 24U, 16U, fd);
    mode_kx(cfg->kp, 12U, dpos, 24U, 16U, fk);
    for (unsigned i = 0; i < 2U; ++i) {
        const int32_t net = fix_sat32((int64_t)fd[i] + fk[i] - in->f[i]); /* [N] Q16 */
        out[i] = fix_div(net, cfg->mp[i], 16U);
    }
}

uint32_t mode_impedance_step(const mode_impedance_config_t *cfg, mode_impedance_state_t *st,
                             const mode_in_t *in, q16_t tau[2])
{
    mode_sense_t s;
    mode_tm_t *tm = &st->tm;
    uint32_t status = mode_sense(&cfg->arm, in, true, &s, tm);
    q16_t ap[2];
    bool with_f = true;
    if (cfg->variant == MODE_IMP_S1) {
        mode_inner_accel(cfg->kpp, cfg->kdp, in->pd, in->pd_d, in->pd_dd, &s, tm->dp, ap);
        with_f = false;
    } else if (cfg->variant == MODE_IMP_S10) {
        q24_t dvel[2];
        q16_t acc[2];
        for (unsigned i = 0; i < 2U; ++i) {
            tm->dp[i] = fix_sub_sat(in->pd[i], s.pe[i]);
            dvel[i] = fix_sub_sat(in->pd_d[i], s.ve[i]);
        }
        impedance_accel(cfg, in, tm->dp, dvel, acc); /* (3.18) */
        for (unsigned i = 0; i < 2U; ++i) {
            ap[i] = fix_add_sat(in->pd_dd[i], acc[i]);
        }
    } else {
        /* (3.25) on Δp_dc: Δp̈_dc = −M_p⁻¹ (D_p Δṗ_dc + K_p Δp_dc − f) */
        q24_t e[2];
        q24_t ed[2];
        q16_t edd[2];
        for (unsigned i = 0; i < 2U; ++i) {
            e[i] = mode_acc_to(st->e[i], 24U);
            ed[i] = mode_acc_to(st->ed[i], 24U);
        }
        impedance_accel(cfg, in, e, ed, edd);
        q24_t pc[2];
        q24_t pcd[2];
        for (unsigned i = 0; i < 2U; ++i) {
            edd[i] = fix_neg_sat(edd[i]);
            pc[i] = fix_sub_sat(in->pd[i], e[i]);
            pcd[i] = fix_sub_sat(in->pd_d[i], ed[i]);
            tm->pcdd[i] = fix_sub_sat(in->pd_dd[i], edd[i]);
            tm->pc[i] = pc[i];
            tm->pcd[i] = pcd[i];
        }
        mode_inner_accel(cfg->kpp, cfg->kdp, pc, pcd, tm->pcdd, &s, tm->dp, ap);
        /* semi-implicit Euler: Δṗ_dc += T Δp̈_dc, then Δp_dc += T Δṗ_dc(new) */
        for (unsigned i = 0; i < 2U; ++i) {
            bool sat = mode_integ(&st->ed[i], edd[i], 16U, cfg->arm.dt_q32, MODE_ACC_LIM);
            sat = mode_integ(&st->e[i], mode_acc_to(st->ed[i], 24U), 24U, cfg->arm.dt_q32,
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
