/*
 * mode_contour.h — a contour-following motion reference for the book's modes (issue 20,
 * docs/modes-contour.md): p_d advances along the tangent of the task-frame estimate (the hybrid
 * controller's, tframe.h: θ from the measured force, gated, held out of contact and rate limited
 * at corners) at the slide speed, and sits inside the estimated surface along the normal by the
 * depth that gives the force set-point at the expected stiffness.
 *
 * Per tick, with n = (cos θ, sin θ) (probe → workpiece), t = (sin θ, −cos θ) and the measured
 * tip position p_e, normal force f_n = nᵀf ≥ 0 and expected contact stiffness k:
 *
 *   p_s  = p_e − (f_n / k) n                  surface point under the probe (the probe sits
 *                                              f_n/k deep in a surface of stiffness k)
 *   ℓ    = clamp(tᵀ(c − p_s) + Δs, ±lead_max)  the reference's tangential lead over the probe
 *   c    = p_s + ℓ t                           the reference point on the surface
 *   p_d  = c + d n                             d = the inward offset (ctl_modes: f̄ (1/k + 1/K))
 *
 * Δs = ṡ T is this tick's advance (ctl_modes' trapezoidal ṡ). c is re-anchored to the surface
 * under the probe every tick (so it neither drifts off a curved surface nor runs away from a
 * probe that lags: the lead is bounded), and it turns with θ, which tframe limits in rate — the
 * hybrid controller's corner handling. Out of contact (tframe's gate open: |F| < tf_f_off)
 * c is held (no advance, no re-anchoring: the last surface point), so the mode presses toward
 * the last known surface; ctl counts the loss and re-approaches as for the hybrid mode
 * (trk_lost_ticks, trk_reapproach_max).
 * The inward offset d (mode_contour_depth): a position-regulating law of stiffness K (S8: K_P,
 * S10/S11: K_p) at rest on a surface of stiffness k gives f = k K/(k + K) · depth, so
 * depth = f (1/k + 1/K); a force law or a motion servo (S1) has no stiffness of its own
 * (1/K = 0): p_d at f/k, where the force set-point and the position reference agree.
 */
#ifndef SCARA_MODE_CONTOUR_H
#define SCARA_MODE_CONTOUR_H

#include <stdbool.h>
#include <stdint.h>

#include "fix.h"

#ifdef __cplusplus
extern "C" {
#endif

/* MODE_CT_* status bits of a step */
#define MODE_CT_LOST 1U     /* out of contact: c held */
#define MODE_CT_LEAD_LIM 2U /* the lead reached ±lead_max: the advance was cut */

typedef struct {
    int32_t inv_k;  /* 1/k, k = expected contact stiffness [m/N] Q40 (k ≥ 513 N/m) */
    q24_t lead_max; /* largest |ℓ| [m] Q7.24, > 0 */
} mode_contour_config_t;

typedef struct {
    q24_t c[2];    /* reference point on the estimated surface [m] Q7.24 */
    q24_t lead;    /* ℓ = tᵀ(c − p_s) of the last tick [m] Q7.24 */
    q24_t ps[2];   /* p_s of the last tick in contact [m] */
    int64_t path;  /* Σ accepted advance [m] Q16.48 (the distance c went along the contour) */
    uint32_t lost; /* consecutive ticks out of contact */
    uint32_t st;   /* MODE_CT_* of the last step */
} mode_contour_state_t;

typedef struct {
    q24_t pe[2];  /* measured tip position p_e [m] Q7.24 */
    q16_t fn;     /* normal force nᵀf [N] Q15.16 (negative values are taken as 0) */
    q30_t cn, sn; /* n = (cos θ, sin θ), unit Q1.30 (tframe) */
    bool contact; /* tframe's contact gate */
    q24_t ds;     /* advance of this tick Δs [m] Q7.24 (any sign) */
    q24_t depth;  /* inward offset d [m] Q7.24 */
} mode_contour_in_t;

/*
 * mode_contour_config: from the expected stiffness k [N/m] (513 ≤ k < 2^31) and lead_max [m]
 * (> 0). Returns 0, −1 (k out of range) or −2 (lead_max ≤ 0). One 64-bit division (start-up).
 */
int mode_contour_config(mode_contour_config_t *cfg, int32_t k_npm, q24_t lead_max);

/*
 * mode_contour_depth: f (1/k + 1/K) [m] Q7.24 for a force f [N] Q15.16 (≤ 0 → 0) and the law's
 * own stiffness K [N/m] Q19.12 (≤ 0: none, 1/K = 0), capped at cap [m]. One 64-bit division
 * when K > 0: call it at a contact, not every tick.
 * Scaling and overflow: f/k as Q16 × Q40 >> 32 in int64 (|f| < 2^15 N, inv_k < 2^31: exact
 * below 2^62); f/K as (f << 20) / K rounded; the sum saturates, then the cap.
 */
q24_t mode_contour_depth(const mode_contour_config_t *cfg, q16_t f, int32_t k_law_q12, q24_t cap);

/* mode_contour_reset: c = p_s of the contact (lead 0), path 0. */
void mode_contour_reset(const mode_contour_config_t *cfg, mode_contour_state_t *st,
                        const q24_t pe[2], q16_t fn, q30_t cn, q30_t sn);

/*
 * mode_contour_step: one tick → p_d [m] Q7.24; returns the accepted advance [m] Q7.24 (between
 * 0 and Δs: less when the lead was cut, 0 out of contact) and sets st->st.
 * Scaling and overflow: f_n/k as in mode_contour_depth; products of Q24 lengths with Q30 unit
 * components rounded to Q24 (≤ 1 LSB each); tᵀ(c − p_s) summed in int64; all sums saturate
 * (±128 m); path integrates in Q16.48 (saturating at ±2^62).
 */
q24_t mode_contour_step(const mode_contour_config_t *cfg, mode_contour_state_t *st,
                        const mode_contour_in_t *in, q24_t pd[2]);

#ifdef __cplusplus
}
#endif

#endif /* SCARA_MODE_CONTOUR_H */
