/*
 * test_mode_forcereg.c — S14 / S15 (firmware/core/mode_forcereg.c) against the
 * double-precision reference over seeded random input sequences, and the configuration check.
 * Bounds: S14 |Δτ| ≤ 2e-3 N·m + 2e-5·|τ|; S15 |Δτ| ≤ 5e-3 N·m + 1e-4·|τ|.
 * Closed-loop properties: tests/modes/test_loop_forcereg.c.
 */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>

#include <cmocka.h>

#include "mode_vs_ref.h"

typedef struct {
    mode_forcereg_config_t cfg;
    mode_forcereg_state_t st;
} ctx_t;

static uint32_t step(void *p, const mode_in_t *in, q16_t tau[2])
{
    ctx_t *c = p;
    return mode_forcereg_step(&c->cfg, &c->st, in, tau);
}

static void reset(void *p, const moderef_cfg_t *cq, moderef_state_t *rs, const moderef_in_t *in0)
{
    ctx_t *c = p;
    double pe[2];
    dynref_fk(&cq->m, in0->q, pe);
    const q24_t pc0[2] = {fixconv_q24(pe[0]), fixconv_q24(pe[1])};
    mode_forcereg_reset(&c->cfg, &c->st, pc0);
    const double pq[2] = {fixconv_from_q24(pc0[0]), fixconv_from_q24(pc0[1])};
    moderef_reset(cq, rs, pq, in0->pd_d);
}

static int config(void *p, const moderef_cfg_t *c)
{
    ctx_t *x = p;
    mrc_forcereg(c, &x->cfg);
    return mode_forcereg_config_check(&x->cfg);
}

static void run_variant(int scheme, double abs_tol, double rel_tol)
{
    ctx_t x;
    mvr_run_variant(scheme, 13U, NULL, config, step, reset, &x, abs_tol, rel_tol);
}

static void test_s14_vs_reference(void **state)
{
    (void)state;
    run_variant(14, 2e-3, 2e-5);
}
static void test_s15_vs_reference(void **state)
{
    (void)state;
    run_variant(15, 5e-3, 1e-4);
}

static void test_config_check(void **state)
{
    (void)state;
    moderef_cfg_t c;
    mrr_default_cfg(&c, 14);
    mode_forcereg_config_t f;
    mrc_forcereg(&c, &f);
    assert_int_equal(mode_forcereg_config_check(&f), 0);
    mode_forcereg_config_t b = f;
    b.variant = 16;
    assert_int_equal(mode_forcereg_config_check(&b), -20);
    b = f;
    b.par.kp_nm = -5;
    assert_int_equal(mode_forcereg_config_check(&b), -21);
    b.variant = MODE_FREG_S15; /* S15 uses the inner-loop gains, not k_Pp [N/m] */
    assert_int_equal(mode_forcereg_config_check(&b), 0);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_s14_vs_reference),
        cmocka_unit_test(test_s15_vs_reference),
        cmocka_unit_test(test_config_check),
    };
    return cmocka_run_group_tests_name("mode_forcereg", tests, NULL, NULL);
}
