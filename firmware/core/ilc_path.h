/*
 * ilc_path.h — ILC of the normal-force set-point indexed by the position along the traced
 * contour (ilc_index = 1, the product default: ../shared/DESIGN.md §3.9, docs/ilc-path.md §8.4;
 * issue 15).
 *
 * The paper's learner (ilc.h) indexes the correction by (q2, θr); where the contour runs across
 * the arm's radius those hardly move and one cell covers millimetres of contour. This learner
 * stores, per cell of ILC_PATH_CELLS, the correction a[i] and the traced point P_i (x, y) of the
 * repetition that laid the cell down:
 *   - laying: the first repetition (and any repetition that runs past the stored end) lays a
 *     new cell each cell_m of travel from the contact start: P_n = P_{n−1} + cell_m·û towards
 *     the probe (so consecutive points are exactly cell_m apart, ≤ 0.25 mm by default).
 *   - locating (each tick): the nearest stored point within ±ILC_PATH_WINDOW cells of the last
 *     index, then the projection on the segment that holds the probe gives s = i + frac
 *     (cells, Q16). So a repetition that starts 5 mm early or late reads the same cells at the
 *     same places (the nearest point at the window's edge, not an end of the path: the window
 *     moves there and the tick is off path, "seeking"; farther than tol_m there: lost). Before
 *     the first point (an early start), farther than tol_m from the path,
 *     beyond the stored end with the store full, or while re-searching: "off path", no
 *     correction and nothing learned there. Lost in the middle (nearest point farther than
 *     tol_m), the whole path is searched again, ILC_PATH_SCAN cells per tick.
 *   - learning between repetitions (a_k = Q(a_{k−1} + ρ·g·e_{k−1}(· + L))): while tracking, the
 *     per-cell mean error ē(i) (e = fn_nominal − fn) of the learnable ticks (the control core
 *     passes learn = false during the force ramp, contact loss, re-approach and after a fault;
 *     and fn ≥ fn_contact_min). At the end of a repetition, spread over later ticks
 *     (ilc_path_commit_step, commit_cells per tick):
 *       pass 1  r(i) = a(i) + ρ(i)·g·ē_L(i), ē_L(i) = ē at i + L (L = lead, Q8 cells, linear
 *               interpolation; only cells with data), ρ the repeatability weight below;
 *       pass 2  a(i) = clamp(Σ_k h_k r(i+k) / Σ_k h_k, ±corr_limit), h_k = M − |k|,
 *               |k| < M (triangular, zero phase; the sum over the cells that exist);
 *       pass 3  clear the per-repetition sums.
 *     A faulted repetition changes nothing: its sums are cleared, the cells it laid dropped.
 *   - repeatability: d(i) = ē_L(i) + a(i) estimates the repeating disturbance at cell i (with
 *     a perfect force loop e = d − a); with d′ the last repetition's,
 *       ρ(i) = 1 − min(1, |d − d′| / max(|d| + |d′|, rep_floor))
 *     (1 where d repeats, 0 where it changes sign; 1 when there is no d′ yet or rep_floor = 0).
 *   - beyond ILC_PATH_CELLS·cell_m (3072 × 0.25 mm = 0.768 m): no cell is added, the rest of
 *     the contour is uncorrected and not learned (counted in ticks_beyond).
 *
 * Call sequence:
 *   ilc_path_config_check(&cfg, &err); ilc_path_init(&st);
 *   per repetition: ilc_path_run_start(&st) at its first tracking tick;
 *     every tracking tick: ilc_path_step(&cfg, &st, x, y, fn_meas, learn, &dfn)
 *     at its end: ilc_path_end_begin(&cfg, &st, faulted), then ilc_path_commit_step(&cfg, &st,
 *     n) each tick until it returns true (ilc_path_step returns ILC_ERR_BUSY meanwhile).
 *
 * sizeof(ilc_path_state_t) ≈ 61.5 KB (asserted ≤ 64 KiB; the control core holds it in a union
 * with the paper's ilc_state_t, one memory budget).
 */
#ifndef SCARA_ILC_PATH_H
#define SCARA_ILC_PATH_H

#include <stdbool.h>
#include <stdint.h>

#include "fix.h"
#include "ilc.h"

