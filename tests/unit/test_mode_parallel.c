/*
 * test_mode_parallel.c — S16 / S17 / S18 (firmware/core/mode_parallel.c) against the
 * double-precision reference over seeded random input sequences (with and without the force
 * action restricted to n), and the configuration check.
 * Bounds: S16 |Δτ| ≤ 2e-3 N·m + 2e-5·|τ|; S17, S18 |Δτ| ≤ 5e-3 N·m + 1e-4·|τ|.
 * Closed-loop properties: tests/modes/test_loop_parallel.c.
 */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>

#include <cmocka.h>

#include "mode_vs_ref.h"

typedef struct {
    mode_parallel_config_t cfg;
    mode_parallel_state_t st;
} ctx_t;

static uint32_t step(void *p, const mode_in_t *in, q16_t tau[2])
{
    ctx_t *c = p;
    return mode_parallel_step(&c->cfg, &c->st, in, tau);
}

static void reset(void *p, const moderef_cfg_t *cq, moderef_state_t *rs, const moderef_in_t *in0)
{
    ctx_t *c = p;
    mode_parallel_init(&c->cfg, &c->st);
    moderef_reset(cq, rs, in0->pd, in0->pd_d);
}

static int config(void *p, const moderef_cfg_t *c)
{
    ctx_t *x = p;
    mrc_parallel(c, &x->cfg);
    return mode_parallel_config_check(&x->cfg);
}

static void tweak(moderef_cfg_t *c, uint64_t seed)
{
    if (seed == 3) {
        c->int_max = 2.0; /* exercise the anti-windup clamp */
    }
}

static void run_variant(int scheme, double abs_tol, double rel_tol)
{
    ctx_t x;
    mvr_run_variant(scheme, 17U, tweak, config, step, reset, &x, abs_tol, rel_tol);
}

static void test_s16_vs_reference(void **state)
{
    (void)state;
    run_variant(16, 2e-3, 2e-5);
}
static void test_s17_vs_reference(void **state)
{
    (void)state;
    run_variant(17, 5e-3, 1e-4);
}
static void test_s18_vs_reference(void **state)
{
    (void)state;
    run_variant(18, 5e-3, 1e-4);
}

static void test_config_check(void **state)
{
    (void)state;
    moderef_cfg_t c;
    mrr_default_cfg(&c, 16);
    mode_parallel_config_t f;
    mrc_parallel(&c, &f);
    assert_int_equal(mode_parallel_config_check(&f), 0);
    mode_parallel_config_t b = f;
    b.variant = 19;
    assert_int_equal(mode_parallel_config_check(&b), -20);
    b = f;
    b.kp_nm = 0;
    assert_int_equal(mode_parallel_config_check(&b), -21);
    b = f;
    b.int_max = 0;
    assert_int_equal(mode_parallel_config_check(&b), -23);
    b = f;
    b.kip = -1;
    assert_int_equal(mode_parallel_config_check(&b), -23);
    mrr_default_cfg(&c, 18);
    mrc_parallel(&c, &f);
    assert_int_equal(mode_parallel_config_check(&f), 0);
    b = f;
    b.kap = 0;
    assert_int_equal(mode_parallel_config_check(&b), -24);
    b = f;
    b.kpp[0] = 0;
    assert_int_equal(mode_parallel_config_check(&b), -22);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_s16_vs_reference),
        cmocka_unit_test(test_s17_vs_reference),
        cmocka_unit_test(test_s18_vs_reference),
        cmocka_unit_test(test_config_check),
    };
    return cmocka_run_group_tests_name("mode_parallel", tests, NULL, NULL);
}
