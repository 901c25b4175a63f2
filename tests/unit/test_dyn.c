/*
 * test_dyn.c — firmware/core/dyn.c (fixed point) against the double-precision reference
 * tests/ref/dyn_ref.cc over random configurations, velocities, accelerations and forces, on the
 * generated plant model (dyn_model_gen.h) and on randomly perturbed models.
 *
 * Bounds asserted (docs/modes.md §4 gives the measured figures):
 *   B: 1e-6 kg·m²;  C(q,v)w, F v: 2e-4 N·m;  J̇w: 2e-4 m/s²;
 *   J⁻¹b: |x|·4·2^-24/|det J| + 2e-4 (det J rounded to Q24 and the FK rounding of J);
 *   B⁻¹: 2e-6 relative;  B_p⁻¹: 2e-6 1/kg + 1e-6 rel.;  B_p: 1e-4 relative + 1e-3 kg;
 *   inverse dynamics τ: 2e-5·|τ| + 2e-3 N·m.
 * Workspace: |sin q2| ≥ 0.3, |q̇| ≤ 6 rad/s, |a| ≤ 60 m/s², |f| ≤ 100 N.
 */
#include <math.h>
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <stdio.h>

#include <cmocka.h>

#include "dyn.h"
#include "dyn_model_gen.h"
#include "dyn_ref.h"
#include "fixconv.h"
#include "kin.h"
#include "modes_ref_rand.h"

#define N_SAMPLES 20000

typedef struct {
    dyn_config_t f;
    dynref_model_t d;
    kin_config_t k;
} model_t;

static model_t model_from(const dynref_model_t *d)
{
    model_t m;
    m.d = *d;
    m.f.l1 = fixconv_q24(d->l1);
    m.f.pi_a = fixconv_q24(d->pa);
    m.f.pi_b = fixconv_q24(d->pb);
    m.f.pi_c = fixconv_q24(d->pc);
    m.f.pi_d = fixconv_q24(d->pd);
    m.f.pi_e = fixconv_q24(d->pe);
    m.f.pi_ek = fixconv_q24(d->pek);
    m.f.pi_f1 = fixconv_q24(d->pf1);
    m.f.pi_f2 = fixconv_q24(d->pf2);
    m.f.det_min = fixconv_q24(1e-3);
    /* the reference uses exactly the quantized constants */
    m.d.l1 = fixconv_from_q24(m.f.l1);
    m.d.pa = fixconv_from_q24(m.f.pi_a);
    m.d.pb = fixconv_from_q24(m.f.pi_b);
    m.d.pc = fixconv_from_q24(m.f.pi_c);
    m.d.pd = fixconv_from_q24(m.f.pi_d);
    m.d.pe = fixconv_from_q24(m.f.pi_e);
    m.d.pek = fixconv_from_q24(m.f.pi_ek);
    m.d.pf1 = fixconv_from_q24(m.f.pi_f1);
    m.d.pf2 = fixconv_from_q24(m.f.pi_f2);
    m.k.l1 = m.f.l1;
    m.k.l2 = fixconv_q24(d->l2);
    m.d.l2 = fixconv_from_q24(m.k.l2);
    m.k.sing_s2 = fixconv_q30(0.05);
    return m;
}

/* a random model that dyn_config_check accepts (B positive definite at every q2) */
static model_t random_model(mrr_rng_t *r)
{
    for (;;) {
        dynref_model_t d = mrr_model();
        d.pa *= mrr_uniform(r, 0.5, 2.0);
        d.pb *= mrr_uniform(r, 0.5, 2.0);
        d.pc *= mrr_uniform(r, 0.5, 1.5);
        d.pd = mrr_uniform(r, -0.05, 0.05);
        d.pe *= mrr_uniform(r, 0.5, 2.0);
        d.pek = mrr_uniform(r, 0, 0.01);
        d.pf1 = mrr_uniform(r, 0, 20);
        d.pf2 = mrr_uniform(r, 0, 20);
        d.l1 = mrr_uniform(r, 0.2, 0.5);
        d.l2 = mrr_uniform(r, 0.2, 0.5);
        const model_t m = model_from(&d);
        if (dyn_config_check(&m.f) == 0) {
            return m;
        }
    }
}

