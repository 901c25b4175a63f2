/* ctl_modes.c — the book's modes inside ctl_step: configuration, trajectory, law (ctl_modes.h). */
#include "ctl_modes.h"

#include <string.h>

#include "dyn_model_gen.h"

/* the contour's inward offset at most the straight press's range (bk_press ≤ 0.05 m, Q7.24) */
#define CTL_MODES_CT_DEPTH_MAX ((q24_t)838861)

/* round(num / den), den > 0 (configuration time only). */
static int64_t cm_div_round(int64_t num, int64_t den)
{
    const uint64_t n = (num < 0) ? (uint64_t)0 - (uint64_t)num : (uint64_t)num;
    const uint64_t q = (n + (uint64_t)den / 2U) / (uint64_t)den;
    return (num < 0) ? -(int64_t)q : (int64_t)q;
}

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
    return (int32_t)cm_div_round((int64_t)1 << 40, (int64_t)k);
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
    /* S8 */
    mc->s8.arm = arm;
    mc->s8.kp[0][0] = q16_to_q12(p->s8_kp);
    mc->s8.kp[1][1] = q16_to_q12(p->s8_kp);
    mc->s8.kd[0] = p->s8_kd1;
    mc->s8.kd[1] = p->s8_kd2;
    if (mode_compliance_config_check(&mc->s8) != 0) {
        return cm_fail(err, PARAM_S8_KP, p->s8_kp, "S8 gains refused (K_P > 0, K_D >= 0)");
    }
    /* S1 / S10 / S11 */
    if (p->imp_variant != 1 && p->imp_variant != 10 && p->imp_variant != 11) {
        return cm_fail(err, PARAM_IMP_VARIANT, p->imp_variant,
                       "must be 1 (S1), 10 (S10) or 11 (S11)");
    }
    mc->imp.arm = arm;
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
    /* S16 / S17 / S18 (and S14 / S15 on top) */
    if (p->par_variant < 16 || p->par_variant > 18) {
        return cm_fail(err, PARAM_PAR_VARIANT, p->par_variant, "must be 16, 17 or 18");
    }
    if (p->freg_variant != 14 && p->freg_variant != 15) {
        return cm_fail(err, PARAM_FREG_VARIANT, p->freg_variant, "must be 14 or 15");
    }
    mode_parallel_config_t par;
    memset(&par, 0, sizeof par);
    par.arm = arm;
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
    /* S20 */
    if (p->s20_kmin > p->s20_k0 || p->s20_k0 > p->s20_kmax) {
        return cm_fail(err, PARAM_S20_K0, p->s20_k0, "must lie in s20_kmin .. s20_kmax");
    }
    mc->s20.arm = arm;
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
    /* Ch.5 passivity-based S23, S24, S26 (mode5_passivity.h; gains docs/modes5.md §4) */
    static const int32_t pbv[3] = {MODE5_S23, MODE5_S24, MODE5_S26};
    for (unsigned v = 0; v < 3U; v++) {
        mode5_pb_config_t *pc = &mc->pb[v];
        pc->arm = arm;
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
        rc->arm = arm;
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
    /* trajectory */
    mc->press_ticks =
        (uint32_t)cm_div_round((int64_t)p->bk_press_s * 1000000, (int64_t)tick_us << 16);
    mc->press = p->bk_press;
    mc->press_speed = p->app_speed;
    mc->press_step = (q24_t)cm_div_round((int64_t)p->app_speed * tick_us, 1000000);
    if (mc->press_step < 1) {
        mc->press_step = 1;
    }
    mc->acc_t = fix_shift_sat(p->vt_acc, -8);
    mc->legs = (uint32_t)p->bk_legs;
    /* contour reference (mode_contour.h) */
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
        (uint32_t)cm_div_round((int64_t)p->ct_stall_s * 1000000, (int64_t)tick_us << 16);
    return 0;
}

