/*
 * test_mode5_regulator.c — S21 / S25 (firmware/core/mode5_regulator.c) against the double
 * reference (tests/ref/modes5_ref.cc) over seeded random input sequences: torque within a stated
 * bound; S25 never reads q̇; the linear observer's initial conditions θ(0) = 0, χ(0) = α2/α1 Δf(0);
 * configuration refusals.
 */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>

#include <cmocka.h>

#include "modes5_ref_conv.h"

#define STEPS 4000
#define SEEDS 6

typedef struct {
    double max_abs, max_norm, max_tau;
} stats_t;

/* run fixed point and reference side by side; bound abs_tol + rel_tol·|τ| */
static void cmp_run(int scheme, uint64_t seed, double abs_tol, double rel_tol, bool garbage_qd,
                    stats_t *out)
{
    modes5ref_cfg_t c;
    m5c_default_cfg(&c, scheme);
    c.along_n = (seed % 2U) == 1U;
    m5c_quantize(&c);
    mode5_reg_config_t f;
    m5c_reg(&c, &f);
    assert_int_equal(mode5_reg_config_check(&f), 0);
    mrr_seq_t seq;
    mrr_seq_init(&seq, seed, &c.m);
    mrr_seq_next(&seq, c.dt);
    mode_in_t fin;
    moderef_in_t din;
    mrc_in(&seq.in, &fin, &din);
    mode5_reg_state_t st;
    modes5ref_state_t rs;
    mode5_reg_reset(&f, &st, &fin);
    modes5ref_reset(&c, &rs, &din);
    for (int k = 0; k < STEPS; ++k) {
        if (k > 0) {
            mrr_seq_next(&seq, c.dt);
            mrc_in(&seq.in, &fin, &din);
        }
        if (garbage_qd) {
            fin.qd[0] = (q16_t)(0x7fff0000 - k * 977);
            fin.qd[1] = (q16_t)(-0x7fff0000 + k * 1313);
        }
        q16_t tf[2];
        double tr[2];
        (void)mode5_reg_step(&f, &st, &fin, tf);
        modes5ref_step(&c, &rs, &din, tr);
        for (int i = 0; i < 2; ++i) {
            const double e = fabs(fixconv_from_q16(tf[i]) - tr[i]);
            out->max_abs = fmax(out->max_abs, e);
            out->max_norm = fmax(out->max_norm, e / (abs_tol + rel_tol * fabs(tr[i])));
            out->max_tau = fmax(out->max_tau, fabs(tr[i]));
        }
    }
}

static void check_scheme(int scheme, double abs_tol, double rel_tol)
{
    stats_t s = {0, 0, 0};
    for (uint64_t seed = 1; seed <= SEEDS; ++seed) {
        cmp_run(scheme, seed, abs_tol, rel_tol, false, &s);
    }
    printf("  S%d: %d seeds × %d steps, max |Δτ| = %.3e N·m (|τ| up to %.1f N·m), bound %.0e + "
           "%.0e·|τ|: worst ratio %.3f\n",
           scheme, SEEDS, STEPS, s.max_abs, s.max_tau, abs_tol, rel_tol, s.max_norm);
    assert_true(s.max_tau > 1.0); /* the sequence exercises the law */
    assert_true(s.max_norm <= 1.0);
}

static void test_s21_vs_ref(void **state)
{
    (void)state;
    check_scheme(21, 2e-3, 1e-5);
}

static void test_s25_vs_ref(void **state)
{
    (void)state;
    /* θ = w_θ + α2 p_e amplifies the FK rounding of p_e (≤ 2e-7 m, kin.h) by α2 = 300 1/s,
     * and k_Dp θ by 1200 N·s/m: 0.07 N at the tip, ≈ 0.03 N·m at the joints */
    check_scheme(25, 3e-2, 1e-5);
}

