/* armsim.c — double-precision 2R arm + elastic wall for the closed-loop mode tests (armsim.h). */
#include "armsim.h"

#include <math.h>
#include <string.h>

#include "fixconv.h"

void armsim_init(armsim_t *s, const dynref_model_t *m, const double q0[2])
{
    memset(s, 0, sizeof(*s));
    s->m = *m;
    s->q[0] = q0[0];
    s->q[1] = q0[1];
    s->substeps = 10;
}

void armsim_set_wall(armsim_t *s, const double n[2], const double po[2], double k, double mu)
{
    s->wall = true;
    const double nn = hypot(n[0], n[1]);
    s->n[0] = n[0] / nn;
    s->n[1] = n[1] / nn;
    s->po[0] = po[0];
    s->po[1] = po[1];
    s->k = k;
    s->mu = mu;
}

static void force_at(const armsim_t *s, const double q[2], const double qd[2], double f[2])
{
    f[0] = f[1] = 0;
    if (!s->wall) {
        return;
    }
    double p[2], j[2][2];
    dynref_fk(&s->m, q, p);
    const double d = s->n[0] * (p[0] - s->po[0]) + s->n[1] * (p[1] - s->po[1]);
    if (d <= 0) {
        return;
    }
    const double fn = s->k * d;
    f[0] = fn * s->n[0];
    f[1] = fn * s->n[1];
    if (s->mu > 0) {
        dynref_jac(&s->m, q, j);
        const double v[2] = {j[0][0] * qd[0] + j[0][1] * qd[1], j[1][0] * qd[0] + j[1][1] * qd[1]};
        const double t[2] = {-s->n[1], s->n[0]};
        const double vt = t[0] * v[0] + t[1] * v[1];
        /* friction on the EE opposes its sliding; the EE pushes the wall along +vt */
        const double ft = s->mu * fn * tanh(vt / 1e-3);
        f[0] += ft * t[0];
        f[1] += ft * t[1];
    }
}

void armsim_force(const armsim_t *s, double f[2])
{
    force_at(s, s->q, s->qd, f);
}

void armsim_pe(const armsim_t *s, double p[2], double v[2])
{
    double j[2][2];
    dynref_fk(&s->m, s->q, p);
    dynref_jac(&s->m, s->q, j);
    v[0] = j[0][0] * s->qd[0] + j[0][1] * s->qd[1];
    v[1] = j[1][0] * s->qd[0] + j[1][1] * s->qd[1];
}

static void deriv(const armsim_t *s, const double x[4], const double tau[2], double dx[4])
{
    const double q[2] = {x[0], x[1]}, qd[2] = {x[2], x[3]};
    double f[2], qdd[2];
    force_at(s, q, qd, f);
    dynref_forward(&s->m, q, qd, tau, f, qdd);
    dx[0] = qd[0];
    dx[1] = qd[1];
    dx[2] = qdd[0];
    dx[3] = qdd[1];
}

void armsim_tick(armsim_t *s, const double tau[2])
{
    const double h = 1e-3 / s->substeps;
    for (int k = 0; k < s->substeps; ++k) {
        const double x[4] = {s->q[0], s->q[1], s->qd[0], s->qd[1]};
        double k1[4], k2[4], k3[4], k4[4], y[4];
        deriv(s, x, tau, k1);
        for (int i = 0; i < 4; ++i) {
            y[i] = x[i] + 0.5 * h * k1[i];
        }
        deriv(s, y, tau, k2);
        for (int i = 0; i < 4; ++i) {
            y[i] = x[i] + 0.5 * h * k2[i];
        }
        deriv(s, y, tau, k3);
        for (int i = 0; i < 4; ++i) {
            y[i] = x[i] + h * k3[i];
        }
        deriv(s, y, tau, k4);
        for (int i = 0; i < 4; ++i) {
            y[i] = x[i] + h / 6.0 * (k1[i] + 2 * k2[i] + 2 * k3[i] + k4[i]);
        }
        s->q[0] = y[0];
        s->q[1] = y[1];
        s->qd[0] = y[2];
        s->qd[1] = y[3];
    }
    s->t += 1e-3;
}

void armsim_inputs(const armsim_t *s, mode_in_t *in)
{
    double f[2];
    armsim_force(s, f);
    for (int i = 0; i < 2; ++i) {
        in->q[i] = fixconv_bang(s->q[i]);
        in->qd[i] = fixconv_q16(s->qd[i]);
        in->f[i] = fixconv_q16(f[i]);
    }
}

void armsim_quintic(double t, double dur, double *s, double *sd, double *sdd)
{
    double x = t / dur;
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

void armsim_set_pd(mode_in_t *in, const double p[2], const double v[2], const double a[2])
{
    for (int i = 0; i < 2; ++i) {
        in->pd[i] = fixconv_q24(p[i]);
        in->pd_d[i] = fixconv_q24(v[i]);
        in->pd_dd[i] = fixconv_q16(a[i]);
    }
}

void armsim_set_fd(mode_in_t *in, const double f[2], const double fd[2], const double fdd[2])
{
    for (int i = 0; i < 2; ++i) {
        in->fd[i] = fixconv_q16(f[i]);
        in->fd_d[i] = fixconv_q16(fd[i]);
        in->fd_dd[i] = fixconv_q16(fdd[i]);
    }
}