static double rand_q2(mrr_rng_t *r)
{
    double q2;
    do {
        q2 = mrr_uniform(r, -3.1, 3.1);
    } while (fabs(sin(q2)) < 0.3);
    return q2;
}

typedef struct {
    double b, cw, fv, jdw, jsol, minv, bpinv, bp, tau;
} maxerr_t;

static void track(double *m, double e)
{
    if (e > *m) {
        *m = e;
    }
}

static void compare_one(const model_t *m, mrr_rng_t *r, maxerr_t *me)
{
    const double qd_[2] = {mrr_uniform(r, -3.1, 3.1), rand_q2(r)};
    const bang_t qf[2] = {fixconv_bang(qd_[0]), fixconv_bang(qd_[1])};
    const double q[2] = {fixconv_rad(qf[0]), fixconv_rad(qf[1])};
    kin_pose_t pose;
    kin_fk(&m->k, qf[0], qf[1], &pose);
    const kin_pose_t *cp = &pose;
    q16_t v[2], w[2], a[2], f[2];
    double vd[2], wd[2], ad[2], fdd[2];
    for (int i = 0; i < 2; ++i) {
        v[i] = fixconv_q16(mrr_uniform(r, -6, 6));
        w[i] = fixconv_q16(mrr_uniform(r, -6, 6));
        a[i] = fixconv_q16(mrr_uniform(r, -60, 60));
        f[i] = fixconv_q16(mrr_uniform(r, -100, 100));
        vd[i] = fixconv_from_q16(v[i]);
        wd[i] = fixconv_from_q16(w[i]);
        ad[i] = fixconv_from_q16(a[i]);
        fdd[i] = fixconv_from_q16(f[i]);
    }
    /* B */
    q24_t bf[2][2];
    double br[2][2];
    dyn_mass(&m->f, pose.s2, pose.c2, bf);
    dynref_mass(&m->d, q, br);
    for (int i = 0; i < 2; ++i) {
        for (int k = 0; k < 2; ++k) {
            track(&me->b, fabs(fixconv_from_q24(bf[i][k]) - br[i][k]));
        }
    }
    /* C(q, v) w and F v */
    q16_t cf[2], ff[2];
    double cr[2];
    dyn_coriolis_mul(&m->f, pose.s2, pose.c2, v, w, cf);
    dynref_coriolis_mul(&m->d, q, vd, wd, cr);
    dyn_viscous(&m->f, v, ff);
    const double fr[2] = {m->d.pf1 * vd[0], m->d.pf2 * vd[1]};
    /* J̇(q, v) w */
    q16_t jf[2];
    double jr[2];
    dyn_jdot_mul(cp->j, v, w, jf);
    dynref_jdot_mul(&m->d, q, vd, wd, jr);
    for (int i = 0; i < 2; ++i) {
        track(&me->cw, fabs(fixconv_from_q16(cf[i]) - cr[i]));
        track(&me->fv, fabs(fixconv_from_q16(ff[i]) - fr[i]));
        track(&me->jdw, fabs(fixconv_from_q16(jf[i]) - jr[i]));
    }
    /* J⁻¹ a (same Q as a) */
    int32_t xs[2];
    const uint32_t st = dyn_jsolve(cp->j, m->f.det_min, a, xs);
    assert_int_equal(st, DYN_OK);
    double jac[2][2];
    dynref_jac(&m->d, q, jac);
    const double det = jac[0][0] * jac[1][1] - jac[0][1] * jac[1][0];
    const double xr[2] = {(jac[1][1] * ad[0] - jac[0][1] * ad[1]) / det,
                          (-jac[1][0] * ad[0] + jac[0][0] * ad[1]) / det};
    for (int i = 0; i < 2; ++i) {
        const double e = fabs(fixconv_from_q16(xs[i]) - xr[i]);
        /* dyn.h: relative 0.5 LSB(det)/|det| from rounding det J to Q24, plus the FK rounding of
         * J (≤ 2 LSB per entry, amplified by |J⁻¹| ≤ 0.66/|det|): 4 LSB/|det| in all */
        track(&me->jsol, e / (4.0 / 16777216.0 / fabs(det) * fabs(xr[i]) + 2e-4));
    }
    /* B⁻¹, B_p⁻¹, B_p */
    q24_t bi[2][2], bpi[2][2];
    q16_t bp[2][2];
    assert_int_equal(dyn_minv(bf, bi), 0);
    dyn_bp_inv(cp->j, (const q24_t(*)[2])bi, bpi);
    assert_int_equal(dyn_bp(cp->j, (const q24_t(*)[2])bf, m->f.det_min, bp), DYN_OK);
    double bir[2][2], bpir[2][2], bpr[2][2];
    dynref_minv(&m->d, q, bir);
    dynref_bp_inv(&m->d, q, bpir);
    dynref_bp(&m->d, q, bpr);
    double nbi = 0, nbp = 0;
    for (int i = 0; i < 2; ++i) {
        for (int k = 0; k < 2; ++k) {
            nbi = fmax(nbi, fabs(bir[i][k]));
            nbp = fmax(nbp, fabs(bpr[i][k]));
        }
    }
    for (int i = 0; i < 2; ++i) {
        for (int k = 0; k < 2; ++k) {
            track(&me->minv, fabs(fixconv_from_q24(bi[i][k]) - bir[i][k]) / nbi);
            track(&me->bpinv, fabs(fixconv_from_q24(bpi[i][k]) - bpir[i][k]) /
                                  (2e-6 + 1e-6 * fabs(bpir[i][k])));
            track(&me->bp, fabs(fixconv_from_q16(bp[i][k]) - bpr[i][k]) / (1e-4 * nbp + 1e-3));
        }
    }
    /* inverse dynamics, with and without f */
    for (int wf = 0; wf < 2; ++wf) {
        dyn_id_terms_t terms;
        q16_t tf[2];
        double tr[2];
        dyn_invdyn(&m->f, pose.s2, pose.c2, cp->j, v, a, wf ? f : NULL, &terms, tf);
        dynref_invdyn(&m->d, q, vd, ad, wf ? fdd : NULL, tr, NULL);
        for (int i = 0; i < 2; ++i) {
            const double e = fabs(fixconv_from_q16(tf[i]) - tr[i]);
            track(&me->tau, e / (2e-5 * fabs(tr[i]) + 2e-3));
        }
    }
}

