/*
 * modes_ref_conv.h — test-only conversions between the double-precision reference
 * configuration (modes_ref.h) and the firmware's fixed-point mode configurations (C only).
 *
 * mrc_quantize() rounds every gain and constant of a reference config to the firmware's
 * format for it (and back to double), so that a fixed-point/reference comparison measures the
 * arithmetic of the law, not the rounding of its parameters. mrc_in() does the same for one
 * tick's inputs.
 */
#ifndef SCARA_MODES_REF_CONV_H
#define SCARA_MODES_REF_CONV_H

#include <math.h>

#include "fixconv.h"
#include "mode_common.h"
#include "mode_compliance.h"
#include "mode_forcereg.h"
#include "mode_impedance.h"
#include "mode_parallel.h"
#include "mode_stiffadapt.h"
#include "modes_ref.h"

static inline double mrc_rt(double x, int q)
{
    return fixconv_from_q(fixconv_to_q(x, q), q);
}

static inline void mrc_quantize(moderef_cfg_t *c)
{
    dynref_model_t *m = &c->m;
    m->l1 = mrc_rt(m->l1, 24);
    m->l2 = mrc_rt(m->l2, 24);
    m->pa = mrc_rt(m->pa, 24);
    m->pb = mrc_rt(m->pb, 24);
    m->pc = mrc_rt(m->pc, 24);
    m->pd = mrc_rt(m->pd, 24);
    m->pe = mrc_rt(m->pe, 24);
    m->pek = mrc_rt(m->pek, 24);
    m->pf1 = mrc_rt(m->pf1, 24);
    m->pf2 = mrc_rt(m->pf2, 24);
    c->dt = fixconv_from_q(mode_dt_q32_from_us((uint32_t)lround(c->dt * 1e6)), 32);
    for (int i = 0; i < 2; ++i) {
        for (int k = 0; k < 2; ++k) {
            c->kp[i][k] = mrc_rt(c->kp[i][k], 12);
            c->dp[i][k] = mrc_rt(c->dp[i][k], 12);
            c->kpi[i][k] = mrc_rt(c->kpi[i][k], 12);
        }
        c->kd[i] = mrc_rt(c->kd[i], 16);
        c->mp[i] = mrc_rt(c->mp[i], 16);
        c->kpp[i] = mrc_rt(c->kpp[i], 16);
        c->kdp[i] = mrc_rt(c->kdp[i], 16);
    }
    c->kp_nm = mrc_rt(c->kp_nm, 12);
    c->kfp = mrc_rt(c->kfp, 16);
    c->kip = mrc_rt(c->kip, 16);
    c->int_max = mrc_rt(c->int_max, 16);
    if (c->scheme == 20) {
        c->kap = mrc_rt(c->kap, 24);
        c->kvp = mrc_rt(c->kvp, 24);
    } else {
        c->kap = mrc_rt(c->kap, 16);
        c->kvp = mrc_rt(c->kvp, 16);
    }
    c->lambda = mrc_rt(c->lambda, 16);
    c->gamma = mrc_rt(c->gamma, 36);
    c->eps0 = mrc_rt(c->eps0, 40);
    c->eps_min = mrc_rt(c->eps_min, 40);
    c->eps_max = mrc_rt(c->eps_max, 40);
}

static inline mode_arm_t mrc_arm(const moderef_cfg_t *c)
{
    mode_arm_t a;
    a.kin.l1 = fixconv_q24(c->m.l1);
    a.kin.l2 = fixconv_q24(c->m.l2);
    a.kin.sing_s2 = fixconv_q30(0.05);
    a.dyn.l1 = a.kin.l1;
    a.dyn.pi_a = fixconv_q24(c->m.pa);
    a.dyn.pi_b = fixconv_q24(c->m.pb);
    a.dyn.pi_c = fixconv_q24(c->m.pc);
    a.dyn.pi_d = fixconv_q24(c->m.pd);
    a.dyn.pi_e = fixconv_q24(c->m.pe);
    a.dyn.pi_ek = fixconv_q24(c->m.pek);
    a.dyn.pi_f1 = fixconv_q24(c->m.pf1);
    a.dyn.pi_f2 = fixconv_q24(c->m.pf2);
    a.dyn.det_min = fixconv_q24(1e-3);
    a.dt_q32 = mode_dt_q32_from_us((uint32_t)lround(c->dt * 1e6));
    return a;
}

