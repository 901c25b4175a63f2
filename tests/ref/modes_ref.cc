// modes_ref.cc — double-precision reference of the book's modes (see modes_ref.h).
#include "modes_ref.h"

#include <algorithm>
#include <cmath>

#include <Eigen/Dense>

namespace
{

using M2 = Eigen::Matrix2d;
using V2 = Eigen::Vector2d;

V2 v2(const double a[2])
{
    return V2(a[0], a[1]);
}
M2 m2(const double a[2][2])
{
    M2 r;
    r << a[0][0], a[0][1], a[1][0], a[1][1];
    return r;
}
void out2(const V2 &v, double o[2])
{
    o[0] = v(0);
    o[1] = v(1);
}

V2 force_error(const moderef_cfg_t &c, const moderef_in_t &in)
{
    V2 df = v2(in.fd) - v2(in.f);
    if (c.along_n) {
        const V2 n = v2(in.n);
        df = n * n.dot(df);
    }
    return df;
}

} // namespace

extern "C" {

void moderef_reset(const moderef_cfg_t *cfg, moderef_state_t *st, const double pc0[2],
                   const double pcd0[2])
{
    *st = moderef_state_t{};
    st->eps = cfg->eps0;
    if (cfg->scheme == 11) {
        for (int i = 0; i < 2; ++i) {
            st->pc[i] = pc0[i];
            st->pcd[i] = pcd0[i];
        }
    }
    if (cfg->scheme == 14 || cfg->scheme == 15) {
        st->pc0[0] = pc0[0];
        st->pc0[1] = pc0[1];
    }
}

void moderef_step(const moderef_cfg_t *cfg, moderef_state_t *st, const moderef_in_t *in_,
                  double tau[2])
{
    const moderef_cfg_t &c = *cfg;
    moderef_in_t in = *in_;
    int scheme = c.scheme;
    if (scheme == 14 || scheme == 15) { // S16/S17 with p_d held at p_c0 (erratum 7)
        for (int i = 0; i < 2; ++i) {
            in.pd[i] = st->pc0[i];
            in.pd_d[i] = 0.0;
            in.pd_dd[i] = 0.0;
        }
        scheme = (scheme == 14) ? 16 : 17;
    }
    double pe[2], jr[2][2];
    dynref_fk(&c.m, in.q, pe);
    dynref_jac(&c.m, in.q, jr);
    const M2 j = m2(jr);
    const V2 p = v2(pe), v = j * v2(in.qd);
    out2(p, st->pe);
    out2(v, st->ve);
    const V2 pd = v2(in.pd), pdd = v2(in.pd_d), pddd = v2(in.pd_dd), f = v2(in.f);
    const V2 kpp = v2(c.kpp), kdp = v2(c.kdp);
    V2 t = V2::Zero();
    V2 ap = V2::Zero();
    bool idyn = false, with_f = true;
    const V2 df = force_error(c, in);
    out2(df, st->df);

    switch (scheme) {
    case 8: {
        const V2 g = m2(c.kp) * (pd - p);
        t = j.transpose() * g - V2(c.kd[0] * in.qd[0], c.kd[1] * in.qd[1]);
        break;
    }
    case 1:
        ap = pddd + kdp.cwiseProduct(pdd - v) + kpp.cwiseProduct(pd - p);
        idyn = true;
        with_f = false;
        break;
    case 10: {
        const V2 net = m2(c.dp) * (pdd - v) + m2(c.kpi) * (pd - p) - f;
        ap = pddd + V2(net(0) / c.mp[0], net(1) / c.mp[1]);
        idyn = true;
        break;
    }
    case 11: {  // (3.25) integrated on Δp_dc = p_d − p_c (pc/pcd hold Δp_dc, Δṗ_dc)
        const V2 e = v2(st->pc), ed = v2(st->pcd);
        const V2 net = m2(c.dp) * ed + m2(c.kpi) * e - f;
        const V2 edd = -V2(net(0) / c.mp[0], net(1) / c.mp[1]);
        const V2 pc = pd - e, pcd = pdd - ed, pcdd = pddd - edd;
        ap = pcdd + kdp.cwiseProduct(pcd - v) + kpp.cwiseProduct(pc - p);
        out2(pcdd, st->pcdd);
        for (int i = 0; i < 2; ++i) {  // semi-implicit Euler
            st->pcd[i] += c.dt * edd(i);
            st->pc[i] += c.dt * st->pcd[i];
        }
        idyn = true;
        break;
    }
    case 16:
    case 17: {
        V2 fpi;
        for (int i = 0; i < 2; ++i) {
            st->fint[i] = std::clamp(st->fint[i] + c.dt * df(i), -c.int_max, c.int_max);
            fpi(i) = c.kfp * df(i) + c.kip * st->fint[i];
        }
        if (scheme == 16) {
            const V2 g = c.kp_nm * (pd - p) + v2(in.fd) + fpi;
            t = j.transpose() * g - V2(c.kd[0] * in.qd[0], c.kd[1] * in.qd[1]);
        } else {
            ap = pddd + kdp.cwiseProduct(pdd - v) + kpp.cwiseProduct(pd - p) + fpi;
            idyn = true;
        }
        break;
    }
    case 18:
    case 20: {
        const V2 pc = v2(st->pc), pcd = v2(st->pcd);
        V2 drive = df; // (4.32): Δf; (4.52): φ
        if (scheme == 20) {
            const V2 fc = c.kap * v2(in.fd_dd) + c.kvp * v2(in.fd_d) + df; // (4.54)
            const V2 psi = v2(st->psi);
            const double eps_dot = c.adapt ? c.gamma * psi.dot(df) : 0.0; // (4.59)
            drive = st->eps * fc + eps_dot * psi;                         // (4.57), corrected
            out2(drive, st->phi);
            for (int i = 0; i < 2; ++i)
                st->psi[i] += c.dt * (fc(i) - c.lambda * psi(i)); // (4.58)
            st->eps = std::clamp(st->eps + c.dt * eps_dot, c.eps_min, c.eps_max);
        }
        const V2 pcdd = (drive - c.kvp * pcd) / c.kap;
        out2(pcdd, st->pcdd);
        ap = pcdd + pddd + kdp.cwiseProduct(pcd + pdd - v) + kpp.cwiseProduct(pc + pd - p);
        for (int i = 0; i < 2; ++i) {
            st->pcd[i] += c.dt * pcdd(i);
            st->pc[i] += c.dt * st->pcd[i];
        }
        idyn = true;
        break;
    }
    default: break;
    }
    if (idyn) {
        out2(ap, st->ap);
        double tt[2];
        dynref_invdyn(&c.m, in.q, in.qd, st->ap, with_f ? in.f : nullptr, tt, st->alpha);
        t = V2(tt[0], tt[1]);
    }
    out2(t, tau);
}

} // extern "C"
