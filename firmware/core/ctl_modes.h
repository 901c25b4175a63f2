/*
 * ctl_modes.h — the book's interaction controllers (Siciliano & Villani, Ch. 3–5) as modes of
 * ctl_step: their configuration from the parameter table, the trajectory p_d(t) and force
 * set-point f_d(t) they need in the tracking phase, and one law step per tick.
 *
 * ctl_step (ctl.c, phase.c) keeps the phase machine, the supervisor and the tick order of the
 * hybrid controller: every mode approaches out of contact with ctl's guarded move (velocity control
 * along app_dir), and retracts with ctl's retract move; only the TRACK phase runs the mode's law
 * (docs/modes.md §7, §10). In TRACK, with p0 = p_e and n0 = (cos θ, sin θ) (the task-frame
 * estimate) latched at the contact, t0 = (sin θ0, −cos θ0) (ctl's tangent, vt_set > 0 along it):
 *
 *   press (0 ≤ t < bk_press_s):   p_d = p0 + d(t) n0,  d ramps 0 → bk_press at app_speed
 *                                  (position-based laws S8, S1/S10/S11 only; 0 for force laws)
 *   slide (t ≥ bk_press_s):        p_d = p0 + bk_press n0 + s(t) t0,  ṡ ramps 0 → vt_set at vt_acc
 *                                  and back to 0 at vt_acc so that s stops at trk_len (> 0;
 *                                  trapezoidal speed), then p_d is held there for bk_press_s
 *                                  and the tracking phase ends (trk_len = 0: slide until STOP);
 *                                  with bk_legs = L > 1 the slide runs L legs, back and forth
 *                                  between s = 0 and trk_len (each a trapezoid at rest at its
 *                                  ends), and the hold follows the last one
 *   f_d = f̄(t) n,  f̄ ramps from the contact force to fn_set at fn_ramp (n = current estimate)
 *
 * Ch.5: S23, S24, S26 (mode5_passivity.h; S26 never reads q̇ — its observer estimates the
 * velocity); S21 (mode 9) and S25 (mode 10, never reads q̇: linear observer) (mode5_regulator.h).
 * The regulators S21/S25 assume a constant p_d (book Ch.5): they follow the same press/slide
 * trajectory, lag behind it while p_d moves (no ṗ_d feed-forward in (5.15)/(5.81)) and regulate
 * at the hold at its end.
 * Contour reference (mode_ref = 1, mode_contour.h, docs/modes-contour.md): p_d = c + d n instead,
 * c on the surface estimated under the probe, advanced along the current task-frame tangent by
 * the same trapezoidal ṡ (s = the distance c went: trk_len is measured along the contour), held
 * out of contact; d ramps at app_speed from the contact force's depth to
 * fn_set (1/ct_k + 1/K) (K = K_P for S8, K_p for S10/S11, none for the other laws);
 * ṗ_d = ḋ n + ṡ t, p̈_d = s̈ t (current n, t). A reference that advanced less than a tenth of the
 * slide's ∫ṡ over a window of ct_stall_s (the law cannot move the probe: the lead cut it) ends
 * the tracking phase (*done, ms->stalled).
 * S14/S15 assign no trajectory (book Ch.4 §1): they hold p_e(contact) and end the tracking phase
 * after bk_press_s. Gravity: none — the SCARA's joint axes are vertical, g(q) ≡ 0 (dyn.h); no
 * gravity term is computed or faked. Friction: ctl adds only its Coulomb compensation to a
 * mode's τ; the modes' gains were designed with the plant's viscous friction, and the
 * inverse-dynamics laws model it as F q̇ (docs/modes.md §2).
 */
#ifndef SCARA_CTL_MODES_H
#define SCARA_CTL_MODES_H

#include <stdbool.h>
#include <stdint.h>

#include "fix.h"
#include "kin.h"
#include "mode_common.h"
#include "mode_compliance.h"
#include "mode_contour.h"
#include "mode_forcereg.h"
#include "mode_impedance.h"
#include "mode_parallel.h"
#include "mode5_passivity.h"
#include "mode5_regulator.h"
#include "mode_stiffadapt.h"
#include "params_gen.h"

