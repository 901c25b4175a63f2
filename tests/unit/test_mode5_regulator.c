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

#include "mode_vs_ref.h"

#define STEPS 4000
#define SEEDS 6

typedef struct {
    mode5_reg_config_t cfg;
    mode5_reg_state_t st;
} ctx_t;

static int reg_config(void *p, const modes5ref_cfg_t *c)
{
    ctx_t *x = p;
    m5c_reg(c, &x->cfg);
    return mode5_reg_config_check(&x->cfg);
}

static void reg_reset(void *p, const mode_in_t *in)
{
    ctx_t *x = p;
    mode5_reg_reset(&x->cfg, &x->st, in);
}

static void reg_step(void *p, const mode_in_t *in, q16_t tau[2])
{
    ctx_t *x = p;
    (void)mode5_reg_step(&x->cfg, &x->st, in, tau);
}

static const m5v_law_t REG = {reg_config, reg_reset, reg_step, NULL, NULL};

static void check_scheme(int scheme, double abs_tol, double rel_tol)
{
    ctx_t x;
    m5v_stats_t s = {0};
    m5v_check(scheme, SEEDS, STEPS, &REG, &x, abs_tol, rel_tol, &s);
    printf("\n");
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
    ctx_t a, b, x, y;
    m5c_reg(&c, &a.cfg);
    b.cfg = a.cfg;
    /* the same check fails for S21 (it uses q̇): the test can tell */
    x.cfg = a.cfg;
    x.cfg.variant = MODE5_S21;
    y.cfg = x.cfg;
    m5v_check_ignores_qd(&c, 7, &REG, &a, &b, &REG, &x, &y);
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
