/*
 * test_loop_impedance.c — S1 / S10 / S11 in closed loop against the 2R arm (armsim).
 *  1. Free motion under model mismatch (the plant carries +2 kg at the tip, the controller
 *     does not know): S11's tracking error must be far below S10's with the same impedance
 *     (book Figs. 3.5 vs 3.6: < 1/5), below 1 mm, as good as S1's (the inner loop alone), and
 *     within 30 % of S11's own error with the exact model (the 1 ms ZOH floor).
 *  2. Frictionless wall, k ∈ {5000, 10⁴, 15000}: f_∞ = k k_p/(k + k_p) nᵀ(p_d − p_o) within
 *     2 %, and the inner loop tracks the compliant frame: |p_c − p_e| → < 0.1 mm.
 *  3. Shifting the wall by Δp_o,n changes f_∞ by −k_eq Δp_o,n (k_eq = k k_p/(k + k_p)), 5 %.
 */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>

#include <cmocka.h>

#include "loop_common.h"

typedef struct {
    double rms, max; /* tracking error |p_d − p_e| during and after the motion [m] */
    double fn;       /* final normal force [N] */
    double pce;      /* final |p_c − p_e| [m] */
} result_t;

static result_t run(int scheme, double tip_mass, bool wall, double k, double wall_shift,
                    double depth)
{
    moderef_cfg_t c;
    mrr_default_cfg(&c, scheme);
    mode_impedance_config_t cfg;
    mrc_impedance(&c, &cfg);
    assert_int_equal(mode_impedance_config_check(&cfg), 0);
    dynref_model_t plant = c.m; /* unmodelled tip mass m: πA += m l1², πB += m l2², πC += m l2 */
    plant.pa += tip_mass * plant.l1 * plant.l1;
    plant.pb += tip_mass * plant.l2 * plant.l2;
    plant.pc += tip_mass * plant.l2;
    armsim_t sim;
    armsim_init(&sim, &plant, LOOP_Q0);
    loop_geom_t g = loop_geom(&c.m);
    double goal[2];
    if (wall) {
        double po[2];
        for (int i = 0; i < 2; ++i) {
            po[i] = g.po[i] + wall_shift * g.n[i];
            goal[i] = g.po[i] + depth * g.n[i];
        }
        armsim_set_wall(&sim, g.n, po, k, 0.0);
    } else {
        goal[0] = g.p0[0] + 0.10;
        goal[1] = g.p0[1] - 0.06;
    }
    mode_impedance_state_t st;
    const q24_t z24[2] = {0, 0}; /* p_c(0) = p_d(0) = p_e(0) */
    mode_impedance_reset(&cfg, &st, z24, z24);
    mode_in_t in = {0};
    result_t r = {0};
    double sum = 0;
    int n = 0;
    const double dur = 1.0, total = wall ? 3.0 : 1.5;
    for (int i = 0; i < (int)(total * 1000); ++i) {
        const double t = i * 1e-3;
        double s, sd, sdd, pd[2], vd[2], ad[2];
        armsim_quintic(t, dur, &s, &sd, &sdd);
        for (int j = 0; j < 2; ++j) {
            pd[j] = g.p0[j] + s * (goal[j] - g.p0[j]);
            vd[j] = sd * (goal[j] - g.p0[j]);
            ad[j] = sdd * (goal[j] - g.p0[j]);
        }
        armsim_set_pd(&in, pd, vd, ad);
        armsim_inputs(&sim, &in);
        q16_t tau[2];
        mode_impedance_step(&cfg, &st, &in, tau);
        const double td[2] = {fixconv_from_q16(tau[0]), fixconv_from_q16(tau[1])};
        armsim_tick(&sim, td);
        double p[2], v[2];
        armsim_pe(&sim, p, v);
        const double e = hypot(pd[0] - p[0], pd[1] - p[1]);
        sum += e * e;
        n++;
        r.max = fmax(r.max, e);
    }
    r.rms = sqrt(sum / n);
    double f[2], p[2], v[2];
    armsim_force(&sim, f);
    armsim_pe(&sim, p, v);
    r.fn = dot2d(f, g.n);
    r.pce = hypot(fixconv_from_q24(st.tm.pc[0]) - p[0], fixconv_from_q24(st.tm.pc[1]) - p[1]);
    return r;
}

static void test_free_motion_mismatch(void **state)
{
    (void)state;
    const result_t s1 = run(1, 2.0, false, 0, 0, 0);
    const result_t s10 = run(10, 2.0, false, 0, 0, 0);
    const result_t s11 = run(11, 2.0, false, 0, 0, 0);
    const result_t s11x = run(11, 0.0, false, 0, 0, 0);
    printf("  free motion, +2 kg unmodelled at the tip (0.117 m in 1 s): RMS / max error\n"
           "    S1  %.3f / %.3f mm\n    S10 %.3f / %.3f mm\n    S11 %.3f / %.3f mm\n"
           "    S11 exact model %.4f / %.4f mm\n",
           1e3 * s1.rms, 1e3 * s1.max, 1e3 * s10.rms, 1e3 * s10.max, 1e3 * s11.rms, 1e3 * s11.max,
           1e3 * s11x.rms, 1e3 * s11x.max);
    assert_true(s11.rms < s10.rms / 5.0); /* the inner loop rejects the disturbance */
    assert_true(s11.max < 1e-3);          /* accurate: below 1 mm throughout */
    assert_true(s11.rms < 1.5 * s1.rms);  /* as good as the motion controller alone */
    /* exact model: what remains is the 1 ms zero-order hold of the torque (≈ 0.2 mm on this
     * motion), and the mismatch adds less than 30 % to it */
    assert_true(s11x.max < 5e-4);
    assert_true(s11.rms < 1.3 * s11x.rms);
    assert_true(s10.max > 2e-3); /* and the mismatch is not trivial */
}

static void test_wall_steady_force(void **state)
{
    (void)state;
    const double ks[] = {5000, 1e4, 15000};
    const double kp = 500, depth = 0.04;
    for (int a = 0; a < 3; ++a) {
        const result_t r = run(11, 0.0, true, ks[a], 0, depth);
        const double expect = ks[a] * kp / (ks[a] + kp) * depth;
        printf("  S11 k = %5.0f: f_n = %.3f N, closed form %.3f N (%+.2f %%), |p_c − p_e| = "
               "%.2e m\n",
               ks[a], r.fn, expect, 100 * (r.fn - expect) / expect, r.pce);
        assert_true(fabs(r.fn - expect) <= 0.02 * expect);
        assert_true(r.pce < 1e-4);
    }
}

static void test_wall_shift(void **state)
{
    (void)state;
    const double k = 1e4, kp = 500, keq = k * kp / (k + kp), shift = 0.01, depth = 0.04;
    const result_t a = run(11, 0.0, true, k, 0, depth);
    const result_t b = run(11, 0.0, true, k, -shift, depth); /* wall 1 cm closer */
    printf("  wall moved %.0f mm towards the EE: Δf = %.3f N, k_eq·Δp_o = %.3f N\n", 1e3 * shift,
           b.fn - a.fn, keq * shift);
    assert_true(fabs((b.fn - a.fn) - keq * shift) <= 0.05 * keq * shift);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_free_motion_mismatch),
        cmocka_unit_test(test_wall_steady_force),
        cmocka_unit_test(test_wall_shift),
    };
    return cmocka_run_group_tests_name("loop_impedance", tests, NULL, NULL);
}
