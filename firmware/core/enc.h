/*
 * enc.h — incremental encoder decoding: raw motor-side counter → joint binary angle.
 *
 * The bus delivers each joint's raw quadrature counter (enc_counter_bits wide, wrapping). The
 * joint angle is zero + dir · counts · 2π / (ppr · quad · gear), kept modulo one joint turn, so
 * the counter may wrap any number of times. Paper: 2000 ppr, ×4, Harmonic Drive 1/100 →
 * 800 000 counts per joint turn, 7.85e-6 rad per count.
 */
#ifndef SCARA_ENC_H
#define SCARA_ENC_H

#include <stdbool.h>
#include <stdint.h>

#include "fix.h"

typedef struct {
    uint32_t counts_per_rev;     /* counts per joint turn (ppr · quad · gear), 1 .. 2^29 */
    uint64_t bang_per_count_q16; /* 2^48 / counts_per_rev, rounded: bang per count in Q16 */
    uint32_t counter_mask;       /* 2^bits − 1 */
    uint32_t counter_half;       /* 2^(bits−1): deltas ≥ this are negative */
    int32_t dir;                 /* +1 or −1 */
    bang_t zero;                 /* joint angle at raw counter 0 */
} enc_config_t;

typedef struct {
    uint32_t raw_prev; /* last raw counter value */
    uint32_t pos;      /* counts in [0, counts_per_rev) from raw 0, direction applied */
    bool init;         /* raw_prev is valid */
} enc_state_t;

/* enc_config_init: fill cfg; returns false if a value is out of its domain (counts_per_rev 0 or
 * > 2^29, bits not in 8..32, dir not ±1). */
bool enc_config_init(enc_config_t *cfg, uint32_t ppr, uint32_t quad, uint32_t gear,
                     uint32_t counter_bits, int32_t dir, bang_t zero);

/* enc_reset: forget the previous sample (the next one initialises pos from the raw value). */
void enc_reset(enc_state_t *st);

/*
 * enc_step: take one raw counter sample. Returns the counts moved since the previous sample
 * (signed, direction applied; 0 for the first sample) and writes the joint angle to *q.
 * Scaling and overflow: the delta is the raw difference modulo 2^bits, sign-extended from bits
 * (so |delta| < 2^(bits−1) counts between two samples is decoded correctly); pos is kept modulo
 * counts_per_rev exactly (integer); angle = zero + round(pos · bang_per_count_q16 / 2^16), a
 * 49-bit product, error ≤ 0.5 bang (7.3e-10 rad)
 * plus the rounding of bang_per_count_q16 (≤ counts_per_rev · 2^-17 bang, < 7 bang at 800 000).
 */
int32_t enc_step(const enc_config_t *cfg, enc_state_t *st, uint32_t raw, bang_t *q);

/* enc_angle: the joint angle of the current pos (as written by enc_step). */
bang_t enc_angle(const enc_config_t *cfg, const enc_state_t *st);

#endif /* SCARA_ENC_H */
