/*
 * mode_parallel.h — parallel force/position control, book schemes S16, S17, S18 (Ch.4 §2).
 * Scalar gains (K_x = k_x I) as the book requires for (4.17); f_d should be ∥ n.
 *
 * MODE_PAR_S16 — parallel regulator (4.11)–(4.13), no dynamic model on a horizontal SCARA:
 *   γ = k_Pp (p_d − p_e) + f_d + k_Fp Δf + k_Ip ∫Δf,   τ = Jᵀ γ − K_D q̇
 *   equilibrium (4.18)–(4.19): p_e,t = p_d,t, nᵀf = f_d,n.
 * MODE_PAR_S17 — parallel control with inverse dynamics (4.20):
 *   a_p = p̈_d + K_Dp (ṗ_d − ṗ_e) + K_Pp (p_d − p_e) + k_Fp Δf + k_Ip ∫Δf,
 *   τ = B J⁻¹(a_p − J̇q̇) + C q̇ + F q̇ + Jᵀ f;  normal force stable iff k_Ip < k_Dp(k_Pp/k + k_Fp)
 * MODE_PAR_S18 — full parallel composition (4.29)–(4.32):
 *   k_Ap p̈_c + k_Vp ṗ_c = Δf  (p_c(0) = 0, ṗ_c(0) = 0),  p_r = p_c + p_d (and derivatives),
 *   a_p = p̈_r + K_Dp (ṗ_r − ṗ_e) + K_Pp (p_r − p_e),  τ as S17;
 *   force dynamics (4.38) k_Ap k⁻¹ f̈_n + k_Vp k⁻¹ ḟ_n = Δf_n, independent of K_Pp, K_Dp.
 * Δf = f_d − f (projected on n when along_n; not in the book, docs/modes.md §3).
 * ∫Δf is integrated by forward Euler including the current sample (I_k = I_{k−1} + T Δf_k) and
 * clamped to ±int_max (anti-windup, not in the book). Gravity: none (g ≡ 0).
 */
#ifndef SCARA_MODE_PARALLEL_H
#define SCARA_MODE_PARALLEL_H

#include "mode_common.h"

#ifdef __cplusplus
extern "C" {
#endif

typedef enum { MODE_PAR_S16 = 16, MODE_PAR_S17 = 17, MODE_PAR_S18 = 18 } mode_par_variant_t;

typedef struct {
    mode_arm_t arm;
    int32_t variant; /* mode_par_variant_t */
    bool along_n;    /* force action only along in->n (default false: the book's law) */
    int32_t kp_nm;   /* S16: k_Pp [N/m] Q19.12, > 0 */
    q16_t kd_j[2];   /* S16: K_D joint damping [N·m·s/rad] Q15.16, ≥ 0 */
    q16_t kpp[2];    /* S17/S18: K_Pp [1/s²] Q15.16, > 0 */
    q16_t kdp[2];    /* S17/S18: K_Dp [1/s] Q15.16, > 0 */
    q16_t kfp;       /* S16: k_Fp [-]; S17: k_Fp [1/kg]; Q15.16, ≥ 0 */
    q16_t kip;       /* S16: k_Ip [1/s]; S17: k_Ip [1/(kg·s)]; Q15.16, ≥ 0 */
    q16_t int_max;   /* S16/S17: |∫Δf| limit per axis [N·s] Q15.16, > 0 */
    q16_t kap;       /* S18: k_Ap [kg] Q15.16, > 0 */
    q16_t kvp;       /* S18: k_Vp [N·s/m] Q15.16, ≥ 0 */
} mode_parallel_config_t;

typedef struct {
    int64_t fint[2]; /* ∫Δf [N·s] Q16.48 (S16, S17) */
    int64_t pc[2];   /* p_c [m] Q16.48 (S18) */
    int64_t pcd[2];  /* ṗ_c [m/s] Q16.48 (S18) */
    mode_tm_t tm;
} mode_parallel_state_t;

/* 0 if usable; mode_arm_check codes; −20 bad variant; −21 S16 k_Pp ≤ 0 or K_D < 0;
 * −22 K_Pp/K_Dp ≤ 0; −23 k_Fp or k_Ip < 0 or int_max ≤ 0; −24 k_Ap ≤ 0 or k_Vp < 0. */
int mode_parallel_config_check(const mode_parallel_config_t *cfg);
/* init = reset: integrators and p_c to 0 (the book's p_c(0) = 0). */
void mode_parallel_init(const mode_parallel_config_t *cfg, mode_parallel_state_t *st);

/*
 * mode_parallel_step: τ [N·m] Q15.16; returns MODE_ST_* bits.
 * Scaling and overflow: Δf Q16 (saturating); ∫Δf in Q16.48, clamped to ±int_max, read as
 * Q20 (±2048 N·s) for k_Ip ∫Δf (Q16×Q20 → Q16, rounded, saturating); k_Pp Δp as Q12×Q24 → Q16
 * [N]; S18: k_Vp ṗ_c Q16×Q24 → Q16 [N], p̈_c = (Δf − k_Vp ṗ_c)/k_Ap by fix_div Q16/Q16 → Q16
 * [m/s²]; p_c, ṗ_c in Q16.48 (semi-implicit Euler); inner loop and inverse dynamics as
 * mode_inner_accel / dyn_invdyn. All sums saturate.
 */
uint32_t mode_parallel_step(const mode_parallel_config_t *cfg, mode_parallel_state_t *st,
                            const mode_in_t *in, q16_t tau[2]);

#ifdef __cplusplus
}
#endif

#endif /* SCARA_MODE_PARALLEL_H */
