/*
 * test_mode_impedance.c — S1 / S10 / S11 (firmware/core/mode_impedance.c) against the
 * double-precision reference over seeded random input sequences, and the configuration check.
 * Bound: |Δτ| ≤ 2e-3 N·m + 5e-5·|τ| (inverse dynamics with the compliant-frame integrators).
 * Closed-loop properties: tests/modes/test_loop_impedance.c.
 */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>

#include <cmocka.h>

#include "modes_ref_cmp.h"

#define ABS_TOL 2e-3
#define REL_TOL 5e-5

typedef struct {
    mode_impedance_config_t cfg;
    mode_impedance_state_t st;
} ctx_t;

static uint32_t step(void *p, const mode_in_t *in, q16_t tau[2])
{
    ctx_t *c = p;
    return mode_impedance_step(&c->cfg, &c->st, in, tau);
}

static void reset(void *p, const moderef_cfg_t *cq, moderef_state_t *rs, const moderef_in_t *in0)
{
    ctx_t *c = p;
    /* a non-zero start error Δp_dc(0), Δṗ_dc(0) (quantized the same for both) */
    (void)in0;
    const q24_t e0[2] = {fixconv_q24(0.01), fixconv_q24(-0.005)};
    const q24_t ed0[2] = {fixconv_q24(0.02), 0};
    const double e0d[2] = {fixconv_from_q24(e0[0]), fixconv_from_q24(e0[1])};
    const double ed0d[2] = {fixconv_from_q24(ed0[0]), fixconv_from_q24(ed0[1])};
    mode_impedance_reset(&c->cfg, &c->st, e0, ed0);
    moderef_reset(cq, rs, e0d, ed0d);
}

static void run_variant(int scheme)
{
    mrc_stats_t s = {0};
    for (uint64_t seed = 1; seed <= 8; ++seed) {
        moderef_cfg_t c;
        mrr_default_cfg(&c, scheme);
        if (seed > 4) { /* the book's 5th-case set: anisotropic impedance, other inner gains */
            c.mp[0] = c.mp[1] = 16;
            c.dp[0][0] = 800;
            c.dp[1][1] = 250;
            c.kpi[0][0] = 1300;
            c.kpi[1][1] = 800;
            c.kpp[0] = c.kpp[1] = 2250;
            c.kdp[0] = c.kdp[1] = 70;
        }
        mrc_quantize(&c);
        ctx_t x;
        mrc_impedance(&c, &x.cfg);
        assert_int_equal(mode_impedance_config_check(&x.cfg), 0);
        mrc_run(&c, step, reset, &x, seed * 31U + (uint64_t)scheme, 2000, ABS_TOL, REL_TOL, &s);
    }
    char name[16];
    snprintf(name, sizeof name, "S%d", scheme);
    mrc_print(name, &s, ABS_TOL, REL_TOL);
    assert_true(s.max_tau > 1.0);
    assert_true(s.max_norm <= 1.0);
}

static void test_s1_vs_reference(void **state)
{
    (void)state;
    run_variant(1);
}
static void test_s10_vs_reference(void **state)
{
    (void)state;
    run_variant(10);
}
static void test_s11_vs_reference(void **state)
{
    (void)state;
    run_variant(11);
}

static void test_config_check(void **state)
{
    (void)state;
    moderef_cfg_t c;
    mrr_default_cfg(&c, 11);
    mode_impedance_config_t f;
    mrc_impedance(&c, &f);
    assert_int_equal(mode_impedance_config_check(&f), 0);
    mode_impedance_config_t b = f;
    b.variant = 12;
    assert_int_equal(mode_impedance_config_check(&b), -20);
    b = f;
    b.mp[0] = 0;
    assert_int_equal(mode_impedance_config_check(&b), -21);
    b.variant = MODE_IMP_S1; /* S1 does not use M_p */
    assert_int_equal(mode_impedance_config_check(&b), 0);
    b = f;
    b.kdp[1] = 0;
    assert_int_equal(mode_impedance_config_check(&b), -22);
    b.variant = MODE_IMP_S10; /* S10 has no inner loop */
    assert_int_equal(mode_impedance_config_check(&b), 0);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_s1_vs_reference),
        cmocka_unit_test(test_s10_vs_reference),
        cmocka_unit_test(test_s11_vs_reference),
        cmocka_unit_test(test_config_check),
    };
    return cmocka_run_group_tests_name("mode_impedance", tests, NULL, NULL);
}
