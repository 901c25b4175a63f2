/*
 * test_mode5_loop.c — model-level closed-loop checks of the Chapter 5 modes' claimed properties
 * (book-spec §6) against a double-precision planar 2R arm (dyn_ref: B q̈ + C q̇ + F q̇ = τ − Jᵀ f)
 * and a linear elastic frictionless wall f = k n nᵀ(p_e − p_o) (while nᵀ(p_e − p_o) > 0),
 * simulated inside the test: RK4 at 0.2 ms, the fixed-point controller sampled at 1 kHz with its
 * torque held (ZOH). The controller gets q (binary angle), f (Q16) and — S21/S23/S24 only — q̇.
 *
 *  - S21: force regulation n·f → f_d from free space and tangential regulation (4.18)–(4.19).
 *  - S23: with k_Pp² > (4/3) k_Ip k, n·f → f_d and the EE tracks a 5 cm tangential slide.
 *  - S24 vs S23 with a wrong payload (plant probe mass +50 %): S23 keeps a tracking error,
 *    S24's adaptation drives it down (last period vs first, and vs S23).
 *  - S25, S26: no q̇ at all (the sim passes garbage in in.qd): the observers' velocity
 *    estimates converge to the true ṗ_e, and n·f → f_d.
 * Not the MuJoCo plant: the HIL proof is a separate step (docs/modes5.md §6).
 */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <stdio.h>

#include <cmocka.h>

#include "modes5_ref_conv.h"

#define PI_D 3.14159265358979323846
#define MAXT 16000

/* ---- the plant: 2R arm + wall ------------------------------------------------------------- */
typedef struct {
    dynref_model_t m;
    double n[2], po[2], k;
    double q[2], qd[2];
} sim_t;

static void sim_force(const sim_t *s, const double q[2], double f[2])
{
    double p[2];
    dynref_fk(&s->m, q, p);
    const double d = s->n[0] * (p[0] - s->po[0]) + s->n[1] * (p[1] - s->po[1]);
    f[0] = f[1] = 0;
    if (d > 0) {
        f[0] = s->k * d * s->n[0];
        f[1] = s->k * d * s->n[1];
    }
}

static void sim_deriv(const sim_t *s, const double x[4], const double tau[2], double dx[4])
{
    const double q[2] = {x[0], x[1]}, qd[2] = {x[2], x[3]};
    double f[2], qdd[2];
    sim_force(s, q, f);
    dynref_forward(&s->m, q, qd, tau, f, qdd);
    dx[0] = qd[0];
    dx[1] = qd[1];
    dx[2] = qdd[0];
    dx[3] = qdd[1];
}

static void sim_tick(sim_t *s, const double tau[2])
{
    const double h = 2e-4;
    for (int n = 0; n < 5; ++n) {
        const double x[4] = {s->q[0], s->q[1], s->qd[0], s->qd[1]};
        double k1[4], k2[4], k3[4], k4[4], y[4];
        sim_deriv(s, x, tau, k1);
        for (int i = 0; i < 4; ++i) y[i] = x[i] + 0.5 * h * k1[i];
        sim_deriv(s, y, tau, k2);
        for (int i = 0; i < 4; ++i) y[i] = x[i] + 0.5 * h * k2[i];
        sim_deriv(s, y, tau, k3);
        for (int i = 0; i < 4; ++i) y[i] = x[i] + h * k3[i];
        sim_deriv(s, y, tau, k4);
        for (int i = 0; i < 4; ++i) y[i] = x[i] + h / 6.0 * (k1[i] + 2 * k2[i] + 2 * k3[i] + k4[i]);
        s->q[0] = y[0];
        s->q[1] = y[1];
        s->qd[0] = y[2];
        s->qd[1] = y[3];
    }
}

