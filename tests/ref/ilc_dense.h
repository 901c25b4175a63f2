/*
 * ilc_dense.h — host-only references for the ILC (firmware/core/ilc.h), for tests and benches.
 *
 * 1. ilc_dense_*: the plain dense layout of the paper, (N1+2) × N2 cells, each with the
 *    (k−1)-th and the k-th tables, in the same integer arithmetic as the firmware (written out
 *    again here, straight from the equations, not calling the firmware's store). The firmware's
 *    sparse store must give bit-identical corrections.
 * 2. ilc_sums_*: the paper's literal law in double precision, with the SUMS ΔF, E, W of eq. 15
 *    (and the memory factor λ on them): the oracle for "averages with a count is the same law";
 *    with the phase lead and Q-filter of ilc.h (cfg->lead, cfg->qf_len) in double.
 * 3. ilc_path_*: contour paths of the paper's six workpiece shapes, sampled at 1 kHz, with
 *    (q2, θr) by inverse kinematics of a 0.33/0.33 m arm, and jitter between repetitions.
 */
#ifndef SCARA_ILC_DENSE_H
#define SCARA_ILC_DENSE_H

#include <stdbool.h>
#include <stddef.h>
#include <stdint.h>
#include <string.h>

#include "ilc.h"

#ifdef __cplusplus
extern "C" {
#endif

/* ---- 0. the paper's configuration (§V: g = 0.5, 700 × 360 cells over q2 ∈ [0°, 170°], 20 N,
 * links 0.33 m), with memory factor lambda [1] Q16.16, shared by the ILC tests and bench ---- */
static inline ilc_config_t ilc_paper_config(int32_t lambda_q16)
{
    ilc_config_t c;
    memset(&c, 0, sizeof c);
    c.gain = FIX_Q16_RATIO(1, 2);
    c.lambda = lambda_q16;
    c.q2_min = 0;
    c.q2_max = (int32_t)FIX_BANG_RATIO(170, 360); /* [0°, 170°] */
    c.n1 = 700;
    c.n2 = 360;
    c.fn_nominal = 20 * FIX_Q16_ONE;
    c.fn_contact_min = 2 * FIX_Q16_ONE;
    c.corr_limit = 20 * FIX_Q16_ONE;
    c.link1_m = FIX_Q24_RATIO(33, 100);
    c.link2_m = FIX_Q24_RATIO(33, 100);
    return c;
}

/* ---- 1. dense fixed-point reference ---- */
typedef struct ilc_dense ilc_dense_t;
ilc_dense_t *ilc_dense_new(const ilc_config_t *cfg);
void ilc_dense_free(ilc_dense_t *d);
q16_t ilc_dense_step(ilc_dense_t *d, bang_t q2, bang_t thetar, q16_t fn_meas, bool learn);
void ilc_dense_end_repetition(ilc_dense_t *d, bool faulted);
/* cfg->lead / cfg->qf_len (the front end of ilc.h) are honoured: direct window sums over every
 * tick since the last reset (end of repetition or ilc_dense_front_reset) */
void ilc_dense_front_reset(ilc_dense_t *d);
/* the (k−1)-th (prev = true) or k-th tables of cell (i, j); i ∈ [0, N1+1], j ∈ [0, N2) */
ilc_cell_t ilc_dense_cell(const ilc_dense_t *d, uint32_t i, uint32_t j, bool prev);
/* non-empty cells of the (k−1)-th tables */
uint32_t ilc_dense_cells_used(const ilc_dense_t *d);

/* ---- 2. double-precision literal sums (the paper's eqs. 7–15 with λ) ---- */
typedef struct ilc_sums ilc_sums_t;
/* g, λ as reals; grid as in cfg (q2 bounds as signed binary angles, N1, N2) */
ilc_sums_t *ilc_sums_new(const ilc_config_t *cfg, double g, double lambda, double corr_limit);
void ilc_sums_free(ilc_sums_t *s);
/* q2, θr in radians; fn_nominal, fn_meas in N; returns Δf̄n [N] */
double ilc_sums_step(ilc_sums_t *s, double q2, double thetar, double fn_nominal, double fn_meas,
                     bool learn);
void ilc_sums_end_repetition(ilc_sums_t *s, bool faulted);
/* the front end in double (cfg->lead, cfg->qf_len): forget its ticks */
void ilc_sums_front_reset(ilc_sums_t *s);
/* eqs. 7–11 in double: the 4 weights in the order of ilc_where_t */
void ilc_sums_weights(const ilc_config_t *cfg, double q2, double thetar, double w[4]);

/* ---- 3. paths ---- */
typedef enum {
    ILC_SHAPE_A_BAR300 = 0, /* aluminium bar A: 300 mm straight edge */
    ILC_SHAPE_B_BAR200,     /* aluminium bar B: 200 mm edge, diagonal, another pose */
    ILC_SHAPE_C_DISK90,     /* iron disk C, Ø 90 mm, closed */
    ILC_SHAPE_D_COMPLEX,    /* wooden complex shape D: irregular smooth outline, closed */
    ILC_SHAPE_E_DIECAST,    /* die-cast piece E: pentagon with 10 mm fillets, closed */
    ILC_SHAPE_F_RECT,       /* iron rectangle F 120 × 80 mm, sharp corners, closed */
    ILC_SHAPE_COUNT
} ilc_shape_t;

typedef struct {
    size_t n;        /* samples (1 kHz) */
    double *x, *y;   /* probe centre [m] */
    double *theta;   /* contact normal direction θ [rad] */
    double *q1, *q2; /* IK, elbow with q2 > 0 [rad] */
    double *thetar;  /* θ − q1 [rad] */
    double length_m; /* contour length traced */
} ilc_path_t;

const char *ilc_shape_name(ilc_shape_t s);
/* the paper's speed for the piece [m/s]: 30 (A, B, F), 20 (D), 10 (C, E) mm/s */
double ilc_shape_speed(ilc_shape_t s);
/* One repetition's path. rep_seed = 0: nominal (no jitter). Otherwise: a smooth normal offset
 * of up to jitter_m, speed ±3 %, a start shift of a few mm and θ noise of theta_noise_rad
 * (white), all from rep_seed. length_scale multiplies the outline's size (1 = paper). */
ilc_path_t ilc_path_make(ilc_shape_t s, uint32_t rep_seed, double jitter_m, double theta_noise_rad,
                         double length_scale);
void ilc_path_free(ilc_path_t *p);

/* a deterministic N(0,1) generator (xorshift + Box–Muller), state ≠ 0 */
double ilc_ref_gauss(uint64_t *state);

#ifdef __cplusplus
}
#endif

#endif /* SCARA_ILC_DENSE_H */
