/*
 * mode_stiffadapt.h — force tracking with contact-stiffness adaptation, book scheme S20
 * (Ch.4 §3.1, (4.52)–(4.65)), with the corrected adaptation law (book-spec §9 erratum 1).
 *
 * S18's structure with the force loop (4.32) replaced by
 *   k_Ap p̈_c + k_Vp ṗ_c = φ                                            (4.52)
 *   f_c = k_Ap f̈_d + k_Vp ḟ_d + Δf                                     (4.54)
 *   φ = ε̂ f_c + (dε̂/dt) ψ           [printed "φ̇ = …"; corrected]        (4.57)
 *   ψ̇ + λ ψ = f_c,  λ > 0                                               (4.58)
 *   dε̂/dt = γ ψᵀ Δf,  γ > 0                                             (4.59)
 *   p_r = p_c + p_d, a_p = p̈_r + K_Dp (ṗ_r − ṗ_e) + K_Pp (p_r − p_e),
 *   τ = B J⁻¹(a_p − J̇q̇) + C q̇ + F q̇ + Jᵀ f                              (g ≡ 0)
 * ε = 1/k is the contact compliance, ε̂ its estimate (ε̂(0) = 1/k_design). With adapt = false,
 * ε̂ stays at eps0: the known-stiffness law (4.53) designed for k_design.
 * Property (4.64)–(4.65): Δf_n, Δḟ_n → 0 for an unknown k if λ < k_Vp/k_Ap (SPR). The book
 * does not claim ε̂ → ε. Units: k_Ap [s²], k_Vp [s], φ [m].
 *
 * Discrete cycle (book-spec S20 [S]): Δf; f_c; ε̂̇ = γ ψᵀΔf (ψ of the last tick); φ; p̈_c from
 * the current ṗ_c; inner loop; then ṗ_c += T p̈_c, p_c += T ṗ_c, ψ += T (f_c − λψ),
 * ε̂ += T ε̂̇ (clamped to [eps_min, eps_max]: ε̂ must stay a positive compliance; not in the
 * book, docs/modes.md §3).
 */
#ifndef SCARA_MODE_STIFFADAPT_H
#define SCARA_MODE_STIFFADAPT_H

#include "mode_common.h"

#ifdef __cplusplus
extern "C" {
#endif

typedef struct {
    mode_arm_t arm;
    bool adapt;      /* true: (4.57)–(4.59); false: fixed ε̂ = eps0, i.e. (4.53) */
    bool along_n;    /* Δf only along in->n (default false: the book's law) */
    q16_t kpp[2];    /* K_Pp inner loop [1/s²] Q15.16, > 0 */
    q16_t kdp[2];    /* K_Dp inner loop [1/s] Q15.16, > 0 */
    q24_t kap;       /* k_Ap [s²] Q7.24, > 0 */
    q24_t kvp;       /* k_Vp [s] Q7.24, ≥ 0 */
    q16_t lambda;    /* λ [1/s] Q15.16, > 0 (SPR: λ < k_Vp/k_Ap) */
    int32_t gamma;   /* γ [m/(N³·s²)] Q36 (book: 1e-4 → 6871948), ≥ 0 */
    int32_t eps0;    /* ε̂(0) = 1/k_design [m/N] Q40 (1/15000 → 73300775) */
    int32_t eps_min; /* ε̂ lower bound [m/N] Q40, > 0 */
    int32_t eps_max; /* ε̂ upper bound [m/N] Q40 (≤ 1.95e-3 m/N, i.e. k ≥ 512 N/m) */
} mode_stiffadapt_config_t;

typedef struct {
    int64_t pc[2];  /* p_c [m] Q16.48 */
    int64_t pcd[2]; /* ṗ_c [m/s] Q16.48 */
    int64_t psi[2]; /* ψ [N·s] Q16.48 */
    int64_t eps;    /* ε̂ [m/N] Q16.48 */
    mode_tm_t tm;   /* tm.eps_hat, psi, fc, phi: S20 terms */
} mode_stiffadapt_state_t;

/* 0 if usable; mode_arm_check codes; −22 K_Pp/K_Dp ≤ 0; −24 k_Ap ≤ 0 or k_Vp < 0;
 * −25 λ ≤ 0 or γ < 0; −26 ε bounds (0 < eps_min ≤ eps0 ≤ eps_max). λ < k_Vp/k_Ap is the
 * book's sufficient condition, not enforced here (it is checked and reported by the docs'
 * gain table and test_mode_stiffadapt). */
int mode_stiffadapt_config_check(const mode_stiffadapt_config_t *cfg);
/* init = reset: p_c = ṗ_c = ψ = 0, ε̂ = eps0. */
void mode_stiffadapt_init(const mode_stiffadapt_config_t *cfg, mode_stiffadapt_state_t *st);

/*
 * mode_stiffadapt_step: τ [N·m] Q15.16; returns MODE_ST_* bits.
 * Scaling and overflow: f_c = k_Ap f̈_d (Q24×Q16 → Q16) + k_Vp ḟ_d + Δf [N], saturating;
 * ψᵀΔf from int64 Q32 rounded to Q16 [N²·s] (saturating at ±32768); ε̂̇ = γ·(ψᵀΔf) Q36×Q16 →
 * Q36 [m/(N·s)] (saturating at ±31); φ = ε̂ f_c (Q40×Q16 → Q24) + ε̂̇ ψ (Q36×Q16 → Q24) [m];
 * p̈_c = (φ − k_Vp ṗ_c)/k_Ap by fix_div Q24/Q24 → Q16 [m/s²] (saturating); states in Q16.48
 * (ε̂ in Q48: T·ε̂̇ of 1e-14 m/N per tick is still 4 LSB); inner loop and inverse dynamics as
 * mode_inner_accel / dyn_invdyn.
 */
uint32_t mode_stiffadapt_step(const mode_stiffadapt_config_t *cfg, mode_stiffadapt_state_t *st,
                              const mode_in_t *in, q16_t tau[2]);

#ifdef __cplusplus
}
#endif

#endif /* SCARA_MODE_STIFFADAPT_H */
