/*
 * ctl_ref.h — double-precision reference of the controller (C++/Eigen, host only).
 *
 * The same laws as firmware/core/ctl.c, written independently in double precision from the
 * same parameter set (params_t, its stored values converted to double): encoder decoding (the
 * integer count bookkeeping is exact in both), velocity filter (coefficients from the analytic
 * bilinear/pre-warped design), force scaling and tare, kinematics with Eigen, task frame,
 * PID/PI with the same anti-windup rule, friction, gain schedule (the same generated table,
 * interpolated in double), phase machine and supervisor. Tests feed it the same ctl_inputs_t.
 */
#ifndef SCARA_CTL_REF_H
#define SCARA_CTL_REF_H

#include "ctl.h"

#ifdef __cplusplus
extern "C" {
#endif

typedef struct ctl_ref ctl_ref_t;

typedef struct {
    double tau[2];      /* joint torque command [N·m] (before the duty clip) */
    double duty[2];     /* duty in [-1, 1) before quantisation (clipped) */
    int drive_enable;
    int phase;          /* ctl_phase_t */
    int fault;          /* sup_fault_t */
    double q[2], qd[2]; /* [rad] (wrapped to [-π, π)), [rad/s] */
    double x, y;        /* [m] */
    double fx, fy;      /* [N], tared, force of the probe on the workpiece */
    double theta;       /* [rad] */
    double fn, ft;      /* [N] */
    double vt, vn;      /* [m/s] */
    double uv, uf;      /* PID/PI outputs [N] */
    double u_t, u_n;    /* task-frame commands [N] */
    double gs_t, gs_n;
} ctl_ref_out_t;

/* A reference controller for the parameter set p (NULL if p is invalid). */
ctl_ref_t *ctl_ref_new(const params_t *p);
void ctl_ref_free(ctl_ref_t *r);
void ctl_ref_step(ctl_ref_t *r, const ctl_inputs_t *in, ctl_ref_out_t *out);
/* The ILC set-point correction [N] to add in the next step while tracking (the ILC itself has
 * its own references, tests/ref/ilc_dense.cc; here it is an input, taken from the fixed-point
 * controller's telemetry). */
void ctl_ref_set_ilc(ctl_ref_t *r, double dfn);
/* The retracing return (ret_retrace = 1): its reference of the next step (q_ref [rad], q̇_ref
 * [rad/s]) and whether it was at the start pose before that step (done, and for how many ticks),
 * as inputs taken from the fixed-point controller (the path recorder and its reference have
 * their own double-precision oracle, tests/unit/test_ret.c); the joint law around it, the
 * integral's freeze and the phase's end are the reference's own. */
void ctl_ref_set_ret(ctl_ref_t *r, int done_before, uint32_t done_ticks_before,
                     const double q_ref[2], const double qd_ref[2]);

/* Pieces, for the module tests. */
void ctl_ref_fk(double l1, double l2, double q1, double q2, double *x, double *y, double j[2][2]);
/* returns 0 ok, 2 unreachable */
int ctl_ref_ik(double l1, double l2, double x, double y, int elbow, double *q1, double *q2);
/* b0 b1 b2 a1 a2 of the pre-warped bilinear 2nd-order low-pass */
void ctl_ref_lpf2_design(double fc, double zeta, double fs, double c[5]);
/* gain-schedule table interpolated in double: m/m_ref and sqrt at (q2, phi) [rad] */
void ctl_ref_gsched(double q2, double phi, double *m_ratio, double *sqrt_ratio);

#ifdef __cplusplus
}
#endif

#endif /* SCARA_CTL_REF_H */
