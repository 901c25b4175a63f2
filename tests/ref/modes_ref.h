/*
 * modes_ref.h — double-precision reference (C++/Eigen, host only) of the book's interaction
 * controllers as implemented in firmware/core/mode_*.c: the same laws and the same discrete
 * update order (book-spec S1, S8, S10, S11, S14–S18, S20), written in plain double arithmetic
 * from the book's equations. One step function for every scheme, chosen by cfg->scheme.
 * Plus conversions from this double configuration to the firmware's fixed-point configs
 * (static inline, for the C tests).
 */
#ifndef SCARA_MODES_REF_H
#define SCARA_MODES_REF_H

#include <stdbool.h>

#include "dyn_ref.h"

#ifdef __cplusplus
extern "C" {
#endif

typedef struct {
    dynref_model_t m; /* arm model */
    double dt;        /* control period [s] */
    int scheme;       /* 1, 8, 10, 11, 14, 15, 16, 17, 18, 20 */
    bool along_n, adapt;
    double kp[2][2];          /* S8 K_P [N/m] */
    double kd[2];             /* S8 K_D, S14/S16 K_D joint damping [N·m·s/rad] */
    double mp[2];             /* S10/S11 M_p [kg] */
    double dp[2][2];          /* S10/S11 D_p [N·s/m] */
    double kpi[2][2];         /* S10/S11 K_p [N/m] */
    double kpp[2];            /* inner K_Pp [1/s²] */
    double kdp[2];            /* inner K_Dp [1/s] */
    double kp_nm;             /* S14/S16 k_Pp [N/m] */
    double kfp, kip, int_max; /* force PI (S14–S17) */
    double kap, kvp;          /* S18 [kg], [N·s/m]; S20 [s²], [s] */
    double lambda, gamma, eps0, eps_min, eps_max; /* S20 */
} moderef_cfg_t;

typedef struct {
    double q[2], qd[2], f[2], pd[2], pd_d[2], pd_dd[2], fd[2], fd_d[2], fd_dd[2], n[2];
} moderef_in_t;

typedef struct {
    double pc[2], pcd[2]; /* S11: Δp_dc, Δṗ_dc; S18/S20: p_c offset and ṗ_c */
    double fint[2];       /* ∫Δf */
    double psi[2], eps;   /* S20 */
    double pc0[2];        /* S14/S15 held pose */
    /* telemetry of the last step */
    double pe[2], ve[2], ap[2], df[2], pcdd[2], phi[2], alpha[2];
} moderef_state_t;

/* reset: zeros, eps = eps0; S11: Δp_dc = pc0, Δṗ_dc = pcd0; S14/S15: held pose pc0 */
void moderef_reset(const moderef_cfg_t *cfg, moderef_state_t *st, const double pc0[2],
                   const double pcd0[2]);
void moderef_step(const moderef_cfg_t *cfg, moderef_state_t *st, const moderef_in_t *in,
                  double tau[2]);

#ifdef __cplusplus
}
#endif

#endif /* SCARA_MODES_REF_H */