static void quintic(double t, double dur, double *s, double *sd, double *sdd)
{
    const double x = t / dur;
    if (x <= 0) {
        *s = *sd = *sdd = 0;
        return;
    }
    if (x >= 1) {
        *s = 1;
        *sd = *sdd = 0;
        return;
    }
    *s = x * x * x * (10 - 15 * x + 6 * x * x);
    *sd = 30 * x * x * (1 - 2 * x + x * x) / dur;
    *sdd = 60 * x * (1 - 3 * x + 2 * x * x) / (dur * dur);
}

/* ---- one closed-loop run ------------------------------------------------------------------ */
typedef struct {
    int scheme;
    double k;         /* wall stiffness [N/m] */
    double gap;       /* wall ahead of the start [m] */
    double slide;     /* tangential quintic slide of p_d [m], from t = 2 s, 2 s long */
    double osc_a;     /* tangential sinusoid of p_d [m] (S24 test), from t = 1 s */
    double osc_hz;
    double payload;   /* extra probe mass in the plant [kg] (the controller's model is nominal) */
    double kip;       /* 0: default */
    double secs;
    double fd_ramp;   /* f_d ramp time [s] (0: 0.5 s) */
    double enc;       /* joint encoder counts per turn (0: exact q); the paper's 2000 × 4 × 100 */
} scen_t;

typedef struct {
    double fn[MAXT], et[MAXT], vt[MAXT], vest_err[MAXT], vabs[MAXT];
    int n;
    double pi_last[MODE5_NPI];
} trace_t;

static const double Q0[2] = {0.3, 1.6};
static const double NDEG = 30.0;

/* measurement options of run() (test-only state): q̇ from the encoder angle by the firmware's
 * velocity estimator (backward difference + vel.h's biquad at VF_HZ, ζ = 1) instead of exact, and
 * S24's adapt_match option (the same biquad on ϱ) */
static bool g_qd_filtered, g_adapt_match;
#define VF_HZ 200

