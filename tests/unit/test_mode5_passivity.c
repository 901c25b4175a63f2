/*
 * test_mode5_passivity.c — S23 / S24 / S26 (firmware/core/mode5_passivity.c) against the double
 * reference (tests/ref/modes5_ref.cc) over seeded random input sequences: the planar regressor
 * (entries and Y π = B ϱ̇ + C ϱ + F ϱ of dyn_ref), torques within stated bounds, S24's π̂,
 * S26's velocity estimate ν; S26 never reads q̇; configuration refusals.
 */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <stdio.h>

#include <cmocka.h>

#include "mode_vs_ref.h"

#define STEPS 4000
#define SEEDS 6

static void test_regressor(void **state)
{
    (void)state;
    const dynref_model_t m = mrr_model();
    mrr_rng_t r = {12345};
    double max_y = 0, max_t = 0, max_mag = 0;
    for (int k = 0; k < 20000; ++k) {
        double q[2] = {mrr_uniform(&r, -3, 3), mrr_uniform(&r, 0.3, 2.8)};
        double v[2], vr[2], vrd[2];
        for (int i = 0; i < 2; ++i) {
            v[i] = mrr_uniform(&r, -8, 8);
            vr[i] = mrr_uniform(&r, -8, 8);
            vrd[i] = mrr_uniform(&r, -200, 200);
        }
        const double ek = (k % 2) ? 0.01 : 0.0;
        q16_t fv[2], fvr[2], fvrd[2];
        for (int i = 0; i < 2; ++i) {
            fv[i] = fixconv_q16(v[i]);
            fvr[i] = fixconv_q16(vr[i]);
            fvrd[i] = fixconv_q16(vrd[i]);
            v[i] = fixconv_from_q16(fv[i]);
            vr[i] = fixconv_from_q16(fvr[i]);
            vrd[i] = fixconv_from_q16(fvrd[i]);
        }
        const bang_t b2 = fixconv_bang(q[1]);
        q[1] = fixconv_rad(b2);
        q16_t y[2][MODE5_NPI];
        mode5_regressor(fixconv_q24(m.l1), fix_sin(b2), fix_cos(b2), fixconv_q30(ek), fv, fvr, fvrd, y);
        double yr[2][MODES5REF_NPI];
        modes5ref_regressor(&m, ek, q, v, vr, vrd, yr);
        for (int i = 0; i < 2; ++i) {
            for (int j = 0; j < MODE5_NPI; ++j) {
                max_y = fmax(max_y, fabs(fixconv_from_q16(y[i][j]) - yr[i][j]));
            }
        }
        /* Y π against B ϱ̇ + C(q, v) ϱ + F ϱ from dyn_ref (ek = 0: the arm has πEk = 0) */
        if (ek == 0.0) {
            q24_t pi[MODE5_NPI];
            const dyn_config_t d = dyn_model_default();
            mode5_pb_pi_from_dyn(&d, pi);
            q16_t t[2];
            mode5_regressor_mul((const q16_t(*)[MODE5_NPI])y, pi, t);
            double bb[2][2], cw[2];
            dynref_mass(&m, q, bb);
            dynref_coriolis_mul(&m, q, v, vr, cw);
            for (int i = 0; i < 2; ++i) {
                const double ref = bb[i][0] * vrd[0] + bb[i][1] * vrd[1] + cw[i] +
                                   (i == 0 ? m.pf1 : m.pf2) * vr[i];
                max_t = fmax(max_t, fabs(fixconv_from_q16(t[i]) - ref));
                max_mag = fmax(max_mag, fabs(ref));
            }
        }
    }
    printf("  regressor: max |ΔY| = %.2e, max |Y π − (B ϱ̇ + C ϱ + F ϱ)| = %.2e N·m (|τ| up to "
           "%.0f N·m)\n",
           max_y, max_t, max_mag);
    assert_true(max_y <= 1.5 * 1.53e-5 + 1e-12);
    assert_true(max_t <= 2e-4);
    assert_true(max_mag > 100);
}

typedef struct {
    mode5_pb_config_t cfg;
    mode5_pb_state_t st;
    double pi0[MODES5REF_NPI]; /* the model's π, from which S24's π̂ starts */
} ctx_t;

static int pb_config(void *p, const modes5ref_cfg_t *c)
{
    ctx_t *x = p;
    m5c_pb(c, &x->cfg);
    modes5ref_pi(&c->m, x->pi0);
    return mode5_pb_config_check(&x->cfg);
}

static void pb_reset(void *p, const mode_in_t *in)
{
    ctx_t *x = p;
    mode5_pb_reset(&x->cfg, &x->st, in);
}

