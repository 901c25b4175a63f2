/*
 * tframe.h — task-frame estimate (paper eq. 1): θ = atan2(fy, fx), the direction of the force
 * the probe exerts on the workpiece, i.e. the inward normal n = (cos θ, sin θ); the tangent is
 * t = (sin θ, −cos θ) (n turned by −90°, so that M0T(θ) = [t n] is a rotation).
 *
 * θ is meaningless when |F| ≈ 0: it is updated only in contact, with hysteresis on |F|
 * (contact above f_on, lost below f_off < f_on), held while out of contact, and its rate is
 * limited (corners of a workpiece turn the measured force faster than the arm can follow).
 */
#ifndef SCARA_TFRAME_H
#define SCARA_TFRAME_H

#include <stdbool.h>
#include <stdint.h>

#include "fix.h"

typedef struct {
    q16_t f_on;            /* [N] Q15.16 */
    q16_t f_off;           /* [N] Q15.16, < f_on */
    int32_t rate_max_bang; /* largest |Δθ| per tick, signed binary angle (2^31 = π), > 0 */
} tframe_config_t;

typedef struct {
    bang_t theta;      /* current estimate */
    bang_t theta_meas; /* last atan2(fy, fx) (valid in contact) */
    q16_t fmag;        /* |F| of the last step [N] */
    bool contact;      /* gate state */
    bool rate_limited; /* the last update was clipped by rate_max */
} tframe_state_t;

/* tframe_reset: θ = theta0 (e.g. the approach direction), out of contact. */
void tframe_reset(tframe_state_t *st, bang_t theta0);

/*
 * tframe_step: update with the force F = (fx, fy) [N] Q15.16. Returns st->theta.
 * Scaling and overflow: |F| by fix_hypot (exact 64-bit squares, saturating at INT32_MAX);
 * θ by fix_atan2 (≈3e-8 rad); the difference θmeas − θ is an exact wrapping binary angle,
 * clamped to ±rate_max_bang; θ += clamped difference wraps exactly.
 */
bang_t tframe_step(const tframe_config_t *cfg, tframe_state_t *st, q16_t fx, q16_t fy);

#endif /* SCARA_TFRAME_H */
