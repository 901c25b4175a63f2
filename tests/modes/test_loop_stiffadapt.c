/*
 * test_loop_stiffadapt.c — S20 force tracking with contact-stiffness adaptation (corrected
 * (4.57), erratum 1) in closed loop against the 2R arm + frictionless elastic wall (armsim).
 * The controller is designed for 15000 N/m (book); the true wall is k ∈ {5000, 10⁴, 20000} N/m.
 * f_d: a 5 N preload (keeps contact, so the wall stays linear), then five 40 N "teeth" (quintic
 * rise 1 s, hold 0.5 s, quintic fall 1 s, 0.5 s lapse; book Ch.4 §3.2).
 * Property (4.64)–(4.65), λ = 20 < k_Vp/k_Ap = 30: with adaptation the force tracking error
 * over the last tooth falls below 5 % of the non-adaptive one (RMS), and below 0.1 N.
 * Also reported: 1/ε̂ at the end (the book does not claim ε̂ → 1/k).
 */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>

#include <cmocka.h>

#include "loop_common.h"

#define TEETH 5
#define T0 1.0
#define PERIOD 3.0

/* f_d(t) along n and its derivatives */
static void fd_profile(double t, double *f, double *fd, double *fdd)
{
    double s, sd, sdd;
    armsim_quintic(t, 0.5, &s, &sd, &sdd);
    *f = 5 * s;
    *fd = 5 * sd;
    *fdd = 5 * sdd;
    if (t < T0 || t >= T0 + TEETH * PERIOD) {
        return;
    }
    const double u = fmod(t - T0, PERIOD);
    if (u < 1.0) {
        armsim_quintic(u, 1.0, &s, &sd, &sdd);
    } else if (u < 1.5) {
        s = 1;
        sd = sdd = 0;
    } else if (u < 2.5) {
        armsim_quintic(u - 1.5, 1.0, &s, &sd, &sdd);
        s = 1 - s;
        sd = -sd;
        sdd = -sdd;
    } else {
        s = sd = sdd = 0;
    }
    *f += 40 * s;
    *fd += 40 * sd;
    *fdd += 40 * sdd;
}

typedef struct {
    double rms_last; /* RMS of n·(f_d − f) over the last tooth [N] */
    double peak_last;
    double k_hat; /* 1/ε̂ at the end [N/m] */
    bool contact; /* contact never lost */
} result_t;

static result_t run(double k, bool adapt)
{
    moderef_cfg_t c;
    mrr_default_cfg(&c, 20);
    c.adapt = adapt;
    mode_stiffadapt_config_t cfg;
    mrc_stiffadapt(&c, &cfg);
    assert_int_equal(mode_stiffadapt_config_check(&cfg), 0);
    mode_stiffadapt_state_t st;
    mode_stiffadapt_init(&cfg, &st);
    armsim_t sim;
    armsim_init(&sim, &c.m, LOOP_Q0);
    loop_geom_t g = loop_geom(&c.m);
    armsim_set_wall(&sim, g.n, g.p0, k, 0.0); /* touching at the start, zero force */
    mode_in_t in = {0};
    loop_set_n(&in, &g);
    const double z[2] = {0, 0};
    armsim_set_pd(&in, g.p0, z, z);
    result_t r = {0, 0, 0, true};
    const int n = (int)((T0 + TEETH * PERIOD) * 1000);
    const int last = (int)((T0 + (TEETH - 1) * PERIOD) * 1000);
    double sum = 0;
    for (int i = 0; i < n; ++i) {
        double f, fd, fdd;
        fd_profile(i * 1e-3, &f, &fd, &fdd);
        const double fv[2] = {f * g.n[0], f * g.n[1]};
        const double fdv[2] = {fd * g.n[0], fd * g.n[1]};
        const double fddv[2] = {fdd * g.n[0], fdd * g.n[1]};
        armsim_set_fd(&in, fv, fdv, fddv);
        armsim_inputs(&sim, &in);
        q16_t tau[2];
        mode_stiffadapt_step(&cfg, &st, &in, tau);
        const double td[2] = {fixconv_from_q16(tau[0]), fixconv_from_q16(tau[1])};
        armsim_tick(&sim, td);
        double fm[2];
        armsim_force(&sim, fm);
        double fref, a1, a2;
        fd_profile((i + 1) * 1e-3, &fref, &a1, &a2);
        const double e = fref - dot2d(fm, g.n);
        if (i > 600 && dot2d(fm, g.n) <= 0) {
            r.contact = false;
        }
        if (i >= last) {
            sum += e * e;
            r.peak_last = fmax(r.peak_last, fabs(e));
        }
    }
    r.rms_last = sqrt(sum / (n - last));
    r.k_hat = 1.0 / fixconv_from_q(st.eps, 48);
    return r;
}

static void test_adaptation_recovers_tracking(void **state)
{
    (void)state;
    const double ks[] = {5000, 1e4, 20000};
    for (int a = 0; a < 3; ++a) {
        const result_t fix = run(ks[a], false);
        const result_t ad = run(ks[a], true);
        printf("  k = %5.0f N/m (design 15000): last tooth RMS Δf_n fixed ε̂ %.3f N (peak %.3f), "
               "adaptive %.4f N (peak %.4f) = %.2f %%; 1/ε̂ → %.0f N/m\n",
               ks[a], fix.rms_last, fix.peak_last, ad.rms_last, ad.peak_last,
               100 * ad.rms_last / fix.rms_last, ad.k_hat);
        assert_true(fix.contact && ad.contact);
        assert_true(fix.rms_last > 0.2); /* the mismatch matters without adaptation */
        assert_true(ad.rms_last < 0.05 * fix.rms_last);
        assert_true(ad.rms_last < 0.1);
    }
}

/* with the design stiffness right, the fixed law already tracks (4.55) */
static void test_known_stiffness(void **state)
{
    (void)state;
    const result_t fix = run(15000, false);
    printf("  k = 15000 N/m = design: last tooth RMS Δf_n %.4f N (fixed ε̂)\n", fix.rms_last);
    assert_true(fix.rms_last < 0.1);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_adaptation_recovers_tracking),
        cmocka_unit_test(test_known_stiffness),
    };
    return cmocka_run_group_tests_name("loop_stiffadapt", tests, NULL, NULL);
}
