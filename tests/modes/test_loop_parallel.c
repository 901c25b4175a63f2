/*
 * test_loop_parallel.c — S16 / S17 / S18 parallel force/position control in closed loop against
 * the 2R arm + frictionless elastic wall (armsim, k ∈ {5000, 10⁴, 15000} N/m). Properties:
 *  - S16 regulator: from free space, f_d = 20 N·n: n·f → f_d (1 %) and the tangential position
 *    error → 0 (< 0.2 mm) (4.18)–(4.19); with f_d tilted by 10° the EE drifts along the wall at
 *    k_Ip f_d,t / k_Pp (book §2.1), within 10 %;
 *  - S17, S18: while the normal force is regulated, p_d slides 5 cm along the wall (quintic,
 *    2 s): tangential error < 0.5 mm during the slide and < 0.05 mm after it, n·f → f_d (1 %);
 *  - S18: the force response to an f_d ramp does not depend on the position gains (two sets:
 *    (K_Pp, K_Dp) = (2500, 90) and (6400, 160): max difference < 2 % of f_d) and follows the
 *    second-order model (4.38) k_Ap/k f̈ + k_Vp/k ḟ + f = f_d within 5 % of f_d.
 */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>

#include <cmocka.h>

#include "loop_common.h"

#define MAXT 9000

typedef struct {
    int scheme;
    double k;
    double gap;      /* wall ahead of the start [m] */
    double fd_deg;   /* f_d tilt from n [deg] */
    double fd_ramp;  /* f_d ramp time [s] */
    double fd_t0;    /* f_d ramp start [s] */
    double pd_off_t; /* constant tangential offset of p_d [m] */
    double slide;    /* tangential slide of p_d [m] (from t = 2 s, 2 s long) */
    double kpp, kdp; /* inner-loop gains (0: defaults) */
    double secs;
    double mu;    /* wall friction coefficient */
    bool along_n; /* force action only along n */
} scen_t;

typedef struct {
    double fn[MAXT], pt[MAXT], et[MAXT]; /* n·f, t·p_e, t·(p_e − p_d) per tick */
    int n;
} trace_t;

static void run(const scen_t *sc, trace_t *tr)
{
    moderef_cfg_t c;
    mrr_default_cfg(&c, sc->scheme);
    if (sc->kpp > 0) {
        c.kpp[0] = c.kpp[1] = sc->kpp;
        c.kdp[0] = c.kdp[1] = sc->kdp;
    }
    c.along_n = sc->along_n;
    mode_parallel_config_t cfg;
    mrc_parallel(&c, &cfg);
    assert_int_equal(mode_parallel_config_check(&cfg), 0);
    mode_parallel_state_t st;
    mode_parallel_init(&cfg, &st);
    armsim_t sim;
    armsim_init(&sim, &c.m, LOOP_Q0);
    loop_geom_t g = loop_geom(&c.m);
    for (int i = 0; i < 2; ++i) {
        g.po[i] = g.p0[i] + sc->gap * g.n[i];
    }
    armsim_set_wall(&sim, g.n, g.po, sc->k, sc->mu);
    const double a = sc->fd_deg * 3.14159265358979323846 / 180.0;
    const double fdir[2] = {cos(a) * g.n[0] + sin(a) * g.t[0], cos(a) * g.n[1] + sin(a) * g.t[1]};
    mode_in_t in = {0};
    loop_set_n(&in, &g);
    tr->n = (int)(sc->secs * 1000);
    assert_true(tr->n <= MAXT);
    for (int i = 0; i < tr->n; ++i) {
        const double t = i * 1e-3;
        double s, sd, sdd, u, ud, udd;
        armsim_quintic(t - sc->fd_t0, sc->fd_ramp, &s, &sd, &sdd);
        const double f[2] = {20 * s * fdir[0], 20 * s * fdir[1]};
        const double fdd[2] = {20 * sd * fdir[0], 20 * sd * fdir[1]};
        const double fddd[2] = {20 * sdd * fdir[0], 20 * sdd * fdir[1]};
        armsim_set_fd(&in, f, fdd, fddd);
        armsim_quintic(t - 2.0, 2.0, &u, &ud, &udd);
        double pd[2], vd[2], ad[2];
        for (int j = 0; j < 2; ++j) {
            pd[j] = g.p0[j] + (sc->pd_off_t + sc->slide * u) * g.t[j];
            vd[j] = sc->slide * ud * g.t[j];
            ad[j] = sc->slide * udd * g.t[j];
        }
        armsim_set_pd(&in, pd, vd, ad);
        armsim_inputs(&sim, &in);
        q16_t tau[2];
        mode_parallel_step(&cfg, &st, &in, tau);
        const double td[2] = {fixconv_from_q16(tau[0]), fixconv_from_q16(tau[1])};
        armsim_tick(&sim, td);
        double fm[2], p[2], v[2];
        armsim_force(&sim, fm);
        armsim_pe(&sim, p, v);
        tr->fn[i] = dot2d(fm, g.n);
        tr->pt[i] = dot2d(p, g.t);
        const double e[2] = {p[0] - pd[0], p[1] - pd[1]};
        tr->et[i] = dot2d(e, g.t);
    }
}