void ctl_modes_start(const ctl_modes_config_t *mc, ctl_modes_state_t *ms, uint8_t mode,
                     const q24_t pe[2], q30_t cn, q30_t sn, q16_t fn)
{
    memset(ms, 0, sizeof *ms);
    ms->mode = mode;
    ms->p0[0] = pe[0];
    ms->p0[1] = pe[1];
    ms->n0[0] = cn;
    ms->n0[1] = sn;
    ms->t0[0] = sn;
    ms->t0[1] = fix_neg_sat(cn);
    const q24_t zero[2] = {0, 0};
    q24_t e0[2] = {0, 0};
    /* position-based laws: p_d starts fn/k ahead along n0 (k = K_P for S8, K_p for S10/S11), so
     * that the law's force at the first tick equals the contact force (p_d = p_e would command
     * 0 N and the wall would push the probe off); one 64-bit division per contact */
    int32_t kstat = 0; /* [N/m] Q19.12 */
    if (mode == CTL_MODES_COMPLIANCE) {
        kstat = mc->s8.kp[0][0];
    } else if (mode == CTL_MODES_IMPEDANCE && mc->imp.variant != (int32_t)MODE_IMP_S1) {
        kstat = mc->imp.kp[0][0];
    }
    if (mc->contour) {
        /* the depth of the contact force and of fn_set, both at 1/k + 1/K (mode_contour.h) */
        ms->d = mode_contour_depth(&mc->ct, fn, kstat, CTL_MODES_CT_DEPTH_MAX);
        ms->dmax = mode_contour_depth(&mc->ct, mc->fn_set, kstat, CTL_MODES_CT_DEPTH_MAX);
        mode_contour_reset(&mc->ct, &ms->ct, pe, fn, cn, sn);
    } else if (kstat > 0 && fn > 0) {
        const int64_t d0 = (((int64_t)fn << 20) + kstat / 2) / kstat; /* Q16·2^20 / Q12 → Q24 */
        ms->d = (d0 > (int64_t)mc->press) ? mc->press : (q24_t)d0;
    }
    switch (mode) {
    case CTL_MODES_COMPLIANCE: mode_compliance_init(&mc->s8, &ms->law.s8); break;
    case CTL_MODES_IMPEDANCE:
        mode_impedance_init(&mc->imp, &ms->law.imp);
        /* S11: Δp_dc(0) = p_d − p_c = d n0, i.e. p_c = p_e and K_p Δp_dc = the contact force */
        e0[0] = fix_mul(ms->d, cn, 30U);
        e0[1] = fix_mul(ms->d, sn, 30U);
        mode_impedance_reset(&mc->imp, &ms->law.imp, e0, zero);
        break;
    case CTL_MODES_FORCEREG:
        mode_forcereg_init(&mc->freg, &ms->law.freg);
        mode_forcereg_reset(&mc->freg, &ms->law.freg, pe);
        break;
    case CTL_MODES_PARALLEL: mode_parallel_init(&mc->par, &ms->law.par); break;
    case CTL_MODES_TRACKING: mode_stiffadapt_init(&mc->s20, &ms->law.s20); break;
    default: break; /* Ch.5: mode5_pb_reset needs the first tick's inputs (ctl_modes_step) */
    }
}

/* a·u for a length/speed a (Q24) along a unit vector component u (Q30) → Q24. */
static q24_t along(q24_t a, q30_t u)
{
    return fix_mul(a, u, 30U);
}