static void check_errors(const maxerr_t *me, const char *what)
{
    printf("  %s: max |err| B %.2e kg·m², Cw %.2e N·m, Fv %.2e N·m, J̇w %.2e m/s²; "
           "normalised (≤ 1): J⁻¹b %.3f, B⁻¹ rel %.2e, B_p⁻¹ %.3f, B_p %.3f, τ %.3f\n",
           what, me->b, me->cw, me->fv, me->jdw, me->jsol, me->minv, me->bpinv, me->bp, me->tau);
    assert_true(me->b <= 1e-6);
    assert_true(me->cw <= 2e-4);
    assert_true(me->fv <= 2e-4);
    assert_true(me->jdw <= 2e-4);
    assert_true(me->jsol <= 1.0);
    assert_true(me->minv <= 2e-6);
    assert_true(me->bpinv <= 1.0);
    assert_true(me->bp <= 1.0);
    assert_true(me->tau <= 1.0);
}

static void test_plant_model_vs_reference(void **state)
{
    (void)state;
    const dynref_model_t d = mrr_model();
    const model_t m = model_from(&d);
    assert_int_equal(dyn_config_check(&m.f), 0);
    mrr_rng_t r = {12345};
    maxerr_t me = {0};
    for (int k = 0; k < N_SAMPLES; ++k) {
        compare_one(&m, &r, &me);
    }
    check_errors(&me, "plant model");
}

