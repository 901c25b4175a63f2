/*
 * dyn.h — rigid-body dynamics of the planar SCARA (2R, vertical joint axes) in fixed point:
 * B(q), C(q, v)·w, J̇(q, v)·w, J⁻¹·b, B⁻¹, the task-space inertia B_p = J⁻ᵀ B J⁻¹ and its inverse
 * B_p⁻¹ = J B⁻¹ Jᵀ, and the resolved-acceleration inverse dynamics the book's modes share.
 *
 * Model (book App. B (B.27)–(B.30) re-indexed to joints 1–2, see docs/modes.md §2):
 *
 *   B11 = πA + πB + 2 l1 (c2 πC − s2 πD)
 *   B12 = πB + l1 (c2 πC − s2 πD) + πEk            (πEk = πE / k_r2, rotor-2 gyroscopic coupling)
 *   B22 = πB + πE
 *   h   = l1 (s2 πC + c2 πD)
 *   C(q, v) = [ −h v2   −h (v1 + v2) ]             (Christoffel choice: Ḃ − 2C is skew-symmetric)
 *             [  h v1    0           ]
 *   F = diag(πF1, πF2)                             (viscous only, as the book's (2.17))
 *   B q̈ + C(q, q̇) q̇ + F q̇ = τ − Jᵀ f                (f: force of the end effector ON the
 *                                                   environment, base frame)
 *
 * Gravity: the joint axes are vertical, so the potential energy does not depend on q and
 * g(q) ≡ 0 (as are g_p, ĝ_p, G_p π_g of the book's Chapter 5). There is deliberately no gravity
 * term anywhere in dyn or the modes: it is not "assumed small", it is identically zero for this
 * arm. A tilted installation would need one (docs/modes.md §2).
 *
 * The constants πA…πF come from the plant's MJCF and drive parameters through
 * tools/gen_model.py (generated header dyn_model_gen.h, dyn_model_default()), so the controller's
 * model and the plant cannot drift apart.
 *
 * Formats: inertias [kg·m²] and first moments [kg·m] Q7.24 (q24_t), viscous coefficients
 * [N·m·s/rad] Q7.24, joint velocities [rad/s] and torques [N·m] Q15.16, Cartesian accelerations
 * [m/s²] and joint accelerations [rad/s²] Q15.16, Jacobian [m/rad] Q7.24 (kin.h), sin/cos Q1.30.
 */
#ifndef SCARA_DYN_H
#define SCARA_DYN_H

#include <stdint.h>

#include "fix.h"

