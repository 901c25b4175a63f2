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

#include "modes5_ref_conv.h"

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
    double max_abs, max_norm, max_tau, max_pi, max_nu, max_move;
} stats_t;

static void cmp_run(int scheme, uint64_t seed, double abs_tol, double rel_tol, stats_t *out)
{
    modes5ref_cfg_t c;
    m5c_default_cfg(&c, scheme);
    c.along_n = (seed % 2U) == 1U;
    if (scheme == 24) {
        /* the random sequence is open loop (ϱ − q̇ does not go to 0): small Γ keeps π̂ bounded */
        for (int j = 0; j < MODES5REF_NPI; ++j) {
            c.gamma[j] = 2e-3;
        }
    }
    m5c_quantize(&c);
    mode5_pb_config_t f;
    m5c_pb(&c, &f);
    assert_int_equal(mode5_pb_config_check(&f), 0);
    mrr_seq_t seq;
    mrr_seq_init(&seq, seed, &c.m);
    mrr_seq_next(&seq, c.dt);
    mode_in_t fin;
    moderef_in_t din;
    mrc_in(&seq.in, &fin, &din);
    mode5_pb_state_t st;
    modes5ref_state_t rs;
    mode5_pb_reset(&f, &st, &fin);
    modes5ref_reset(&c, &rs, &din);
    double pi0[MODES5REF_NPI];
    modes5ref_pi(&c.m, pi0);
    for (int k = 0; k < STEPS; ++k) {
        if (k > 0) {
            mrr_seq_next(&seq, c.dt);
            mrc_in(&seq.in, &fin, &din);
        }
        q16_t tf[2];
        double tr[2];
        (void)mode5_pb_step(&f, &st, &fin, tf);
        modes5ref_step(&c, &rs, &din, tr);
        for (int i = 0; i < 2; ++i) {
            const double e = fabs(fixconv_from_q16(tf[i]) - tr[i]);
            out->max_abs = fmax(out->max_abs, e);
            out->max_norm = fmax(out->max_norm, e / (abs_tol + rel_tol * fabs(tr[i])));
            out->max_tau = fmax(out->max_tau, fabs(tr[i]));
            if (scheme == 26) {
                out->max_nu = fmax(out->max_nu, fabs(fixconv_from_q24(st.t5.nu[i]) - rs.nu[i]));
            }
        }
        if (scheme == 24) {
            for (int j = 0; j < MODE5_NPI; ++j) {
                const double pf = fixconv_from_q(st.pihat[j], 48);
                out->max_pi = fmax(out->max_pi, fabs(pf - rs.pihat[j]));
                out->max_move = fmax(out->max_move, fabs(rs.pihat[j] - pi0[j]));
            }
        }
    }
}

static void check_scheme(int scheme, double abs_tol, double rel_tol)
{
    stats_t s = {0, 0, 0, 0, 0, 0};
    for (uint64_t seed = 1; seed <= SEEDS; ++seed) {
        cmp_run(scheme, seed, abs_tol, rel_tol, &s);
    }
    printf("  S%d: %d seeds × %d steps, max |Δτ| = %.3e N·m (|τ| up to %.1f N·m), bound %.0e + "
           "%.0e·|τ|: worst ratio %.3f",
           scheme, SEEDS, STEPS, s.max_abs, s.max_tau, abs_tol, rel_tol, s.max_norm);
    if (scheme == 24) {
        printf("; max |Δπ̂| = %.2e (π̂ moved up to %.3f from π(0))", s.max_pi, s.max_move);
    }
    if (scheme == 26) {
        printf("; max |Δν| = %.2e m/s", s.max_nu);
    }
    printf("\n");
    assert_true(s.max_tau > 1.0);
    assert_true(s.max_norm <= 1.0);
    if (scheme == 24) {
        assert_true(s.max_pi <= 1e-4);
        assert_true(s.max_move > 0.05); /* the adaptation is exercised */
    }
    if (scheme == 26) {
        assert_true(s.max_nu <= 1e-4);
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
    mode5_pb_config_t f;
    m5c_pb(&c, &f);
    mrr_seq_t seq;
    mrr_seq_init(&seq, 3, &c.m);
    mode_in_t a, b;
    moderef_in_t d;
    mrr_seq_next(&seq, c.dt);
    mrc_in(&seq.in, &a, &d);
    mode5_pb_state_t sa, sb, x, y;
    mode5_pb_reset(&f, &sa, &a);
    mode5_pb_reset(&f, &sb, &a);
    mode5_pb_config_t f23 = f;
    f23.variant = MODE5_S23;
    mode5_pb_reset(&f23, &x, &a);
    mode5_pb_reset(&f23, &y, &a);
    int differ_s23 = 0;
    for (int k = 0; k < 2000; ++k) {
        mrr_seq_next(&seq, c.dt);
        mrc_in(&seq.in, &a, &d);
        b = a;
        b.qd[0] = (q16_t)(12345 * k);
        b.qd[1] = (q16_t)(-54321 * k);
        q16_t ta[2], tb[2];
        mode5_pb_step(&f, &sa, &a, ta);
        mode5_pb_step(&f, &sb, &b, tb);
        assert_int_equal(ta[0], tb[0]);
        assert_int_equal(ta[1], tb[1]);
        mode5_pb_step(&f23, &x, &a, ta);
        mode5_pb_step(&f23, &y, &b, tb);
        differ_s23 += (ta[0] != tb[0] || ta[1] != tb[1]);
    }
    assert_true(differ_s23 > 1000);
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
