/*
 * ctl_law.h — what the files of ctl_step share (internal to firmware/core; not part of the
 * core's interface): the terms of one tick (ctl_tick_t: the estimate, the task frame's
 * projections and every law's intermediate terms, which the telemetry reports) and the small
 * fixed-point helpers of the laws.
 */
#ifndef SCARA_CTL_LAW_H
#define SCARA_CTL_LAW_H

#include <stdbool.h>
#include <stdint.h>

#include "ctl.h"
#include "fix.h"
#include "kin.h"

/* static inline: each law's file gets its own copy, as in the one file before the split (the
 * tick's instruction count, docs/controller.md) */
static inline int32_t clamp_s32(int32_t x, int32_t lo, int32_t hi)
{
    if (x < lo) {
        return lo;
    }
    if (x > hi) {
        return hi;
    }
    return x;
}

/* Step x towards target by at most step (step ≥ 0). Saturating. */
static inline int32_t ramp_to(int32_t x, int32_t target, int32_t step)
{
    if (x < target) {
        const int32_t n = fix_add_sat(x, step);
        return (n > target) ? target : n;
    }
    if (x > target) {
        const int32_t n = fix_sub_sat(x, step);
        return (n < target) ? target : n;
    }
    return x;
}

/* Gain-schedule scaling of a velocity-loop gain: Q15.16 gain · Q15.16 factor → Q17.14 gain.
 * Scaling and overflow: the schedule's factors reach 4 (gsched_table.h clamps them to [1/4, 4])
 * and the table's gains 30000 (ki_v), so k · s reaches 120000, beyond Q15.16's 32768: in Q17.14
 * (±131072, resolution 6.1e-5) it fits; fix_mul rounds and saturates. The loops that use it
 * shift by VEL_GAIN_SHIFT (error or velocity Q7.24 · gain Q17.14 → output Q15.16). */
#define VEL_GAIN_SHIFT 22U /* 24 (Q7.24 error) + 14 (Q17.14 gain) − 16 (Q15.16 output) */
static inline int32_t gain_scale(int32_t k, q16_t s)
{
    return fix_mul(k, s, 18U);
}

/* a · cos + b · sin style projections: (a·c + b·s) with Q30 unit components, result in the
 * format of a and b. Exact 64-bit sum, one rounding. */
static inline int32_t dot30(int32_t a, q30_t ca, int32_t b, q30_t cb)
{
    return fix_sat32(fix_rshift_round64((int64_t)a * ca + (int64_t)b * cb, 30U));
}

/* Which law drives the arm this tick (ctl_tick_t.law). */
typedef enum {
    CTL_LAW_NONE = 0,   /* no torque: idle, the tare, a fault */
    CTL_LAW_MOVE = 1,   /* velocity control on both task axes: guarded move, retract (phase.c) */
    CTL_LAW_RETURN = 2, /* joint-space PID on the return trajectory (law_return.c) */
    CTL_LAW_BOOK = 3,   /* one of the book's laws in TRACK (law_book.c, ctl_modes.h) */
    CTL_LAW_HYBRID = 4, /* the paper's hybrid force/velocity law in TRACK (law_hybrid.c) */
} ctl_law_t;

/* The terms of one tick, from the estimate to the torque: the laws read and fill it, the
 * telemetry (ctl_telem.c) reports it. The estimate and the task frame write every one of their
 * terms each tick; ctl_step clears `status` and the terms from `law` on (the law's: a term the
 * phase's law does not compute is 0, as the telemetry says). Clearing only those saves about 80
 * Cortex-M4 instructions per tick against clearing all 256 bytes: keep `law` the first of the
 * law's terms. */
