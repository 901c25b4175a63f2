/*
 * test_mode_compliance.c — S8 active compliance (firmware/core/mode_compliance.c) against the
 * double-precision reference (tests/ref/modes_ref.cc) over seeded random input sequences, and
 * its configuration check. Bound: |Δτ| ≤ 1e-3 N·m + 1e-5·|τ|.
 * The closed-loop property (3.12) is tested in tests/modes/test_loop_compliance.c.
 */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>

#include <cmocka.h>

#include "modes_ref_cmp.h"

#define ABS_TOL 1e-3
#define REL_TOL 1e-5

typedef struct {
    mode_compliance_config_t cfg;
    mode_compliance_state_t st;
} ctx_t;

static uint32_t step(void *p, const mode_in_t *in, q16_t tau[2])
{
    ctx_t *c = p;
    return mode_compliance_step(&c->cfg, &c->st, in, tau);
}

static void reset(void *p, const moderef_cfg_t *cq, moderef_state_t *rs, const moderef_in_t *in0)
{
    ctx_t *c = p;
    mode_compliance_init(&c->cfg, &c->st);
    moderef_reset(cq, rs, in0->pd, in0->pd_d);
}

static void test_vs_reference(void **state)
{
    (void)state;
    mrc_stats_t s = {0};
    for (uint64_t seed = 1; seed <= 10; ++seed) {
        moderef_cfg_t c;
        mrr_default_cfg(&c, 8);
        if (seed > 5) { /* a non-diagonal stiffness (book §3, S12 geometry) */
            c.kp[0][0] = 3000;
            c.kp[1][1] = 800;
            c.kp[0][1] = c.kp[1][0] = 600;
        }
        mrc_quantize(&c);
        ctx_t x;
        mrc_compliance(&c, &x.cfg);
        assert_int_equal(mode_compliance_config_check(&x.cfg), 0);
        mrc_run(&c, step, reset, &x, seed, 2000, ABS_TOL, REL_TOL, &s);
    }
    mrc_print("S8", &s, ABS_TOL, REL_TOL);
    assert_true(s.max_tau > 1.0);
    assert_true(s.max_norm <= 1.0);
}

static void test_config_check(void **state)
{
    (void)state;
    moderef_cfg_t c;
    mrr_default_cfg(&c, 8);
    mode_compliance_config_t f;
    mrc_compliance(&c, &f);
    assert_int_equal(mode_compliance_config_check(&f), 0);
    mode_compliance_config_t b = f;
    b.kp[0][1] = 1; /* not symmetric */
    assert_int_equal(mode_compliance_config_check(&b), -20);
    b = f;
    b.kp[0][1] = b.kp[1][0] = b.kp[0][0]; /* det ≤ 0 */
    b.kp[1][1] = b.kp[0][0];
    assert_int_equal(mode_compliance_config_check(&b), -20);
    b = f;
    b.kd[1] = -1;
    assert_int_equal(mode_compliance_config_check(&b), -21);
    b = f;
    b.arm.dt_q32 = 0;
    assert_int_equal(mode_compliance_config_check(&b), -3);
    b = f;
    b.arm.dyn.l1 += 1;
    assert_int_equal(mode_compliance_config_check(&b), -2);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_vs_reference),
        cmocka_unit_test(test_config_check),
    };
    return cmocka_run_group_tests_name("mode_compliance", tests, NULL, NULL);
}
