/*
 * ctl.h — the controller: one deterministic step per 1 kHz tick.
 *
 * This is the seed paper's explicit hybrid force/velocity controller (eq. 2) with everything
 * around it: encoder decoding, velocity estimate, force scaling and tare, SCARA kinematics,
 * task-frame estimate, tangential-velocity PID, normal-force PI with anti-windup, normal velocity
 * feedback, feedforward, friction compensation, gain scheduling, the phase machine and the
 * supervisor. Design notes, defaults and measured figures: docs/controller.md.
 *
 * How the firmware process uses it (the port, e.g. firmware/port/posix):
 *
 *   params_t p;  params_defaults(&p);  [load a parameter file into p]
 *   ctl_config_t cfg;  ctl_cfg_error_t err;
 *   if (ctl_config_from_params(&p, &cfg, &err) != 0) { report err; refuse to run; }
 *   ctl_state_t st;  ctl_init(&cfg, &st);
 *   every tick (after SYNC, with what the bus delivered for this tick):
 *     ctl_inputs_t in = { .tick, .enc_raw, .force_raw, .fresh, .drive_ready, .drive_on, .cmd,
 *                         .mode };
 *     ctl_outputs_t out;
 *     ctl_step(&cfg, &st, &in, &out);
 *     send out.duty[], out.drive_enable; publish out.phase/.fault/.status and out.tm (telemetry)
 *
 * ctl_step is a pure function of (cfg, st, in) → (st, out): no globals, no heap, no float, no
 * clock; the same inputs give the same bits on every target and build.
 *
 * Order inside one tick (fixed, STYLE.md):
 *   1. outputs invalidated (zero duty, drives off)
 *   2. supervisor: watchdog (tick increment) and stale inputs
 *   3. estimate: encoders → q, velocity filter → q̇, force scaling/tare → F, kinematics
 *      (x, y, J), task frame θ, v = J q̇, (vt, vn), (ft, fn)
 *   4. commands and phase machine
 *   5. supervisor: force, velocity and workspace limits (while the drives are enabled)
 *   6. control law of the phase → τ (joint torques)
 *   7. supervisor: torque limits
 *   8. actuate: τ → PWM duty; any latched fault gives zero duty and drives off in this tick
 *
 * Units and formats are given on every field (fix.h: q16 = Q15.16, q24 = Q7.24, bang = binary
 * angle, 2^32 = one turn; "sbang" = signed binary angle, 2^31 = π).
 */
#ifndef SCARA_CTL_H
#define SCARA_CTL_H

#include <stdbool.h>
#include <stdint.h>

