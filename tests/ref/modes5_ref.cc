// modes5_ref.cc — double-precision reference of the book's Chapter 5 modes (see modes5_ref.h).
// Written from book-spec §6 with Eigen and dyn_ref; shares no code with firmware/core/mode5_*.c.
#include "modes5_ref.h"

#include <cmath>
#include <cstring>

#include <Eigen/Dense>

namespace
{

using M2 = Eigen::Matrix2d;
using V2 = Eigen::Vector2d;

M2 get(void (*fn)(const dynref_model_t *, const double *, double (*)[2]), const dynref_model_t &m,
       const double q[2])
{
    double a[2][2];
    fn(&m, q, a);
    M2 r;
    r << a[0][0], a[0][1], a[1][0], a[1][1];
    return r;
}

V2 v2(const double *x)
{
    return V2(x[0], x[1]);
}

void put(const V2 &v, double *out)
{
    out[0] = v(0);
    out[1] = v(1);
}

V2 force_error(const modes5ref_cfg_t &c, const moderef_in_t &in)
{
    V2 df = v2(in.fd) - v2(in.f);
    if (c.along_n) {
        const V2 n = v2(in.n);
        df = n * n.dot(df);
    }
    return df;
}

// B ϱ̇ + C(q, v) ϱ + F ϱ, formed from the matrices (not the regressor)
V2 model_term(const dynref_model_t &m, const double q[2], const V2 &v, const V2 &vr, const V2 &vrd)
{
    const M2 b = get(dynref_mass, m, q);
    double cw[2];
    const double va[2] = {v(0), v(1)}, wa[2] = {vr(0), vr(1)};
    dynref_coriolis_mul(&m, q, va, wa, cw);
    return b * vrd + v2(cw) + V2(m.pf1 * vr(0), m.pf2 * vr(1));
}

} // namespace

extern "C" void modes5ref_pi(const dynref_model_t *m, double pi[MODES5REF_NPI])
{
    pi[0] = m->pa;
    pi[1] = m->pb;
    pi[2] = m->pc;
    pi[3] = m->pd;
    pi[4] = m->pe;
    pi[5] = m->pf1;
    pi[6] = m->pf2;
}

extern "C" void modes5ref_regressor(const dynref_model_t *m, double ek, const double q[2],
                                    const double v[2], const double vr[2], const double vrd[2],
                                    double y[2][MODES5REF_NPI])
{
    const double s2 = std::sin(q[1]), c2 = std::cos(q[1]), l1 = m->l1;
    const double a = v[1] * vr[0] + (v[0] + v[1]) * vr[1];
    const double b = v[0] * vr[0];
    const double A = 2.0 * vrd[0] + vrd[1];
    const double r1[MODES5REF_NPI] = {vrd[0],         vrd[0] + vrd[1], l1 * (c2 * A - s2 * a),
                                      -l1 * (s2 * A + c2 * a), vrd[1] * ek, vr[0], 0.0};
    const double r2[MODES5REF_NPI] = {0.0,  vrd[0] + vrd[1], l1 * (c2 * vrd[0] + s2 * b),
                                      l1 * (-s2 * vrd[0] + c2 * b), vrd[0] * ek + vrd[1], 0.0,
                                      vr[1]};
    for (int j = 0; j < MODES5REF_NPI; ++j) {
        y[0][j] = r1[j];
        y[1][j] = r2[j];
    }
}

extern "C" void modes5ref_reset(const modes5ref_cfg_t *c, modes5ref_state_t *st,
                                const moderef_in_t *in0)
{
    std::memset(st, 0, sizeof(*st));
    modes5ref_pi(&c->m, st->pihat);
    double p[2];
    dynref_fk(&c->m, in0->q, p);
    if (c->scheme == 25) {
        const V2 df = force_error(*c, *in0);
        for (int i = 0; i < 2; ++i) {
            st->wth[i] = -c->alpha2 * p[i];
            st->chi[i] = c->alpha2 / c->alpha1 * df(i);
        }
    }
    if (c->scheme == 26) {
        st->phat[0] = p[0];
        st->phat[1] = p[1];
    }
}

