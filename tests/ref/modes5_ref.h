/*
 * modes5_ref.h — double-precision reference (C++/Eigen, host only) of the book's Chapter 5
 * modes as implemented in firmware/core/mode5_regulator.c (S21, S25) and mode5_passivity.c
 * (S23, S24, S26): the same laws and the same discrete update order, written in plain double
 * arithmetic from the book's equations (book-spec §6). The model term of S23/S24/S26 is formed
 * here from B, C, F directly (dyn_ref), not from the regressor, so the comparison also checks the
 * firmware's regressor; the regressor itself (needed by the S24 adaptation) is written out from
 * book-spec §2.2. Callable from C and C++.
 */
#ifndef SCARA_MODES5_REF_H
#define SCARA_MODES5_REF_H

#include <stdbool.h>

#include "dyn_ref.h"
#include "modes_ref.h"

#ifdef __cplusplus
extern "C" {
#endif

#define MODES5REF_NPI 7

typedef struct {
    dynref_model_t m; /* the controller's model (π, π̂(0)) */
    double dt;        /* [s] */
    int scheme;       /* 21, 23, 24, 25, 26 */
    bool along_n;
    double kpp;       /* S21/S25 [N/m]; S23/S24/S26 [1/s] */
    double kdp;       /* S21/S25 [N·s/m] */
    double kfp;       /* S21/S25 [-] */
    double kip;       /* S21/S25 [1/s]; S23/S24/S26 [m/(N·s²)] */
    double int_max;   /* [N·s] */
    double alpha1, alpha2;   /* S25 [1/s] */
    double lambda1, lambda2; /* S23/S24/S26 [N·s/m], [N/m] */
    double ko;               /* S26 [1/s] */
    double inv_kr2;          /* 1/k_r2 */
    double gamma[MODES5REF_NPI]; /* S24 Γ */
    double det_min;          /* damped J⁻¹ floor [m²] (as dyn_config_t) */
} modes5ref_cfg_t;

typedef struct {
    double fint[2], wth[2], chi[2];
    double pihat[MODES5REF_NPI];
    double phat[2], kappa[2];
    /* telemetry of the last step */
    double pe[2], ve[2], rho[2], theta[2], chi_out[2], nu[2], ptil[2], r[2], sigma[2];
    double vrho[2], vrho_d[2];
} modes5ref_state_t;

/* π = [πA πB πC πD πE πF1 πF2] of a model */
void modes5ref_pi(const dynref_model_t *m, double pi[MODES5REF_NPI]);
/* Y(q, v, ϱ, ϱ̇) (2×7) with Y π = B ϱ̇ + C(q, v) ϱ + F ϱ (book-spec §2.2) */
void modes5ref_regressor(const dynref_model_t *m, double inv_kr2, const double q[2],
                         const double v[2], const double vr[2], const double vrd[2],
                         double y[2][MODES5REF_NPI]);
void modes5ref_reset(const modes5ref_cfg_t *cfg, modes5ref_state_t *st, const moderef_in_t *in0);
void modes5ref_step(const modes5ref_cfg_t *cfg, modes5ref_state_t *st, const moderef_in_t *in,
                    double tau[2]);

#ifdef __cplusplus
}
#endif

#endif /* SCARA_MODES5_REF_H */
