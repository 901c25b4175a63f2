/* ctl_modes_config.c — every wired book mode's configuration from the parameter table
 * (ctl_modes_config, ctl_modes.h), one helper per mode family, in the order of their checks (the
 * first refusal is the one reported). */
#include "ctl_modes.h"

#include <string.h>

#include "dyn_model_gen.h"

static int cm_fail(ctl_modes_err_t *err, int param, int32_t value, const char *reason)
{
    if (err != NULL) {
        err->param = param;
        err->value = value;
        err->reason = reason;
    }
    return -1;
}

/* Q15.16 parameter → Q19.12 gain (N/m), rounded. */
static int32_t q16_to_q12(int32_t x)
{
    return fix_shift_sat(x, -4);
}

/* 1/k [m/N] in Q40 for k [N/m] ≥ 513 (< 2^31). */
static int32_t eps_q40(int32_t k)
{
    return (int32_t)fix_div_round64((int64_t)1 << 40, (int64_t)k);
}

/* S8 active compliance */
static int cm_compliance(const params_t *p, const mode_arm_t *arm, ctl_modes_config_t *mc,
                         ctl_modes_err_t *err)
{
    mc->s8.arm = *arm;
    mc->s8.kp[0][0] = q16_to_q12(p->s8_kp);
    mc->s8.kp[1][1] = q16_to_q12(p->s8_kp);
    mc->s8.kd[0] = p->s8_kd1;
    mc->s8.kd[1] = p->s8_kd2;
    if (mode_compliance_config_check(&mc->s8) != 0) {
        return cm_fail(err, PARAM_S8_KP, p->s8_kp, "S8 gains refused (K_P > 0, K_D >= 0)");
    }
    return 0;
}

/* S1 / S10 / S11 impedance */
static int cm_impedance(const params_t *p, const mode_arm_t *arm, ctl_modes_config_t *mc,
                        ctl_modes_err_t *err)
{
    if (p->imp_variant != 1 && p->imp_variant != 10 && p->imp_variant != 11) {
        return cm_fail(err, PARAM_IMP_VARIANT, p->imp_variant,
                       "must be 1 (S1), 10 (S10) or 11 (S11)");
    }
    mc->imp.arm = *arm;
    mc->imp.variant = p->imp_variant;
    for (unsigned i = 0; i < 2U; i++) {
        mc->imp.mp[i] = p->imp_mp;
        mc->imp.dp[i][i] = q16_to_q12(p->imp_dp);
        mc->imp.kp[i][i] = q16_to_q12(p->imp_kp);
        mc->imp.kpp[i] = p->id_kpp;
        mc->imp.kdp[i] = p->id_kdp;
    }
    if (mode_impedance_config_check(&mc->imp) != 0) {
        return cm_fail(err, PARAM_IMP_MP, p->imp_mp,
                       "impedance gains refused by mode_impedance_config_check (M_p > 0, "
                       "D_p, K_p >= 0, id_kpp, id_kdp > 0)");
    }
    return 0;
}

/* S16 / S17 / S18 parallel (and S14 / S15 force regulation on top) */
static int cm_parallel(const params_t *p, const mode_arm_t *arm, ctl_modes_config_t *mc,
                       ctl_modes_err_t *err)
{
    if (p->par_variant < 16 || p->par_variant > 18) {
        return cm_fail(err, PARAM_PAR_VARIANT, p->par_variant, "must be 16, 17 or 18");
    }
    if (p->freg_variant != 14 && p->freg_variant != 15) {
        return cm_fail(err, PARAM_FREG_VARIANT, p->freg_variant, "must be 14 or 15");
    }
    mode_parallel_config_t par;
    memset(&par, 0, sizeof par);
    par.arm = *arm;
    par.along_n = p->mode_along_n != 0;
    par.kp_nm = q16_to_q12(p->jt_kpp);
    par.kd_j[0] = p->jt_kd1;
    par.kd_j[1] = p->jt_kd2;
    par.kpp[0] = p->id_kpp;
    par.kpp[1] = p->id_kpp;
    par.kdp[0] = p->id_kdp;
    par.kdp[1] = p->id_kdp;
    par.int_max = p->f_int_max;
    par.kap = p->s18_kap;
    par.kvp = p->s18_kvp;
    mc->par = par;
    mc->par.variant = p->par_variant;
    /* the force gains are the Jᵀ set (S16) or the inverse-dynamics set (S17) */
    mc->par.kfp = (p->par_variant == 16) ? p->jt_kfp : p->id_kfp;
    mc->par.kip = (p->par_variant == 16) ? p->jt_kip : p->id_kip;
    if (mode_parallel_config_check(&mc->par) != 0) {
        return cm_fail(err, PARAM_PAR_VARIANT, p->par_variant,
                       "parallel-mode gains refused by mode_parallel_config_check (jt_kpp, "
                       "id_kpp, id_kdp, s18_kap > 0; the rest >= 0)");
    }
    mc->freg.variant = p->freg_variant;
    mc->freg.par = par;
    mc->freg.par.kfp = (p->freg_variant == 14) ? p->jt_kfp : p->id_kfp;
    mc->freg.par.kip = (p->freg_variant == 14) ? p->jt_kip : p->id_kip;
    if (mode_forcereg_config_check(&mc->freg) != 0) {
        return cm_fail(err, PARAM_FREG_VARIANT, p->freg_variant,
                       "force-regulation gains refused by mode_forcereg_config_check");
    }
    return 0;
}

