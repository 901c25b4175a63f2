/*
 * dyn_ref.h — double-precision reference (C++/Eigen, host only) of the planar SCARA dynamics
 * in firmware/core/dyn.h: the same model written from the formulas of book-spec §2.1–2.4,
 * independently of the fixed-point code (J̇ from its analytic form, B_p by matrix inversion).
 * Callable from C (the CMocka tests) and C++.
 */
#ifndef SCARA_DYN_REF_H
#define SCARA_DYN_REF_H

#ifdef __cplusplus
extern "C" {
#endif

typedef struct {
    double l1, l2;         /* [m] */
    double pa, pb, pc, pd; /* πA [kg·m²], πB [kg·m²], πC [kg·m], πD [kg·m] */
    double pe, pek;        /* πE [kg·m²], πE/k_r2 [kg·m²] */
    double pf1, pf2;       /* viscous [N·m·s/rad] */
} dynref_model_t;

void dynref_fk(const dynref_model_t *m, const double q[2], double p[2]);
void dynref_jac(const dynref_model_t *m, const double q[2], double j[2][2]);
void dynref_mass(const dynref_model_t *m, const double q[2], double b[2][2]);
/* C(q, v) w (Christoffel form) */
void dynref_coriolis_mul(const dynref_model_t *m, const double q[2], const double v[2],
                         const double w[2], double out[2]);
/* C(q, v) as a matrix */
void dynref_coriolis(const dynref_model_t *m, const double q[2], const double v[2], double c[2][2]);
/* J̇(q, v) w */
void dynref_jdot_mul(const dynref_model_t *m, const double q[2], const double v[2],
                     const double w[2], double out[2]);
void dynref_minv(const dynref_model_t *m, const double q[2], double binv[2][2]);
void dynref_bp(const dynref_model_t *m, const double q[2], double bp[2][2]);
void dynref_bp_inv(const dynref_model_t *m, const double q[2], double bpi[2][2]);
/* τ = B J⁻¹(a − J̇q̇) + C q̇ + F q̇ + Jᵀ f (f may be NULL); also returns α if alpha ≠ NULL */
void dynref_invdyn(const dynref_model_t *m, const double q[2], const double qd[2],
                   const double a[2], const double *f, double tau[2], double *alpha);
/* forward dynamics: q̈ = B⁻¹ (τ − C q̇ − F q̇ − Jᵀ f) (f may be NULL) */
void dynref_forward(const dynref_model_t *m, const double q[2], const double qd[2],
                    const double tau[2], const double *f, double qdd[2]);

#ifdef __cplusplus
}
#endif

#endif /* SCARA_DYN_REF_H */