static void test_random_models_vs_reference(void **state)
{
    (void)state;
    mrr_rng_t r = {777};
    maxerr_t me = {0};
    for (int n = 0; n < 200; ++n) {
        const model_t m = random_model(&r);
        assert_int_equal(dyn_config_check(&m.f), 0);
        for (int k = 0; k < N_SAMPLES / 200; ++k) {
            compare_one(&m, &r, &me);
        }
    }
    check_errors(&me, "random models");
}

/* Ḃ − 2C is skew-symmetric (Christoffel choice), checked on the fixed-point B and C: for
 * random x, xᵀ(Ḃ − 2C)x = 0 with Ḃ by central differences along q̇. */
static void test_skew_property(void **state)
{
    (void)state;
    const dynref_model_t d = mrr_model();
    const model_t m = model_from(&d);
    mrr_rng_t r = {99};
    double worst = 0, scale = 0;
    for (int k = 0; k < 2000; ++k) {
        const double q2 = rand_q2(&r);
        const double qd[2] = {mrr_uniform(&r, -3, 3), mrr_uniform(&r, -3, 3)};
        const double x[2] = {mrr_uniform(&r, -2, 2), mrr_uniform(&r, -2, 2)};
        const double h = 1e-3;
        q24_t bp[2][2], bm[2][2], c[2][2];
        kin_pose_t pp, pm, p0;
        kin_fk(&m.k, 0, fixconv_bang(q2 + h * qd[1]), &pp);
        kin_fk(&m.k, 0, fixconv_bang(q2 - h * qd[1]), &pm);
        kin_fk(&m.k, 0, fixconv_bang(q2), &p0);
        dyn_mass(&m.f, pp.s2, pp.c2, bp);
        dyn_mass(&m.f, pm.s2, pm.c2, bm);
        const q16_t v[2] = {fixconv_q16(qd[0]), fixconv_q16(qd[1])};
        dyn_coriolis(&m.f, p0.s2, p0.c2, v, c);
        double s = 0;
        for (int i = 0; i < 2; ++i) {
            for (int j = 0; j < 2; ++j) {
                const double bdot =
                    (fixconv_from_q24(bp[i][j]) - fixconv_from_q24(bm[i][j])) / (2 * h);
                const double n = bdot - 2 * fixconv_from_q24(c[i][j]);
                s += x[i] * n * x[j];
                scale = fmax(scale, fabs(bdot));
            }
        }
        worst = fmax(worst, fabs(s));
    }
    printf("  max |xᵀ(Ḃ − 2C)x| = %.2e (|Ḃ| up to %.2f)\n", worst, scale);
    assert_true(scale > 0.1); /* the test exercises a non-trivial Ḃ */
    assert_true(worst < 1e-3);
}

/* Near and at the singularity J⁻¹ is damped (|det| clamped) and flagged; nothing overflows
 * into garbage: the solution keeps the sign and magnitude of the clamped inverse. */
static void test_singular_damped(void **state)
{
    (void)state;
    const dynref_model_t d = mrr_model();
    const model_t m = model_from(&d);
    const double q2s[] = {0.0, 1e-4, -1e-4, 3.14159265};
    for (size_t k = 0; k < sizeof q2s / sizeof q2s[0]; ++k) {
        kin_pose_t pose;
        kin_fk(&m.k, fixconv_bang(0.3), fixconv_bang(q2s[k]), &pose);
        const kin_pose_t *cp = &pose;
        const int32_t b[2] = {fixconv_q16(10.0), fixconv_q16(-5.0)};
        int32_t x[2];
        assert_int_equal(dyn_jsolve(cp->j, m.f.det_min, b, x), DYN_NEAR_SINGULAR);
        /* |x| ≤ |adj J|·|b| / det_min */
        const double bound = 2 * 0.66 * 10.0 / 1e-3;
        assert_true(fabs(fixconv_from_q16(x[0])) <= bound);
        assert_true(fabs(fixconv_from_q16(x[1])) <= bound);
        q16_t bp[2][2];
        q24_t bm[2][2];
        dyn_mass(&m.f, pose.s2, pose.c2, bm);
        /* B_p itself is unbounded there: J⁻¹ in Q24 saturates too (flagged) */
        assert_true(dyn_bp(cp->j, (const q24_t(*)[2])bm, m.f.det_min, bp) & DYN_NEAR_SINGULAR);
    }
    /* just outside the floor: not flagged */
    kin_pose_t pose;
    kin_fk(&m.k, 0, fixconv_bang(0.3), &pose);
    const kin_pose_t *cp = &pose;
    const int32_t b[2] = {1, 1};
    int32_t x[2];
    assert_int_equal(dyn_jsolve(cp->j, m.f.det_min, b, x), DYN_OK);
}

