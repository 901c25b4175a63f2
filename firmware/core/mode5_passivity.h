/*
 * mode5_passivity.h — the book's Chapter 5 passivity-based force/position controllers (Siciliano
 * & Villani, Ch.5 §2.2 and §3.2), planar, joint-space implementation, scalar gains, f_d ∥ n:
 *
 * Common references (5.39), (5.57), ṙ [D]:
 *   ρ = Δp_de + k_Pp⁻¹ k_Ip ∫Δf,  r = ṗ_d + k_Pp ρ,  ṙ = p̈_d + k_Pp (ṗ_d − ṗ_e) + k_Ip Δf
 *
 * MODE5_S23 — passivity-based control (5.56) in joint space (the non-adaptive (5.77)):
 *   ϱ = J⁻¹ r,  ϱ̇ = J⁻¹ (ṙ − J̇(q, q̇) ϱ)
 *   τ = Y(q, q̇, ϱ, ϱ̇) π + Jᵀ (f + λ1 (r − ṗ_e) + λ2 ρ)
 *   with Y π = B(q) ϱ̇ + C(q, q̇) ϱ + F ϱ (the 7-parameter planar regressor, book-spec §2.2;
 *   π = the arm's model cfg->arm.dyn). Stability: k_Pp² > (4/3) k_Ip k (5.70), any λ1, λ2 > 0.
 * MODE5_S24 — adaptive passivity-based control (5.77)–(5.80):
 *   τ = Y(q, q̇, ϱ, ϱ̇) π̂ + Jᵀ (f + λ1 J (ϱ − q̇) + λ2 ρ),   dπ̂/dt = Γ Yᵀ (ϱ − q̇)
 *   (Γ = Υ⁻¹ diagonal; π̂(0) = cfg->arm.dyn). Errata used: (5.77) λ2 ρ, (5.79) J̇.
 *   Option (not in the book), cfg->adapt_match: the adaptation error is formed against a
 *   reference delayed like the measured velocity, e = F(ϱ) − q̇, where F is the velocity
 *   estimator's own path (half a tick of the backward difference, then cfg->adapt_lp, the same
 *   biquad as vel.h's): with q̇ = F(q̇_true), e = F(ϱ − q̇_true) has no bias from the lag; the
 *   book's e = ϱ − F(q̇_true) carries ≈ τ_F q̈, which Yᵀ correlates with the inertia columns and
 *   makes π̂ drift (docs/modes5.md §7). The torque law is unchanged.
 * MODE5_S26 — passivity-based control with the nonlinear observer (5.104)–(5.110), (5.131)–
 *   (5.134), the corrected observer (erratum 4: dp̂_e/dt where dp̃_e/dt is printed); no q̇:
 *   p̃ = p̂ − p_e,  ν = κ − k_O p̃,  dp̂/dt = ν − k_Pp p̃ (= κ − (k_Pp + k_O) p̃)
 *   r_ν = ṗ_d + k_Pp (ρ − p̃),  ṙ_ν = p̈_d + k_Pp (ṗ_d − dp̂/dt) + k_Ip Δf
 *   κ̇ = ṙ_ν + λ2 B_p⁻¹ (ρ − p̃) − k_Pp k_O p̃,   B_p⁻¹ = J B⁻¹ Jᵀ
 *   ϱ = J⁻¹ r_ν,  q_ν = J⁻¹ ν,  ϱ_ν = J⁻¹ (ṙ_ν − J̇(q, q_ν) ϱ)
 *   τ = Y(q, q_ν, ϱ, ϱ_ν) π + Jᵀ (f + λ1 (r_ν − ν) + λ2 ρ)
 *   Reset: p̂(0) = p_e(0), κ(0) = 0 (the book gives none; ν(0) = 0 for a start at rest).
 *   The step never reads in->qd (test_mode5_passivity checks it).
 *
 * Friction: the book's Ch.5 neglects it; this arm's model has viscous F (dyn.h), compensated as
 * F ϱ (columns 6–7 of the regressor) with the reference velocity ϱ — in S26 too, where q̇ is not
 * known; the residual F (q̇ − ϱ) only adds damping to the σ / e_ν loop (docs/modes5.md §3).
 * Gravity: none (g ≡ 0). Δf = f_d − f (projected on n when along_n; not in the book). ∫Δf by
 * forward Euler including the current sample, clamped to ±int_max (anti-windup, not in the
 * book); π̂, p̂, κ by forward Euler after the output is formed.
 * Units: k_Pp [1/s], k_Ip [m/(N·s²)], λ1 [N·s/m], λ2 [N/m], k_O [1/s]; Γ_j [π_j]²/(W·s).
 *
 * Use (caller owns both structs):
 *   mode5_pb_config_t cfg = {...};  if (mode5_pb_config_check(&cfg) != 0) refuse;
 *   mode5_pb_state_t st;  mode5_pb_reset(&cfg, &st, &in0);   (at the start of a run)
 *   each tick: status = mode5_pb_step(&cfg, &st, &in, tau);   telemetry in st.tm, st.t5
 */
