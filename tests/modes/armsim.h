/*
 * armsim.h — the model-level test bench of the book modes: a double-precision planar 2R arm
 * (the dynamics of tests/ref/dyn_ref.h, B q̈ + C q̇ + F q̇ = τ − Jᵀ f) against a linear elastic
 * wall (book (4.14)–(4.15): f = k n nᵀ(p_e − p_o) while nᵀ(p_e − p_o) > 0, else 0; optional
 * Coulomb friction μ·|f_n| against the tangential velocity, smoothed over 1 mm/s), integrated
 * by RK4 at 0.1 ms, with the controller sampled and its torque held (ZOH) at 1 kHz.
 * Not the MuJoCo plant: the HIL proof runs on sim/ (docs/modes.md §6).
 */
#ifndef SCARA_ARMSIM_H
#define SCARA_ARMSIM_H

#include <stdbool.h>

#include "dyn_ref.h"
#include "mode_common.h"

typedef struct {
    dynref_model_t m; /* the arm (may differ from the controller's model: mismatch tests) */
    bool wall;
    double n[2];  /* wall normal, unit, from the EE into the wall */
    double po[2]; /* a point of the undeformed wall surface [m] */
    double k;     /* wall stiffness [N/m] */
    double mu;    /* Coulomb friction coefficient at the wall (0: frictionless) */
    int substeps; /* per 1 ms tick (10) */
    /* state */
    double q[2], qd[2], t;
} armsim_t;

void armsim_init(armsim_t *s, const dynref_model_t *m, const double q0[2]);
void armsim_set_wall(armsim_t *s, const double n[2], const double po[2], double k, double mu);
/* force of the EE on the environment (wall + friction) at the current state [N] */
void armsim_force(const armsim_t *s, double f[2]);
void armsim_pe(const armsim_t *s, double p[2], double v[2]);
/* advance one 1 ms tick with the torque held */
void armsim_tick(armsim_t *s, const double tau[2]);
/* the firmware's inputs for this tick: q, q̇, f from the sim (quantized) */
void armsim_inputs(const armsim_t *s, mode_in_t *in);

/* t ∈ [0, 1] → quintic s(t) = 10t³ − 15t⁴ + 6t⁵ and its derivatives (book-spec §0) */
void armsim_quintic(double t, double dur, double *s, double *sd, double *sdd);

/* set the desired position/velocity/acceleration of in (Q24/Q24/Q16) from doubles */
void armsim_set_pd(mode_in_t *in, const double p[2], const double v[2], const double a[2]);
void armsim_set_fd(mode_in_t *in, const double f[2], const double fd[2], const double fdd[2]);

#endif /* SCARA_ARMSIM_H */