/* S25 is output feedback: garbage in q̇ must give bit-identical torques */
static void test_s25_ignores_qd(void **state)
{
    (void)state;
    modes5ref_cfg_t c;
    m5c_default_cfg(&c, 25);
    mode5_reg_config_t f;
    m5c_reg(&c, &f);
    mrr_seq_t seq;
    mrr_seq_init(&seq, 7, &c.m);
    mode_in_t a, b;
    moderef_in_t d;
    mrr_seq_next(&seq, c.dt);
    mrc_in(&seq.in, &a, &d);
    mode5_reg_state_t sa, sb;
    mode5_reg_reset(&f, &sa, &a);
    mode5_reg_reset(&f, &sb, &a);
    int differ_s21 = 0;
    for (int k = 0; k < 2000; ++k) {
        mrr_seq_next(&seq, c.dt);
        mrc_in(&seq.in, &a, &d);
        b = a;
        b.qd[0] = (q16_t)(12345 * k);
        b.qd[1] = (q16_t)(-54321 * k);
        q16_t ta[2], tb[2];
        mode5_reg_step(&f, &sa, &a, ta);
        mode5_reg_step(&f, &sb, &b, tb);
        assert_int_equal(ta[0], tb[0]);
        assert_int_equal(ta[1], tb[1]);
        /* the same check would fail for S21 (it uses q̇): the test can tell */
        mode5_reg_config_t f21 = f;
        f21.variant = MODE5_S21;
        mode5_reg_state_t x, y;
        mode5_reg_init(&f21, &x);
        mode5_reg_init(&f21, &y);
        mode5_reg_step(&f21, &x, &a, ta);
        mode5_reg_step(&f21, &y, &b, tb);
        differ_s21 += (ta[0] != tb[0] || ta[1] != tb[1]);
    }
    assert_true(differ_s21 > 1000);
}

static void test_s25_initial_conditions(void **state)
{
    (void)state;
    modes5ref_cfg_t c;
    m5c_default_cfg(&c, 25);
    c.alpha2 = 450.0; /* α2/α1 = 1.5 */
    mode5_reg_config_t f;
    m5c_reg(&c, &f);
    assert_int_equal(mode5_reg_config_check(&f), 0);
    mode_in_t in;
    memset(&in, 0, sizeof(in));
    in.q[0] = fixconv_bang(0.3);
    in.q[1] = fixconv_bang(1.6);
    in.f[0] = fixconv_q16(5.0);
    in.fd[0] = fixconv_q16(20.0);
    in.fd[1] = fixconv_q16(-4.0);
    mode5_reg_state_t st;
    mode5_reg_reset(&f, &st, &in);
    q16_t tau[2];
    mode5_reg_step(&f, &st, &in, tau);
    assert_true(abs(st.t5.theta[0]) <= 2 && abs(st.t5.theta[1]) <= 2); /* θ(0) = 0 */
    assert_true(fabs(fixconv_from_q16(st.t5.chi[0]) - 1.5 * 15.0) < 1e-4);
    assert_true(fabs(fixconv_from_q16(st.t5.chi[1]) - 1.5 * (-4.0)) < 1e-4);
    /* k_χ = k_Dp k_Ip / k_Pp (5.99) */
    assert_true(fabs(fixconv_from_q16(st.t5.kchi) - 1200.0 * 7.5 / 20000.0) < 1e-4);
}

static void test_config_refusals(void **state)
{
    (void)state;
    modes5ref_cfg_t c;
    m5c_default_cfg(&c, 25);
    mode5_reg_config_t f0, f;
    m5c_reg(&c, &f0);
    assert_int_equal(mode5_reg_config_check(&f0), 0);
    f = f0;
    f.variant = 22; /* S22 is not built (degenerate on a horizontal SCARA) */
    assert_int_equal(mode5_reg_config_check(&f), -20);
    f = f0;
    f.kpp = 0;
    assert_int_equal(mode5_reg_config_check(&f), -21);
    f = f0;
    f.kdp = -1;
    assert_int_equal(mode5_reg_config_check(&f), -21);
    f = f0;
    f.kip = -1;
    assert_int_equal(mode5_reg_config_check(&f), -22);
    f = f0;
    f.int_max = 0;
    assert_int_equal(mode5_reg_config_check(&f), -22);
    f = f0;
    f.alpha1 = fixconv_q16(1001.0); /* α1·T > 1: forward Euler would not decay */
    assert_int_equal(mode5_reg_config_check(&f), -23);
    f = f0;
    f.alpha2 = 0;
    assert_int_equal(mode5_reg_config_check(&f), -23);
    f = f0;
    f.variant = MODE5_S21;
    f.alpha1 = 0; /* not used by S21 */
    assert_int_equal(mode5_reg_config_check(&f), 0);
    f = f0;
    f.arm.dt_q32 = 0;
    assert_int_equal(mode5_reg_config_check(&f), -3);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_s21_vs_ref),
        cmocka_unit_test(test_s25_vs_ref),
        cmocka_unit_test(test_s25_ignores_qd),
        cmocka_unit_test(test_s25_initial_conditions),
        cmocka_unit_test(test_config_refusals),
    };
    return cmocka_run_group_tests_name("mode5_regulator", tests, NULL, NULL);
}