typedef struct {
    uint16_t status; /* CTL_ST_* bits of this tick (the latched ones are added at the end) */
    /* the estimate (ctl.c) */
    bang_t q[2];       /* joint angles */
    int32_t qd[2];     /* [rad/s] Q7.24, filtered */
    int32_t qd_raw[2]; /* [rad/s] Q7.24 */
    bool f_fresh;      /* a force sample of this tick (a held one is no measurement) */
    bool tare_done;    /* the tare ended this tick */
    q16_t f[2];        /* tared force [N] */
    q16_t fmag;        /* |F| [N] */
    kin_pose_t kp;     /* forward kinematics: tip and Jacobian */
    q24_t v[2];        /* tip velocity [m/s] */
    bool enabled;      /* the phase drives the arm (approach, track, retract, return) */
    /* the task frame: n = (cn, sn), t = (sn, −cn) (tframe_project) */
    q30_t sn, cn;
    q16_t fn, ft;   /* [N] */
    q24_t vn, vt;   /* [m/s] */
    bang_t theta_r; /* θ − q1 */
    /* the gain schedule (1 without it) and the scheduled tangential gains, Q17.14 */
    q16_t s_t, s_n, m_n;
    int32_t kp_t, ki_t, kd_t;
    /* the law of the phase: from here on cleared by ctl_step every tick */
    uint8_t law;    /* ctl_law_t */
    q16_t u_t, u_n; /* total task-frame command U + K_R R [N] */
    q24_t vn_ref;
    q16_t fn_ref, fn_ilc, ff_t, ff_n, vfb, un_app;
    q16_t exc;         /* loop-analysis excitation (excite.h), 0 when off */
    q16_t exc_d;       /* … of it, the force disturbance along n (exc_mode 2) */
    bang_t q_ref[2];   /* the return's joint reference */
    int32_t qd_ref[2]; /* … and its velocity [rad/s] Q7.24 */
    q16_t fc[2];       /* Cartesian force command [N] */
    q16_t tau_task[2], tau_fric[2], tau[2]; /* [N·m] */
} ctl_tick_t;

static inline void ctl_set_phase(ctl_state_t *st, ctl_phase_t ph)
{
    st->phase = (uint8_t)ph;
    st->phase_ticks = 0U;
}

/* phase.c: the commands and the phase machine; the guarded move and retract law */
void phase_step(const ctl_config_t *cfg, ctl_state_t *st, const ctl_inputs_t *in, ctl_tick_t *t);
void phase_move_law(const ctl_config_t *cfg, ctl_state_t *st, ctl_tick_t *t);
/* law_hybrid.c: paper eq. 2 in TRACK; law_task_torque: τ = Jᵀ M0T(θ) (U + K_R R) + f̂ of the
 * task-frame command u_t, u_n (the hybrid law and the guarded move) */
void law_hybrid_step(const ctl_config_t *cfg, ctl_state_t *st, ctl_tick_t *t);
void law_task_torque(const ctl_config_t *cfg, ctl_state_t *st, ctl_tick_t *t);
/* law_book.c: the book's laws in TRACK (ctl_modes.h) with ctl's Coulomb compensation */
void law_book_step(const ctl_config_t *cfg, ctl_state_t *st, const ctl_inputs_t *in, ctl_tick_t *t,
                   ctl_modes_tm_t *md);
/* law_return.c: the return to the start pose (its plan at its start, its joint PID per tick,
 * the recording of the path the retracing return follows) */
void law_return_begin(const ctl_config_t *cfg, ctl_state_t *st, const bang_t q[2],
                      const kin_pose_t *kp);
void law_return_step(const ctl_config_t *cfg, ctl_state_t *st, ctl_tick_t *t);
void law_return_record(const ctl_config_t *cfg, ctl_state_t *st, const ctl_tick_t *t);
/* ctl_ilc.c: the end of a tracking run, and its merge a few slots per tick */
void ctl_ilc_end_run(const ctl_config_t *cfg, ctl_state_t *st, bool faulted);
void ctl_ilc_commit(const ctl_config_t *cfg, ctl_state_t *st);
/* ctl_telem.c: status bits and telemetry of the tick */
void ctl_telem_fill(const ctl_state_t *st, const ctl_tick_t *t, ctl_outputs_t *out);

#endif