static void run(const scen_t *sc, trace_t *tr)
{
    modes5ref_cfg_t c;
    m5c_default_cfg(&c, sc->scheme);
    if (sc->kip > 0) {
        c.kip = sc->kip;
    }
    const bool reg = (sc->scheme == 21 || sc->scheme == 25);
    mode5_reg_config_t fr;
    mode5_pb_config_t fp;
    mode5_reg_state_t sr;
    mode5_pb_state_t sp;
    if (reg) {
        m5c_reg(&c, &fr);
        assert_int_equal(mode5_reg_config_check(&fr), 0);
    } else {
        m5c_pb(&c, &fp);
        fp.adapt_match = g_adapt_match;
        assert_true(lpf2_design(&fp.adapt_lp, VF_HZ << 16, 1 << 16, 1000U));
        assert_int_equal(mode5_pb_config_check(&fp), 0);
    }
    lpf2_config_t vlp;
    assert_true(lpf2_design(&vlp, VF_HZ << 16, 1 << 16, 1000U));
    lpf2_state_t vst[2];
    lpf2_reset(&vst[0], 0);
    lpf2_reset(&vst[1], 0);
    double qprev[2] = {Q0[0], Q0[1]};
    sim_t s;
    memset(&s, 0, sizeof(s));
    s.m = c.m;
    const double me = sc->payload; /* a point mass at the tip: πA += m l1², πB += m l2², πC += m l2 */
    s.m.pa += me * s.m.l1 * s.m.l1;
    s.m.pb += me * s.m.l2 * s.m.l2;
    s.m.pc += me * s.m.l2;
    s.q[0] = Q0[0];
    s.q[1] = Q0[1];
    const double a = NDEG * PI_D / 180.0;
    const double n[2] = {cos(a), sin(a)}, t[2] = {-sin(a), cos(a)};
    double p0[2];
    dynref_fk(&s.m, Q0, p0);
    s.n[0] = n[0];
    s.n[1] = n[1];
    s.po[0] = p0[0] + sc->gap * n[0];
    s.po[1] = p0[1] + sc->gap * n[1];
    s.k = sc->k;
    mode_in_t in;
    memset(&in, 0, sizeof(in));
    in.n[0] = fixconv_q30(n[0]);
    in.n[1] = fixconv_q30(n[1]);
    tr->n = (int)(sc->secs * 1000);
    assert_true(tr->n <= MAXT);
    const bool no_qd = (sc->scheme == 25 || sc->scheme == 26);
    for (int i = 0; i < tr->n; ++i) {
        const double tt = i * 1e-3;
        double fs, fsd, fsdd, u, ud, udd;
        quintic(tt - 0.1, sc->fd_ramp > 0 ? sc->fd_ramp : 0.5, &fs, &fsd, &fsdd);
        quintic(tt - 2.0, 2.0, &u, &ud, &udd);
        double o = 0, od = 0, odd = 0;
        if (sc->osc_a > 0 && tt > 1.0) {
            const double w = 2 * PI_D * sc->osc_hz, ph = w * (tt - 1.0);
            /* 1 − cos start: zero velocity at t = 1 s */
            o = sc->osc_a * (1 - cos(ph));
            od = sc->osc_a * w * sin(ph);
            odd = sc->osc_a * w * w * cos(ph);
        }
        double pd[2], vd[2], ad[2], f[2];
        for (int j = 0; j < 2; ++j) {
            pd[j] = p0[j] + (sc->slide * u + o) * t[j];
            vd[j] = (sc->slide * ud + od) * t[j];
            ad[j] = (sc->slide * udd + odd) * t[j];
            in.pd[j] = fixconv_q24(pd[j]);
            in.pd_d[j] = fixconv_q24(vd[j]);
            in.pd_dd[j] = fixconv_q16(ad[j]);
            in.fd[j] = fixconv_q16(20.0 * fs * n[j]);
        }
        sim_force(&s, s.q, f);
        for (int j = 0; j < 2; ++j) {
            const double qm =
                sc->enc > 0 ? round(s.q[j] * sc->enc / (2 * PI_D)) * (2 * PI_D) / sc->enc : s.q[j];
            in.q[j] = fixconv_bang(qm);
            in.f[j] = fixconv_q16(f[j]);
            /* output-feedback modes get no velocity: garbage, which they must never read */
            in.qd[j] = no_qd ? (q16_t)(0x55555555 ^ (i * 7919)) : fixconv_q16(s.qd[j]);
            if (g_qd_filtered && !no_qd) {
                const double raw = (qm - qprev[j]) * 1000.0;
                qprev[j] = qm;
                in.qd[j] = fix_shift_sat(lpf2_step(&vlp, &vst[j], fixconv_q24(raw)), -8);
            }
        }
        q16_t tau[2];
        double vest[2] = {0, 0};
        if (reg) {
            if (i == 0) {
                mode5_reg_reset(&fr, &sr, &in);
            }
            mode5_reg_step(&fr, &sr, &in, tau);
            vest[0] = fixconv_from_q24(sr.t5.theta[0]);
            vest[1] = fixconv_from_q24(sr.t5.theta[1]);
        } else {
            if (i == 0) {
                mode5_pb_reset(&fp, &sp, &in);
            }
            mode5_pb_step(&fp, &sp, &in, tau);
            vest[0] = fixconv_from_q24(sp.t5.nu[0]);
            vest[1] = fixconv_from_q24(sp.t5.nu[1]);
        }
        /* the state the controller saw this tick, before the plant moves */
        double p[2], jj[2][2];
        dynref_fk(&s.m, s.q, p);
        dynref_jac(&s.m, s.q, jj);
        const double v[2] = {jj[0][0] * s.qd[0] + jj[0][1] * s.qd[1],
                             jj[1][0] * s.qd[0] + jj[1][1] * s.qd[1]};
        tr->fn[i] = f[0] * n[0] + f[1] * n[1];
        tr->et[i] = (p[0] - pd[0]) * t[0] + (p[1] - pd[1]) * t[1];
        tr->vt[i] = v[0] * t[0] + v[1] * t[1];
        tr->vest_err[i] = hypot(vest[0] - v[0], vest[1] - v[1]);
        tr->vabs[i] = hypot(v[0], v[1]);
        const double td[2] = {fixconv_from_q16(tau[0]), fixconv_from_q16(tau[1])};
        sim_tick(&s, td);
    }
    if (!reg) {
        for (int j = 0; j < MODE5_NPI; ++j) {
            tr->pi_last[j] = fixconv_from_q24(sp.t5.pi[j]);
        }
    }
}

