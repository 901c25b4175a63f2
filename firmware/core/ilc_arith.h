/*
 * ilc_arith.h — exact integer arithmetic of the learners' per-tick paths, fast on a Cortex-M4
 * (issue 17: ≤ 10 000 instructions per ctl_step). Each returns exactly what the general
 * function named returns, for every input: a square root and a division have one integer
 * result, so only the cost changes. The fast branches avoid the M4's slow cases: the 64-bit
 * digit-by-digit root fix_hypot had (≈ 360 instructions; fix_isqrt64 has had a fast path since,
 * docs/pil.md) and the 64-bit division library call
 * (__aeabi_uldivmod, ≈ 100–500). tests/unit/test_ilc_path.c (test_search_arith_exact) checks
 * each against the general one on edge and random inputs.
 */
#ifndef SCARA_ILC_ARITH_H
#define SCARA_ILC_ARITH_H

#include <stdint.h>

#include "fix.h"

#ifdef __cplusplus
extern "C" {
#endif

/*
 * ilc_root_round32: √sq rounded to nearest (ties cannot occur), as fix_hypot rounds: the floor
 * root r, plus 1 when sq − r² > r. Scaling and overflow: 32-bit digit-by-digit root, ≤ 31
 * steps; result ≤ 65536.
 */
uint32_t ilc_root_round32(uint32_t sq);

/* ilc_hypot: fix_hypot(a, b); by ilc_root_round32 when |a|, |b| < 46340 (a² + b² < 2^32). */
int32_t ilc_hypot(int32_t a, int32_t b);

/*
 * ilc_frac: ⌊num·2^bits / den⌋ for 0 ≤ num < den, bits ≤ 31, num < 2^(63 − bits) (the fraction
 * of a ratio below 1, e.g. bits = 16: Q16). Scaling and overflow: when den < 2^31, `bits`
 * shift-and-subtract steps in 32 bits (the remainder stays below den, so twice it fits); else the
 * 64-bit division (num·2^bits < 2^63). Inline (in the search it runs on the worst tick).
 */
static inline uint32_t ilc_frac(uint64_t num, uint64_t den, uint32_t bits)
{
    if (den >= ((uint64_t)1 << 31)) {
        return (uint32_t)((num << bits) / den);
    }
    uint32_t r = (uint32_t)num; /* r < den < 2^31: 2r fits */
    const uint32_t d = (uint32_t)den;
    uint32_t q = 0u;
    for (uint32_t k = 0u; k < bits; ++k) {
        r <<= 1;
        q <<= 1;
        if (r >= d) {
            r -= d;
            q |= 1u;
        }
    }
    return q;
}

/* ilc_div_round: fix_div_round64(num, den) (ties away from zero; 0 for den ≤ 0); by the 32-bit
 * divide when den ≤ INT32_MAX and |num| + den/2 < 2^32. */
int64_t ilc_div_round(int64_t num, int64_t den);

#ifdef __cplusplus
}
#endif

#endif /* SCARA_ILC_ARITH_H */
