/*
 * ilc_path_ref.h — double-precision reference of the contour-position ILC
 * (firmware/core/ilc_path.h), host tests only. The same law written out again in double, not
 * calling the firmware: lay cells exactly `cell` apart from the contact start, locate by the
 * nearest stored point within ±window cells of the last index and the projection on its
 * segment, per-cell mean error, lead by linear interpolation, repeatability weight
 * ρ = 1 − min(1, |d − d′| / max(|d| + |d′|, floor)), r = a + ρ g ē_L, the triangular
 * zero-phase Q filter h_k = M − |k| (renormalised at the ends), clamp. Units: m, N, cells.
 */
#ifndef SCARA_ILC_PATH_REF_H
#define SCARA_ILC_PATH_REF_H

#include <stdbool.h>

#ifdef __cplusplus
extern "C" {
#endif

typedef struct {
    double gain;       /* g */
    double fn_nominal; /* [N] */
    double fn_min;     /* [N] */
    double corr_limit; /* [N] */
    double cell;       /* [m] */
    double tol;        /* [m] */
    double lead;       /* [cells] */
    int qf_m;          /* M */
    double rep_floor;  /* [N]; 0 = no repeatability weighting */
    int max_cells;     /* store size */
    int window;        /* ± cells searched */
} ilcp_ref_cfg_t;

typedef struct ilcp_ref ilcp_ref_t;

ilcp_ref_t *ilcp_ref_new(const ilcp_ref_cfg_t *cfg);
void ilcp_ref_free(ilcp_ref_t *r);
void ilcp_ref_run_start(ilcp_ref_t *r);
/* one tick: returns the correction [N]; *s = index [cells] or −1 off path */
double ilcp_ref_step(ilcp_ref_t *r, double x, double y, double fn, bool learn, double *s);
void ilcp_ref_end(ilcp_ref_t *r, bool faulted);
int ilcp_ref_cells(const ilcp_ref_t *r);
double ilcp_ref_a(const ilcp_ref_t *r, int i);
void ilcp_ref_set_a(ilcp_ref_t *r, int i, double a);

/* |H(f)| of the triangular filter of half-length M at f [cycles per cell]:
 * (sin(π f M) / (M sin(π f)))²; 1 at f = 0 */
double ilcp_ref_q_gain(int m, double f);

#ifdef __cplusplus
}
#endif

#endif
