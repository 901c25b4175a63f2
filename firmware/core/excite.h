/*
 * excite.h — the excitation generator of the force-loop analysis (issue 14; docs/loop-analysis.md).
 *
 * A periodic multisine (Schroeder phases) that the hybrid law adds, while tracking, either to
 * the normal-force set-point (EXC_SETPOINT: r in fn_ref) or as a force disturbance along the
 * contact normal added to the Cartesian force command (EXC_DISTURB: d in F = u_t t + (u_n + d) n).
 * hil/loopan identifies the loop's frequency responses from it.
 *
 *   e(n) = Σ_i a · sin(2π k_i (n − n_0) / P + φ_i),   n_0 ≤ n < n_0 + N_per · P, else 0
 *
 *   P = EXC_PERIOD ticks (1024: at 1 kHz one period is 1.024 s, line spacing 0.977 Hz);
 *   k_i = k_lo + i · stride, i = 0 … L − 1: every harmonic of 1/(P · tick) in [f0, f1], or every
 *        stride-th one so that L ≤ EXC_MAX_LINES;
 *   a = amp_rms · √(2 / L): the signal's RMS is amp_rms;
 *   φ_i = −π i (i + 1) / L (Schroeder: crest factor ≈ 1.5 instead of √(2L) for equal phases);
 *   n_0 = the start delay, N_per = the duration in whole periods (at least 1).
 *
 * Periodic, so an analysis over whole periods has no leakage; a pure function of the tick count
 * (no state): the same n gives the same bits on every target. Off (EXC_OFF), exc_value is 0 and
 * law_hybrid.c adds nothing: the controller's bits are exactly those without the module.
 */
#ifndef SCARA_EXCITE_H
#define SCARA_EXCITE_H

#include <stdint.h>

#include "fix.h"

#define EXC_PERIOD_LOG2 10U
#define EXC_PERIOD (1U << EXC_PERIOD_LOG2) /* ticks per period of the multisine */
#define EXC_MAX_LINES 64U                  /* sines summed per tick at most */

typedef enum {
    EXC_OFF = 0,      /* no excitation (the default) */
    EXC_SETPOINT = 1, /* added to the normal-force set-point fn_ref [N] */
    EXC_DISTURB = 2,  /* added along the contact normal to the Cartesian force command [N] */
} exc_target_t;

typedef struct {
    uint8_t target;              /* exc_target_t */
    uint16_t n_lines;            /* L, 1 … EXC_MAX_LINES (0 when off) */
    uint16_t k_lo;               /* first harmonic (of 1/(P · tick)) */
    uint16_t stride;             /* harmonic step between lines, ≥ 1 */
    q16_t a_line;                /* amplitude of each line [N] Q15.16 */
    uint32_t delay_ticks;        /* n_0: start after this many ticks of tracking */
    uint32_t dur_ticks;          /* N_per · P */
    bang_t phase[EXC_MAX_LINES]; /* φ_i as binary angles */
} exc_config_t;

typedef enum {
    EXC_CFG_OK = 0,
    EXC_CFG_TARGET = 1,  /* target not one of exc_target_t */
    EXC_CFG_BAND = 2,    /* f0 ≥ f1, or no harmonic of 1/(P · tick) in [f0, f1] */
    EXC_CFG_NYQUIST = 3, /* f1 at or above half the tick rate */
} exc_cfg_status_t;

/*
 * exc_config_init: the lines, their amplitude and phases. target EXC_OFF gives an all-zero
 * configuration (returns EXC_CFG_OK, the other arguments unused). amp_rms [N], f0/f1 [Hz],
 * dur_s and delay_s [s]: Q15.16, ≥ 0 (the parameter table's ranges); tick_us > 0.
 * Scaling and overflow: k = f · P · tick_us / (2^16 · 10^6) in 64 bits (f < 2^31, P · tick_us
 * < 2^24); durations likewise rounded to whole ticks and periods (≤ 2^32 − 1 ticks, clamped);
 * a_line = ⌊√(2 amp² / L)⌋ with amp² in Q32 (< 2^62); φ_i = −(i (i+1) · 2^31 / L) mod 2^32.
 * Uses 64-bit divisions: call at start-up, not in the tick.
 */
exc_cfg_status_t exc_config_init(exc_config_t *cfg, uint8_t target, q16_t amp_rms, q16_t f0_hz,
                                 q16_t f1_hz, q16_t dur_s, q16_t delay_s, uint32_t tick_us);

/*
 * exc_value: e(n) [N] Q15.16 for n ticks since the start of tracking (0 outside
 * [n_0, n_0 + N_per · P) and when off).
 * Scaling and overflow: the phase of line i is (k_i · m) · 2^(32 − log2 P) + φ_i in uint32
 * (m = (n − n_0) mod P; the product wraps modulo one turn, which is exact); a_line (Q16) ·
 * sin (Q30) summed exactly in int64 over L ≤ 64 lines, one rounding to Q16, saturated:
 * |e| ≤ L · a_line ≤ √(2L) · amp_rms ≤ 11.4 amp_rms (Schroeder phases keep it near 1.5 amp_rms).
 * Cost: L calls of fix_sin.
 */
q16_t exc_value(const exc_config_t *cfg, uint32_t n);

#endif /* SCARA_EXCITE_H */
