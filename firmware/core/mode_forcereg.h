/*
 * mode_forcereg.h — force regulation, book schemes S14 and S15 (Ch.4 §1, (4.1)–(4.10)).
 *
 * MODE_FREG_S14 — static model-based compensation (2.92), (4.1), (4.5):
 *   τ = Jᵀ [ f_d + k_Fp Δf + k_Ip ∫Δf + k_Pp (p_c0 − p_e) ] − K_D q̇
 * MODE_FREG_S15 — dynamic model-based compensation (3.17), (4.9):
 *   a_p = −K_Dp ṗ_e + K_Pp (p_c0 − p_e) + k_Fp Δf + k_Ip ∫Δf,
 *   τ = B J⁻¹(a_p − J̇q̇) + C q̇ + F q̇ + Jᵀ f;   stable iff k_Ip < k_Dp (k_Pp/k + k_Fp)
 * Property (4.7): f_∞ = f_d (integral action), for f_d ∥ n.
 *
 * Erratum 7 (book-spec §9): (4.5) as printed makes p_c absolute (pulling the EE to the base
 * origin); the book's experiment assigns no trajectory from the initial pose, so p_c is offset
 * by p_c0 = p_e(0): mode_forcereg_reset(cfg, st, p_e at the start).
 * With that, S14 is exactly S16 with the constant p_d = p_c0, and S15 is S17 with p_d = p_c0,
 * ṗ_d = p̈_d = 0 — which is how this module is built (on mode_parallel). Gravity: none (g ≡ 0).
 */
#ifndef SCARA_MODE_FORCEREG_H
#define SCARA_MODE_FORCEREG_H

#include "mode_parallel.h"

#ifdef __cplusplus
extern "C" {
#endif

typedef enum { MODE_FREG_S14 = 14, MODE_FREG_S15 = 15 } mode_freg_variant_t;

typedef struct {
    int32_t variant;            /* mode_freg_variant_t */
    mode_parallel_config_t par; /* gains: S14 uses the S16 fields (kp_nm, kd_j, kfp, kip,
                                   int_max), S15 the S17 fields (kpp, kdp, kfp, kip, int_max);
                                   par.variant is ignored (set from variant) */
} mode_forcereg_config_t;

typedef struct {
    q24_t pc0[2]; /* p_c0 [m] Q7.24 (the pose held) */
    mode_parallel_state_t par;
} mode_forcereg_state_t;

/* 0 if usable; −20 bad variant; else mode_parallel_config_check codes. */
int mode_forcereg_config_check(const mode_forcereg_config_t *cfg);
void mode_forcereg_init(const mode_forcereg_config_t *cfg, mode_forcereg_state_t *st);
/* Start: hold p_c0 [m] Q24 (normally p_e at the start), integrator cleared. */
void mode_forcereg_reset(const mode_forcereg_config_t *cfg, mode_forcereg_state_t *st,
                         const q24_t pc0[2]);

/* mode_forcereg_step: τ [N·m] Q15.16; returns MODE_ST_* bits; telemetry in st->par.tm (tm.pc =
 * p_c0). Scaling and overflow: as mode_parallel_step (in->pd, pd_d, pd_dd are ignored). */
uint32_t mode_forcereg_step(const mode_forcereg_config_t *cfg, mode_forcereg_state_t *st,
                            const mode_in_t *in, q16_t tau[2]);

#ifdef __cplusplus
}
#endif

#endif /* SCARA_MODE_FORCEREG_H */
