/*
 * fixconv.h — double ↔ fixed-point conversions for tests and host tools only.
 * Never include this from firmware/core (the core has no floating point).
 *
 * Rounding: to nearest, ties away from zero (as the core's fix_mul); out-of-range values
 * saturate to the type's limits, so a test can see saturation instead of UB.
 */
#ifndef SCARA_FIXCONV_H
#define SCARA_FIXCONV_H

#include <math.h>
#include <stdint.h>

#include "fix.h"

#define FIXCONV_PI 3.14159265358979323846
#define FIXCONV_TWO_POW32 4294967296.0

/* x · 2^q rounded and saturated to int32 */
static inline int32_t fixconv_to_q(double x, int q)
{
    const double v = round(ldexp(x, q));
    if (!(v < 2147483647.5)) {
        return (v != v) ? 0 : INT32_MAX; /* NaN → 0 */
    }
    if (v < -2147483648.0) {
        return INT32_MIN;
    }
    return (int32_t)v;
}

/* v / 2^q */
static inline double fixconv_from_q(int64_t v, int q)
{
    return ldexp((double)v, -q);
}

static inline q30_t fixconv_q30(double x)
{
    return fixconv_to_q(x, 30);
}
static inline q24_t fixconv_q24(double x)
{
    return fixconv_to_q(x, 24);
}
static inline q16_t fixconv_q16(double x)
{
    return fixconv_to_q(x, 16);
}
static inline double fixconv_from_q30(q30_t v)
{
    return fixconv_from_q(v, 30);
}
static inline double fixconv_from_q24(q24_t v)
{
    return fixconv_from_q(v, 24);
}
static inline double fixconv_from_q16(q16_t v)
{
    return fixconv_from_q(v, 16);
}

/* Q0.15 duty from a double in [−1, 1), saturated */
static inline q15_t fixconv_q15(double x)
{
    const int32_t v = fixconv_to_q(x, 15);
    return (q15_t)(v > INT16_MAX ? INT16_MAX : (v < INT16_MIN ? INT16_MIN : v));
}
static inline double fixconv_from_q15(q15_t v)
{
    return fixconv_from_q(v, 15);
}

/* radians (any value) → binary angle, rounded, wrapped modulo one turn */
static inline bang_t fixconv_bang(double rad)
{
    double turns = rad / (2.0 * FIXCONV_PI);
    turns -= floor(turns); /* [0, 1) */
    double v = round(turns * FIXCONV_TWO_POW32);
    if (v >= FIXCONV_TWO_POW32) {
        v -= FIXCONV_TWO_POW32;
    }
    return (bang_t)v;
}

/* binary angle → radians in [0, 2π) */
static inline double fixconv_rad(bang_t a)
{
    return (double)a * (2.0 * FIXCONV_PI / FIXCONV_TWO_POW32);
}

/* signed binary angle (2^31 = π) → radians in [−π, π) */
static inline double fixconv_rad_s32(int32_t a)
{
    return (double)a * (FIXCONV_PI / 2147483648.0);
}

/* the difference a − b of two angles in radians, wrapped to [−π, π] */
static inline double fixconv_angle_err(double a, double b)
{
    return remainder(a - b, 2.0 * FIXCONV_PI);
}

#endif /* SCARA_FIXCONV_H */