#ifdef __cplusplus
extern "C" {
#endif

#include "ctl_modes.h"
#include "enc.h"
#include "excite.h"
#include "facts_gen.h"
#include "fix.h"
#include "fric.h"
#include "fsens.h"
#include "gsched.h"
#include "ilc.h"
#include "ilc_path.h"
#include "jdamp.h"
#include "kin.h"
#include "params_gen.h"
#include "pid.h"
#include "ret.h"
#include "sup.h"
#include "tframe.h"
#include "vel.h"

/* ---- inputs ---------------------------------------------------------------------------------- */

/* Bits of ctl_inputs_t.fresh: a new, valid (CRC and alive counter checked by the bus layer)
 * sample arrived for this tick. A sample that is not fresh is not used: the last fresh value is
 * held, and the supervisor trips after sup_stale_ticks consecutive misses. */
#define CTL_FRESH_ENC1 0x01U
#define CTL_FRESH_ENC2 0x02U
#define CTL_FRESH_FORCE 0x04U
#define CTL_FRESH_ALL 0x07U

/* Bits of ctl_inputs_t.drive_ready: drive j reports ready (no drive fault). The same bits in
 * ctl_inputs_t.drive_on: drive j reports its power stage on (the feedback's Enabled bit). */
#define CTL_DRIVE1 0x01U
#define CTL_DRIVE2 0x02U

typedef enum {
    CTL_CMD_NONE = 0,
    CTL_CMD_START = 1, /* idle → approach (tare, guarded move) → track; ignored unless idle */
    CTL_CMD_STOP = 2,  /* approach/track → retract (→ return) → idle; return → idle */
    CTL_CMD_RESET = 3, /* fault → idle (clears the latched fault) */
} ctl_cmd_t;

/* Controller modes (= firmware parameter `mode`; the scenario key controller.mode).
 * The mode is latched by CTL_CMD_START, i.e. only while idle; in any other phase a different
 * ctl_inputs_t.mode is ignored and flagged (CTL_ST_MODE_REFUSED). 1..5 are the book's Ch.3–4
 * controllers (ctl_modes.h: approach and retract as the hybrid mode, the law in TRACK);
 * 6..8 are the Ch.5 passivity-based laws S23, S24, S26, 9 and 10 the Ch.5 regulators S21, S25;
 * START with a mode above 10 is refused (CTL_ST_REFUSED). */
/* ctl_mode_t: CTL_MODE_HYBRID = 0 … CTL_MODE_OUTPUT_FB_LIN = 10, generated from
 * firmware/facts/modes.csv (facts_gen.h, docs/facts.md). */

typedef struct {
    uint32_t tick;        /* tick counter of this step; must advance by 1 (wraps) */
    uint32_t enc_raw[2];  /* raw motor encoder counters (low enc_counter_bits bits used) */
    int16_t force_raw[2]; /* raw Fx, Fy counts of the F/T sensor (base frame, belt-held) */
    uint8_t fresh;        /* CTL_FRESH_* bits */
    uint8_t drive_ready;  /* CTL_DRIVE* bits */
    uint8_t drive_on;     /* CTL_DRIVE* bits: Enabled in this tick's drive feedback (it answers
                             the previous tick's command; sup_drive_off_ticks of grace) */
    uint8_t cmd;          /* ctl_cmd_t, acted on in this tick (edge, not level) */
    uint8_t mode;         /* ctl_mode_t requested with CTL_CMD_START */
} ctl_inputs_t;

/* ---- outputs --------------------------------------------------------------------------------- */

/* ctl_phase_t: CTL_PHASE_IDLE = 0, APPROACH, TRACK, RETRACT, FAULT, RETURN = 5, generated from
 * firmware/facts/phases.csv (facts_gen.h, docs/facts.md). */

/* Bits of ctl_outputs_t.status (this tick). */
#define CTL_ST_CONTACT 0x0001U       /* task-frame gate: in contact */
#define CTL_ST_SINGULAR 0x0002U      /* |sin q2| < kin_sing_s2 */
#define CTL_ST_THETA_LIMITED 0x0004U /* θ update clipped by tf_rate_max */
#define CTL_ST_VPID_SAT 0x0008U      /* tangential PID output at ±u_v_max */
#define CTL_ST_FPI_SAT 0x0010U       /* normal-force PI output at ±u_f_max */
#define CTL_ST_DUTY_SAT 0x0020U      /* a duty command was clipped to [−1, 1) */
#define CTL_ST_TARING 0x0040U        /* approach: tare in progress */
#define CTL_ST_NO_CONTACT 0x0080U    /* the last approach travelled app_max_dist without contact */
#define CTL_ST_REFUSED 0x0100U       /* a command was refused this tick (wrong phase or mode) */
#define CTL_ST_TRACK_DONE 0x0200U    /* the last tracking run reached trk_len */
#define CTL_ST_REAPPROACH 0x0400U    /* the current approach is a re-approach after contact loss */
#define CTL_ST_GIVEN_UP 0x0800U      /* re-approaches exhausted: tracking given up */
#define CTL_ST_RET_TIMEOUT 0x1000U   /* the last retract ended by its timeout, not its distance */
#define CTL_ST_MODE_REFUSED                                                                        \
    0x2000U /* ctl_inputs_t.mode differs from the running mode: ignored
                                        (a mode is changed only by START while idle) */
/* the last return ended by its timeout (trajectory + home_settle), not within home_tol */
#define CTL_ST_RETURN_TIMEOUT 0x4000U

/* Every intermediate term worth plotting. */
typedef struct {
    bang_t q[2];                /* joint angles */
    int32_t qd[2];              /* filtered joint velocities [rad/s] Q7.24 */
    int32_t qd_raw[2];          /* differentiated (unfiltered) joint velocities [rad/s] Q7.24 */
    q24_t x, y;                 /* tip position [m] */
    q24_t vx, vy;               /* tip velocity [m/s] */
    q16_t fx, fy;               /* force of the probe on the workpiece, tared [N] */
    q16_t fmag;                 /* |F| [N] */
    bang_t theta;               /* task-frame angle (normal n = (cos θ, sin θ)) */
    bang_t theta_r;             /* θ − q1 (gain schedule and ILC index) */
    q16_t ft, fn;               /* force in the task frame [N] */
    q24_t vt, vn;               /* velocity in the task frame [m/s] */
    q24_t vt_ref;               /* tangential set-point after the ramp [m/s] */
    q24_t vn_ref;               /* normal velocity set-point (approach/retract; 0 in track) [m/s] */
    q16_t fn_ref;               /* normal-force set-point after ramp + ILC [N] */
    q16_t fn_ilc;               /* ILC correction Δf̄n [N] (0 outside tracking or without ILC) */
    q16_t uv_p, uv_i, uv_d, uv; /* tangential velocity PID terms and output [N] */
    q16_t uf_p, uf_i, uf;       /* normal force PI terms and output [N] */
    q16_t un_vfb;               /* k_v,fb·(0 − vn) [N] */
    q16_t un_app;               /* normal velocity loop output in approach/retract [N] */
    q16_t ff_t, ff_n;           /* K_R R: k_v,ff·v̄t and k_f,ff·f̄n [N] */
    q16_t u_t, u_n;             /* total task-frame command U + K_R R [N] */
    q16_t f_cmd[2];             /* Cartesian force command M0T(θ)(U + K_R R) [N] */
    q16_t tau_task[2];          /* Jᵀ f_cmd [N·m] */
    q16_t tau_fric[2];          /* f̂(q̇) [N·m] */
    q16_t tau[2];               /* total joint torque command (before the duty clip) [N·m] */
    q16_t gs_t, gs_n;           /* gain-schedule factors: tangential gains, k_v,fb */
    q24_t path;                 /* tangential distance tracked in this run [m] */
    uint8_t reapproaches;       /* re-approaches in this run */
    uint8_t sub;                /* approach sub-phase: 0 tare, 1 guarded move */
    uint8_t fault_joint;
    int32_t fault_value; /* value that tripped the fault (format: sup.h) */
    uint32_t fault_tick;
    bang_t q_ref[2];   /* return: joint reference of the trajectory (else 0) */
    int32_t qd_ref[2]; /* return: its joint velocity [rad/s] Q7.24 (else 0) */
    uint8_t mode;      /* running (latched) ctl_mode_t */
    ctl_modes_tm_t md; /* book modes in TRACK: p_d, ṗ_d, f_d, s and the law's terms (else 0) */
    q16_t exc;         /* loop-analysis excitation this tick [N] (excite.h; 0 when off): r in
                          fn_ref (exc_mode 1) or d along n in f_cmd (exc_mode 2) */
} ctl_telemetry_t;

typedef struct {
    q15_t duty[2];        /* PWM duty per joint, Q0.15 (sign: j*_dir applied) */
    uint8_t drive_enable; /* CTL_DRIVE* bits */
    uint8_t phase;        /* ctl_phase_t */
    uint8_t fault;        /* sup_fault_t (latched), 0 = none */
    uint16_t status;      /* CTL_ST_* bits */
    ctl_telemetry_t tm;
} ctl_outputs_t;

/* ---- configuration (derived from params_t by ctl_config_from_params) -------------------------- */

typedef struct {
    uint32_t tick_us;
    enc_config_t enc[2];
    vel_config_t vel;
    fsens_config_t fs;
    q16_t tare_max;
    kin_config_t kin;
    tframe_config_t tf;
    pid_config_t pid_v; /* tangential velocity PID (also the approach/retract velocity loops) */
    pid_config_t pid_f; /* normal force PI */
    int32_t kp_v, ki_v, kd_v, kp_f, ki_f, kvfb, kvff, kfff; /* Q15.16, see params.csv */
    bool gs_enable;
    fric_config_t fric[2];
    fric_config_t fric_coulomb[2]; /* fric without viscous term and hump: the book modes' (1–10) */
    jdamp_config_t jdamp;          /* joint damping about q̇_c in hybrid tracking (jdamp.h) */
    uint8_t fric_src; /* fric_src_t: f̂ from the measured or the commanded joint velocity */
    sup_config_t sup;
    q24_t vt_set;    /* [m/s] */
    q24_t vt_step;   /* vt ramp per tick [m/s] */
    q16_t fn_set;    /* [N] */
    q16_t fn_step;   /* fn ramp per tick [N] */
    uint32_t dt_q32; /* tick period [s] Q0.32 */
    bang_t app_dir;
    q24_t app_speed, app_max_dist;
    q16_t app_f_contact;
    uint32_t app_contact_ticks;
    q24_t trk_len;
    uint32_t trk_lost_ticks, trk_reapproach_max;
    q24_t ret_speed, ret_dist;
    uint32_t ret_timeout_ticks;
    bool home_enable;        /* retract → return → idle (else retract → idle) */
    bool ret_retrace;        /* return: retrace the recorded path (ret.h), else the quintic */
    ret_config_t ret;        /* the retracing return (firmware/core/ret.h) */
    uint64_t home_ticks_q40; /* return duration [ticks] per signed binary angle, Q40:
                                  1.875 / (home_qd_max · tick) */
    int32_t home_kp[2], home_kd[2], home_ki[2]; /* Q15.16 [N·m/rad], [N·m·s/rad], [N·m/(rad·s)] */
    q16_t home_i_max;                           /* [N·m] */
    int32_t home_tol;                           /* signed binary angle (2^31 = π) */
    int32_t home_qd_tol;                        /* [rad/s] Q7.24 */
    uint32_t home_settle_ticks;
    uint32_t home_blend_ticks;   /* 0: no blend */
    uint64_t home_blend_inv_q32; /* round(2^32 / home_blend_ticks) */
    int32_t dir[2];              /* joint directions ±1 */
    int32_t duty_per_nm_q30[2];  /* duty (Q0.15 full scale = 1) per N·m of joint torque, Q30 */
    bool ilc_enable;
    ilc_config_t ilc;           /* ILC of the normal-force set-point (firmware/core/ilc.h) */
    uint32_t ilc_commit_slots;  /* end of repetition: slots merged per tick */
    uint8_t ilc_index;          /* ctl_ilc_index_t: which learner (ilc_index) */
    ilc_path_config_t ilc_path; /* the contour-position learner (firmware/core/ilc_path.h) */
    uint32_t ilc_path_commit;   /* its end of repetition: cells per tick */
    uint8_t mode;               /* parameter `mode`: the mode START selects by default (the port
                                  passes it as ctl_inputs_t.mode) */
    ctl_modes_config_t modes;   /* every wired book mode (ctl_modes.h), all checked */
    exc_config_t exc;           /* loop-analysis excitation (excite.h; off by default) */
} ctl_config_t;

/* What ctl_config_from_params refused. */
typedef struct {
    int param;          /* param_id_t of the (first) offending parameter, −1 if none */
    int param2;         /* second parameter of a cross-check, −1 if none */
    int32_t value;      /* stored value of `param` */
    const char *reason; /* static text: what was expected */
} ctl_cfg_error_t;

/*
 * ctl_config_from_params: validate p (every range of the parameter table, then the cross-checks
 * listed in docs/parameters.md) and build cfg. Returns 0, or −1 with *err filled (err may be
 * NULL) and cfg unspecified. Uses 64-bit divisions; call at start-up, not in the tick.
 */
int ctl_config_from_params(const params_t *p, ctl_config_t *cfg, ctl_cfg_error_t *err);

/* ---- state ------------------------------------------------------------------------------------ */

typedef struct {
    uint8_t phase;         /* ctl_phase_t */
    uint8_t sub;           /* approach: 0 = tare, 1 = guarded move */
    uint16_t status_latch; /* NO_CONTACT, TRACK_DONE, GIVEN_UP, RET_TIMEOUT, REAPPROACH: kept
                              until the next start */
    enc_state_t enc[2];
    vel_state_t vel[2];
    fsens_state_t fs;
    int16_t force_raw_last[2];
    tframe_state_t tf;
    pid_state_t pid_t;   /* tangential velocity PID */
    jdamp_state_t jdamp; /* joint damping (hybrid tracking) */
    pid_state_t pid_f;   /* normal force PI */
    pid_state_t pid_n;   /* normal velocity loop in approach/retract */
    sup_state_t sup;
    uint8_t drive_cmd_last; /* CTL_DRIVE* bits commanded in the last tick (out.drive_enable) */
    q24_t vt_ref;           /* ramped tangential set-point */
    q16_t fn_ramp;          /* ramped force set-point (without ILC) */
    q16_t u_n_last;         /* last normal command U_n + ff (bumpless transfer) */
    q24_t p0[2];            /* start position of the current approach/retract [m] */
    q24_t path;             /* tangential distance tracked [m] */
    uint32_t contact_count; /* approach: consecutive ticks above app_f_contact */
    uint32_t lost_count;    /* track: consecutive ticks out of contact */
    uint32_t phase_ticks;   /* ticks in the current phase */
    uint8_t reapproaches;
    bool home_valid;        /* home_q holds a start pose (captured at a START from idle) */
    bang_t home_q[2];       /* start pose: the joint angles at the START (kept by a START within
                               home_tol of it, so repeated returns do not creep) */
    bang_t ret_q0[2];       /* return: joint angles at its start */
    int32_t ret_dq[2];      /* return: home_q − ret_q0, signed binary angle */
    q24_t ret_w[2];         /* return: ret_dq / duration [rad/s] Q7.24 */
    uint32_t ret_T;         /* return: trajectory duration [ticks] ≥ 1 */
    uint64_t ret_inv_T_q32; /* round(2^32 / ret_T) */
    int64_t ret_i[2];       /* return: integral terms [N·m] Q32 (±home_i_max) */
    q16_t ret_tau_b0[2];    /* return: bumpless offset at its first tick [N·m] */
    q16_t tau_last[2];      /* last torque command of a moving phase [N·m] */
    ret_state_t ret;        /* the retracing return: the path recorded since START (5 KB) */
    bool ilc_run_open;      /* a tracking run (an ILC repetition) is in progress */
    uint8_t mode;           /* mode latched at the last START (ctl_mode_t) */
    q16_t fn_ramp_d;        /* book modes: rate of fn_ramp this tick [N/s] */
    bool mode_done;         /* book modes: the tracking phase reached its end (hold or slide) */
    ctl_modes_state_t ms;   /* book modes: trajectory and law state */
    union {                 /* one memory budget: the learner of cfg->ilc_index */
        ilc_state_t ilc;    /* the paper's tables (58 KB): the port may persist them
                                (ilc_persist.h) between runs, never while ilc_committing() */
        ilc_path_state_t ilc_path; /* the contour-position table (61.5 KB) */
    };
} ctl_state_t;

/* Note: ctl_state_t is large (the ILC tables): give it static storage, not the stack. */

/* ctl_init: idle, everything cleared. */
void ctl_init(const ctl_config_t *cfg, ctl_state_t *st);

/*
 * ctl_step: one tick (order above). Never fails: any problem is a latched fault with zero duty
 * and the drives disabled in this very tick.
 * Scaling and overflow: every term is in the format its telemetry field states; each stage
 * saturates (see the module headers); the duty is clipped to [−1, 1 − 2^-15].
 */
void ctl_step(const ctl_config_t *cfg, ctl_state_t *st, const ctl_inputs_t *in, ctl_outputs_t *out);

/*
 * ctl_ilc_correction: the ILC hook. The normal-force set-point correction Δf̄n for this tick
 * of the tracking phase from the ILC module (firmware/core/ilc.h): the tables of the previous
 * runs indexed by (q2, θr = θ − q1); 0 when ilc_enable = 0, in the first run, or while the end
 * of the previous run is still being merged. learn: the tick may be learned from (tracking, in
 * contact, tangential set-point non-zero, no fault; the ILC adds fn ≥ ilc_fn_min).
 * A run (one ILC repetition) starts at the first contact of a START and ends at its retract
 * (STOP, trk_len, re-approaches exhausted) or at a fault (then it is discarded); re-approaches
 * after a contact loss stay within the run. The end is merged over the following ticks,
 * ilc_commit_slots slots per tick.
 */
/* ilc_index: the learner (the state union holds one of them) */
typedef enum {
    CTL_ILC_INDEX_PAPER = 0, /* (q2, θr) grid, ilc.h */
    CTL_ILC_INDEX_PATH = 1,  /* position along the contour, ilc_path.h */
} ctl_ilc_index_t;

/* The path learner's hook (cfg->ilc_index = path): (x, y) the probe [m], learn as for
 * ctl_ilc_correction and not during the force ramp. */
q16_t ctl_ilc_path_correction(const ctl_config_t *cfg, ctl_state_t *st, q24_t x, q24_t y,
                              q16_t fn_meas, bool learn);

/* true while the end of a repetition is being merged (whichever learner): no save meanwhile */
bool ctl_ilc_committing(const ctl_config_t *cfg, const ctl_state_t *st);

q16_t ctl_ilc_correction(const ctl_config_t *cfg, ctl_state_t *st, bang_t q2, bang_t theta_r,
                         q16_t fn_meas, bool learn);

#ifdef __cplusplus
}
#endif

#endif /* SCARA_CTL_H */
