/* mode_compliance.c — active compliance, book S8 (see mode_compliance.h). */
#include "mode_compliance.h"

#include <string.h>

int mode_compliance_config_check(const mode_compliance_config_t *cfg)
{
    const int a = mode_arm_check(&cfg->arm);
    if (a != 0) {
        return a;
    }
    const int64_t det =
        (int64_t)cfg->kp[0][0] * cfg->kp[1][1] - (int64_t)cfg->kp[0][1] * cfg->kp[1][0];
    if (cfg->kp[0][1] != cfg->kp[1][0] || cfg->kp[0][0] <= 0 || det <= 0) {
        return -20;
    }
    if (cfg->kd[0] < 0 || cfg->kd[1] < 0) {
        return -21;
    }
    return 0;
}

void mode_compliance_init(const mode_compliance_config_t *cfg, mode_compliance_state_t *st)
{
    (void)cfg;
    memset(st, 0, sizeof(*st));
}

uint32_t mode_compliance_step(const mode_compliance_config_t *cfg, mode_compliance_state_t *st,
                              const mode_in_t *in, q16_t tau[2])
{
    mode_sense_t s;
    mode_tm_t *tm = &st->tm;
    uint32_t status = mode_sense(&cfg->arm, in, true, &s, tm);
    const kin_pose_t *pose = &s.pose; /* const view of J */
    for (unsigned i = 0; i < 2U; ++i) {
        tm->dp[i] = fix_sub_sat(in->pd[i], s.pe[i]);
    }
    mode_kx(cfg->kp, 12U, tm->dp, 24U, 16U, tm->ucmd); /* γ = K_P Δp [N] */
    q16_t tj[2];
    dyn_jt(pose->j, tm->ucmd, tj);
    for (unsigned i = 0; i < 2U; ++i) {
        tau[i] = fix_sub_sat(tj[i], fix_mul(cfg->kd[i], in->qd[i], 16U));
        tm->tau[i] = tau[i];
    }
    tm->status = status;
    return status;
}