/* S20 force tracking with stiffness adaptation */
static int cm_stiffadapt(const params_t *p, const mode_arm_t *arm, ctl_modes_config_t *mc,
                         ctl_modes_err_t *err)
{
    if (p->s20_kmin > p->s20_k0 || p->s20_k0 > p->s20_kmax) {
        return cm_fail(err, PARAM_S20_K0, p->s20_k0, "must lie in s20_kmin .. s20_kmax");
    }
    mc->s20.arm = *arm;
    mc->s20.adapt = p->s20_adapt != 0;
    mc->s20.along_n = p->mode_along_n != 0;
    for (unsigned i = 0; i < 2U; i++) {
        mc->s20.kpp[i] = p->id_kpp;
        mc->s20.kdp[i] = p->id_kdp;
    }
    mc->s20.kap = p->s20_kap;
    mc->s20.kvp = p->s20_kvp;
    mc->s20.lambda = p->s20_lambda;
    mc->s20.gamma = fix_shift_sat(p->s20_gamma, 12); /* Q24 → Q36 */
    mc->s20.eps0 = eps_q40(p->s20_k0);
    mc->s20.eps_min = eps_q40(p->s20_kmax);
    mc->s20.eps_max = eps_q40(p->s20_kmin);
    if (mode_stiffadapt_config_check(&mc->s20) != 0) {
        return cm_fail(err, PARAM_S20_KAP, p->s20_kap,
                       "S20 gains refused by mode_stiffadapt_config_check (k_Ap > 0, k_Vp >= 0, "
                       "lambda > 0)");
    }
    return 0;
}

static int cm_passivity(const params_t *p, const mode_arm_t *arm, uint32_t tick_us,
                        ctl_modes_config_t *mc, ctl_modes_err_t *err)
{
    /* Ch.5 passivity-based S23, S24, S26 (mode5_passivity.h; gains docs/modes5.md §4) */
    static const int32_t pbv[3] = {MODE5_S23, MODE5_S24, MODE5_S26};
    for (unsigned v = 0; v < 3U; v++) {
        mode5_pb_config_t *pc = &mc->pb[v];
        pc->arm = *arm;
        pc->variant = pbv[v];
        pc->along_n = p->mode_along_n != 0;
        pc->kpp = p->m5_kpp;
        pc->kip = p->m5_kip;
        pc->lambda1 = p->m5_lambda1;
        pc->lambda2 = p->m5_lambda2;
        pc->ko = p->m5_ko;
        pc->int_max = p->f_int_max;
        pc->inv_kr2 = 0; /* πEk = 0: the plant's rotors are not carried by link 1 (§2) */
        for (unsigned j = 0; j < MODE5_NPI; j++) {
            pc->gamma[j] = (j < 5U) ? p->m5_gamma_pi : p->m5_gamma_f;
        }
        /* S24 option: the adaptation error against ϱ delayed like q̇ (the velocity filter's) */
        pc->adapt_match = p->m5_adapt_match != 0;
        if (pc->adapt_match && !lpf2_design(&pc->adapt_lp, p->vel_lp_fc, p->vel_lp_zeta, tick_us)) {
            return cm_fail(err, PARAM_M5_ADAPT_MATCH, p->m5_adapt_match,
                           "m5_adapt_match needs a valid velocity filter (vel_lp_fc, vel_lp_zeta)");
        }
        if (mode5_pb_config_check(pc) != 0) {
            return cm_fail(err, PARAM_M5_KPP, p->m5_kpp,
                           "Ch.5 passivity gains refused by mode5_pb_config_check (m5_kpp, "
                           "m5_lambda1, m5_ko > 0, (m5_kpp + m5_ko) T < 1, the rest >= 0)");
        }
    }
    return 0;
}