static trace_t tr_a, tr_b, tr_c;

static double max_dev(const double *x, int from, int to, double ref)
{
    double m = 0;
    for (int i = from; i < to; ++i) {
        m = fmax(m, fabs(x[i] - ref));
    }
    return m;
}

static double rms(const double *x, int from, int to)
{
    double s = 0;
    for (int i = from; i < to; ++i) {
        s += x[i] * x[i];
    }
    return sqrt(s / (to - from));
}

static void test_s21_regulation(void **state)
{
    (void)state;
    const double ks[] = {5000, 1e4, 15000};
    for (int a = 0; a < 3; ++a) {
        const scen_t sc = {21, ks[a], 0.005, 0, 0, 0, 0, 0, 4.0, 0, 0};
        run(&sc, &tr_a);
        const int n = tr_a.n;
        const double fdev = max_dev(tr_a.fn, n - 500, n, 20.0);
        const double et = max_dev(tr_a.et, n - 500, n, 0.0);
        printf("  S21 k = %5.0f: last 0.5 s max |n·f − f_d| = %.4f N, max |t·(p_e − p_d)| = %.4f "
               "mm\n",
               ks[a], fdev, 1e3 * et);
        assert_true(fdev <= 0.2);
        assert_true(et <= 1e-4);
    }
}

static void test_s23_force_and_tracking(void **state)
{
    (void)state;
    const double ks[] = {5000, 1e4, 15000};
    for (int a = 0; a < 3; ++a) {
        const double k = ks[a], kpp = 40.0, kip = 0.06;
        assert_true(kpp * kpp > 4.0 / 3.0 * kip * k); /* (5.70) holds for this run */
        const scen_t sc = {23, k, 0.005, 0.05, 0, 0, 0, 0, 6.0, 0, 0};
        run(&sc, &tr_a);
        const int n = tr_a.n;
        const double et_slide = max_dev(tr_a.et, 2000, 4000, 0.0);
        const double et_after = max_dev(tr_a.et, 5000, n, 0.0);
        const double fdev = max_dev(tr_a.fn, n - 500, n, 20.0);
        const double fdev_slide = max_dev(tr_a.fn, 2000, 4000, 20.0);
        printf("  S23 k = %5.0f (k_Pp² = %.0f > 4/3 k_Ip k = %.0f): 5 cm slide max |e_t| %.4f mm "
               "(slide) %.4f mm (after); max |n·f − f_d| %.3f N (slide) %.4f N (end)\n",
               k, kpp * kpp, 4.0 / 3.0 * kip * k, 1e3 * et_slide, 1e3 * et_after, fdev_slide,
               fdev);
        assert_true(et_slide <= 2e-4);
        assert_true(et_after <= 2e-5);
        assert_true(fdev <= 0.2);
    }
}

/* the condition is only sufficient: beyond it the loop stays stable but the force response
 * becomes oscillatory (ζ = k_Pp / (2 √(k_Ip k)) < 0.577); logged, with the overshoot compared */