static trace_t tr_a, tr_b;

static double max_abs_range(const double *x, int from, int to, double sub)
{
    double m = 0;
    for (int i = from; i < to; ++i) {
        m = fmax(m, fabs(x[i] - sub));
    }
    return m;
}

static void test_s16_regulation(void **state)
{
    (void)state;
    const double ks[] = {5000, 1e4, 15000};
    for (int a = 0; a < 3; ++a) {
        const scen_t sc = {16, ks[a], 0.005, 0, 0.5, 0, 0.02, 0, 0, 0, 5.0, 0, false};
        run(&sc, &tr_a);
        const int n = tr_a.n;
        const double fdev = max_abs_range(tr_a.fn, n - 500, n, 20.0);
        const double et = max_abs_range(tr_a.et, n - 500, n, 0.0);
        printf("  S16 k = %5.0f: last 0.5 s max |n·f − f_d| = %.4f N, max |t·(p_e − p_d)| = "
               "%.4f mm\n",
               ks[a], fdev, 1e3 * et);
        assert_true(fdev <= 0.2);
        assert_true(et <= 2e-4);
    }
}

static void test_s16_drift(void **state)
{
    (void)state;
    const scen_t sc = {16, 1e4, 0.005, 10.0, 0.5, 0, 0, 0, 0, 0, 6.0, 0, false};
    run(&sc, &tr_a);
    const double rate = (tr_a.pt[5999] - tr_a.pt[3999]) / 2.0;
    const double expect = 30.0 * 20.0 * sin(10.0 * 3.14159265358979323846 / 180.0) / 20000.0;
    printf("  S16 f_d tilted 10°: drift %.3f mm/s along the wall, k_Ip f_d,t/k_Pp = %.3f mm/s\n",
           1e3 * rate, 1e3 * expect);
    assert_true(fabs(rate - expect) <= 0.1 * expect);
}

static void check_slide(int scheme)
{
    const double ks[] = {5000, 1e4, 15000};
    for (int a = 0; a < 3; ++a) {
        const scen_t sc = {scheme, ks[a], 0.005, 0, 0.5, 0, 0, 0.05, 0, 0, 6.0, 0, false};
        run(&sc, &tr_a);
        const double et_slide = max_abs_range(tr_a.et, 2000, 4000, 0.0);
        const double et_after = max_abs_range(tr_a.et, 5000, 6000, 0.0);
        const double fdev_slide = max_abs_range(tr_a.fn, 2000, 4000, 20.0);
        const double fdev_end = max_abs_range(tr_a.fn, 5500, 6000, 20.0);
        printf("  S%d k = %5.0f, 5 cm slide: max |e_t| %.3f mm (slide) %.4f mm (after); max "
               "|n·f − f_d| %.3f N (slide) %.4f N (end)\n",
               scheme, ks[a], 1e3 * et_slide, 1e3 * et_after, fdev_slide, fdev_end);
        assert_true(et_slide <= 5e-4);
        assert_true(et_after <= 5e-5);
        assert_true(fdev_end <= 0.2);
    }
}