#ifdef __cplusplus
extern "C" {
#endif

#define ILC_PATH_CELLS 3072u /* cells; 20 bytes each */
#define ILC_PATH_WINDOW 16u /* ± cells searched around the last index each tick (4 mm at 0.25 mm) */
#define ILC_PATH_SCAN 32u   /* cells per tick of the full re-search when lost */
#define ILC_PATH_QF_MAX 32u   /* Q filter: M ≤ this (2M − 1 ≤ 63 taps) */
#define ILC_PATH_LEAD_MAX 64u /* lead ≤ this many cells */
#define ILC_PATH_D_NONE INT16_MIN
/* the cut-off of the triangular filter: |H| = 1/2 at f·M·Δ = 0.44295 (sinc² = 1/2), ·2^40 */
#define ILC_PATH_HALF_GAIN_Q40 487024795005LL

typedef struct {
    q16_t gain;           /* g [-] Q15.16, [0, 2] */
    q16_t fn_nominal;     /* nominal normal-force set-point [N] Q15.16, (0, 1000] */
    q16_t fn_contact_min; /* learn only while fn ≥ this [N] Q15.16, [0, fn_nominal] */
    q16_t corr_limit;     /* |a| ≤ this [N] Q15.16, (0, 100] */
    q24_t cell_m;         /* cell length [m] Q7.24, [1e-5, 2e-3] */
    q24_t tol_m;          /* off path when the nearest point is farther [m] Q7.24, [cell_m, 0.05] */
    uint32_t lead_q8;     /* lead L [cells] Q8, [0, ILC_PATH_LEAD_MAX·256] */
    uint16_t qf_m;        /* Q filter M [cells], [1, ILC_PATH_QF_MAX]; 1 = none */
    q16_t rep_floor;      /* repeatability denominator floor [N] Q15.16, [0, 100]; 0 = off */
    q24_t link1_m;        /* geometry the points were traced with (persistence check) */
    q24_t link2_m;
} ilc_path_config_t;

/* One cell. */
typedef struct {
    q24_t x;       /* traced point P_i [m] Q7.24 */
    q24_t y;       /* [m] Q7.24 */
    q16_t a;       /* learned correction [N] Q15.16 */
    int32_t esum;  /* this repetition: Σ e [N] Q19.12 (|e| ≤ 128 N; at most 4095 samples);
                     during the commit: r(i) of pass 1 [N] Q15.16 */
    uint16_t cnt;  /* this repetition: samples in esum (≤ 4095) */
    int16_t dprev; /* d of the last repetition with data [N] Q7.8; ILC_PATH_D_NONE = none */
} ilc_path_cell_t;

/* Where the probe is on the stored path (ilc_path_locate). */
typedef enum {
    ILC_PATH_ON = 0,   /* on the path: s valid */
    ILC_PATH_BEFORE,   /* before the first point (an early start) */
    ILC_PATH_LOST,     /* farther than tol_m from the nearest point (re-search started) */
    ILC_PATH_BEYOND,   /* past the stored end with the store full (uncorrected) */
    ILC_PATH_SCANNING, /* the full re-search is in progress */
    ILC_PATH_SEEKING,  /* the nearest point at the window's edge, within tol_m: the window moves
                          there (off path this tick) */
} ilc_path_where_t;

typedef struct {
    ilc_path_cell_t cell[ILC_PATH_CELLS];
    uint32_t n_cells;     /* cells stored (including those laid by this repetition) */
    uint32_t n_committed; /* cells of the committed table (what a repetition reads) */
    uint32_t cur;         /* cell of the last located tick */
    bool scanning;        /* full re-search in progress */
    uint32_t scan_pos;    /* next cell of the re-search */
    uint32_t scan_best;   /* nearest cell so far */
    int64_t scan_best_d2; /* its squared distance [m²] Q48 */
    /* commit */
    uint8_t commit_phase; /* 0 none, 1 r, 2 filter, 3 clear */
    bool commit_faulted;
    uint32_t commit_cursor;
    uint32_t commit_n; /* cells the clear pass covers */
    /* counters */
    uint32_t reps_learned;
    uint32_t reps_faulted;
    uint32_t ticks_learned; /* this repetition */
    uint32_t ticks_off;     /* this repetition: ticks before / lost / scanning */
    uint32_t ticks_beyond;  /* this repetition: ticks past a full store */
    /* last tick (telemetry) */
    int32_t last_s; /* s [cells] Q16 (−1 when off path) */
    uint8_t last_where;
    bool last_learned;
    q16_t last_delta; /* correction [N] */
    q16_t last_err;   /* e [N] */
} ilc_path_state_t;

#ifndef __cplusplus
_Static_assert(sizeof(ilc_path_state_t) <= 65536u, "path ILC state must fit 64 KiB");
#endif

typedef struct {
    const char *field; /* NULL when valid */
    int64_t value;
    int64_t min;
    int64_t max;
} ilc_path_cfg_error_t;

ilc_status_t ilc_path_config_check(const ilc_path_config_t *cfg, ilc_path_cfg_error_t *err);

/*
 * ilc_path_qf_m_from_cut: the filter length M for a −6 dB cut-off fc [cycles/mm] Q15.16 and a
 * cell of cell_m [m] Q7.24: M = round(0.44295 / (fc·Δ[mm])), clamped to [1, ILC_PATH_QF_MAX].
 * Scaling and overflow: 0.44295·2^40 / (fc·cell·1000) in 64 bits (denominator ≤ 2^53).
 */
uint16_t ilc_path_qf_m_from_cut(q16_t fc_per_mm, q24_t cell_m);

/*
 * ilc_path_lead_q8: the lead in cells Q8 from a delay [ms] at a speed [m/s] Q7.24:
 * round(delay·|v|·256 / (1000·cell)), clamped to ILC_PATH_LEAD_MAX·256.
 */
uint32_t ilc_path_lead_q8(uint32_t delay_ms, q24_t speed, q24_t cell_m);

/* Empty table (no path, no corrections), counters zero. */
void ilc_path_init(ilc_path_state_t *st);

/* A new repetition's first tracking tick: locate from the path's start. */
void ilc_path_run_start(ilc_path_state_t *st);

/*
 * ilc_path_locate: where (x, y) [m] Q7.24 falls on the stored path; lays new cells past the end
 * (at most 1 per tick, exactly cell_m apart: vt_set ≤ 0.2 m/s moves less than the default
 * 0.25 mm cell a tick; a probe that runs ahead is caught up on the next ticks).
 * *s_q16 = i + frac [cells] Q16 when ON.
 * Scaling and overflow: offsets in Q24 m (|Δ| < 2^31), squares and dot products in int64
 * (≤ 2^63 for |Δ| ≤ 2^31 per axis... |Δ| is limited to 2^30 = 64 m by saturation); frac =
 * dot·2^16/|seg|² (64-bit division), clamped to [0, 65535]. Cost: ≤ 2·ILC_PATH_WINDOW + 1
 * squared distances, or ILC_PATH_SCAN while re-searching (the worst tick's Cortex-M4
 * instructions: `make bench-ctl-m4`, docs/ilc-path.md).
 */
ilc_path_where_t ilc_path_locate(const ilc_path_config_t *cfg, ilc_path_state_t *st, q24_t x,
                                 q24_t y, int32_t *s_q16);

/*
 * ilc_path_step: one tracking tick. *delta_fn = the committed correction interpolated at s
 * (0 off path or beyond the committed cells); when learn and fn_meas ≥ fn_contact_min and on
 * path, e = fn_nominal − fn_meas is added to the cell floor(s). ILC_ERR_BUSY (and 0) while a
 * commit is in progress.
 * Scaling and overflow: e saturates at ±128 N, summed in Q12 (≤ 4095·2^19 < 2^31); the
 * interpolation a_j + (a_{j+1} − a_j)·frac in 64 bits, rounded.
 */
ilc_status_t ilc_path_step(const ilc_path_config_t *cfg, ilc_path_state_t *st, q24_t x, q24_t y,
                           q16_t fn_meas, bool learn, q16_t *delta_fn);

/* End of a repetition: start the commit (faulted: discard). ILC_ERR_BUSY if one is running. */
ilc_status_t ilc_path_end_begin(const ilc_path_config_t *cfg, ilc_path_state_t *st, bool faulted);

/*
 * ilc_path_commit_step: at most max_cells cell-steps of the commit (the filter pass costs
 * 2M − 1 multiply-adds a cell); true when done. The same result whatever max_cells is.
 * Scaling and overflow: ē = esum·16/cnt (Q12 → Q16, rounded); ē_L by Q8 interpolation in 64
 * bits; ρ Q16 = 65536 − |Δd|·65536/den (64-bit); r = a + g·ρ·ē_L saturating; the filter sum
 * Σ h·r ≤ M²·2^31 ≤ 2^41 in int64, divided by Σh rounded; a clamped to ±corr_limit.
 */
bool ilc_path_commit_step(const ilc_path_config_t *cfg, ilc_path_state_t *st, uint32_t max_cells);
bool ilc_path_committing(const ilc_path_state_t *st);
/* ilc_path_end_discard: the repetition whose commit has begun (ilc_path_end_begin) but not yet
 * stepped turns out faulted (a fault in its retract or return): discard it as if it had been
 * ended faulted. ILC_OK also when nothing is pending; ILC_ERR_BUSY once a commit step has run
 * (the table is changing: too late). */
ilc_status_t ilc_path_end_discard(ilc_path_state_t *st);

/* The whole end of a repetition at once (tests, host tools). */
ilc_status_t ilc_path_end_repetition(const ilc_path_config_t *cfg, ilc_path_state_t *st,
                                     bool faulted);

/* The per-cell mean error of this repetition [N] Q15.16 (0 when no sample); tests. */
q16_t ilc_path_cell_mean(const ilc_path_cell_t *c);

#ifdef __cplusplus
}
#endif

#endif /* SCARA_ILC_PATH_H */
