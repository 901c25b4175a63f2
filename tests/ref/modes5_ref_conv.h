/*
 * modes5_ref_conv.h — test-only: the default gains of the Chapter 5 modes for this arm (the
 * values of docs/modes5.md §4, checked by tools/gaincheck.py) and conversions from the double
 * reference configuration (modes5_ref.h) to the firmware's fixed-point configs (C only).
 * m5c_quantize() rounds every gain to its firmware format so that a fixed/double comparison
 * measures the arithmetic of the law, not the rounding of its parameters.
 */
#ifndef SCARA_MODES5_REF_CONV_H
#define SCARA_MODES5_REF_CONV_H

#include <string.h>

#include "mode5_passivity.h"
#include "mode5_regulator.h"
#include "modes5_ref.h"
#include "modes_ref_conv.h"
#include "modes_ref_rand.h"

static inline void m5c_default_cfg(modes5ref_cfg_t *c, int scheme)
{
    memset(c, 0, sizeof(*c));
    c->m = mrr_model();
    c->dt = 1e-3;
    c->scheme = scheme;
    c->int_max = 200.0;
    c->det_min = 0.02;
    if (scheme == 21) {
        c->kpp = 20000.0; /* [N/m] */
        c->kdp = 1000.0;  /* [N·s/m] */
        c->kfp = 2.0;
        c->kip = 30.0; /* [1/s] */
    } else if (scheme == 25) {
        c->kpp = 20000.0;
        c->kdp = 1200.0;
        c->kfp = 19.0;
        c->kip = 7.5;
        c->alpha1 = 300.0;
        c->alpha2 = 300.0;
    } else {
        c->kpp = 40.0;  /* [1/s] (book) */
        c->kip = 0.06;  /* [m/(N·s²)] (book S26) */
        c->lambda1 = 500.0;
        c->lambda2 = 100.0;
        c->ko = 200.0;
        for (int j = 0; j < MODES5REF_NPI; ++j) {
            c->gamma[j] = 0.0;
        }
        if (scheme == 24) {
            c->gamma[0] = c->gamma[1] = c->gamma[2] = c->gamma[3] = c->gamma[4] = 10.0;
            c->gamma[5] = c->gamma[6] = 20.0;
        }
    }
}

static inline void m5c_quantize(modes5ref_cfg_t *c)
{
    moderef_cfg_t t;
    memset(&t, 0, sizeof(t));
    t.m = c->m;
    t.dt = c->dt;
    mrc_quantize(&t);
    c->m = t.m;
    c->dt = t.dt;
    const bool reg = (c->scheme == 21 || c->scheme == 25);
    c->kpp = mrc_rt(c->kpp, reg ? 12 : 16);
    c->kdp = mrc_rt(c->kdp, 16);
    c->kfp = mrc_rt(c->kfp, 16);
    c->kip = mrc_rt(c->kip, reg ? 16 : 24);
    c->int_max = mrc_rt(c->int_max, 16);
    c->alpha1 = mrc_rt(c->alpha1, 16);
    c->alpha2 = mrc_rt(c->alpha2, 16);
    c->lambda1 = mrc_rt(c->lambda1, 16);
    c->lambda2 = mrc_rt(c->lambda2, 16);
    c->ko = mrc_rt(c->ko, 16);
    c->inv_kr2 = mrc_rt(c->inv_kr2, 30);
    for (int j = 0; j < MODES5REF_NPI; ++j) {
        c->gamma[j] = mrc_rt(c->gamma[j], 16);
    }
}

static inline mode_arm_t m5c_arm(const modes5ref_cfg_t *c)
{
    moderef_cfg_t t;
    memset(&t, 0, sizeof(t));
    t.m = c->m;
    t.dt = c->dt;
    mode_arm_t a = mrc_arm(&t);
    a.dyn.det_min = fixconv_q24(c->det_min);
    return a;
}

static inline void m5c_reg(const modes5ref_cfg_t *c, mode5_reg_config_t *f)
{
    memset(f, 0, sizeof(*f));
    f->arm = m5c_arm(c);
    f->variant = c->scheme;
    f->along_n = c->along_n;
    f->kpp = fixconv_to_q(c->kpp, 12);
    f->kdp = fixconv_q16(c->kdp);
    f->kfp = fixconv_q16(c->kfp);
    f->kip = fixconv_q16(c->kip);
    f->int_max = fixconv_q16(c->int_max);
    f->alpha1 = fixconv_q16(c->alpha1);
    f->alpha2 = fixconv_q16(c->alpha2);
}

static inline void m5c_pb(const modes5ref_cfg_t *c, mode5_pb_config_t *f)
{
    memset(f, 0, sizeof(*f));
    f->arm = m5c_arm(c);
    f->variant = c->scheme;
    f->along_n = c->along_n;
    f->kpp = fixconv_q16(c->kpp);
    f->kip = fixconv_q24(c->kip);
    f->lambda1 = fixconv_q16(c->lambda1);
    f->lambda2 = fixconv_q16(c->lambda2);
    f->ko = fixconv_q16(c->ko);
    f->int_max = fixconv_q16(c->int_max);
    f->inv_kr2 = fixconv_q30(c->inv_kr2);
    for (int j = 0; j < MODE5_NPI; ++j) {
        f->gamma[j] = fixconv_q16(c->gamma[j]);
    }
}

#endif /* SCARA_MODES5_REF_CONV_H */