static void pb_step(void *p, const mode_in_t *in, q16_t tau[2])
{
    ctx_t *x = p;
    (void)mode5_pb_step(&x->cfg, &x->st, in, tau);
}

static void pb_tweak(modes5ref_cfg_t *c, int scheme)
{
    if (scheme == 24) {
        /* the random sequence is open loop (ϱ − q̇ does not go to 0): small Γ keeps π̂ bounded */
        for (int j = 0; j < MODES5REF_NPI; ++j) {
            c->gamma[j] = 2e-3;
        }
    }
}

/* extra[0] = max |Δπ̂| and extra[1] = how far π̂ moved from π(0) (S24); extra[2] = max |Δν| (S26) */
static void pb_after(void *p, const modes5ref_cfg_t *c, const modes5ref_state_t *rs, m5v_stats_t *s)
{
    const ctx_t *x = p;
    (void)c;
    if (x->cfg.variant == MODE5_S26) {
        for (int i = 0; i < 2; ++i) {
            s->extra[2] = fmax(s->extra[2], fabs(fixconv_from_q24(x->st.t5.nu[i]) - rs->nu[i]));
        }
    }
    if (x->cfg.variant == MODE5_S24) {
        for (int j = 0; j < MODE5_NPI; ++j) {
            s->extra[0] = fmax(s->extra[0], fabs(fixconv_from_q(x->st.pihat[j], 48) - rs->pihat[j]));
            s->extra[1] = fmax(s->extra[1], fabs(rs->pihat[j] - x->pi0[j]));
        }
    }
}

static const m5v_law_t PB = {pb_config, pb_reset, pb_step, pb_tweak, pb_after};

static void check_scheme(int scheme, double abs_tol, double rel_tol)
{
    ctx_t x;
    m5v_stats_t s = {0};
    m5v_check(scheme, SEEDS, STEPS, &PB, &x, abs_tol, rel_tol, &s);
    if (scheme == 24) {
        printf("; max |Δπ̂| = %.2e (π̂ moved up to %.3f from π(0))", s.extra[0], s.extra[1]);
    }
    if (scheme == 26) {
        printf("; max |Δν| = %.2e m/s", s.extra[2]);
    }
    printf("\n");
    if (scheme == 24) {
        assert_true(s.extra[0] <= 1e-4);
        assert_true(s.extra[1] > 0.05); /* the adaptation is exercised */
    }
    if (scheme == 26) {
        assert_true(s.extra[2] <= 1e-4);
    }
}

static void test_s23_vs_ref(void **state)
{
    (void)state;
    check_scheme(23, 2e-3, 2e-5);
}

static void test_s24_vs_ref(void **state)
{
    (void)state;
    check_scheme(24, 2e-3, 2e-5);
}

static void test_s26_vs_ref(void **state)
{
    (void)state;
    /* p̃ = p̂ − p_e carries the FK rounding of p_e (≤ 2e-7 m, kin.h): ×k_O in ν (4e-5 m/s), ×λ1
     * in the task force (0.02 N) and through ṙ_ν into B ϱ_ν: ≈ 0.02 N·m at the joints */
    check_scheme(26, 3e-2, 2e-5);
}

static void test_s26_ignores_qd(void **state)
{
    (void)state;
    modes5ref_cfg_t c;
    m5c_default_cfg(&c, 26);
    ctx_t a, b, x, y;
    m5c_pb(&c, &a.cfg);
    b.cfg = a.cfg;
    /* the same check fails for S23 (it uses q̇): the test can tell */
    x.cfg = a.cfg;
    x.cfg.variant = MODE5_S23;
    y.cfg = x.cfg;
    m5v_check_ignores_qd(&c, 3, &PB, &a, &b, &PB, &x, &y);
}

/* S24 adapt_match: the torque law is unchanged (same τ on the first tick, where π̂ = π(0) in
 * both); F has unit DC gain, so with inputs held constant the adaptation rate converges to the
 * book's (5.80) rate; during a random sequence the estimates differ (the option is live). */
