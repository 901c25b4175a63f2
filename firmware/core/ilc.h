/*
 * ilc.h — Iterative Learning Control of the normal-force set-point (seed paper §IV, eqs. 3–15)
 * in bounded RAM.
 *
 * The law, as published (full derivation and figures: docs/ilc.md):
 *   eq. 7   q̃2 = (q2 − q2min)/(q2max − q2min)·N1   (clamped to [0, N1]),  θ̃r = θr/2π·N2
 *   eq. 8   ĩ = trunc(q̃2), j̃ = trunc(θ̃r); cells (ĩ|ĩ+1, j̃|j̃+1), j̃+1 wraps modulo N2
 *   eq. 10  d = distance of (q̃2, θ̃r) to each cell centre (centres on the integer lattice)
 *   eq. 11  w = p⁺(1 − d) / Σ p⁺(1 − d)                 (Σw = 1 exactly, in Q16)
 *   eq. 12  per cell: Δf̄(i,j) = ΔF/W, e(i,j) = E/W       (a never-visited cell reads 0)
 *   eq. 13  Δf̄n^k = Σ w·(Δf̄(i,j)^(k−1) + g·e(i,j)^(k−1))  (clamped to ±corr_limit)
 *   eq. 14  e^k = f̄n(nominal) − fn(measured)
 *   eq. 15  ΔF += w·Δf̄n^k, E += w·e^k, W += w            (only while learning and in contact)
 *   plus a memory factor λ: the k-th sums start as λ × the (k−1)-th sums (λ = 1: the paper's
 *   literal tables, the average over every repetition; λ = 0: eq. 3, the previous one only).
 *
 * Representation (why it is the same law): each cell stores its averages A = S/W (not the sums
 * S) and its weight W. Multiplying the sums by λ leaves A unchanged and multiplies W by λ;
 * adding a weighted sample (or a whole repetition) to the sums is the weighted mean of the two
 * averages with weights W_a, W_b. So the averages read back are exactly those of eq. 12, while
 * nothing grows: A is bounded by the inputs, W saturates at 2^32 − 1 (65 536 sample weights;
 * past that the oldest data is forgotten very slowly — counted in `w_saturations`).
 *
 * Storage: only visited cells are stored, in an open-addressing hash table of ILC_SLOTS slots
 * (Robin Hood linear probing, at most ILC_PROBE_MAX probes, no wrap-around). Each slot holds
 * the cell's tables of repetition k−1 (read by repetition k) and of repetition k (being
 * written): the paper's double buffering. When the store holds ILC_CELLS_MAX cells, or a new
 * cell finds no empty slot within ILC_PROBE_MAX probes, `full` latches for the rest of the
 * repetition: no new cell is added (samples for cells not in the store are dropped and
 * counted in `samples_dropped`), the cells already learned keep learning and are never
 * overwritten.
 * The corrections are bit-identical to the dense 702 × 360 layout (tests/ref/ilc_dense.cc) as
 * long as nothing was dropped.
 *
 * Call sequence (one instance per arm; the control core owns the state):
 *   ilc_config_check(&cfg, &err)          once, refuse a bad config (err names the field)
 *   ilc_init(&cfg, &st)                   once: empty tables
 *   [ilc_persist_load(...)]               optional: the tables learned before a restart
 *   per repetition:
 *     every 1 kHz tick while tracking:  ilc_step(&cfg, &st, q2, thetar, fn_meas, learn, &dfn)
 *                                       set-point = fn_nominal + dfn
 *     at the end (retract/idle):        ilc_end_repetition(&cfg, &st, faulted), or spread over
 *                                       ticks: ilc_end_repetition_begin + ilc_commit_step
 *                                       [ilc_persist_save(...)]
 *
 * sizeof(ilc_state_t) = 58 284 bytes with the default ILC_HASH_BITS = 11 (checked by a
 * static assertion below: it must stay within 64 KiB).
 */
#ifndef SCARA_ILC_H
#define SCARA_ILC_H