static int cm_regulators(const params_t *p, const mode_arm_t *arm, ctl_modes_config_t *mc,
                         ctl_modes_err_t *err)
{
    /* Ch.5 regulators S21, S25 (mode5_regulator.h; gains docs/modes5.md §4). k_Pp is stored in
     * the table as Q15.16 [N/m] and converted to the module's Q19.12; α1, α2 are S25's only */
    const struct {
        int32_t variant, kpp, kdp, kfp, kip, alpha1, alpha2;
        int param; /* the parameter a refusal names */
        const char *reason;
    } rg[2] = {
        {MODE5_S21, p->m21_kpp, p->m21_kdp, p->m21_kfp, p->m21_kip, 0, 0, PARAM_M21_KPP,
         "S21 gains refused by mode5_reg_config_check (m21_kpp, m21_kdp > 0, m21_kfp, m21_kip "
         ">= 0)"},
        {MODE5_S25, p->m25_kpp, p->m25_kdp, p->m25_kfp, p->m25_kip, p->m25_alpha1, p->m25_alpha2,
         PARAM_M25_ALPHA1,
         "S25 gains refused by mode5_reg_config_check (m25_kpp, m25_kdp, m25_alpha1, m25_alpha2 "
         "> 0, m25_alpha1 T < 1, m25_kfp, m25_kip >= 0)"},
    };
    for (unsigned v = 0; v < 2U; v++) {
        mode5_reg_config_t *rc = &mc->reg[v];
        rc->arm = *arm;
        rc->variant = rg[v].variant;
        rc->along_n = p->mode_along_n != 0;
        rc->kpp = q16_to_q12(rg[v].kpp);
        rc->kdp = rg[v].kdp;
        rc->kfp = rg[v].kfp;
        rc->kip = rg[v].kip;
        rc->int_max = p->f_int_max;
        rc->alpha1 = rg[v].alpha1;
        rc->alpha2 = rg[v].alpha2;
        if (mode5_reg_config_check(rc) != 0) {
            return cm_fail(err, rg[v].param, (v == 0U) ? p->m21_kpp : p->m25_alpha1, rg[v].reason);
        }
    }
    return 0;
}

/* the press/slide trajectory and the contour reference (mode_contour.h) */
static int cm_trajectory(const params_t *p, uint32_t tick_us, ctl_modes_config_t *mc,
                         ctl_modes_err_t *err)
{
    mc->press_ticks =
        (uint32_t)fix_div_round64((int64_t)p->bk_press_s * 1000000, (int64_t)tick_us << 16);
    mc->press = p->bk_press;
    mc->press_speed = p->app_speed;
    mc->press_step = (q24_t)fix_div_round64((int64_t)p->app_speed * tick_us, 1000000);
    if (mc->press_step < 1) {
        mc->press_step = 1;
    }
    mc->acc_t = fix_shift_sat(p->vt_acc, -8);
    mc->legs = (uint32_t)p->bk_legs;
    if (p->mode_ref != 0 && p->mode_ref != 1) {
        return cm_fail(err, PARAM_MODE_REF, p->mode_ref, "must be 0 (straight) or 1 (contour)");
    }
    mc->contour = p->mode_ref == 1;
    if (mode_contour_config(&mc->ct, p->ct_k, p->ct_lead) != 0) {
        return cm_fail(err, PARAM_CT_K, p->ct_k,
                       "contour reference refused (ct_k >= 513 N/m, ct_lead > 0)");
    }
    mc->fn_set = p->fn_set;
    mc->stall_ticks =
        (uint32_t)fix_div_round64((int64_t)p->ct_stall_s * 1000000, (int64_t)tick_us << 16);
    return 0;
}

int ctl_modes_config(const params_t *p, const kin_config_t *kin, uint32_t tick_us,
                     ctl_modes_config_t *mc, ctl_modes_err_t *err)
{
    memset(mc, 0, sizeof *mc);
    mode_arm_t arm;
    memset(&arm, 0, sizeof arm);
    arm.kin = *kin;
    arm.dyn = dyn_model_default();
    arm.dt_q32 = mode_dt_q32_from_us(tick_us);
    if (arm.dyn.l1 != kin->l1) {
        return cm_fail(err, PARAM_L1, p->l1,
                       "must equal the plant model's l1 (the book modes' dynamics model, "
                       "tools/gen_model.py)");
    }
    if (mode_arm_check(&arm) != 0) {
        return cm_fail(err, PARAM_L1, p->l1, "the arm model is refused by mode_arm_check");
    }
    if (cm_compliance(p, &arm, mc, err) != 0 || cm_impedance(p, &arm, mc, err) != 0 ||
        cm_parallel(p, &arm, mc, err) != 0 || cm_stiffadapt(p, &arm, mc, err) != 0 ||
        cm_passivity(p, &arm, tick_us, mc, err) != 0 || cm_regulators(p, &arm, mc, err) != 0) {
        return -1;
    }
    return cm_trajectory(p, tick_us, mc, err);
}