static inline void mrc_compliance(const moderef_cfg_t *c, mode_compliance_config_t *f)
{
    f->arm = mrc_arm(c);
    for (int i = 0; i < 2; ++i) {
        for (int k = 0; k < 2; ++k) {
            f->kp[i][k] = fixconv_to_q(c->kp[i][k], 12);
        }
        f->kd[i] = fixconv_q16(c->kd[i]);
    }
}

static inline void mrc_impedance(const moderef_cfg_t *c, mode_impedance_config_t *f)
{
    f->arm = mrc_arm(c);
    f->variant = c->scheme;
    for (int i = 0; i < 2; ++i) {
        for (int k = 0; k < 2; ++k) {
            f->dp[i][k] = fixconv_to_q(c->dp[i][k], 12);
            f->kp[i][k] = fixconv_to_q(c->kpi[i][k], 12);
        }
        f->mp[i] = fixconv_q16(c->mp[i]);
        f->kpp[i] = fixconv_q16(c->kpp[i]);
        f->kdp[i] = fixconv_q16(c->kdp[i]);
    }
}

static inline void mrc_parallel(const moderef_cfg_t *c, mode_parallel_config_t *f)
{
    f->arm = mrc_arm(c);
    f->variant = c->scheme;
    f->along_n = c->along_n;
    f->kp_nm = fixconv_to_q(c->kp_nm, 12);
    for (int i = 0; i < 2; ++i) {
        f->kd_j[i] = fixconv_q16(c->kd[i]);
        f->kpp[i] = fixconv_q16(c->kpp[i]);
        f->kdp[i] = fixconv_q16(c->kdp[i]);
    }
    f->kfp = fixconv_q16(c->kfp);
    f->kip = fixconv_q16(c->kip);
    f->int_max = fixconv_q16(c->int_max);
    f->kap = fixconv_q16(c->kap);
    f->kvp = fixconv_q16(c->kvp);
}

static inline void mrc_forcereg(const moderef_cfg_t *c, mode_forcereg_config_t *f)
{
    f->variant = c->scheme;
    mrc_parallel(c, &f->par);
}

static inline void mrc_stiffadapt(const moderef_cfg_t *c, mode_stiffadapt_config_t *f)
{
    f->arm = mrc_arm(c);
    f->adapt = c->adapt;
    f->along_n = c->along_n;
    for (int i = 0; i < 2; ++i) {
        f->kpp[i] = fixconv_q16(c->kpp[i]);
        f->kdp[i] = fixconv_q16(c->kdp[i]);
    }
    f->kap = fixconv_q24(c->kap);
    f->kvp = fixconv_q24(c->kvp);
    f->lambda = fixconv_q16(c->lambda);
    f->gamma = fixconv_to_q(c->gamma, 36);
    f->eps0 = fixconv_to_q(c->eps0, 40);
    f->eps_min = fixconv_to_q(c->eps_min, 40);
    f->eps_max = fixconv_to_q(c->eps_max, 40);
}

/* Quantize one tick's inputs: f gets the firmware inputs, dq the same values back in double
 * (angles in [0, 2π)). */
static inline void mrc_in(const moderef_in_t *d, mode_in_t *f, moderef_in_t *dq)
{
    for (int i = 0; i < 2; ++i) {
        f->q[i] = fixconv_bang(d->q[i]);
        dq->q[i] = fixconv_rad(f->q[i]);
        f->qd[i] = fixconv_q16(d->qd[i]);
        dq->qd[i] = fixconv_from_q16(f->qd[i]);
        f->f[i] = fixconv_q16(d->f[i]);
        dq->f[i] = fixconv_from_q16(f->f[i]);
        f->pd[i] = fixconv_q24(d->pd[i]);
        dq->pd[i] = fixconv_from_q24(f->pd[i]);
        f->pd_d[i] = fixconv_q24(d->pd_d[i]);
        dq->pd_d[i] = fixconv_from_q24(f->pd_d[i]);
        f->pd_dd[i] = fixconv_q16(d->pd_dd[i]);
        dq->pd_dd[i] = fixconv_from_q16(f->pd_dd[i]);
        f->fd[i] = fixconv_q16(d->fd[i]);
        dq->fd[i] = fixconv_from_q16(f->fd[i]);
        f->fd_d[i] = fixconv_q16(d->fd_d[i]);
        dq->fd_d[i] = fixconv_from_q16(f->fd_d[i]);
        f->fd_dd[i] = fixconv_q16(d->fd_dd[i]);
        dq->fd_dd[i] = fixconv_from_q16(f->fd_dd[i]);
        f->n[i] = fixconv_q30(d->n[i]);
        dq->n[i] = fixconv_from_q30(f->n[i]);
    }
}

#endif /* SCARA_MODES_REF_CONV_H */