static void test_s17_slide(void **state)
{
    (void)state;
    check_slide(17);
}

static void test_s18_slide(void **state)
{
    (void)state;
    check_slide(18);
}

static void test_s18_force_dynamics(void **state)
{
    (void)state;
    const double k = 1e4, kap = 8.0, kvp = 480.0;
    /* in contact at zero force (wall at the start pose), f_d ramps 0 → 20 N in 0.1 s at 0.1 s */
    const scen_t a = {18, k, 0.0, 0, 0.1, 0.1, 0, 0, 2500, 90, 1.5, 0, false};
    const scen_t b = {18, k, 0.0, 0, 0.1, 0.1, 0, 0, 6400, 160, 1.5, 0, false};
    run(&a, &tr_a);
    run(&b, &tr_b);
    /* (4.38) integrated finely with the same f_d(t) */
    double f = 0, fd1 = 0, dmodel = 0, dgain = 0;
    const int sub = 100;
    for (int i = 0; i < tr_a.n; ++i) {
        for (int j = 0; j < sub; ++j) {
            const double t = (i + (double)j / sub) * 1e-3;
            double s, sd, sdd;
            armsim_quintic(t - 0.1, 0.1, &s, &sd, &sdd);
            const double acc = (k / kap) * (20 * s - f) - (kvp / kap) * fd1;
            fd1 += acc * 1e-3 / sub;
            f += fd1 * 1e-3 / sub;
        }
        dmodel = fmax(dmodel, fabs(tr_a.fn[i] - f));
        dgain = fmax(dgain, fabs(tr_a.fn[i] - tr_b.fn[i]));
    }
    printf("  S18 force step, k = %.0f (ωn = %.1f rad/s, ζ = %.2f): max |f − model (4.38)| = %.3f "
           "N, max |f(2500, 90) − f(6400, 160)| = %.3f N\n",
           k, sqrt(k / kap), kvp / (2 * sqrt(k * kap)), dmodel, dgain);
    assert_true(dmodel <= 0.05 * 20);
    assert_true(dgain <= 0.02 * 20);
    assert_true(fabs(tr_a.fn[tr_a.n - 1] - 20) < 0.2);
}

/* Friction (μ = 0.3) while sliding, S18: with the book's law the force loop acts on every
 * component, so the tangential friction force is "regulated" by moving p_c along the wall at
 * ṗ_c,t = −f_t/k_Vp: a tangential error of centimetres (the book's Y_b error, §2.4/§3.2). With
 * along_n the force action is normal only; the measured friction is cancelled by the Jᵀ f term
 * of the inverse dynamics and the tangential error stays at the frictionless level. */
static void test_s18_friction_along_n(void **state)
{
    (void)state;
    const scen_t book = {18, 1e4, 0.005, 0, 0.5, 0, 0, 0.05, 0, 0, 6.0, 0.3, false};
    const scen_t alongn = {18, 1e4, 0.005, 0, 0.5, 0, 0, 0.05, 0, 0, 6.0, 0.3, true};
    run(&book, &tr_a);
    run(&alongn, &tr_b);
    const double ea = max_abs_range(tr_a.et, 2000, 4000, 0.0);
    const double eb = max_abs_range(tr_b.et, 2000, 4000, 0.0);
    const double fa = max_abs_range(tr_a.fn, 5500, 6000, 20.0);
    const double fb = max_abs_range(tr_b.fn, 5500, 6000, 20.0);
    printf("  S18 μ = 0.3, 5 cm slide: max |e_t| book law %.2f mm, along_n %.3f mm; end "
           "|n·f − f_d| %.4f / %.4f N\n",
           1e3 * ea, 1e3 * eb, fa, fb);
    assert_true(ea > 5e-3);
    assert_true(eb < 5e-4);
    assert_true(fb <= 0.2);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_s16_regulation),     cmocka_unit_test(test_s16_drift),
        cmocka_unit_test(test_s17_slide),          cmocka_unit_test(test_s18_slide),
        cmocka_unit_test(test_s18_force_dynamics), cmocka_unit_test(test_s18_friction_along_n),
    };
    return cmocka_run_group_tests_name("loop_parallel", tests, NULL, NULL);
}
