/*
 * ilc_arith.c — exact integer arithmetic of the learners' per-tick paths. See ilc_arith.h.
 */
#include "ilc_arith.h"

#define ROOT32_MAX 46340u /* |a|, |b| below this: a² + b² < 2^32 */

uint32_t ilc_root_round32(uint32_t sq)
{
    uint32_t rem = sq;
    uint32_t root = 0u;
    uint32_t bit = 1u << 30;
    while (bit > rem) { /* ≤ 15 steps: the highest power of four ≤ sq */
        bit >>= 2;
    }
    while (bit != 0u) { /* ≤ 16 steps */
        const uint32_t t = root + bit;
        root >>= 1;
        if (rem >= t) {
            rem -= t;
            root += bit;
        }
        bit >>= 2;
    }
    /* root = ⌊√sq⌋ and rem = sq − root²: round up iff sq − root² > root */
    return (rem > root) ? root + 1u : root;
}

static uint32_t mag32(int32_t v)
{
    return (v < 0) ? 0u - (uint32_t)v : (uint32_t)v;
}

int32_t ilc_hypot(int32_t a, int32_t b)
{
    const uint32_t ua = mag32(a);
    const uint32_t ub = mag32(b);
    if (ua >= ROOT32_MAX || ub >= ROOT32_MAX) {
        return fix_hypot(a, b);
    }
    return (int32_t)ilc_root_round32(ua * ua + ub * ub); /* ≤ 2·46339² < 2^32 */
}

int64_t ilc_div_round(int64_t num, int64_t den)
{
    const uint64_t n = (num < 0) ? (uint64_t)0 - (uint64_t)num : (uint64_t)num;
    if (den <= 0 || den > INT32_MAX || n > (uint64_t)UINT32_MAX - (uint64_t)den / 2u) {
        return fix_div_round64(num, den);
    }
    const uint32_t q = ((uint32_t)n + (uint32_t)den / 2u) / (uint32_t)den;
    return (num < 0) ? -(int64_t)q : (int64_t)q;
}
