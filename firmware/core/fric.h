/*
 * fric.h — joint friction compensation f̂ of paper eq. 2: Coulomb + Stribeck + viscous, smooth
 * near zero.
 *
 *   f̂(q̇) = (fc + fh · exp(−(q̇/vs)²)) · sat(q̇ / eps) + fv · q̇,  sat(x) = clamp(x, −1, 1)
 *
 * fh = fs − fc is the Stribeck hump: the friction of a Harmonic Drive at low sliding velocity is
 * above its Coulomb level (breakaway fs at q̇ → 0, decaying over vs). fh = 0 (the default):
 * Coulomb + viscous only, the form before session 3. The Gaussian decay is the plant's (sim/plant.cc) and the
 * common identified form (Armstrong-Hélouvry); on a real arm fs and vs come from a slow
 * constant-velocity sweep (docs/parameters.md).
 * The linear ramp over |q̇| < eps avoids the chatter a sign function gives at velocity reversals
 * (paper §III-C names static friction at reversals as a main error source; a smooth ramp trades a
 * little compensation near zero for no limit cycle from the quantised velocity).
 *
 * Which velocity f̂ is computed from (parameter fric_src, docs/controller.md §7):
 *   FRIC_SRC_MEASURED  the measured (filtered) joint velocity q̇ — the paper's f̂(q̇). On a
 *                      falling friction characteristic (Stribeck) its slope fc/eps adds to the
 *                      plant's negative damping near q̇ = 0: anti-damping (docs/tuning.md §1).
 *   FRIC_SRC_COMMANDED the joint velocity the controller is commanding, q̇_c = J⁻¹ v̄ with v̄ the
 *                      task-space velocity reference (v̄t t + v̄n n), or the joint trajectory's
 *                      q̇_ref in the return phase, J⁻¹ ṗ_d in the book modes (law_hybrid.c, law_return.c, law_book.c): a
 *                      feedforward that does not feed the measured velocity back, so it adds no
 *                      damping of either sign.
 */
#ifndef SCARA_FRIC_H
#define SCARA_FRIC_H

#include <stdint.h>

#include "fix.h"
#include "kin.h"

typedef enum {
    FRIC_SRC_MEASURED = 0,  /* f̂(q̇), q̇ measured */
    FRIC_SRC_COMMANDED = 1, /* f̂(q̇_c), q̇_c = J⁻¹ v̄ (or the return trajectory's q̇_ref) */
} fric_src_t;

typedef struct {
    q16_t fc;        /* Coulomb [N·m] Q15.16, ≥ 0 */
    q16_t fv;        /* viscous [N·m·s/rad] Q15.16, ≥ 0 */
    int32_t inv_eps; /* 1/eps [s/rad] Q15.16, > 0 */
    q16_t fh;        /* Stribeck hump fh = fs − fc [N·m] Q15.16, ≥ 0 (0: none) */
    int32_t inv_vs;  /* 1/vs [s/rad] Q15.16, > 0 */
} fric_config_t;

/* fric_config_init: inv_eps = 1/eps (eps [rad/s] Q15.16 > 0), no Stribeck hump (fh = 0). */
void fric_config_init(fric_config_t *cfg, q16_t fc, q16_t fv, q16_t eps);

/* fric_config_stribeck: the hump fh = fs − fc [N·m] Q15.16 (a negative one is held at 0) over the
 * Stribeck velocity vs [rad/s] Q15.16 > 0. */
void fric_config_stribeck(fric_config_t *cfg, q16_t fh, q16_t vs);

/*
 * fric_torque: f̂ for the joint velocity qd [rad/s] Q7.24 → [N·m] Q15.16.
 * Scaling and overflow: the ramp qd · inv_eps is rounded to Q24 (shift 16) and clamped to ±1
 * (saturating); the hump's argument x = qd · inv_vs (Q24, saturating; |x| ≥ 6 gives
 * exp(−x²) < 2.4e-16, taken as 0) squared to Q16, fh · exp(−x²) (shift 30) added to fc
 * (saturating); that level · ramp (shift 24) and fv · qd (shift 24) by fix_mul (rounded,
 * saturating); sum saturating. Error ≤ 5 LSB (the roundings of x², the hump, the level and the
 * ramp), i.e. < 1e-4 N·m (test_fric measures 7.5e-5 with fs − fc = 1.5 N·m, vs = 0.02 rad/s).
 */
q16_t fric_torque(const fric_config_t *cfg, int32_t qd_q24);

/* |det J| below which fric_qd_from_task divides by this instead: 2^-10 m² (Q24), i.e.
 * |sin q2| < 0.009 with 0.33 m links (the workspace limits keep q2 ≥ 10°, |det J| ≥ 0.019 m²).
 * A compile-time constant. */
#define FRIC_DET_MIN_Q24 ((int64_t)1 << 14)

/*
 * fric_qd_from_task: the joint velocity q̇ = J⁻¹ v that gives the tip velocity v [m/s] Q7.24
 * at the pose kp (kin_fk's Jacobian), [rad/s] Q7.24:
 *   q̇1 = (J22 vx − J12 vy) / det,  q̇2 = (J11 vy − J21 vx) / det,  det = J11 J22 − J12 J21.
 * Scaling and overflow: |J| ≤ l1 + l2 ≤ 4 m (Q24) and |v| < 128 m/s, so each product is exact
 * in int64 (< 2^59) and the numerators (Q48) < 2^60; det is rounded once to Q24 and its magnitude
 * held at ≥ FRIC_DET_MIN_Q24 (sign kept; near the singular poses the result is large but
 * finite); one 64-bit division per joint (Q48 / Q24 → Q24, rounded to nearest), saturated to
 * int32 (±128 rad/s). Error: the Jacobian's and det's rounding (≈ 1e-7 m over det J, i.e.
 * relative ≈ 1.3e-6 / |sin q2|; test_fric measures ≤ 7.5e-6 of |q̇| at q2 = 10°) plus 0.5 LSB.
 */
void fric_qd_from_task(const kin_pose_t *kp, const q24_t v[2], int32_t qd[2]);

#endif /* SCARA_FRIC_H */