#ifdef __cplusplus
extern "C" {
#endif

/* Modes by number (= firmware parameter `mode`, hil/runner/scenario.py CONTROLLER_MODES). */
#define CTL_MODES_COMPLIANCE 1U     /* S8 */
#define CTL_MODES_IMPEDANCE 2U      /* S1 / S10 / S11 (imp_variant) */
#define CTL_MODES_FORCEREG 3U       /* S14 / S15 (freg_variant) */
#define CTL_MODES_PARALLEL 4U       /* S16 / S17 / S18 (par_variant) */
#define CTL_MODES_TRACKING 5U       /* S20 (s20_adapt) */
#define CTL_MODES_PASSIVITY 6U      /* S23 (Ch.5) */
#define CTL_MODES_ADAPTIVE 7U       /* S24 (Ch.5) */
#define CTL_MODES_OUTPUT_FB 8U      /* S26 (Ch.5, nonlinear observer) */
#define CTL_MODES_REGULATOR 9U      /* S21 (Ch.5 task-space force/position regulator) */
#define CTL_MODES_OUTPUT_FB_LIN 10U /* S25 (Ch.5 output-feedback regulator, linear observer) */
#define CTL_MODES_LAST_WIRED 10U

typedef struct {
    mode_compliance_config_t s8;
    mode_impedance_config_t imp;
    mode_forcereg_config_t freg;
    mode_parallel_config_t par;
    mode_stiffadapt_config_t s20;
    mode5_pb_config_t pb[3];   /* S23, S24, S26 */
    mode5_reg_config_t reg[2]; /* S21, S25 */
    uint32_t press_ticks;      /* bk_press_s in ticks */
    q24_t press;               /* bk_press [m] */
    q24_t press_step;          /* app_speed per tick [m] */
    q24_t press_speed;         /* app_speed [m/s] */
    q16_t acc_t;               /* vt_acc [m/s²] Q15.16 (p̈_d while ṡ ramps) */
    uint32_t legs;             /* bk_legs: slide legs (1: one slide; odd legs come back) */
    bool contour;              /* mode_ref = 1: the contour reference (mode_contour.h) */
    mode_contour_config_t ct;  /* ct_k, ct_lead */
    q16_t fn_set;              /* fn_set [N] (the contour depth's force) */
    uint32_t stall_ticks;      /* ct_stall_s in ticks (0: never) */
} ctl_modes_config_t;

/* The running law's state: only the member of the latched mode is live. */
typedef union {
    mode_compliance_state_t s8;
    mode_impedance_state_t imp;
    mode_forcereg_state_t freg;
    mode_parallel_state_t par;
    mode_stiffadapt_state_t s20;
    mode5_pb_state_t pb;   /* S23 / S24 / S26 */
    mode5_reg_state_t reg; /* S21 / S25 */
} ctl_modes_law_t;

typedef struct {
    uint8_t mode;       /* the mode latched at START (0 = hybrid) */
    q24_t p0[2];        /* contact point [m] */
    q30_t n0[2];        /* normal at the contact, unit Q1.30 */
    q30_t t0[2];        /* tangent at the contact, unit Q1.30 */
    q24_t d;            /* press offset along n0 [m] */
    int64_t s;          /* slide distance along t0 [m] Q16.48 */
    q24_t sd;           /* slide speed ṡ [m/s] */
    uint32_t end_ticks; /* ticks held at the end of the slide */
    uint32_t leg;       /* slide legs completed (bk_legs) */
    q24_t dmax;         /* contour: the inward offset of fn_set [m] */
    int64_t sref;       /* contour: ∫ṡ dt [m] Q16.48 (the advance asked of the reference) */
    uint32_t stall;     /* contour: sliding ticks of the current stall window */
    int64_t win_path;   /* contour: ct.path at the window's start [m] Q16.48 */
    int64_t win_sref;   /* contour: sref at the window's start [m] Q16.48 */
    bool stalled;       /* contour: the tracking phase ended by ct_stall_s */
    mode_contour_state_t ct;
    ctl_modes_law_t law;
} ctl_modes_state_t;

/* What a mode tick publishes (ctl_telemetry_t.md). */
typedef struct {
    q24_t pd[2];    /* p_d [m] */
    q24_t pd_d[2];  /* ṗ_d [m/s] */
    q16_t fd[2];    /* f_d [N] */
    q24_t s;        /* slide distance s [m] */
    uint32_t mstat; /* MODE_ST_* bits of the law */
    q24_t vhat[2];  /* the observer's velocity estimate [m/s]: S25 θ (= the low-passed ṗ_e when
                       m25_alpha1 = m25_alpha2), S26 ν; 0 in the other modes */
    q24_t pi[MODE5_NPI]; /* S23/S24/S26: the dynamic parameters of this tick (S24: π̂), Q7.24;
                            0 in the other modes */
    mode_tm_t
        law; /* the law's terms (mode_common.h): p_e, errors, p_c, Δf, integral, a_p, τ, ε̂, ψ */
} ctl_modes_tm_t;

/* What ctl_modes_config refused: param_id_t, the value and the reason (static text). */
typedef struct {
    int param;
    int32_t value;
    const char *reason;
} ctl_modes_err_t;

/*
 * ctl_modes_config: every mode's configuration from p (all wired modes, so that any of them may
 * be selected while idle), checked with the modules' mode_*_config_check. tick_us: control period.
 * kin: the arm's kinematics (ctl's). Returns 0, or −1 with *err (the offending parameter).
 * Uses 64-bit divisions: start-up only.
 */
int ctl_modes_config(const params_t *p, const kin_config_t *kin, uint32_t tick_us,
                     ctl_modes_config_t *mc, ctl_modes_err_t *err);

/* ctl_modes_start: bumpless start of `mode` at the contact: p0 = pe, n0 = (cn, sn), law state
 * reset (S16/S17 with p_d = p_e; S14/S15 p_c0 = p_e; S18/S20 p_c = 0); S8 and S10/S11 start
 * with p_d = p_e + (fn/k) n0 (fn: normal contact force [N], k = K_P or K_p; S11 with
 * Δp_dc = (fn/k) n0, i.e. p_c = p_e), so their force at the first tick is the contact force
 * (capped at bk_press).
 * Scaling and overflow: fn ≥ 0 Q16 shifted by 20 in int64, divided by k Q12 → Q24 (≤ bk_press). */
void ctl_modes_start(const ctl_modes_config_t *mc, ctl_modes_state_t *ms, uint8_t mode,
                     const q24_t pe[2], q30_t cn, q30_t sn, q16_t fn);

/* Inputs of one mode tick (from ctl's estimate stage). */
typedef struct {
    bang_t q[2];     /* joint angles */
    int32_t qd[2];   /* filtered joint velocities [rad/s] Q7.24 */
    q16_t f[2];      /* force of the probe on the workpiece, tared [N] (= the book's f) */
    q30_t cn, sn;    /* current normal estimate n = (cn, sn) */
    q16_t fbar;      /* force set-point magnitude f̄ [N] (ramped) */
    q16_t fbar_d;    /* its rate [N/s] (S20's ḟ_d) */
    q24_t vt_set;    /* slide speed set-point [m/s] */
    q24_t vt_step;   /* ṡ ramp per tick [m/s] */
    uint32_t dt_q32; /* period [s] Q0.32 */
    uint32_t ticks;  /* ticks since the contact (0 at the first tracking tick) */
    q24_t trk_len;   /* slide length (0: until stopped) [m] */
    bool contact;    /* the task frame's contact gate (contour reference) */
    q16_t fn;        /* normal force nᵀf [N] (contour reference) */
    q24_t pe[2];     /* tip position p_e = FK(q) [m] (ctl's; contour reference) */
} ctl_modes_in_t;

/*
 * ctl_modes_step: p_d(t), f_d(t), the law of ms->mode → τ [N·m] Q15.16 (without friction
 * compensation). Returns the law's MODE_ST_* bits; *done is set when the tracking phase has
 * reached its end (the hold at the end of the slide, or the hold time for S14/S15).
 * Scaling and overflow: d, s in Q24/Q16.48 (s saturates at ±16384 m), n0·d and t0·s as
 * Q24×Q30 → Q24 rounded; p_d sums saturate (±128 m); f_d = f̄ n as Q16×Q30 → Q16; the laws as
 * their headers state.
 */
uint32_t ctl_modes_step(const ctl_modes_config_t *mc, ctl_modes_state_t *ms,
                        const ctl_modes_in_t *in, q16_t tau[2], ctl_modes_tm_t *tm, bool *done);

#ifdef __cplusplus
}
#endif

#endif /* SCARA_CTL_MODES_H */
