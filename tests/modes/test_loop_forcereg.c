/*
 * test_loop_forcereg.c — S14 / S15 force regulation in closed loop against the 2R arm +
 * frictionless elastic wall (armsim), starting in free space 5 mm before the wall with
 * f_d = 20 N · n ramped in 0.5 s (quintic). Properties:
 *  - contact is made ("pushing in the air", descent K_Pp⁻¹ K_Ip Δf) and n·f → f_d within 1 %
 *    (integral action), for k ∈ {5000, 10⁴, 15000} N/m, with this arm's gains;
 *  - S15's Routh bound k_Ip < k_Dp (k_Pp/k + k_Fp): with the book's gains (k_Ip = 37.5, bound
 *    8571 N/m) the loop converges on 7500 N/m and does not on 10⁴ N/m (the book's box).
 */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>

#include <cmocka.h>

#include "loop_common.h"

typedef struct {
    double fn_end;     /* mean n·f over the last 0.5 s [N] */
    double fn_dev_end; /* max |n·f − f_d| over the last 0.5 s [N] */
    double t_contact;  /* first contact [s] (−1: none) */
    double ft_end;     /* |t·f| at the end [N] */
} result_t;

static result_t run(int scheme, double k, double kip, double secs)
{
    moderef_cfg_t c;
    mrr_default_cfg(&c, scheme);
    if (kip > 0) {
        c.kip = kip;
    }
    mode_forcereg_config_t cfg;
    mrc_forcereg(&c, &cfg);
    assert_int_equal(mode_forcereg_config_check(&cfg), 0);
    armsim_t sim;
    armsim_init(&sim, &c.m, LOOP_Q0);
    const loop_geom_t g = loop_geom(&c.m);
    armsim_set_wall(&sim, g.n, g.po, k, 0.0);
    mode_forcereg_state_t st;
    const q24_t pc0[2] = {fixconv_q24(g.p0[0]), fixconv_q24(g.p0[1])};
    mode_forcereg_reset(&cfg, &st, pc0);
    mode_in_t in = {0};
    loop_set_n(&in, &g);
    result_t r = {0, 0, -1, 0};
    const double fd = 20.0;
    const int n = (int)(secs * 1000);
    int cnt = 0;
    for (int i = 0; i < n; ++i) {
        double s, sd, sdd;
        armsim_quintic(i * 1e-3, 0.5, &s, &sd, &sdd);
        const double f[2] = {fd * s * g.n[0], fd * s * g.n[1]};
        const double z[2] = {0, 0};
        armsim_set_fd(&in, f, z, z);
        armsim_inputs(&sim, &in);
        q16_t tau[2];
        mode_forcereg_step(&cfg, &st, &in, tau);
        const double td[2] = {fixconv_from_q16(tau[0]), fixconv_from_q16(tau[1])};
        armsim_tick(&sim, td);
        double fm[2];
        armsim_force(&sim, fm);
        const double fnv = dot2d(fm, g.n);
        if (fnv > 0 && r.t_contact < 0) {
            r.t_contact = i * 1e-3;
        }
        if (i >= n - 500) {
            r.fn_end += fnv;
            r.fn_dev_end = fmax(r.fn_dev_end, fabs(fnv - fd));
            cnt++;
        }
        r.ft_end = fabs(dot2d(fm, g.t));
    }
    r.fn_end /= cnt;
    return r;
}

static void test_force_regulated(void **state)
{
    (void)state;
    const double ks[] = {5000, 1e4, 15000};
    for (int scheme = 14; scheme <= 15; ++scheme) {
        for (int a = 0; a < 3; ++a) {
            const result_t r = run(scheme, ks[a], 0, 4.0);
            printf("  S%d k = %5.0f: contact at %.3f s, n·f = %.4f N (last 0.5 s: max dev %.4f N), "
                   "|t·f| %.1e N\n",
                   scheme, ks[a], r.t_contact, r.fn_end, r.fn_dev_end, r.ft_end);
            assert_true(r.t_contact > 0);
            assert_true(fabs(r.fn_end - 20.0) <= 0.2);
            assert_true(r.fn_dev_end <= 0.2);
            assert_true(r.ft_end < 1e-6); /* frictionless wall: the force is normal */
        }
    }
}

static void test_s15_routh_bound(void **state)
{
    (void)state;
    /* book gains: K_Dp 90, K_Pp 2500, K_Fp 0.125, K_Ip 37.5 → stable iff k < 8571 N/m */
    const double bound = 90.0 * 2500.0 / (37.5 - 90.0 * 0.125);
    const result_t lo = run(15, 7500, 37.5, 8.0);
    const result_t hi = run(15, 10000, 37.5, 8.0);
    printf("  S15 book gains (Routh bound k < %.0f N/m): k = 7500: max dev %.3f N; k = 10^4 (the "
           "book's box): "
           "max dev %.3f N (last 0.5 s)\n",
           bound, lo.fn_dev_end, hi.fn_dev_end);
    assert_true(lo.fn_dev_end < 0.2);
    assert_true(hi.fn_dev_end > 5.0);
    /* and this arm's k_Ip = 15 is stable at 15000 N/m (test_force_regulated) */
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_force_regulated),
        cmocka_unit_test(test_s15_routh_bound),
    };
    return cmocka_run_group_tests_name("loop_forcereg", tests, NULL, NULL);
}
