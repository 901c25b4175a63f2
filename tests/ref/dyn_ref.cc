// dyn_ref.cc — double-precision reference of the planar SCARA dynamics (see dyn_ref.h).
// Written from book-spec §2.1–2.4 with Eigen; shares no code with firmware/core/dyn.c.
#include "dyn_ref.h"

#include <cmath>

#include <Eigen/Dense>

namespace
{

using M2 = Eigen::Matrix2d;
using V2 = Eigen::Vector2d;

M2 jac(const dynref_model_t &m, const double q[2])
{
    const double s1 = std::sin(q[0]), c1 = std::cos(q[0]);
    const double s12 = std::sin(q[0] + q[1]), c12 = std::cos(q[0] + q[1]);
    M2 j;
    j << -m.l1 * s1 - m.l2 * s12, -m.l2 * s12, m.l1 * c1 + m.l2 * c12, m.l2 * c12;
    return j;
}

M2 mass(const dynref_model_t &m, const double q[2])
{
    const double s2 = std::sin(q[1]), c2 = std::cos(q[1]);
    const double u = m.l1 * (c2 * m.pc - s2 * m.pd);
    M2 b;
    b(0, 0) = m.pa + m.pb + 2.0 * u;
    b(0, 1) = m.pb + u + m.pek;
    b(1, 0) = b(0, 1);
    b(1, 1) = m.pb + m.pe;
    return b;
}

M2 coriolis(const dynref_model_t &m, const double q[2], const double v[2])
{
    const double s2 = std::sin(q[1]), c2 = std::cos(q[1]);
    const double h = m.l1 * (s2 * m.pc + c2 * m.pd);
    M2 c;
    c << -h * v[1], -h * (v[0] + v[1]), h * v[0], 0.0;
    return c;
}

// analytic J̇(q, v) (book-spec §2.1)
M2 jdot(const dynref_model_t &m, const double q[2], const double v[2])
{
    const double s1 = std::sin(q[0]), c1 = std::cos(q[0]);
    const double s12 = std::sin(q[0] + q[1]), c12 = std::cos(q[0] + q[1]);
    const double v12 = v[0] + v[1];
    M2 jd;
    jd << -m.l1 * c1 * v[0] - m.l2 * c12 * v12, -m.l2 * c12 * v12,
        -m.l1 * s1 * v[0] - m.l2 * s12 * v12, -m.l2 * s12 * v12;
    return jd;
}

void put(const M2 &a, double out[2][2])
{
    for (int r = 0; r < 2; ++r)
        for (int c = 0; c < 2; ++c)
            out[r][c] = a(r, c);
}

} // namespace

extern "C" {

void dynref_fk(const dynref_model_t *m, const double q[2], double p[2])
{
    p[0] = m->l1 * std::cos(q[0]) + m->l2 * std::cos(q[0] + q[1]);
    p[1] = m->l1 * std::sin(q[0]) + m->l2 * std::sin(q[0] + q[1]);
}

void dynref_jac(const dynref_model_t *m, const double q[2], double j[2][2])
{
    put(jac(*m, q), j);
}

void dynref_mass(const dynref_model_t *m, const double q[2], double b[2][2])
{
    put(mass(*m, q), b);
}

void dynref_coriolis(const dynref_model_t *m, const double q[2], const double v[2], double c[2][2])
{
    put(coriolis(*m, q, v), c);
}

void dynref_coriolis_mul(const dynref_model_t *m, const double q[2], const double v[2],
                         const double w[2], double out[2])
{
    const V2 r = coriolis(*m, q, v) * V2(w[0], w[1]);
    out[0] = r(0);
    out[1] = r(1);
}

void dynref_jdot_mul(const dynref_model_t *m, const double q[2], const double v[2],
                     const double w[2], double out[2])
{
    const V2 r = jdot(*m, q, v) * V2(w[0], w[1]);
    out[0] = r(0);
    out[1] = r(1);
}

void dynref_minv(const dynref_model_t *m, const double q[2], double binv[2][2])
{
    put(mass(*m, q).inverse(), binv);
}

void dynref_bp(const dynref_model_t *m, const double q[2], double bp[2][2])
{
    const M2 ji = jac(*m, q).inverse();
    put(ji.transpose() * mass(*m, q) * ji, bp);
}

void dynref_bp_inv(const dynref_model_t *m, const double q[2], double bpi[2][2])
{
    const M2 j = jac(*m, q);
    put(j * mass(*m, q).inverse() * j.transpose(), bpi);
}

void dynref_invdyn(const dynref_model_t *m, const double q[2], const double qd[2],
                   const double a[2], const double *f, double tau[2], double *alpha)
{
    const V2 v(qd[0], qd[1]);
    const M2 j = jac(*m, q);
    const V2 al = j.inverse() * (V2(a[0], a[1]) - jdot(*m, q, qd) * v);
    V2 t = mass(*m, q) * al + coriolis(*m, q, qd) * v + V2(m->pf1 * qd[0], m->pf2 * qd[1]);
    if (f != nullptr)
        t += j.transpose() * V2(f[0], f[1]);
    tau[0] = t(0);
    tau[1] = t(1);
    if (alpha != nullptr) {
        alpha[0] = al(0);
        alpha[1] = al(1);
    }
}

void dynref_forward(const dynref_model_t *m, const double q[2], const double qd[2],
                    const double tau[2], const double *f, double qdd[2])
{
    const V2 v(qd[0], qd[1]);
    V2 rhs = V2(tau[0], tau[1]) - coriolis(*m, q, qd) * v - V2(m->pf1 * qd[0], m->pf2 * qd[1]);
    if (f != nullptr)
        rhs -= jac(*m, q).transpose() * V2(f[0], f[1]);
    const V2 a = mass(*m, q).ldlt().solve(rhs);
    qdd[0] = a(0);
    qdd[1] = a(1);
}

} // extern "C"
