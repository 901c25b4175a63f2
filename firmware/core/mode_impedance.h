/*
 * mode_impedance.h — impedance control, book schemes S1, S10, S11 (Ch.2 §2.1, Ch.3 §2.1–2.3).
 *
 * MODE_IMP_S1 — inverse dynamics + resolved-acceleration motion control (2.22), (2.26), (2.33):
 *   a_p = p̈_d + K_Dp (ṗ_d − ṗ_e) + K_Pp (p_d − p_e),   τ = B J⁻¹(a_p − J̇q̇) + C q̇ + F q̇
 * MODE_IMP_S10 — impedance control with force measurement (3.17), (3.18):
 *   a_p = p̈_d + M_p⁻¹ (D_p (ṗ_d − ṗ_e) + K_p (p_d − p_e) − f),   τ = … + Jᵀ f
 * MODE_IMP_S11 — impedance with inner motion loop (3.24)–(3.27): the compliant frame p_c is
 * integrated from the impedance equation driven by the measured force,
 *   M_p Δp̈_dc + D_p Δṗ_dc + K_p Δp_dc = f,   Δp_dc = p_d − p_c                (3.25)
 *   p_c = p_d − Δp_dc,  ṗ_c = ṗ_d − Δṗ_dc,  p̈_c = p̈_d − Δp̈_dc
 * (the state is Δp_dc, not p_c: out of contact Δp_dc stays exactly 0, so the discretization of
 * the integrator adds no tracking error; integrating p_c itself would lag p_d by ≈ T·ṗ_d/2)
 *   a_p = p̈_c + K_Dp (ṗ_c − ṗ_e) + K_Pp (p_c − p_e),  τ = B J⁻¹(a_p − J̇q̇) + C q̇ + F q̇ + Jᵀ f
 * and the stiff inner loop tracks it, so motion out of contact is tracked accurately even with a soft
 * impedance and a wrong model (the inner error obeys Δp̈ + K_Dp Δṗ + K_Pp Δp = d).
 * Gravity: none (g ≡ 0, vertical joint axes).
 *
 * Start: mode_impedance_reset(cfg, st, Δp_dc(0), Δṗ_dc(0)) — the book leaves the initial
 * compliant frame open; zeros give p_c(0) = p_d(0), ṗ_c(0) = ṗ_d(0) [S]; for a bumpless start
 * from rest use Δp_dc(0) = p_d(0) − p_e, Δṗ_dc(0) = ṗ_d(0).
 */
#ifndef SCARA_MODE_IMPEDANCE_H
#define SCARA_MODE_IMPEDANCE_H

#include "mode_common.h"

#ifdef __cplusplus
extern "C" {
#endif

typedef enum { MODE_IMP_S1 = 1, MODE_IMP_S10 = 10, MODE_IMP_S11 = 11 } mode_imp_variant_t;

typedef struct {
    mode_arm_t arm;
    int32_t variant;  /* mode_imp_variant_t */
    q16_t mp[2];      /* M_p impedance mass [kg] Q15.16, diagonal, > 0 (S10, S11) */
    int32_t dp[2][2]; /* D_p impedance damping [N·s/m] Q19.12 (S10, S11) */
    int32_t kp[2][2]; /* K_p impedance stiffness [N/m] Q19.12 (S10, S11) */
    q16_t kpp[2];     /* K_Pp inner-loop stiffness [1/s²] Q15.16, diagonal, > 0 (S1, S11) */
    q16_t kdp[2];     /* K_Dp inner-loop damping [1/s] Q15.16, diagonal, > 0 (S1, S11) */
} mode_impedance_config_t;

typedef struct {
    int64_t e[2];  /* Δp_dc = p_d − p_c [m] Q16.48 (S11) */
    int64_t ed[2]; /* Δṗ_dc [m/s] Q16.48 (S11) */
    mode_tm_t tm;
} mode_impedance_state_t;

/* 0 if usable; mode_arm_check codes; −20 bad variant; −21 M_p ≤ 0; −22 K_Pp or K_Dp ≤ 0. */
int mode_impedance_config_check(const mode_impedance_config_t *cfg);
void mode_impedance_init(const mode_impedance_config_t *cfg, mode_impedance_state_t *st);
/* Start the compliant frame at Δp_dc = e0 [m] Q24, Δṗ_dc = ed0 [m/s] Q24 (S11). */
void mode_impedance_reset(const mode_impedance_config_t *cfg, mode_impedance_state_t *st,
                          const q24_t e0[2], const q24_t ed0[2]);

/*
 * mode_impedance_step: τ [N·m] Q15.16; returns MODE_ST_* bits.
 * Scaling and overflow: errors Q24 (saturating ±128 m, m/s); D_p, K_p products Q12×Q24 →
 * Q16 [N] (int64, rounded, saturating); M_p⁻¹(·) by fix_div Q16/Q16 → Q16 [m/s²] (saturating;
 * M_p > 0 checked); K_Pp, K_Dp products Q16×Q24 → Q16; inverse dynamics as dyn_invdyn;
 * Δp_dc, Δṗ_dc in Q16.48 accumulators (semi-implicit Euler), saturating at ±16384 m (m/s).
 * Error vs the double reference: docs/modes.md §4 (bound asserted in test_mode_impedance).
 */
uint32_t mode_impedance_step(const mode_impedance_config_t *cfg, mode_impedance_state_t *st,
                             const mode_in_t *in, q16_t tau[2]);

#ifdef __cplusplus
}
#endif

#endif /* SCARA_MODE_IMPEDANCE_H */