uint32_t ctl_modes_step(const ctl_modes_config_t *mc, ctl_modes_state_t *ms,
                        const ctl_modes_in_t *in, q16_t tau[2], ctl_modes_tm_t *tm, bool *done)
{
    const bool position_law = ms->mode == CTL_MODES_COMPLIANCE || ms->mode == CTL_MODES_IMPEDANCE;
    const bool no_slide = ms->mode == CTL_MODES_FORCEREG;
    const bool contour = mc->contour && !no_slide; /* S14/S15 hold p_c0 (book Ch.4 §1) */
    q24_t ds = 0;                                  /* contour: the advance asked this tick */
    /* trajectory: press along n0, then a trapezoidal slide along t0. p_d of this tick is taken
     * from the state before it advances, so the first tracking tick has p_d = p_e (bumpless) */
    q24_t dd = 0;  /* ḋ [m/s] */
    q16_t sdd = 0; /* s̈ [m/s²] */
    *done = false;
    const q24_t d = ms->d;
    const q24_t s = mode_acc_to(ms->s, 24U);
    const q24_t sd = ms->sd;
    if (in->ticks < mc->press_ticks || no_slide) {
        if (contour && ms->d != ms->dmax) {
            /* from the contact force's depth to fn_set's, at app_speed, either way */
            const bool up = ms->d < ms->dmax;
            const q24_t n =
                up ? fix_add_sat(ms->d, mc->press_step) : fix_sub_sat(ms->d, mc->press_step);
            ms->d = (up ? n > ms->dmax : n < ms->dmax) ? ms->dmax : n;
            dd = up ? mc->press_speed : fix_neg_sat(mc->press_speed);
        } else if (!contour && position_law && ms->d < mc->press) {
            const q24_t n = fix_add_sat(ms->d, mc->press_step);
            ms->d = (n > mc->press) ? mc->press : n;
            dd = mc->press_speed;
        }
        if (no_slide && in->ticks >= mc->press_ticks) {
            *done = true;
        }
    } else {
        if (mc->contour) { /* = contour: no_slide is false here */
            ms->d = ms->dmax;
        } else if (position_law) {
            ms->d = mc->press;
        }
        /* trapezoidal speed: accelerate to vt_set, decelerate at vt_acc so as to stop at
         * trk_len (odd legs: back at s = 0), then the next leg or, after the last one, hold
         * the end point for bk_press_s (the tracking phase ends after it) */
        const bool back = (ms->leg & 1U) != 0U;
        const q24_t u = (in->vt_set < 0) ? fix_neg_sat(s) : s; /* along the slide direction */
        const q24_t sabs = back ? fix_sub_sat(in->trk_len, u) : u;
        const q24_t sdabs = fix_abs_sat(ms->sd);
        q24_t target = back ? fix_neg_sat(in->vt_set) : in->vt_set;
        if (in->trk_len > 0) {
            const q24_t rem = fix_sub_sat(in->trk_len, sabs);
            if (rem <= 0 && ms->leg + 1U < mc->legs) {
                ms->leg++; /* at rest at this end: the next leg starts with the next tick */
                target = 0;
                ms->sd = 0;
            } else if (rem <= 0) {
                target = 0;
                ms->sd = 0;
                if (ms->end_ticks < UINT32_MAX) {
                    ms->end_ticks++;
                }
                if (ms->end_ticks >= mc->press_ticks) {
                    *done = true;
                }
            } else if (((int64_t)rem * mc->acc_t * 2) * 256 <= (int64_t)sdabs * sdabs) {
                target = 0; /* 2 a rem ≤ ṡ² (Q40·2^8 vs Q48): brake */
            }
        }
        if (ms->sd < target) {
            const q24_t n = fix_add_sat(ms->sd, in->vt_step);
            ms->sd = (n > target) ? target : n;
            sdd = mc->acc_t;
        } else if (ms->sd > target) {
            const q24_t n = fix_sub_sat(ms->sd, in->vt_step);
            ms->sd = (n < target) ? target : n;
            sdd = fix_neg_sat(mc->acc_t);
        }
        if (contour) {
            const q24_t s_old = mode_acc_to(ms->sref, 24U);
            (void)mode_integ(&ms->sref, ms->sd, 24U, in->dt_q32, MODE_ACC_LIM);
            ds = fix_sub_sat(mode_acc_to(ms->sref, 24U), s_old);
        } else {
            (void)mode_integ(&ms->s, ms->sd, 24U, in->dt_q32, MODE_ACC_LIM);
        }
    }
    mode_in_t mi;
    memset(&mi, 0, sizeof mi);
    q24_t pd_ct[2] = {0, 0};
    q24_t s_tm = s;
    q24_t sd_ct = sd;
    const q30_t n_now[2] = {in->cn, in->sn};
    const q30_t t_now[2] = {in->sn, fix_neg_sat(in->cn)};
    if (contour) {
        /* the reference on the surface under the probe (mode_contour.h) */
        const mode_contour_in_t ci = {.pe = {in->pe[0], in->pe[1]},
                                      .fn = in->fn,
                                      .cn = in->cn,
                                      .sn = in->sn,
                                      .contact = in->contact,
                                      .ds = ds,
                                      .depth = d};
        (void)mode_contour_step(&mc->ct, &ms->ct, &ci, pd_ct);
        ms->s = ms->ct.path;
        /* a stall: over each window of ct_stall_s of sliding, the reference went less than a
         * tenth of what the slide asked (the lead cut it: the law does not move the probe) */
        if (ds != 0 && mc->stall_ticks > 0U) {
            if (ms->stall == 0U) {
                ms->win_path = ms->ct.path;
                ms->win_sref = ms->sref;
            }
            if (++ms->stall >= mc->stall_ticks) {
                const int64_t went = ms->ct.path - ms->win_path;
                const int64_t asked = ms->sref - ms->win_sref;
                const int64_t w = (went < 0) ? -went : went;
                const int64_t a = (asked < 0) ? -asked : asked;
                if (w * 10 < a) { /* |went|, |asked| < 2^62 / 10: Q48 lengths below 400 m */
                    ms->stalled = true;
                    *done = true;
                }
                ms->stall = 0U;
            }
        }
        s_tm = mode_acc_to(ms->s, 24U);
        if ((ms->ct.st & MODE_CT_LOST) != 0U) {
            sd_ct = 0; /* c is held */
            sdd = 0;
        }
    }
    for (unsigned i = 0; i < 2U; i++) {
        mi.q[i] = in->q[i];
        mi.qd[i] = fix_shift_sat(in->qd[i], -8); /* Q24 → Q16 */
        mi.f[i] = in->f[i];
        if (contour) {
            mi.pd[i] = pd_ct[i];
            mi.pd_d[i] = fix_add_sat(along(dd, n_now[i]), along(sd_ct, t_now[i]));
            mi.pd_dd[i] = fix_mul(sdd, t_now[i], 30U);
        } else {
            mi.pd[i] =
                fix_add_sat(fix_add_sat(ms->p0[i], along(d, ms->n0[i])), along(s, ms->t0[i]));
            mi.pd_d[i] = fix_add_sat(along(dd, ms->n0[i]), along(sd, ms->t0[i]));
            mi.pd_dd[i] = fix_mul(sdd, ms->t0[i], 30U);
        }
    }
    mi.n[0] = in->cn;
    mi.n[1] = in->sn;
    mi.fd[0] = fix_mul(in->fbar, in->cn, 30U);
    mi.fd[1] = fix_mul(in->fbar, in->sn, 30U);
    mi.fd_d[0] = fix_mul(in->fbar_d, in->cn, 30U);
    mi.fd_d[1] = fix_mul(in->fbar_d, in->sn, 30U);
    uint32_t st = MODE_ST_OK;
    const mode_tm_t *ltm = NULL;
    const q24_t *vhat = NULL; /* S25 θ, S26 ν */
    const q24_t *pi = NULL;   /* S23/S24/S26 π (S24 π̂) */
    switch (ms->mode) {
    case CTL_MODES_COMPLIANCE:
        st = mode_compliance_step(&mc->s8, &ms->law.s8, &mi, tau);
        ltm = &ms->law.s8.tm;
        break;
    case CTL_MODES_IMPEDANCE:
        st = mode_impedance_step(&mc->imp, &ms->law.imp, &mi, tau);
        ltm = &ms->law.imp.tm;
        break;
    case CTL_MODES_FORCEREG:
        st = mode_forcereg_step(&mc->freg, &ms->law.freg, &mi, tau);
        ltm = &ms->law.freg.par.tm;
        break;
    case CTL_MODES_PARALLEL:
        st = mode_parallel_step(&mc->par, &ms->law.par, &mi, tau);
        ltm = &ms->law.par.tm;
        break;
    case CTL_MODES_TRACKING:
        st = mode_stiffadapt_step(&mc->s20, &ms->law.s20, &mi, tau);
        ltm = &ms->law.s20.tm;
        break;
    case CTL_MODES_PASSIVITY:
    case CTL_MODES_ADAPTIVE:
    case CTL_MODES_OUTPUT_FB: {
        const mode5_pb_config_t *pc = &mc->pb[ms->mode - CTL_MODES_PASSIVITY];
        if (in->ticks == 0U) {
            mode5_pb_reset(pc, &ms->law.pb, &mi); /* S26: the observer starts at p_e(0) */
        }
        st = mode5_pb_step(pc, &ms->law.pb, &mi, tau);
        ltm = &ms->law.pb.tm;
        if (ms->mode == CTL_MODES_OUTPUT_FB) {
            vhat = ms->law.pb.t5.nu;
        }
        pi = ms->law.pb.t5.pi;
        break;
    }
    case CTL_MODES_REGULATOR:
    case CTL_MODES_OUTPUT_FB_LIN: {
        const mode5_reg_config_t *rc = &mc->reg[ms->mode - CTL_MODES_REGULATOR];
        if (in->ticks == 0U) {
            mode5_reg_reset(rc, &ms->law.reg, &mi); /* S25: θ(0) = 0, χ(0) from Δf(0) */
        }
        st = mode5_reg_step(rc, &ms->law.reg, &mi, tau);
        ltm = &ms->law.reg.tm;
        if (ms->mode == CTL_MODES_OUTPUT_FB_LIN) {
            vhat = ms->law.reg.t5.theta;
        }
        break;
    }
    default:
        tau[0] = 0;
        tau[1] = 0;
        break;
    }
    for (unsigned i = 0; i < 2U; i++) {
        tm->pd[i] = mi.pd[i];
        tm->pd_d[i] = mi.pd_d[i];
        tm->fd[i] = mi.fd[i];
        tm->vhat[i] = (vhat != NULL) ? vhat[i] : 0;
    }
    for (unsigned j = 0; j < MODE5_NPI; j++) {
        tm->pi[j] = (pi != NULL) ? pi[j] : 0;
    }
    tm->s = s_tm;
    tm->mstat = st;
    if (ltm != NULL) {
        tm->law = *ltm;
    } else {
        memset(&tm->law, 0, sizeof tm->law);
    }
    return st;
}
