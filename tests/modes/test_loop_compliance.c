/*
 * test_loop_compliance.c — S8 active compliance in closed loop against the 2R arm + elastic
 * wall (armsim). Property (3.12): at rest on a frictionless wall,
 *   f_∞ = k k_P/(k + k_P) · nᵀ(p_d − p_o) · n   within 5 %,   tᵀ p_e,∞ = tᵀ p_d within 0.5 mm,
 * for k ∈ {5000, 10⁴, 15000} N/m and k_P ∈ {2000, 500} N/m; and the slope df_n/dp_d,n.
 */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>

#include <cmocka.h>

#include "loop_common.h"

/* run S8 with p_d = p_o + depth·n + 0.01·t for `secs`; return the final f_n and tangential error */
static void run(double k, double kp, double depth, double secs, double *fn, double *et,
                double *vmax_end)
{
    moderef_cfg_t c;
    mrr_default_cfg(&c, 8);
    c.kp[0][0] = c.kp[1][1] = kp;
    mode_compliance_config_t cfg;
    mrc_compliance(&c, &cfg);
    assert_int_equal(mode_compliance_config_check(&cfg), 0);
    mode_compliance_state_t st;
    mode_compliance_init(&cfg, &st);
    armsim_t sim;
    armsim_init(&sim, &c.m, LOOP_Q0);
    const loop_geom_t g = loop_geom(&c.m);
    armsim_set_wall(&sim, g.n, g.po, k, 0.0);
    double pd[2];
    for (int i = 0; i < 2; ++i) {
        pd[i] = g.po[i] + depth * g.n[i] + 0.01 * g.t[i];
    }
    const double z[2] = {0, 0};
    mode_in_t in = {0};
    armsim_set_pd(&in, pd, z, z);
    const int n = (int)(secs * 1000);
    *vmax_end = 0;
    for (int i = 0; i < n; ++i) {
        armsim_inputs(&sim, &in);
        q16_t tau[2];
        mode_compliance_step(&cfg, &st, &in, tau);
        const double td[2] = {fixconv_from_q16(tau[0]), fixconv_from_q16(tau[1])};
        armsim_tick(&sim, td);
        if (i > n - 200) {
            double p[2], v[2];
            armsim_pe(&sim, p, v);
            *vmax_end = fmax(*vmax_end, hypot(v[0], v[1]));
        }
    }
    double f[2], p[2], v[2];
    armsim_force(&sim, f);
    armsim_pe(&sim, p, v);
    *fn = dot2d(f, g.n);
    const double e[2] = {p[0] - pd[0], p[1] - pd[1]};
    *et = dot2d(e, g.t);
}

static void test_steady_force_closed_form(void **state)
{
    (void)state;
    const double ks[] = {5000, 1e4, 15000};
    const double kps[] = {2000, 500};
    for (int a = 0; a < 3; ++a) {
        for (int b = 0; b < 2; ++b) {
            const double depth = 0.012;
            double fn, et, vmax;
            run(ks[a], kps[b], depth, 4.0, &fn, &et, &vmax);
            const double expect = ks[a] * kps[b] / (ks[a] + kps[b]) * depth;
            printf("  k = %5.0f N/m, k_P = %4.0f N/m: f_n = %7.3f N, closed form %7.3f N "
                   "(%+.2f %%), t-error %+.3f mm, |v| %.1e m/s\n",
                   ks[a], kps[b], fn, expect, 100 * (fn - expect) / expect, 1e3 * et, vmax);
            assert_true(fabs(fn - expect) <= 0.05 * expect);
            assert_true(fabs(et) <= 5e-4);
            assert_true(vmax < 1e-3); /* at rest */
        }
    }
}

/* the slope df_n/dp_d,n equals the series stiffness k k_P/(k + k_P) */
static void test_slope(void **state)
{
    (void)state;
    const double k = 1e4, kp = 2000;
    double f1, f2, et, vmax;
    run(k, kp, 0.008, 4.0, &f1, &et, &vmax);
    run(k, kp, 0.016, 4.0, &f2, &et, &vmax);
    const double slope = (f2 - f1) / 0.008, expect = k * kp / (k + kp);
    printf("  slope df_n/dp_d,n = %.1f N/m, k k_P/(k + k_P) = %.1f N/m\n", slope, expect);
    assert_true(fabs(slope - expect) <= 0.05 * expect);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_steady_force_closed_form),
        cmocka_unit_test(test_slope),
    };
    return cmocka_run_group_tests_name("loop_compliance", tests, NULL, NULL);
}