extern "C" void modes5ref_step(const modes5ref_cfg_t *c, modes5ref_state_t *st,
                               const moderef_in_t *in, double tau[2])
{
    const dynref_model_t &m = c->m;
    double pa[2];
    dynref_fk(&m, in->q, pa);
    const V2 pe = v2(pa);
    const M2 j = get(dynref_jac, m, in->q);
    const M2 ji = j.inverse();
    const V2 qd = v2(in->qd);
    const bool no_qd = (c->scheme == 25 || c->scheme == 26);
    const V2 ve = no_qd ? V2(0, 0) : V2(j * qd);
    put(pe, st->pe);
    put(ve, st->ve);
    const V2 df = force_error(*c, *in);
    for (int i = 0; i < 2; ++i) {
        st->fint[i] += c->dt * df(i);
        st->fint[i] = std::fmax(-c->int_max, std::fmin(c->int_max, st->fint[i]));
    }
    const V2 fint = v2(st->fint);
    const V2 dp = v2(in->pd) - pe;

    if (c->scheme == 21 || c->scheme == 25) {
        V2 u = c->kpp * dp + c->kip * fint + v2(in->fd) + c->kfp * df;
        const double kchi = c->kdp * c->kip / c->kpp;
        V2 theta(0, 0), chi(0, 0);
        if (c->scheme == 25) {
            theta = v2(st->wth) + c->alpha2 * pe;
            chi = v2(st->chi);
            u -= c->kdp * theta + kchi * chi;
        } else {
            u -= c->kdp * ve;
        }
        put(dp + c->kip * fint / c->kpp, st->rho);
        put(theta, st->theta);
        put(chi, st->chi_out);
        put(j.transpose() * u, tau);
        if (c->scheme == 25) {
            for (int i = 0; i < 2; ++i) {
                st->wth[i] += c->dt * (-c->alpha1 * theta(i));
                st->chi[i] += c->dt * (c->alpha2 * df(i) - c->alpha1 * chi(i));
            }
        }
        return;
    }

    // S23 / S24 / S26
    const V2 rho = dp + c->kip * fint / c->kpp; // (5.39)
    put(rho, st->rho);
    const V2 pdd = v2(in->pd_d), pddd = v2(in->pd_dd);
    V2 r, rd, sigma, vel, ptil(0, 0), phat_d(0, 0);
    if (c->scheme == 26) {
        ptil = v2(st->phat) - pe;
        const V2 nu = v2(st->kappa) - c->ko * ptil;
        phat_d = nu - c->kpp * ptil;
        r = pdd + c->kpp * (rho - ptil);
        rd = pddd + c->kpp * (pdd - phat_d) + c->kip * df;
        sigma = r - nu;
        vel = nu;
        put(nu, st->nu);
    } else {
        r = pdd + c->kpp * rho;
        rd = pddd + c->kpp * (pdd - ve) + c->kip * df;
        sigma = r - ve;
        vel = ve;
    }
    put(ptil, st->ptil);
    put(r, st->r);
    put(sigma, st->sigma);
    const V2 vr = ji * r;
    const V2 v = (c->scheme == 26) ? V2(ji * vel) : qd;
    double jdw[2];
    const double va[2] = {v(0), v(1)}, wa[2] = {vr(0), vr(1)};
    dynref_jdot_mul(&m, in->q, va, wa, jdw);
    const V2 vrd = ji * (rd - v2(jdw));
    put(vr, st->vrho);
    put(vrd, st->vrho_d);
    V2 tm;
    double y[2][MODES5REF_NPI];
    modes5ref_regressor(&m, c->inv_kr2, in->q, va, wa, st->vrho_d, y);
    if (c->scheme == 24) {
        tm = V2(0, 0);
        for (int k = 0; k < MODES5REF_NPI; ++k) {
            tm(0) += y[0][k] * st->pihat[k];
            tm(1) += y[1][k] * st->pihat[k];
        }
    } else {
        tm = model_term(m, in->q, v, vr, vrd);
    }
    const V2 w = v2(in->f) + c->lambda1 * sigma + c->lambda2 * rho;
    put(tm + j.transpose() * w, tau);
    if (c->scheme == 24) {
        const V2 e = vr - qd;
        for (int k = 0; k < MODES5REF_NPI; ++k) {
            st->pihat[k] += c->dt * c->gamma[k] * (y[0][k] * e(0) + y[1][k] * e(1));
        }
    }
    if (c->scheme == 26) {
        const M2 bpi = get(dynref_bp_inv, m, in->q);
        const V2 kd = rd + bpi * (c->lambda2 * (rho - ptil)) - c->kpp * c->ko * ptil;
        for (int i = 0; i < 2; ++i) {
            st->phat[i] += c->dt * phat_d(i);
            st->kappa[i] += c->dt * kd(i);
        }
    }
}