static void test_s23_beyond_condition(void **state)
{
    (void)state;
    const scen_t in_c = {23, 1e4, 0.0, 0, 0, 0, 0, 0.06, 3.0, 0.01, 0};
    const scen_t out_c = {23, 1e4, 0.0, 0, 0, 0, 0, 0.5, 3.0, 0.01, 0};
    run(&in_c, &tr_a);
    run(&out_c, &tr_b);
    const double ov_a = max_dev(tr_a.fn, 0, tr_a.n, 0.0) - 20.0;
    const double ov_b = max_dev(tr_b.fn, 0, tr_b.n, 0.0) - 20.0;
    printf("  S23 k = 10⁴: k_Ip = 0.06 (4/3 k_Ip k = 800 < 1600) overshoot %.2f N; k_Ip = 0.5 "
           "(6667 > 1600) overshoot %.2f N, end error %.4f N\n",
           ov_a, ov_b, fabs(tr_b.fn[tr_b.n - 1] - 20.0));
    assert_true(ov_b > ov_a + 1.0);
    assert_true(fabs(tr_b.fn[tr_b.n - 1] - 20.0) < 0.2);
}

static void test_s24_adapts_wrong_payload(void **state)
{
    (void)state;
    /* plant probe 0.45 kg + 50 % = +0.225 kg; the controllers' model is the nominal arm */
    const double me = 0.225, amp = 0.02, hz = 1.0;
    const scen_t exact = {23, 1e4, 0.0, 0, amp, hz, 0.0, 0, 11.0, 0, 0};
    const scen_t wrong23 = {23, 1e4, 0.0, 0, amp, hz, me, 0, 11.0, 0, 0};
    const scen_t wrong24 = {24, 1e4, 0.0, 0, amp, hz, me, 0, 11.0, 0, 0};
    run(&exact, &tr_a);
    run(&wrong23, &tr_b);
    run(&wrong24, &tr_c);
    const int p1a = 1000, p1b = 3000, pla = 9000, plb = 11000; /* first / last 2 periods */
    const double e_exact = rms(tr_a.et, pla, plb);
    const double e23 = rms(tr_b.et, pla, plb);
    const double e24_first = rms(tr_c.et, p1a, p1b);
    const double e24_last = rms(tr_c.et, pla, plb);
    const double f23 = max_dev(tr_b.fn, pla, plb, 20.0);
    const double f24 = max_dev(tr_c.fn, pla, plb, 20.0);
    printf("  S24 vs S23, plant probe +50 %% (+%.3f kg), 2 cm / 1 Hz tangential oscillation in "
           "contact: RMS e_t over the last 2 s: S23 exact %.4f mm, S23 wrong %.4f mm, S24 wrong "
           "%.4f mm (first 2 s %.4f mm); max |n·f − f_d| S23 %.3f N, S24 %.3f N\n",
           me, 1e3 * e_exact, 1e3 * e23, 1e3 * e24_last, 1e3 * e24_first, f23, f24);
    printf("  S24 π̂ at the end: πA %.4f πB %.4f πC %.4f πD %.4f πE %.4f πF1 %.3f πF2 %.3f (plant "
           "πA %.4f πB %.4f πC %.4f)\n",
           tr_c.pi_last[0], tr_c.pi_last[1], tr_c.pi_last[2], tr_c.pi_last[3], tr_c.pi_last[4],
           tr_c.pi_last[5], tr_c.pi_last[6], mrr_model().pa + me * 0.33 * 0.33,
           mrr_model().pb + me * 0.33 * 0.33, mrr_model().pc + me * 0.33);
    assert_true(e23 > 2.0 * e_exact);  /* the wrong payload matters for S23 */
    assert_true(e24_last < 0.5 * e23); /* S24 recovers */
    assert_true(e24_last < 0.5 * e24_first);
    assert_true(e24_last < 2.0 * e_exact); /* book-spec S24 test: within 2× the exact model */
    assert_true(f24 <= 1.0);
}

