/*
 * compare_modes.c — the book modes side by side on one task, model level (armsim: the 2R arm
 * with the plant's constants, a 10⁴ N/m wall 5 mm ahead, Coulomb friction μ given on the
 * command line). `make report-modes` runs it for μ = 0 and μ = 0.1 and prints Markdown tables.
 *
 * Task (book Ch.3–4 experiments, shortened): p_d moves into the wall along n at 10 mm/s with
 * f_d = 0; contact is detected at n·f > 1 N; then
 *  - force laws (S16–S20): f_d ramps 0 → 20 N·n in 0.5 s (quintic), p_d,n stops 5 mm inside;
 *  - S14, S15 (no trajectory, book §1.3): f_d ramps from t = 0, the EE "pushes in the air";
 *  - position laws (S8, S10, S11): p_d,n continues to the depth that gives 20 N at equilibrium,
 *    20/k_eq with k_eq = k k_P/(k + k_P) (the stiffness is known to them);
 * the slide (p_d 5 cm along the wall, quintic, 2 s; S14/S15 hold their pose) starts 1.5 s after
 * contact or 1 s after the approach ends, whichever is later, then 1 s hold.
 * Figures: peak n·f; steady |n·f − 20| (mean of the last 0.5 s before the slide); RMS of
 * n·f − 20 during the slide; max |t·(p_e − p_d)| during the slide; |n·f − 20| at the end.
 * Usage: compare_modes MU
 */
#include <stdio.h>
#include <stdlib.h>

#include "mode_any.h"

typedef struct {
    double peak, steady, rms_slide, et_slide, f_end;
    int contact_ms;
} row_t;

static row_t run(int scheme, double mu, bool along_n)
{
    const double k = 1e4;
    moderef_cfg_t c;
    mrr_default_cfg(&c, scheme);
    c.along_n = along_n;
    armsim_t sim;
    armsim_init(&sim, &c.m, LOOP_Q0);
    const loop_geom_t g = loop_geom(&c.m);
    armsim_set_wall(&sim, g.n, g.po, k, mu);
    const q24_t p0[2] = {fixconv_q24(g.p0[0]), fixconv_q24(g.p0[1])};
    static mode_any_t m;
    if (mode_any_init(&m, scheme, &c, p0) != 0) {
        fprintf(stderr, "compare_modes: default config of S%d refused\n", scheme);
        exit(1);
    }
    /* the position laws (S8, S10, S11) press to the depth that gives 20 N: k_eq in series */
    double keq = 0;
    if (scheme == 8) {
        keq = k * c.kp[0][0] / (k + c.kp[0][0]);
    } else if (scheme == 10 || scheme == 11) {
        keq = k * c.kpi[0][0] / (k + c.kpi[0][0]);
    }
    const bool position_law = keq > 0;
    const double depth_end = position_law ? LOOP_GAP + 20.0 / keq : LOOP_GAP + 0.005;
    mode_in_t in = {0};
    loop_set_n(&in, &g);
    row_t r = {0, 0, 0, 0, 0, -1};
    const bool hold = scheme == 14 || scheme == 15;
    double dn = 0; /* p_d along n from the start [m] */
    double sum = 0, ssum = 0;
    int nsum = 0, nss = 0;
    const double t_app_end = depth_end / 0.01;
    double t_slide = 1e9;
    for (int i = 0; i < 20000 && i * 1e-3 < t_slide + 3.0; ++i) {
        const double t = i * 1e-3;
        if (r.contact_ms >= 0 && t_slide > 1e8) {
            t_slide = fmax(r.contact_ms * 1e-3 + 1.5, t_app_end + 1.0);
        }
        /* approach at 10 mm/s until depth_end */
        double vn = 0;
        if (dn < depth_end) {
            vn = 0.01;
            dn = fmin(depth_end, dn + vn * 1e-3);
        }
        double fdm = 0, fdd = 0, fddd = 0, u = 0, ud = 0, udd = 0;
        if ((r.contact_ms >= 0 || hold) && !position_law) {
            const double tc = hold ? t : t - r.contact_ms * 1e-3;
            armsim_quintic(tc, 0.5, &fdm, &fdd, &fddd);
            fdm *= 20;
            fdd *= 20;
            fddd *= 20;
        }
        if (r.contact_ms >= 0 && !hold) {
            armsim_quintic(t - t_slide, 2.0, &u, &ud, &udd);
        }
        double pd[2], vd[2], ad[2], fv[2], fdv[2], fddv[2];
        for (int j = 0; j < 2; ++j) {
            pd[j] = g.p0[j] + dn * g.n[j] + 0.05 * u * g.t[j];
            vd[j] = vn * g.n[j] + 0.05 * ud * g.t[j];
            ad[j] = 0.05 * udd * g.t[j];
            fv[j] = fdm * g.n[j];
            fdv[j] = fdd * g.n[j];
            fddv[j] = fddd * g.n[j];
        }
        armsim_set_pd(&in, pd, vd, ad);
        armsim_set_fd(&in, fv, fdv, fddv);
        mode_any_tick(&m, &sim, &in);
        double fm[2], p[2], v[2];
        armsim_force(&sim, fm);
        armsim_pe(&sim, p, v);
        const double fn = dot2d(fm, g.n);
        r.peak = fmax(r.peak, fn);
        if (r.contact_ms < 0 && fn > 1.0) {
            r.contact_ms = i;
        }
        if (r.contact_ms < 0) {
            continue;
        }
        if (t >= t_slide - 0.5 && t < t_slide) {
            ssum += fn - 20;
            nss++;
        }
        if (t >= t_slide && t < t_slide + 2.0) {
            sum += (fn - 20) * (fn - 20);
            nsum++;
            const double e[2] = {p[0] - pd[0], p[1] - pd[1]};
            r.et_slide = fmax(r.et_slide, fabs(dot2d(e, g.t)));
        }
        r.f_end = fabs(fn - 20);
    }
    r.steady = nss ? fabs(ssum / nss) : NAN;
    r.rms_slide = nsum ? sqrt(sum / nsum) : NAN;
    return r;
}

int main(int argc, char **argv)
{
    if (argc != 2) {
        fprintf(stderr, "usage: compare_modes MU   (wall friction coefficient, e.g. 0.1)\n");
        return 2;
    }
    char *end = NULL;
    const double mu = strtod(argv[1], &end);
    if (end == argv[1] || *end != '\0' || !(mu >= 0 && mu <= 1)) {
        fprintf(stderr, "compare_modes: friction coefficient '%s': expected a number in [0, 1]\n",
                argv[1]);
        return 2;
    }
    printf("Wall k = 10⁴ N/m, μ = %g; approach 10 mm/s, 20 N, 5 cm slide in 2 s (model level, "
           "armsim)\n\n",
           mu);
    printf("| mode | contact [s] | peak n·f [N] | steady \\|Δf_n\\| [N] | RMS Δf_n sliding [N] | "
           "max \\|e_t\\| sliding [mm] | \\|Δf_n\\| end [N] |\n|---|---|---|---|---|---|---|\n");
    const int schemes[] = {8, 10, 11, 14, 15, 16, 17, 18, 20, 16, 18, 20};
    for (int k = 0; k < 12; ++k) {
        const bool an = k >= 9;
        const row_t r = run(schemes[k], mu, an);
        printf("| S%d%s | %.3f | %.2f | %.3f | %.3f | %.3f | %.3f |\n", schemes[k],
               an ? " along_n" : "", r.contact_ms * 1e-3, r.peak, r.steady, r.rms_slide,
               1e3 * r.et_slide, r.f_end);
    }
    return 0;
}
