/*
 * test_mode_stiffadapt.c — S20 (firmware/core/mode_stiffadapt.c, corrected (4.57)) against the
 * double-precision reference over seeded random input sequences, with and without adaptation,
 * and the configuration check. Bounds: |Δτ| ≤ 5e-3 N·m + 1e-4·|τ|; the estimate ε̂ within
 * 1e-4 relative of the reference's.
 * Closed-loop properties: tests/modes/test_loop_stiffadapt.c.
 */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>

#include <cmocka.h>

#include "modes_ref_cmp.h"

#define ABS_TOL 5e-3
#define REL_TOL 1e-4

typedef struct {
    mode_stiffadapt_config_t cfg;
    mode_stiffadapt_state_t st;
    const moderef_state_t *rs;
    double eps_err, eps_moved;
} ctx_t;

static uint32_t step(void *p, const mode_in_t *in, q16_t tau[2])
{
    ctx_t *c = p;
    /* ε̂ before this step, against the reference's (compared one step behind: both updated) */
    const double ef = fixconv_from_q(c->st.eps, 48);
    c->eps_err = fmax(c->eps_err, fabs(ef - c->rs->eps) / c->rs->eps);
    c->eps_moved = fmax(c->eps_moved, fabs(c->rs->eps - fixconv_from_q(c->cfg.eps0, 40)) /
                                          fixconv_from_q(c->cfg.eps0, 40));
    return mode_stiffadapt_step(&c->cfg, &c->st, in, tau);
}

static moderef_state_t *g_rs; /* the reference state of the current run (for step()) */

static void reset(void *p, const moderef_cfg_t *cq, moderef_state_t *rs, const moderef_in_t *in0)
{
    ctx_t *c = p;
    mode_stiffadapt_init(&c->cfg, &c->st);
    moderef_reset(cq, rs, in0->pd, in0->pd_d);
    c->rs = rs;
    g_rs = rs;
}

static void run(bool adapt, bool along_n, uint64_t seed0)
{
    mrc_stats_t s = {0};
    double eps_err = 0, eps_moved = 0;
    for (uint64_t seed = seed0; seed < seed0 + 6; ++seed) {
        moderef_cfg_t c;
        mrr_default_cfg(&c, 20);
        c.adapt = adapt;
        c.along_n = along_n;
        /* the random forces are not those of a wall, so the estimate would wander to its
         * bounds and drive the compliant frame (and α) beyond the Q15.16 range: keep it in
         * a realistic band (k from 3750 to 60000 N/m) with a smaller γ */
        c.gamma = 2e-5;
        c.eps_min = c.eps0 / 4;
        c.eps_max = c.eps0 * 4;
        mrc_quantize(&c);
        ctx_t x = {0};
        mrc_stiffadapt(&c, &x.cfg);
        assert_int_equal(mode_stiffadapt_config_check(&x.cfg), 0);
        mrc_run(&c, step, reset, &x, seed, 2000, ABS_TOL, REL_TOL, &s);
        eps_err = fmax(eps_err, x.eps_err);
        eps_moved = fmax(eps_moved, x.eps_moved);
    }
    mrc_print(adapt ? "S20 adaptive" : "S20 fixed ε̂", &s, ABS_TOL, REL_TOL);
    printf("  ε̂: max relative difference %.2e; ε̂ moved by up to %.1f %% from ε̂(0)\n", eps_err,
           100 * eps_moved);
    assert_true(s.max_tau > 1.0);
    assert_true(s.max_norm <= 1.0);
    assert_true(eps_err <= 1e-4);
    if (adapt) {
        assert_true(eps_moved > 0.01); /* the adaptation really ran */
    } else {
        assert_true(eps_moved == 0.0);
    }
}

static void test_adaptive_vs_reference(void **state)
{
    (void)state;
    run(true, false, 1);
    run(true, true, 100);
}
static void test_fixed_vs_reference(void **state)
{
    (void)state;
    run(false, false, 200);
}

static void test_config_check(void **state)
{
    (void)state;
    moderef_cfg_t c;
    mrr_default_cfg(&c, 20);
    mode_stiffadapt_config_t f;
    mrc_stiffadapt(&c, &f);
    assert_int_equal(mode_stiffadapt_config_check(&f), 0);
    mode_stiffadapt_config_t b = f;
    b.kap = 0;
    assert_int_equal(mode_stiffadapt_config_check(&b), -24);
    b = f;
    b.lambda = 0;
    assert_int_equal(mode_stiffadapt_config_check(&b), -25);
    b = f;
    b.eps0 = b.eps_max + 1;
    assert_int_equal(mode_stiffadapt_config_check(&b), -26);
    b = f;
    b.eps_min = 0;
    assert_int_equal(mode_stiffadapt_config_check(&b), -26);
}

int main(void)
{
    (void)g_rs;
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_adaptive_vs_reference),
        cmocka_unit_test(test_fixed_vs_reference),
        cmocka_unit_test(test_config_check),
    };
    return cmocka_run_group_tests_name("mode_stiffadapt", tests, NULL, NULL);
}