static void test_s24_adapt_match(void **state)
{
    (void)state;
    modes5ref_cfg_t c;
    m5c_default_cfg(&c, 24);
    mode5_pb_config_t fb, fm;
    m5c_pb(&c, &fb);
    fm = fb;
    fm.adapt_match = true;
    assert_true(lpf2_design(&fm.adapt_lp, 200 << 16, 1 << 16, 1000U));
    assert_int_equal(mode5_pb_config_check(&fm), 0);
    mrr_seq_t seq;
    mrr_seq_init(&seq, 5, &c.m);
    mode_in_t a;
    moderef_in_t d;
    mrr_seq_next(&seq, c.dt);
    mrc_in(&seq.in, &a, &d);
    mode5_pb_state_t sb, sm;
    mode5_pb_reset(&fb, &sb, &a);
    mode5_pb_reset(&fm, &sm, &a);
    q16_t tb[2], tm[2];
    mode5_pb_step(&fb, &sb, &a, tb);
    mode5_pb_step(&fm, &sm, &a, tm);
    assert_int_equal(tb[0], tm[0]);
    assert_int_equal(tb[1], tm[1]);
    int64_t db = 0;
    for (int k = 0; k < 1000; ++k) {
        mrr_seq_next(&seq, c.dt);
        mrc_in(&seq.in, &a, &d);
        mode5_pb_step(&fb, &sb, &a, tb);
        mode5_pb_step(&fm, &sm, &a, tm);
    }
    for (unsigned j = 0; j < MODE5_NPI; ++j) {
        const int64_t x = sb.pihat[j] - sm.pihat[j];
        db += x < 0 ? -x : x;
    }
    assert_true(db > 0);
    /* hold the last inputs: after the biquad settles the per-tick increments agree */
    int64_t pb[MODE5_NPI], pm[MODE5_NPI];
    for (int k = 0; k < 300; ++k) {
        for (unsigned j = 0; j < MODE5_NPI; ++j) {
            pb[j] = sb.pihat[j];
            pm[j] = sm.pihat[j];
        }
        mode5_pb_step(&fb, &sb, &a, tb);
        mode5_pb_step(&fm, &sm, &a, tm);
    }
    double worst = 0;
    for (unsigned j = 0; j < MODE5_NPI; ++j) {
        const double ib = (double)(sb.pihat[j] - pb[j]), im = (double)(sm.pihat[j] - pm[j]);
        const double tol = 0.01 * fabs(ib) + 4.0 * 65536.0; /* 1 % + 4 Q16 LSB of rate × dt */
        worst = fmax(worst, fabs(ib - im) / tol);
        assert_true(fabs(ib - im) <= tol);
    }
    printf("  S24 adapt_match: τ on tick 1 identical; π̂ differ after 1000 random ticks (Σ %.3g); "
           "held inputs: increments within %.2f of the bound (1 %% + 4 LSB)\n",
           (double)db / 281474976710656.0, worst);
}

static void test_config_refusals(void **state)
{
    (void)state;
    modes5ref_cfg_t c;
    m5c_default_cfg(&c, 26);
    mode5_pb_config_t f0, f;
    m5c_pb(&c, &f0);
    assert_int_equal(mode5_pb_config_check(&f0), 0);
    f = f0;
    f.variant = 22; /* S22 is not built (degenerate on a horizontal SCARA) */
    assert_int_equal(mode5_pb_config_check(&f), -20);
    f = f0;
    f.kpp = 0;
    assert_int_equal(mode5_pb_config_check(&f), -21);
    f = f0;
    f.kip = -1;
    assert_int_equal(mode5_pb_config_check(&f), -21);
    f = f0;
    f.lambda1 = 0;
    assert_int_equal(mode5_pb_config_check(&f), -22);
    f = f0;
    f.lambda2 = -1;
    assert_int_equal(mode5_pb_config_check(&f), -22);
    f = f0;
    f.ko = 0;
    assert_int_equal(mode5_pb_config_check(&f), -23);
    f = f0;
    f.ko = fixconv_q16(970.0); /* (k_Pp + k_O)·T = 1.01 */
    assert_int_equal(mode5_pb_config_check(&f), -23);
    f = f0;
    f.variant = MODE5_S24;
    f.gamma[2] = -1;
    assert_int_equal(mode5_pb_config_check(&f), -24);
    f = f0;
    f.inv_kr2 = fixconv_q30(0.01); /* πE/k_r2 = 0.0033 ≠ πEk = 0 of the model */
    assert_int_equal(mode5_pb_config_check(&f), -25);
    f = f0;
    f.arm.kin.l1 = 0;
    assert_int_equal(mode5_pb_config_check(&f), -1);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_regressor),      cmocka_unit_test(test_s23_vs_ref),
        cmocka_unit_test(test_s24_vs_ref),     cmocka_unit_test(test_s26_vs_ref),
        cmocka_unit_test(test_s26_ignores_qd), cmocka_unit_test(test_config_refusals),
        cmocka_unit_test(test_s24_adapt_match),
    };
    return cmocka_run_group_tests_name("mode5_passivity", tests, NULL, NULL);
}