#ifdef __cplusplus
extern "C" {
#endif

typedef struct {
    q24_t l1;   /* [m] length of link 1 (joint 1 → joint 2), Q7.24; must equal kin l1 */
    q24_t pi_a; /* [kg·m²] πA: link 1 about joint 1 + (m2 + m_e) l1² + reflected rotor 1, Q7.24 */
    q24_t pi_b;  /* [kg·m²] πB: link 2 + end effector about joint 2, Q7.24 */
    q24_t pi_c;  /* [kg·m] πC: first moment of link 2 + EE along link 2, Q7.24 */
    q24_t pi_d;  /* [kg·m] πD: first moment of link 2 + EE perpendicular to link 2, Q7.24 */
    q24_t pi_e;  /* [kg·m²] πE: reflected rotor-2 inertia k_r2² I_m2, Q7.24 */
    q24_t pi_ek; /* [kg·m²] πE/k_r2: rotor-2 coupling (0 unless motor 2 rides on link 1), Q7.24 */
    q24_t pi_f1;   /* [N·m·s/rad] viscous friction joint 1, Q7.24 */
    q24_t pi_f2;   /* [N·m·s/rad] viscous friction joint 2, Q7.24 */
    q24_t det_min; /* [m²] floor of |det J| used by dyn_jsolve (damped inverse), Q7.24, > 0 */
} dyn_config_t;

/* Status bits returned by the functions that invert J. */
#define DYN_OK 0x0U
#define DYN_NEAR_SINGULAR 0x1U /* |det J| < det_min: det J was clamped to ±det_min */
#define DYN_SATURATED 0x2U     /* a component of J⁻¹b (e.g. α) hit the int32 limit */

/*
 * dyn_config_check: 0 if cfg is usable (every inertia ≥ 0, πA + πB > 0, πB + πE > 0,
 * det_min > 0, 0 < l1 ≤ 2 m, B positive definite at every q: (πA+πB)(πB+πE) > (|πC|+|πD|)² l1²
 * + …, checked conservatively), else a negative number naming the first bad field:
 * −1 l1, −2 an inertia < 0, −3 det_min, −4 B not positive definite somewhere.
 * Scaling and overflow: 64-bit products of Q24 values (Q48), no overflow for |values| < 128.
 */
int dyn_config_check(const dyn_config_t *cfg);

/*
 * dyn_mass: B(q) [kg·m²] Q7.24 from s2 = sin q2, c2 = cos q2 (Q1.30).
 * Scaling and overflow: Q24×Q30 products rounded to Q24, then ×l1 (Q24×Q24 → Q24); sums
 * saturate. Error ≤ 3 LSB (2e-7 kg·m²) per entry for constants < 16.
 */
void dyn_mass(const dyn_config_t *cfg, q30_t s2, q30_t c2, q24_t b[2][2]);

/*
 * dyn_coriolis: the matrix C(q, v) [kg·m²/s = N·m·s/rad] Q7.24 for a joint velocity v [rad/s]
 * Q15.16. Scaling and overflow: h in Q24 (as dyn_mass), × v (Q24×Q16 → Q24, saturating at
 * ±128 N·m·s/rad). Error ≤ 2 LSB + |v|·2 LSB(h).
 */
void dyn_coriolis(const dyn_config_t *cfg, q30_t s2, q30_t c2, const q16_t v[2], q24_t c[2][2]);

/*
 * dyn_coriolis_mul: C(q, v)·w [N·m] Q15.16 for joint velocities v, w [rad/s] Q15.16
 * (C(q, q̇) q̇ with v = w = q̇; C(q, q̇) ϱ and C(q, q_ν) ϱ for Chapter 5).
 *   (C w)1 = −h (v2 w1 + (v1 + v2) w2),  (C w)2 = h v1 w1
 * Scaling and overflow: velocity products rounded to Q16 [rad²/s²] and summed with saturation
 * (±32768 rad²/s², i.e. |v|,|w| up to ~128 rad/s jointly), × h (Q24) → Q16, saturating.
 * Error ≤ 1 LSB + |h|·1.5 LSB(Q16) ≈ 2 LSB (3e-5 N·m).
 */
void dyn_coriolis_mul(const dyn_config_t *cfg, q30_t s2, q30_t c2, const q16_t v[2],
                      const q16_t w[2], q16_t out[2]);

/*
 * dyn_viscous: F·v [N·m] Q15.16. Scaling and overflow: Q24×Q16 → Q16 rounded, saturating.
 */
void dyn_viscous(const dyn_config_t *cfg, const q16_t v[2], q16_t out[2]);

/*
 * dyn_jdot_mul: J̇(q, v)·w [m/s²] Q15.16 from the Jacobian (kin_fk) and joint velocities v, w
 * [rad/s] Q15.16 (J̇(q, q̇) q̇ with v = w = q̇). With l1c1 = J10 − J11, l1s1 = J01 − J00:
 *   (J̇ w)x = −l1c1 v1 w1 − J11 (v1+v2)(w1+w2),   (J̇ w)y = −l1s1 v1 w1 + J01 (v1+v2)(w1+w2)
 * Scaling and overflow: velocity products as dyn_coriolis_mul (Q16, saturating), × J (Q24) →
 * Q16 rounded, sums saturate. Error ≤ 2 LSB.
 */
void dyn_jdot_mul(const q24_t j[2][2], const q16_t v[2], const q16_t w[2], q16_t out[2]);

/*
 * dyn_jsolve: x = J⁻¹ b for any vector b in any Q format (x has the same Q format; units
 * [b]/[m]·[rad], e.g. b [m/s²] → x [rad/s²], b [m/s] → x [rad/s]).
 * det J = J00 J11 − J01 J10 is formed exactly in Q48 and rounded to Q24; if |det J| < det_min it
 * is replaced by ±det_min (sign of det J, + at 0) and DYN_NEAR_SINGULAR is returned — a damped
 * inverse, as the book allows near singularities (Ch.2 §2.1). DYN_SATURATED is returned (or'ed)
 * when a component of x saturated.
 * Scaling and overflow: adj(J)·b exact in int64 (|J| < 2^30 LSB, i.e. < 64 m), one rounded
 * 64-bit division by det (Q24), saturation to int32. Error ≤ 0.5 LSB + |x|·0.5 LSB(det)/|det|,
 * i.e. relative < 2e-6 for |det| ≥ 0.02 m² (|sin q2| ≥ 0.2 with 0.33 m links); with the FK
 * rounding of J itself (kin_fk, ≤ 2 LSB per entry) the error against exact J⁻¹(q)·b is
 * ≤ |x|·4·2^-24/|det| (asserted in test_dyn).
 */
uint32_t dyn_jsolve(const q24_t j[2][2], q24_t det_min, const int32_t b[2], int32_t x[2]);

/*
 * dyn_minv: B⁻¹ [1/(kg·m²)] Q7.24 from B (dyn_mass).
 * Scaling and overflow: det B exact in Q48, rounded to Q24; entries by fix_div (Q24/Q24 → Q24)
 * saturate at ±128 1/(kg·m²). det B ≤ 0 (impossible for a checked config) gives all zeros and
 * returns −1, else 0. Relative error < 1e-6 for det B > 0.01 (kg·m²)².
 */
int dyn_minv(const q24_t b[2][2], q24_t binv[2][2]);

/*
 * dyn_bp_inv: B_p⁻¹ = J B⁻¹ Jᵀ [1/kg] Q7.24 (the nonlinear observer (5.106) needs it).
 * Scaling and overflow: Q24 products rounded to Q24 at each of the two matrix products,
 * saturating at ±128 1/kg. Error ≤ 4 LSB·(1 + |J|²·|B⁻¹|).
 */
void dyn_bp_inv(const q24_t j[2][2], const q24_t binv[2][2], q24_t out[2][2]);

/*
 * dyn_bp: B_p = J⁻ᵀ B J⁻¹ [kg] Q15.16 (task-space inertia, (5.2)). Returns dyn_jsolve's status.
 * Scaling and overflow: J⁻¹ in Q24 [rad/m] (saturates at ±128, i.e. only for |det J| < 5e-3 m²
 * with 0.33 m links; det_min should be larger), B J⁻¹ in Q24 [kg·m/rad·…], J⁻ᵀ(B J⁻¹) rounded
 * to Q16, saturating at ±32768 kg. Relative error < 1e-5 away from singularities.
 */
uint32_t dyn_bp(const q24_t j[2][2], const q24_t b[2][2], q24_t det_min, q16_t out[2][2]);

/* Terms of one resolved-acceleration inverse-dynamics evaluation (telemetry). */
typedef struct {
    q16_t jdqd[2];  /* J̇(q, q̇) q̇ [m/s²] */
    q16_t alpha[2]; /* α = J⁻¹ (a − J̇ q̇) [rad/s²] */
    q16_t t_b[2];   /* B α [N·m] */
    q16_t t_c[2];   /* C(q, q̇) q̇ [N·m] */
    q16_t t_f[2];   /* F q̇ [N·m] */
    q16_t t_jtf[2]; /* Jᵀ f [N·m] (0 if f is NULL) */
} dyn_id_terms_t;

/*
 * dyn_invdyn: τ = B(q) J⁻¹(q) (a − J̇(q, q̇) q̇) + C(q, q̇) q̇ + F q̇ + Jᵀ(q) f      ((2.22), (2.26),
 * (3.17)); a [m/s²] Q15.16 is the resolved task acceleration, f [N] Q15.16 the measured force
 * of the EE on the environment (NULL: no force compensation, as S1). Gravity: none (g ≡ 0).
 * Returns dyn_jsolve's status.
 * Scaling and overflow: each term as its function above; B α is Q24×Q16 summed exactly in
 * int64 and rounded to Q16; all sums saturate at ±32768 N·m. Error vs exact arithmetic on the
 * same inputs: ≤ |B|·|α|·3e-6 + 8 LSB (docs/modes.md §4 has the measured figure).
 */
uint32_t dyn_invdyn(const dyn_config_t *cfg, q30_t s2, q30_t c2, const q24_t j[2][2],
                    const q16_t qd[2], const q16_t a[2], const q16_t *f, dyn_id_terms_t *terms,
                    q16_t tau[2]);

/*
 * dyn_jt: τ = Jᵀ f [N·m] Q15.16 for f [N] Q15.16. Scaling and overflow: Q24×Q16 products summed
 * exactly in int64 (|J| < 2^30 LSB), one rounding to Q16, saturating. Error ≤ 0.5 LSB.
 */
void dyn_jt(const q24_t j[2][2], const q16_t f[2], q16_t tau[2]);

/*
 * dyn_jv: v = J q̇ [m/s] Q7.24 for q̇ [rad/s] Q15.16. Scaling and overflow: as dyn_jt (shift 16),
 * saturating at ±128 m/s. Error ≤ 0.5 LSB.
 */
void dyn_jv(const q24_t j[2][2], const q16_t qd[2], q24_t v[2]);

#ifdef __cplusplus
}
#endif

#endif /* SCARA_DYN_H */