#include <stdbool.h>
#include <stddef.h>
#include <stdint.h>

#ifdef __cplusplus
extern "C" {
#endif

#include "fix.h"

/* ---- sizes (compile-time constants) -------------------------------------------------------- */
#ifndef ILC_HASH_BITS
#define ILC_HASH_BITS 11 /* 2^11 = 2048 home slots */
#endif
#define ILC_PROBE_MAX 32 /* probes per lookup (bounded loop) */
#define ILC_HOME_SLOTS (1u << ILC_HASH_BITS)
/* no wrap-around: a home slot h probes h .. h + ILC_PROBE_MAX − 1 */
#define ILC_SLOTS (ILC_HOME_SLOTS + ILC_PROBE_MAX - 1u)
/* at most this many cells (15/16 of the home slots, 1920): beyond it, or when a new cell finds
 * no empty slot within ILC_PROBE_MAX probes, the store is full and adds no cell until the end
 * of the repetition */
#define ILC_CELLS_MAX ((ILC_HOME_SLOTS / 16u) * 15u)

/* the learner's front end: a ring of the last ILC_RING ticks (position, applied correction,
 * error), long enough for the lead plus the filter's delay (L + M ≤ ILC_RING) and for the
 * filter's window update (2M + 1 ≤ ILC_RING) */
#define ILC_RING 192u
#define ILC_LEAD_MAX 100u
#define ILC_QF_MAX 90u

#define ILC_N1_MAX 4096u /* grid limits accepted by ilc_config_check */
#define ILC_N2_MAX 4096u
#define ILC_N2_MIN 4u

/* ---- configuration ------------------------------------------------------------------------- */
typedef struct {
    q16_t gain;           /* g: P-type learning gain [-] Q15.16, [0, 2]; paper 0.5 */
    int32_t lambda;       /* λ: memory factor [-] Q16 (65536 = 1.0), [0, 65536]; 1.0 = paper */
    int32_t q2_min;       /* lower end of the q2 grid: signed binary angle (2^31 = π) */
    int32_t q2_max;       /* upper end of the q2 grid: signed binary angle, > q2_min */
    uint16_t n1;          /* N1: intervals over [q2_min, q2_max], [1, 4096]; paper 700 */
    uint16_t n2;          /* N2: intervals over 2π of θr, [4, 4096]; paper 360 */
    q16_t fn_nominal;     /* f̄n: NOMINAL normal-force set-point [N] Q15.16, (0, 1000]; eq. 14 */
    q16_t fn_contact_min; /* learn only while fn_meas ≥ this [N] Q15.16, [0, fn_nominal] */
    q16_t corr_limit;     /* |Δf̄n| ≤ this [N] Q15.16, (0, 100] */
    q24_t link1_m;        /* l1 the table is learned for [m] Q7.24 (persistence check), > 0 */
    q24_t link2_m;        /* l2 [m] Q7.24, > 0 */
    /* the learner's front end (docs/ilc.md §6); lead = 0 and qf_len = 1: the paper's law */
    uint16_t lead;   /* phase lead L [ticks], [0, ILC_LEAD_MAX]: the error measured at tick t is
                        learned for the position of tick t − L (the next repetition applies it L
                        ticks before the place where it was measured); 0 = paper */
    uint16_t qf_len; /* Q-filter M [ticks], [1, ILC_QF_MAX]: the applied correction and the
                        error are low-passed by a linear-phase triangular FIR of 2M − 1 taps
                        (two M-tick moving averages), its delay M − 1 removed by storing at the
                        position of the filter's centre; 1 = no filter (paper) */
} ilc_config_t;

typedef enum {
    ILC_OK = 0,
    ILC_ERR_NULL,  /* a NULL pointer */
    ILC_ERR_RANGE, /* a config field out of range: see ilc_cfg_error_t */
    ILC_ERR_BUSY,  /* the end of the repetition is still being merged (ilc_commit_step) */
} ilc_status_t;

/* What ilc_config_check refused: field name, its value and the allowed range (same unit and
 * format as the field). */
typedef struct {
    const char *field; /* e.g. "lambda"; NULL when the config is valid */
    int64_t value;
    int64_t min;
    int64_t max;
} ilc_cfg_error_t;

/* ---- state --------------------------------------------------------------------------------- */
/* One cell's tables: averages of eq. 12 and the weight sum of eq. 15. */
typedef struct {
    int32_t df; /* ΔF/W: mean applied set-point correction [N] Q7.24 */
    int32_t e;  /* E/W: mean normal-force error [N] Q7.24 */
    uint32_t w; /* W: sum of weights, Q16 (65536 = one full-weight sample); 0 = empty */
} ilc_cell_t;

typedef struct {
    uint32_t key;    /* 0 = empty; else 1 + i·N2 + j, i ∈ [0, N1+1], j ∈ [0, N2) */
    ilc_cell_t prev; /* repetition k−1: what this repetition reads */
    ilc_cell_t cur;  /* repetition k: what this repetition adds (merged at its end) */
} ilc_slot_t;

/* One tick in the learner's ring (lead and Q-filter). */
typedef struct {
    bang_t q2;     /* position of the tick (as passed to ilc_step) */
    bang_t thetar; /* θr of the tick */
    int32_t u;     /* applied correction Δf̄n [N] Q15.16 */
    int32_t e;     /* error e = f̄n − fn [N] Q15.16, clamped to ±128 N */
    int32_t fu;    /* Q-filtered u centred at this tick − (M − 1) [N] Q15.16 */
    uint32_t v;    /* 1: the tick was learnable (learn_enable and fn ≥ fn_contact_min) */
} ilc_tick_t;

/* The front end's state: ring and the running sums of the triangular FIR (for x = v·u, v·e, v:
 * D = S1(t) − S1(t − M) and T = Σ h_k x(t − k), S1 the M-tick sum; exact integers). */
typedef struct {
    ilc_tick_t ring[ILC_RING];
    uint32_t head;  /* index of the newest tick */
    uint32_t count; /* ticks in the ring since the last reset, saturating at ILC_RING */
    int64_t d[3];   /* D of v·u, v·e, v (Q16 N; count) */
    int64_t t[3];   /* T of v·u, v·e, v */
} ilc_front_t;

typedef struct {
    ilc_slot_t slot[ILC_SLOTS];
    ilc_front_t front; /* lead and Q-filter (unused when lead = 0 and qf_len = 1) */
    /* store */
    uint32_t cells_used;      /* occupied slots */
    uint32_t cells_peak;      /* most occupied slots ever */
    uint32_t samples_dropped; /* (cell, sample) pairs not stored this repetition: store full */
    uint32_t dropped_total;   /* same, over every repetition */
    uint32_t w_saturations;   /* merges where W reached 2^32 − 1 (oldest data fades) */
    bool full;                /* latched this repetition: a new cell found no empty slot */
    /* repetitions */
    uint32_t reps_learned;  /* repetitions merged into the tables (k − 1 during the k-th) */
    uint32_t reps_faulted;  /* repetitions discarded because they ended in a fault */
    uint32_t ticks_learned; /* ticks of this repetition that were learned from */
    /* last tick (telemetry) */
    uint16_t last_i;    /* ĩ of eq. 8 */
    uint16_t last_j;    /* j̃ of eq. 8 */
    uint32_t last_w[4]; /* w of eq. 11, Q16 (65536 = 1.0), order (ĩ,j̃), (ĩ,j̃+1),
                                  (ĩ+1,j̃), (ĩ+1,j̃+1) */
    uint8_t last_hits;  /* how many of the 4 cells had k−1 data */
    bool last_learned;  /* this tick was learned from */
    /* end of repetition in progress (ilc_end_repetition_begin / ilc_commit_step) */
    uint8_t commit_phase;   /* 0 none, 1 merging, 2 compacting */
    bool commit_faulted;    /* the repetition being closed ended in a fault */
    uint32_t commit_cursor; /* next slot */
    q16_t last_delta;       /* Δf̄n of eq. 13 [N] Q15.16 (after the clamp) */
    q16_t last_err;         /* e of eq. 14 [N] Q15.16 */
} ilc_state_t;

#ifndef __cplusplus
_Static_assert(sizeof(ilc_state_t) <= 65536u, "ILC state must fit 64 KiB");
_Static_assert(ILC_LEAD_MAX + ILC_QF_MAX <= ILC_RING && 2u * ILC_QF_MAX + 1u <= ILC_RING,
               "the ring must hold the lead, the filter's delay and its window");
#endif

/* ---- the pieces of the law (pure, exposed for tests and the dense reference) ---------------- */

/* Where a configuration falls on the grid (eqs. 7–11). */
typedef struct {
    uint32_t i;     /* ĩ ∈ [0, N1] */
    uint32_t j;     /* j̃ ∈ [0, N2) */
    uint32_t fx;    /* q̃2 − ĩ, Q16 ∈ [0, 65536) */
    uint32_t fy;    /* θ̃r − j̃, Q16 ∈ [0, 65536) */
    uint32_t ci[4]; /* row of each of the 4 cells: ĩ, ĩ, ĩ+1, ĩ+1 */
    uint32_t cj[4]; /* column: j̃, j̃+1, j̃, j̃+1 (modulo N2) */
    uint32_t d[4];  /* eq. 10 distance, Q16 (65536 = one cell), rounded; capped at 65536 */
    uint32_t w[4];  /* eq. 11 weight, Q16; Σ w = 65536 exactly */
} ilc_where_t;

/*
 * ilc_locate: eqs. 7–11 for one sample.
 * q2 is the joint angle as a binary angle (read as signed, 2^31 = π), thetar = θ − q1 (binary
 * angle, wraps). q2 outside [q2_min, q2_max] is clamped to the bound (so at q2 = q2_max the
 * cells ĩ+1 = N1+1 get weight 0).
 * Scaling and overflow: q̃2 = (q2 − q2min)·N1·2^16/(q2max − q2min) in a 64-bit intermediate
 * (≤ 2^32·2^12·2^16 = 2^60), floor (eq. 9's trunc of a non-negative number); θ̃r =
 * θr·N2/2^16 (≤ 2^44), floor. Distances: fix_hypot of Q16 offsets (rounded), or 65536 without
 * a square root when the squared distance is ≥ 1 (the weight is 0 either way). Weights:
 * p = max(0, 65536 − d); w = floor(p·2^16/Σp) with Σp ≥ 19195 (the nearest corner is within
 * √2/2), the remainder (0..3 LSB) added to the largest p so that Σw = 65536 exactly. Weights of
 * corners at distance ≥ 1 are exactly 0.
 */
void ilc_locate(const ilc_config_t *cfg, bang_t q2, bang_t thetar, ilc_where_t *out);

/*
 * ilc_cell_merge: the cell holding averages (a->df, a->e) over weight a->w absorbs averages
 * (df, e) of weight w: the tables' sums S_a + S_b, held as averages.
 * Scaling and overflow: f = w·2^30/(a->w + w) in Q30 (64-bit, ≤ 2^30); a->df += round((df −
 * a->df)·f / 2^30), the difference ≤ 2^32 and the product ≤ 2^62, result saturated to int32
 * (cannot saturate: it lies between the two averages). a->w = min(a->w + w, 2^32 − 1); returns
 * true when it saturated. Rounding: ≤ 0.5 LSB of Q24 (3e-8 N) per merge. a->w = 0: the result
 * is (df, e, w) exactly. w = 0: no change.
 */
bool ilc_cell_merge(ilc_cell_t *a, int32_t df, int32_t e, uint32_t w);

/*
 * ilc_cell_read: eq. 12 then the bracket of eq. 13 for one cell: Δf̄(i,j) + g·e(i,j), Q7.24;
 * an empty cell (w = 0) reads 0.
 * Scaling and overflow: g·e is fix_mul(g Q16, e Q24, 16) → Q24, rounded; the sum saturates.
 */
int32_t ilc_cell_read(const ilc_config_t *cfg, const ilc_cell_t *c);

/*
 * ilc_cell_scale_w: W·λ for the start of a repetition (λ Q16). Scaling and overflow:
 * (W·λ + 2^15)/2^16 in 64 bits; ≤ W; λ = 1 is exact; may round a small W down to 0 (the cell
 * is then empty, as in the dense layout).
 */
uint32_t ilc_cell_scale_w(const ilc_config_t *cfg, uint32_t w);

/* ---- the learner's front end: phase lead and Q-filter (docs/ilc.md §6) ---------------------- */

/* What the front end hands to eq. 15: a position and the averages to store there. */
typedef struct {
    bang_t q2; /* position s = t − L − (M − 1) */
    bang_t thetar;
    int32_t df; /* Q-filtered applied correction around s [N] Q15.16 */
    int32_t e;  /* Q-filtered error around s + L [N] Q15.16 */
} ilc_sample_t;

/* true when the front end is in use (lead > 0 or qf_len > 1); otherwise ilc_step learns each
 * tick's own pair, the paper's law, bit for bit as without the front end. */
bool ilc_front_active(const ilc_config_t *cfg);

/* Forget the ring (the tracking was interrupted, e.g. a re-approach inside one run: the ticks
 * before and after the gap must not be paired). ilc_end_repetition_begin does it too. */
void ilc_front_reset(ilc_state_t *st);

/*
 * ilc_front_push: tick t enters the ring: position (q2, θr), applied correction u, error e,
 * valid = learnable (learn_enable and fn ≥ fn_contact_min). When the ring holds L + M ticks and
 * both the tick s = t − L − (M − 1) and the tick s + L were valid, writes the sample for
 * position s and returns true:
 *   df = Σ h_k v u / Σ h_k v around s,  e = Σ h_k v e / Σ h_k v around s + L,
 * h = 1, 2, …, M, …, 2, 1 (2M − 1 taps, the cascade of two M-tick moving averages: linear phase,
 * delay M − 1, gain |sin(πfM/fs)/(M sin(πf/fs))|², first zero at fs/M); the weighted mean over
 * the valid ticks of the window (a window cut by the start of the run or by an invalid tick
 * is renormalised). L = 0, M = 1: df = u(t), e = e(t).
 * Scaling and overflow: u, e clamped to ±(2^23 − 1) (128 N in Q16); running sums D, T in
 * int64 updated exactly (T ≤ M²·2^23 ≤ 2^37, D ≤ 2M·2^23), so the result equals the direct
 * sum bit for bit; the means are rounded to nearest (Q16) and lie within the inputs' range.
 * Cost: O(1) per tick (3 running sums, 2 divisions).
 */
bool ilc_front_push(const ilc_config_t *cfg, ilc_front_t *f, bang_t q2, bang_t thetar, q16_t u,
                    q16_t e, bool valid, ilc_sample_t *out);

/* ---- the API for the control core ----------------------------------------------------------- */

/* Validate every field; on error fill *err (may be NULL) and return ILC_ERR_RANGE. */
ilc_status_t ilc_config_check(const ilc_config_t *cfg, ilc_cfg_error_t *err);

/* ilc_init: empty tables, counters zero. cfg is not used beyond being checked for NULL: call
 * ilc_config_check first. Cost: clears sizeof(ilc_state_t) bytes. */
ilc_status_t ilc_init(const ilc_config_t *cfg, ilc_state_t *st);

/*
 * ilc_step: one 1 kHz tick of the tracking phase. Writes the set-point correction Δf̄n of
 * eq. 13 to *delta_fn (the control core adds it to fn_nominal), from the tables of the previous
 * repetitions; 0 in the first repetition. When learn_enable is true and fn_meas ≥ fn_contact_min,
 * the tick is learned from (eqs. 14–15) into this repetition's tables. learn_enable: the control
 * core passes true only while tracking, in contact, with a valid task frame and no fault.
 * With the front end (lead > 0 or qf_len > 1) the tick enters the ring instead and what is
 * learned is ilc_front_push's sample for the position L + M − 1 ticks ago.
 * Scaling and overflow: Δf̄n = round(Σ w·r / 2^16) with r Q24 and w Q16 in 64 bits (≤ 2^49),
 * then Q24 → Q16 rounded and clamped to ±corr_limit. e = fn_nominal − fn_meas saturating (Q16),
 * then ×2^8 → Q24 saturating (|e| ≤ 128 N stored; larger errors saturate at ±128 N).
 * Cost: 4 hash lookups (≤ ILC_PROBE_MAX probes each) + 4 merges (one 64/64 division each) when
 * learning; with the front end one more ilc_locate, 4 more lookups and 2 divisions. Measured
 * figures: docs/ilc.md.
 */
ilc_status_t ilc_step(const ilc_config_t *cfg, ilc_state_t *st, bang_t q2, bang_t thetar,
                      q16_t fn_meas, bool learn_enable, q16_t *delta_fn);

/*
 * ilc_end_repetition: close the k-th repetition. Not faulted: every cell's k-th tables become
 * λ·(k−1)-th + what the k-th added (eq. 15 with memory), the next repetition reads them.
 * Faulted: what this repetition added is discarded, the tables stay as they were. Cells left
 * with W = 0 are removed from the store. `full` and `samples_dropped` restart at zero.
 * Cost: one pass over ILC_SLOTS slots (a merge each) plus a compaction pass; measured in
 * docs/ilc.md. Call it outside the tracking phase (retract or idle).
 */
ilc_status_t ilc_end_repetition(const ilc_config_t *cfg, ilc_state_t *st, bool faulted);

/*
 * The same, spread over ticks (for a target where the whole pass would overrun one tick):
 * ilc_end_repetition_begin, then ilc_commit_step(cfg, st, n) once per tick (it handles at most
 * n slots; 2·ILC_SLOTS + 1 slot-steps in all) until it returns true. Meanwhile ilc_step returns
 * ILC_ERR_BUSY with a zero correction, and the tables must not be saved (ilc_committing).
 * The result is bit-identical to ilc_end_repetition whatever n is (tested).
 */
ilc_status_t ilc_end_repetition_begin(const ilc_config_t *cfg, ilc_state_t *st, bool faulted);
bool ilc_commit_step(const ilc_config_t *cfg, ilc_state_t *st, uint32_t max_slots);
bool ilc_committing(const ilc_state_t *st);
/* ilc_end_discard: a repetition ended (ilc_end_repetition_begin) whose merge has not yet
 * stepped turns out faulted: merge nothing of it. ILC_OK also when nothing is pending;
 * ILC_ERR_BUSY once ilc_commit_step has run. */
ilc_status_t ilc_end_discard(ilc_state_t *st);

/* ---- store access (persistence, tests, telemetry) ------------------------------------------- */

/* The key of cell (i, j): 1 + i·N2 + j. */
uint32_t ilc_key(const ilc_config_t *cfg, uint32_t i, uint32_t j);

/* Slot index holding key, or -1. Bounded: ≤ ILC_PROBE_MAX probes. */
int32_t ilc_find(const ilc_state_t *st, uint32_t key);

/* Slot index holding key, inserting an empty cell when absent; -1 when the store is full
 * (latched `full`, ILC_CELLS_MAX cells, or no empty slot within ILC_PROBE_MAX probes; sets
 * `full`). */
int32_t ilc_find_or_insert(ilc_state_t *st, uint32_t key);

/* Home slot of a key (Fibonacci hashing), in [0, ILC_HOME_SLOTS). */
uint32_t ilc_home(uint32_t key);

#ifdef __cplusplus
}
#endif

#endif /* SCARA_ILC_H */