/* The HIL finding at model level (docs/modes5.md §7): with q̇ from the firmware's velocity
 * estimator (backward difference + 200 Hz biquad: ≈ 2 ms of lag), the book's error ϱ − q̇ carries
 * ≈ τ q̈, which Yᵀ correlates with the inertia columns: π̂ drifts and the tracking error grows
 * back. adapt_match (ϱ through the same path) removes the bias. Same task as above, 16 s. */
static double mean_abs_dpi(const trace_t *a, const trace_t *b)
{
    double d = 0;
    for (int j = 0; j < 5; ++j) {
        d += fabs(a->pi_last[j] - b->pi_last[j]);
    }
    return d;
}

static void test_s24_filtered_qd_drift(void **state)
{
    (void)state;
    const double me = 0.225, amp = 0.02, hz = 1.0;
    g_qd_filtered = true;
    const scen_t wrong23 = {23, 1e4, 0.0, 0, amp, hz, me, 0, 16.0, 0, 0};
    const scen_t wrong24 = {24, 1e4, 0.0, 0, amp, hz, me, 0, 16.0, 0, 0};
    run(&wrong23, &tr_a);
    g_adapt_match = false;
    run(&wrong24, &tr_b);
    trace_t *book = &tr_b;
    g_adapt_match = true;
    run(&wrong24, &tr_c);
    trace_t *match = &tr_c;
    g_adapt_match = false;
    g_qd_filtered = false;
    const double e23 = rms(tr_a.et, 14000, 16000);
    const double eb_mid = rms(book->et, 5000, 7000), eb_last = rms(book->et, 14000, 16000);
    const double em_mid = rms(match->et, 5000, 7000), em_last = rms(match->et, 14000, 16000);
    const double fm = max_dev(match->fn, 14000, 16000, 20.0);
    printf("  S24 with q̇ from the 200 Hz velocity filter, probe +50 %%: RMS e_t 5–7 s / 14–16 s: "
           "book (5.80) %.4f / %.4f mm, adapt_match %.4f / %.4f mm; S23 wrong %.4f mm; max "
           "|n·f − f_d| (match) %.3f N\n",
           1e3 * eb_mid, 1e3 * eb_last, 1e3 * em_mid, 1e3 * em_last, 1e3 * e23, fm);
    printf("  π̂ at 16 s: book πA %.4f πB %.4f πC %.4f πD %.4f πE %.4f; match πA %.4f πB %.4f πC "
           "%.4f πD %.4f πE %.4f (Σ|diff| %.4f)\n",
           book->pi_last[0], book->pi_last[1], book->pi_last[2], book->pi_last[3],
           book->pi_last[4], match->pi_last[0], match->pi_last[1], match->pi_last[2],
           match->pi_last[3], match->pi_last[4], mean_abs_dpi(book, match));
    assert_true(em_last < 0.5 * e23);     /* with the option S24 beats S23 by a clear margin */
    assert_true(em_last < 0.25 * eb_last); /* and the book's error under the lag does not */
    assert_true(em_last < 0.5 * em_mid);   /* it converges */
    assert_true(fm <= 1.0);
}

