/* mode_parallel.c — book S16 / S17 / S18 (see mode_parallel.h). No gravity term (g ≡ 0). */
#include "mode_parallel.h"

#include <string.h>

int mode_parallel_config_check(const mode_parallel_config_t *cfg)
{
    const int a = mode_arm_check(&cfg->arm);
    if (a != 0) {
        return a;
    }
    const int32_t v = cfg->variant;
    if (v != MODE_PAR_S16 && v != MODE_PAR_S17 && v != MODE_PAR_S18) {
        return -20;
    }
    if (v == MODE_PAR_S16 && (cfg->kp_nm <= 0 || cfg->kd_j[0] < 0 || cfg->kd_j[1] < 0)) {
        return -21;
    }
    if (v != MODE_PAR_S16 &&
        (cfg->kpp[0] <= 0 || cfg->kpp[1] <= 0 || cfg->kdp[0] <= 0 || cfg->kdp[1] <= 0)) {
        return -22;
    }
    if (v != MODE_PAR_S18 && (cfg->kfp < 0 || cfg->kip < 0 || cfg->int_max <= 0)) {
        return -23;
    }
    if (v == MODE_PAR_S18 && (cfg->kap <= 0 || cfg->kvp < 0)) {
        return -24;
    }
    return 0;
}

void mode_parallel_init(const mode_parallel_config_t *cfg, mode_parallel_state_t *st)
{
    (void)cfg;
    memset(st, 0, sizeof(*st));
}

uint32_t mode_parallel_step(const mode_parallel_config_t *cfg, mode_parallel_state_t *st,
                            const mode_in_t *in, q16_t tau[2])
{
    mode_sense_t s;
    mode_tm_t *tm = &st->tm;
    uint32_t status = mode_sense(&cfg->arm, in, true, &s, tm);
    const kin_pose_t *pose = &s.pose; /* const view of J */
    mode_force_error(in, cfg->along_n, tm->df);

    if (cfg->variant == MODE_PAR_S18) {
        q24_t pr[2];
        q24_t prd[2];
        q16_t prdd[2];
        for (unsigned i = 0; i < 2U; ++i) {
            tm->pc[i] = mode_acc_to(st->pc[i], 24U);
            tm->pcd[i] = mode_acc_to(st->pcd[i], 24U);
            const int32_t net = fix_sub_sat(tm->df[i], fix_mul(cfg->kvp, tm->pcd[i], 24U));
            tm->pcdd[i] = fix_div(net, cfg->kap, 16U); /* (4.32) */
            pr[i] = fix_add_sat(tm->pc[i], in->pd[i]);
            prd[i] = fix_add_sat(tm->pcd[i], in->pd_d[i]);
            prdd[i] = fix_add_sat(tm->pcdd[i], in->pd_dd[i]);
        }
        q16_t ap[2];
        mode_inner_accel(cfg->kpp, cfg->kdp, pr, prd, prdd, &s, tm->dp, ap);
        tm->ucmd[0] = ap[0];
        tm->ucmd[1] = ap[1];
        status |= mode_idyn(&cfg->arm, &s, in, ap, true, tm, tau);
        for (unsigned i = 0; i < 2U; ++i) {
            bool sat = mode_integ(&st->pcd[i], tm->pcdd[i], 16U, cfg->arm.dt_q32, MODE_ACC_LIM);
            sat = mode_integ(&st->pc[i], mode_acc_to(st->pcd[i], 24U), 24U, cfg->arm.dt_q32,
                             MODE_ACC_LIM) ||
                  sat;
            if (sat) {
                status |= MODE_ST_INT_SAT;
            }
        }
        tm->status = status;
        return status;
    }

    /* S16, S17: force PI; ∫Δf includes this sample */
    const int64_t lim = (int64_t)cfg->int_max * ((int64_t)1 << 32); /* Q16 → Q48 */
    int32_t fpi[2];
    for (unsigned i = 0; i < 2U; ++i) {
        if (mode_integ(&st->fint[i], tm->df[i], 16U, cfg->arm.dt_q32, lim)) {
            status |= MODE_ST_INT_SAT;
        }
        tm->fi[i] = fix_mul(cfg->kip, mode_acc_to(st->fint[i], 20U), 20U);
        fpi[i] = fix_add_sat(fix_mul(cfg->kfp, tm->df[i], 16U), tm->fi[i]);
    }
    if (cfg->variant == MODE_PAR_S16) {
        q16_t tj[2];
        for (unsigned i = 0; i < 2U; ++i) {
            tm->dp[i] = fix_sub_sat(in->pd[i], s.pe[i]);
            const int64_t g = (int64_t)fix_mul(cfg->kp_nm, tm->dp[i], 20U) + in->fd[i] + fpi[i];
            tm->ucmd[i] = fix_sat32(g);
        }
        dyn_jt(pose->j, tm->ucmd, tj);
        for (unsigned i = 0; i < 2U; ++i) {
            tau[i] = fix_sub_sat(tj[i], fix_mul(cfg->kd_j[i], in->qd[i], 16U));
            tm->tau[i] = tau[i];
        }
    } else {
        q16_t ap[2];
        mode_inner_accel(cfg->kpp, cfg->kdp, in->pd, in->pd_d, in->pd_dd, &s, tm->dp, ap);
        for (unsigned i = 0; i < 2U; ++i) {
            ap[i] = fix_add_sat(ap[i], fpi[i]);
            tm->ucmd[i] = ap[i];
        }
        status |= mode_idyn(&cfg->arm, &s, in, ap, true, tm, tau);
    }
    tm->status = status;
    return status;
}