/* Extreme inputs saturate (no UB under -fsanitize=undefined) with the right sign. */
static void test_saturation(void **state)
{
    (void)state;
    const dynref_model_t d = mrr_model();
    const model_t m = model_from(&d);
    kin_pose_t pose;
    kin_fk(&m.k, fixconv_bang(0.5), fixconv_bang(1.2), &pose);
    const kin_pose_t *cp = &pose;
    const q16_t big[2] = {INT32_MAX, INT32_MAX};
    const q16_t nbig[2] = {INT32_MIN, INT32_MIN};
    q16_t out[2];
    dyn_coriolis_mul(&m.f, pose.s2, pose.c2, big, big, out);
    assert_true(out[0] == INT32_MIN || out[0] < 0); /* −h·(big) */
    assert_true(out[1] > 0);
    dyn_jdot_mul(cp->j, nbig, big, out);
    dyn_viscous(&m.f, nbig, out);
    assert_int_equal(out[0], INT32_MIN);
    dyn_id_terms_t t;
    q16_t tau[2];
    dyn_invdyn(&m.f, pose.s2, pose.c2, cp->j, big, nbig, big, &t, tau);
    int32_t x[2];
    const int32_t bb[2] = {INT32_MAX, INT32_MIN};
    assert_true(dyn_jsolve(cp->j, m.f.det_min, bb, x) & DYN_SATURATED);
    assert_true(x[0] == INT32_MAX || x[0] == INT32_MIN || x[1] == INT32_MAX || x[1] == INT32_MIN);
    assert_true(
        (dyn_invdyn(&m.f, pose.s2, pose.c2, cp->j, big, nbig, big, &t, tau) & DYN_SATURATED) != 0);
    const int32_t small[2] = {fixconv_q16(1.0), fixconv_q16(-2.0)};
    assert_int_equal(dyn_jsolve(cp->j, m.f.det_min, small, x), DYN_OK);
}

static void test_config_check(void **state)
{
    (void)state;
    const dynref_model_t d = mrr_model();
    const model_t m0 = model_from(&d);
    dyn_config_t c = m0.f;
    assert_int_equal(dyn_config_check(&c), 0);
    c.l1 = 0;
    assert_int_equal(dyn_config_check(&c), -1);
    c = m0.f;
    c.pi_b = -1;
    assert_int_equal(dyn_config_check(&c), -2);
    c = m0.f;
    c.pi_f2 = -1;
    assert_int_equal(dyn_config_check(&c), -2);
    c = m0.f;
    c.det_min = 0;
    assert_int_equal(dyn_config_check(&c), -3);
    c = m0.f;
    c.pi_c = fixconv_q24(5.0); /* first moment far too large for the inertias: B indefinite */
    assert_int_equal(dyn_config_check(&c), -4);
    /* and B really is indefinite somewhere for that model (so −4 is not over-conservative) */
    q24_t b[2][2];
    dyn_mass(&c, 0, FIX_Q30_ONE, b);
    const double det = fixconv_from_q24(b[0][0]) * fixconv_from_q24(b[1][1]) -
                       fixconv_from_q24(b[0][1]) * fixconv_from_q24(b[1][0]);
    assert_true(det < 0);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_plant_model_vs_reference),
        cmocka_unit_test(test_random_models_vs_reference),
        cmocka_unit_test(test_skew_property),
        cmocka_unit_test(test_singular_damped),
        cmocka_unit_test(test_saturation),
        cmocka_unit_test(test_config_check),
    };
    return cmocka_run_group_tests_name("dyn", tests, NULL, NULL);
}