static void check_observer(int scheme)
{
    /* S25 needs 16 s (slow integral action, docs/modes5.md §4): two stiffnesses only */
    const double ks[] = {5000, 15000, 1e4};
    for (int a = 0; a < (scheme == 25 ? 2 : 3); ++a) {
        const scen_t sc = {scheme, ks[a], 0.005, 0.05, 0, 0, 0, 0, scheme == 25 ? 16.0 : 6.0, 0, 0};
        run(&sc, &tr_a);
        const int n = tr_a.n;
        /* velocity estimate during the slide, relative to the true speed, and at rest */
        const double ev_slide = rms(tr_a.vest_err, 2000, 4000) / rms(tr_a.vabs, 2000, 4000);
        const double ev_end = max_dev(tr_a.vest_err, n - 500, n, 0.0);
        const double fdev = max_dev(tr_a.fn, n - 500, n, 20.0);
        const double et = max_dev(tr_a.et, n - 500, n, 0.0);
        printf("  S%d k = %5.0f, no q̇: RMS |v̂ − ṗ_e| / RMS |ṗ_e| during the slide %.4f, max |v̂ − "
               "ṗ_e| last 0.5 s %.2e m/s; max |n·f − f_d| last 0.5 s %.4f N, |e_t| %.4f mm\n",
               scheme, ks[a], ev_slide, ev_end, fdev, 1e3 * et);
        assert_true(ev_slide <= 0.05);
        assert_true(ev_end <= 1e-4);
        assert_true(fdev <= 0.2);
        assert_true(et <= 1e-4);
        if (scheme == 26) {
            /* the observer does not compromise S23's tracking (book Ch.5 §3.3): same task, S23
             * with the exact q̇ */
            const scen_t s23 = {23, ks[a], 0.005, 0.05, 0, 0, 0, 0, 6.0, 0, 0};
            run(&s23, &tr_b);
            const double r26 = rms(tr_a.et, 2000, 4000), r23 = rms(tr_b.et, 2000, 4000);
            printf("    slide RMS e_t: S26 %.4f µm, S23 (exact q̇) %.4f µm\n", 1e6 * r26, 1e6 * r23);
            /* the observer transient costs ≈ 1 µm RMS on a 5 cm slide: allowed 2 µm over 1.5× S23 */
            assert_true(r26 <= 1.5 * r23 + 2e-6);
        }
    }
}

/* with the paper's encoders (2000 ppr × 4 × 100 = 800000 counts/turn at the joint) the
 * observers see quantized positions: the force must still be regulated (1 %), the estimate noise
 * is reported and bounded */
static void check_quantized(int scheme)
{
    const scen_t sc = {scheme, 1e4, 0.005, 0.05, 0, 0, 0, 0, scheme == 25 ? 16.0 : 6.0, 0, 800000};
    run(&sc, &tr_a);
    const int n = tr_a.n;
    const double ev_slide = rms(tr_a.vest_err, 2000, 4000) / rms(tr_a.vabs, 2000, 4000);
    const double ev_end = rms(tr_a.vest_err, n - 500, n);
    const double fdev = max_dev(tr_a.fn, n - 500, n, 20.0);
    for (int i = n - 500; i < n; ++i) {
        tr_b.fn[i] = tr_a.fn[i] - 20.0;
    }
    const double frms = rms(tr_b.fn, n - 500, n);
    printf("  S%d k = 10⁴, encoder-quantized q (800000 counts/turn), no q̇: RMS |v̂ − ṗ_e| / RMS "
           "|ṗ_e| during the slide %.3f, RMS |v̂ − ṗ_e| at rest %.2e m/s; max |n·f − f_d| last 0.5 s "
           "%.3f N (RMS %.3f N)\n",
           scheme, ev_slide, ev_end, fdev, frms);
    assert_true(fdev <= 0.2);
    assert_true(ev_slide <= 0.05);
}

static void test_s25_observer(void **state)
{
    (void)state;
    check_observer(25);
}

static void test_s26_observer(void **state)
{
    (void)state;
    check_observer(26);
}

static void test_s25_quantized(void **state)
{
    (void)state;
    check_quantized(25);
}

static void test_s26_quantized(void **state)
{
    (void)state;
    check_quantized(26);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_s21_regulation),
        cmocka_unit_test(test_s23_force_and_tracking),
        cmocka_unit_test(test_s23_beyond_condition),
        cmocka_unit_test(test_s24_adapts_wrong_payload),
        cmocka_unit_test(test_s24_filtered_qd_drift),
        cmocka_unit_test(test_s25_observer),
        cmocka_unit_test(test_s26_observer),
        cmocka_unit_test(test_s25_quantized),
        cmocka_unit_test(test_s26_quantized),
    };
    return cmocka_run_group_tests_name("mode5_loop", tests, NULL, NULL);
}