#ifndef SCARA_MODE5_PASSIVITY_H
#define SCARA_MODE5_PASSIVITY_H

#include "mode_common.h"
#include "vel.h"

#ifdef __cplusplus
extern "C" {
#endif

typedef enum { MODE5_S23 = 23, MODE5_S24 = 24, MODE5_S26 = 26 } mode5_pb_variant_t;

/* the 7 dynamic parameters, in this order: πA, πB, πC, πD, πE [kg·m², kg·m²], πF1, πF2 */
#define MODE5_NPI 7

typedef struct {
    mode_arm_t arm;         /* the model: π (S23, S26) or π̂(0) (S24) come from arm.dyn */
    int32_t variant;        /* mode5_pb_variant_t */
    bool along_n;           /* force action only along in->n (default false: the book's law) */
    q16_t kpp;              /* k_Pp [1/s] Q15.16, > 0 */
    q24_t kip;              /* k_Ip [m/(N·s²)] Q7.24, ≥ 0 */
    q16_t lambda1;          /* λ1 [N·s/m] Q15.16, > 0 */
    q16_t lambda2;          /* λ2 [N/m] Q15.16, ≥ 0 */
    q16_t ko;               /* S26: k_O [1/s] Q15.16, > 0, (k_Pp + k_O)·T < 1 */
    q16_t int_max;          /* |∫Δf| limit per axis [N·s] Q15.16, > 0 */
    q30_t inv_kr2;          /* 1/k_r2 (rotor-2 coupling πEk = πE/k_r2), Q1.30, in [0, 1] */
    q16_t gamma[MODE5_NPI]; /* S24: Γ = Υ⁻¹ (diagonal) Q15.16, ≥ 0 */
    /* S24 option: e = F(ϱ) − q̇ with F = ½(1 + z⁻¹)·adapt_lp (false: the book's (5.80)) */
    bool adapt_match;
    lpf2_config_t adapt_lp; /* S24 with adapt_match: the velocity estimator's biquad */
} mode5_pb_config_t;

typedef struct {
    q24_t rho[2];        /* ρ [m] Q7.24 */
    q24_t r[2];          /* r (S23/S24) or r_ν (S26) [m/s] Q7.24 */
    q16_t rd[2];         /* ṙ or ṙ_ν [m/s²] Q15.16 */
    q24_t sigma[2];      /* σ = r − ṗ_e (S23/S24) or r_ν − ν (S26) [m/s] Q7.24 */
    q24_t nu[2];         /* S26: ν, the velocity estimate [m/s] Q7.24 */
    q24_t ptil[2];       /* S26: p̃ = p̂ − p_e [m] Q7.24 */
    q24_t phat_d[2];     /* S26: dp̂/dt [m/s] Q7.24 */
    q16_t kappa_d[2];    /* S26: κ̇ [m/s²] Q15.16 */
    q16_t vrho[2];       /* ϱ [rad/s] Q15.16 */
    q16_t vrho_d[2];     /* ϱ̇ (or ϱ_ν) [rad/s²] Q15.16 */
    q16_t qnu[2];        /* S26: q_ν = J⁻¹ ν [rad/s] Q15.16 */
    q16_t t_model[2];    /* Y π [N·m] Q15.16 */
    q24_t pi[MODE5_NPI]; /* π used this tick (π̂ for S24) Q7.24 */
} mode5_pb_tm_t;

typedef struct {
    int64_t fint[2];          /* ∫Δf [N·s] Q16.48 */
    int64_t pihat[MODE5_NPI]; /* S24: π̂ Q16.48 */
    int64_t phat[2];          /* S26: p̂ [m] Q16.48 */
    int64_t kappa[2];         /* S26: κ [m/s] Q16.48 */
    lpf2_state_t elp[2];      /* S24 adapt_match: F's biquad states (rad/s Q24) */
    q24_t vrho_prev[2];       /* S24 adapt_match: ϱ of the previous tick [rad/s] Q24 */
    q16_t vrho_f[2];          /* S24 adapt_match: F(ϱ) this tick [rad/s] Q16 (telemetry) */
    mode_tm_t tm;             /* shared telemetry (pe, ve (not S26), dp, df, ucmd, tau) */
    mode5_pb_tm_t t5;
} mode5_pb_state_t;

/* 0 if usable; mode_arm_check codes; −20 bad variant; −21 k_Pp ≤ 0, k_Ip < 0 or int_max ≤ 0;
 * −22 λ1 ≤ 0 or λ2 < 0; −23 S26: k_O ≤ 0 or (k_Pp + k_O)·T ≥ 1; −24 S24: some Γ_j < 0;
 * −25 inv_kr2 outside [0, 1] or πE·inv_kr2 ≠ arm.dyn.pi_ek (beyond 4 LSB). The stability
 * conditions themselves are checked by tools/gaincheck.py. */
int mode5_pb_config_check(const mode5_pb_config_t *cfg);

/* mode5_pb_pi_from_dyn: π = [πA πB πC πD πE πF1 πF2] of a dyn config (Q7.24). */
void mode5_pb_pi_from_dyn(const dyn_config_t *d, q24_t pi[MODE5_NPI]);

/*
 * mode5_pb_reset: start a run: ∫Δf = 0, π̂ = π(arm.dyn); S26: p̂ = p_e(in0), κ = 0. Only in0->q
 * is read. Scaling and overflow: copies into Q48 accumulators, exact.
 */
void mode5_pb_reset(const mode5_pb_config_t *cfg, mode5_pb_state_t *st, const mode_in_t *in0);

/*
 * mode5_regressor: the planar reference regressor Y(q, v, ϱ, ϱ̇) (book-spec §2.2, 2×7) with
 * Y π = B(q) ϱ̇ + C(q, v) ϱ + F ϱ, from s2 = sin q2, c2 = cos q2 (Q1.30), l1 [m] Q7.24, v, ϱ
 * [rad/s] and ϱ̇ [rad/s²] Q15.16. Entries Q15.16 in [rad/s²] (columns A, B, E), [m·rad/s²]
 * (C, D), [rad/s] (F1, F2).
 * Scaling and overflow: velocity products v_i ϱ_j and the sin/cos combinations are formed
 * exactly in int64 (Q46) and rounded once to Q16, then × l1 (Q24 → Q16, rounded); sums of
 * accelerations saturate at ±32768. Error ≤ 1.5 LSB per entry (2.3e-5).
 */
void mode5_regressor(q24_t l1, q30_t s2, q30_t c2, q30_t inv_kr2, const q16_t v[2],
                     const q16_t vr[2], const q16_t vrd[2], q16_t y[2][MODE5_NPI]);

/*
 * mode5_regressor_mul: τ = Y π [N·m] Q15.16 for π Q7.24. Scaling and overflow: each Y_ij π_j
 * exact in int64 and rounded to Q16, the 7 terms summed in int64 and saturated. Error ≤ 3.5 LSB.
 */
void mode5_regressor_mul(const q16_t y[2][MODE5_NPI], const q24_t pi[MODE5_NPI], q16_t tau[2]);

/*
 * mode5_pb_step: τ [N·m] Q15.16; returns MODE_ST_* bits (MODE_ST_SINGULAR when J⁻¹ was damped).
 * Scaling and overflow: k_Ip ∫Δf Q24×Q20 → Q24 [m/s]; ρ's integral part by fix_div (/k_Pp,
 * Q24); r, r_ν, ν, dp̂/dt Q24 (±128 m/s, saturating); ṙ, κ̇ Q16 (±32768 m/s²); ϱ, q_ν by dyn_jsolve
 * in Q24 then rounded to Q16 [rad/s]; ϱ̇ by dyn_jsolve in Q16; Y π as mode5_regressor_mul;
 * λ1 σ, λ2 ρ Q16×Q24 → Q16 [N]; Jᵀ by dyn_jt; B_p⁻¹ by dyn_minv/dyn_bp_inv (Q24), B_p⁻¹·(λ2(ρ − p̃))
 * Q24×Q16 → Q16; k_Pp k_O (Q16, saturating at 32768 1/s²) × p̃ → Q16. Adaptation: (Yᵀe)_j exact
 * Q32 in int64 (saturating), rounded to Q16, × Γ_j → Q16 rate, integrated by mode_integ.
 * adapt_match: ½(ϱ + ϱ_prev) in Q24 (int64 sum, exact halving with rounding), lpf2_step (Q24,
 * clamped to ±64 rad/s, vel.h), rounded to Q16.
 * All sums saturate.
 */
uint32_t mode5_pb_step(const mode5_pb_config_t *cfg, mode5_pb_state_t *st, const mode_in_t *in,
                       q16_t tau[2]);

#ifdef __cplusplus
}
#endif

#endif /* SCARA_MODE5_PASSIVITY_H */
