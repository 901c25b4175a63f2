/*
 * fsens.h — force sensor scaling, sign convention and bias removal (tare).
 *
 * Sign convention (docs/controller.md §3): the controller works with the force the probe exerts
 * ON THE WORKPIECE, in the base frame. With fs_sign = −1 (default) the raw counts are taken to be
 * the force acting on the probe (what a wrist F/T sensor measures: the reaction of the
 * workpiece), so F = −raw · full_scale / 32768 − bias. Then θ = atan2(fy, fx) points into the
 * workpiece, the normal force fn = F·n is positive in contact, and a positive normal command
 * pushes harder.
 */
#ifndef SCARA_FSENS_H
#define SCARA_FSENS_H

#include <stdbool.h>
#include <stdint.h>

#include "fix.h"

typedef struct {
    int32_t n_per_count_q30; /* sign · full_scale / 32768 in Q30 (signed) */
    uint32_t tare_samples;   /* samples averaged by a tare, ≥ 1 */
} fsens_config_t;

typedef struct {
    q16_t bias[2];  /* [N] Q15.16, subtracted from the scaled force */
    int32_t sum[2]; /* tare: sum of raw counts (≤ 4096 · 32768 = 2^27) */
    uint32_t count; /* tare: samples summed so far */
    bool taring;    /* a tare is in progress */
} fsens_state_t;

/* fsens_config_init: returns false unless full_scale > 0, sign ±1, tare_samples in 1..4096. */
bool fsens_config_init(fsens_config_t *cfg, q16_t full_scale, int32_t sign, uint32_t tare_samples);
void fsens_reset(fsens_state_t *st);
/* fsens_tare_start: start averaging the next tare_samples fresh samples into the bias. */
void fsens_tare_start(fsens_state_t *st);

/*
 * fsens_scale: raw counts → [N] Q15.16 (sign applied, bias NOT removed).
 * Scaling and overflow: raw (int16) · Q30 gain → Q30 product in int64 (< 2^46), rounded to Q16;
 * |result| ≤ full_scale ≤ 1000 N, never saturates. Max error 0.5 LSB (the gain full_scale/2^15
 * is exact in Q30 for an even full_scale in Q16, else off by 2^-31 N per count).
 */
q16_t fsens_scale(const fsens_config_t *cfg, int16_t raw);

/*
 * fsens_step: one tick. If fresh, scales raw[2] and, during a tare, accumulates it. Writes the
 * bias-corrected force (the last fresh sample's when not fresh) to f[2]. Returns true in the tick in
 * which a tare completes (the new bias is already applied to f).
 * Scaling and overflow: bias = round(sum · gain / count) in Q16 with a 64-bit intermediate
 * (|sum · gain| < 2^27 · 2^30 ≤ 2^57); f = scaled − bias saturating.
 */
bool fsens_step(const fsens_config_t *cfg, fsens_state_t *st, const int16_t raw[2], bool fresh,
                q16_t f[2]);

#endif /* SCARA_FSENS_H */
