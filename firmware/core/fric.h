/*
 * fric.h — joint friction compensation f̂(q̇) of paper eq. 2: Coulomb + viscous, smooth near zero.
 *
 *   f̂(q̇) = fc · sat(q̇ / eps) + fv · q̇,  sat(x) = clamp(x, −1, 1)
 * The linear ramp over |q̇| < eps avoids the chatter a sign function gives at velocity reversals
 * (paper §III-C names static friction at reversals as a main error source; a smooth ramp trades a
 * little compensation near zero for no limit cycle from the quantised velocity).
 */
#ifndef SCARA_FRIC_H
#define SCARA_FRIC_H

#include <stdint.h>

#include "fix.h"

typedef struct {
    q16_t fc;        /* Coulomb [N·m] Q15.16, ≥ 0 */
    q16_t fv;        /* viscous [N·m·s/rad] Q15.16, ≥ 0 */
    int32_t inv_eps; /* 1/eps [s/rad] Q15.16, > 0 */
} fric_config_t;

/* fric_config_init: inv_eps = 1/eps (eps [rad/s] Q15.16 > 0). */
void fric_config_init(fric_config_t *cfg, q16_t fc, q16_t fv, q16_t eps);

/*
 * fric_torque: f̂ for the joint velocity qd [rad/s] Q7.24 → [N·m] Q15.16.
 * Scaling and overflow: the ramp qd · inv_eps is rounded to Q24 (shift 16) and clamped to ±1
 * (saturating); fc · ramp (shift 24) and fv · qd (shift 24) by fix_mul (rounded, saturating);
 * sum saturating. Error ≤ 1 LSB + fc · 2^-25 (the ramp's rounding), i.e. < 3e-5 N·m.
 */
q16_t fric_torque(const fric_config_t *cfg, int32_t qd_q24);

#endif /* SCARA_FRIC_H */
