/*
 * mode_common.h — what the book's interaction-control modes (Siciliano & Villani, Ch. 3–4)
 * share: the arm description, the per-tick inputs, the telemetry record, and fixed-point helpers
 * (sensing, force error, 64-bit integrators, the resolved-acceleration inner loop).
 *
 * Every mode module (mode_compliance, mode_impedance, mode_forcereg, mode_parallel,
 * mode_stiffadapt) has the same shape:
 *
 *   mode_X_config_t cfg;      (gains, arm; checked by mode_X_config_check)
 *   mode_X_state_t st;        mode_X_init(&cfg, &st);  mode_X_reset(&cfg, &st, ...) at start
 *   each tick:  uint32_t status = mode_X_step(&cfg, &st, &in, tau);   telemetry in st.tm
 *
 * Conventions (book-spec §0):
 *  - f is the force exerted BY the end effector ON the environment, base frame (the negated
 *    sensor reading if the sensor reports the force acting on the probe);
 *  - n (when used) is the unit contact normal pointing from the EE into the environment;
 *  - gravity terms do not exist: the SCARA's joint axes are vertical, g(q) ≡ 0 (dyn.h).
 *
 * Integrators: explicit forward Euler for ∫Δf and ψ, semi-implicit Euler for the second-order
 * compliant frames (ṗ_c += T p̈_c, then p_c += T ṗ_c), at the period cfg.arm.dt_q32. State is
 * held in 64-bit accumulators in Q16.48 (±32768 in the quantity's unit, 3.6e-15 resolution).
 */
#ifndef SCARA_MODE_COMMON_H
#define SCARA_MODE_COMMON_H

#include <stddef.h>
#include <stdbool.h>
#include <stdint.h>

#include "dyn.h"
#include "fix.h"
#include "kin.h"

#ifdef __cplusplus
extern "C" {
#endif

/* The arm: kinematics, dynamics constants and control period. */
typedef struct {
    kin_config_t kin; /* l1, l2, singularity threshold (kin.h) */
    dyn_config_t dyn; /* dynamics constants (dyn.h; defaults from the generated dyn_model_gen.h) */
    uint32_t dt_q32;  /* control period [s] Q0.32 (1 ms = 4294967); mode_dt_q32_from_us() */
} mode_arm_t;

/* Inputs of one tick (one trajectory / set-point sample). */
typedef struct {
    bang_t q[2];    /* joint angles (binary angle) */
    q16_t qd[2];    /* joint velocities [rad/s] Q15.16 */
    q16_t f[2];     /* force of the EE on the environment, base frame [N] Q15.16 */
    q24_t pd[2];    /* desired position p_d [m] Q7.24 */
    q24_t pd_d[2];  /* ṗ_d [m/s] Q7.24 */
    q16_t pd_dd[2]; /* p̈_d [m/s²] Q15.16 */
    q16_t fd[2];    /* desired force f_d [N] Q15.16 (should be ∥ n, book Ch.4) */
    q16_t fd_d[2];  /* ḟ_d [N/s] Q15.16 (S20 only) */
    q16_t fd_dd[2]; /* f̈_d [N/s²] Q15.16 (S20 only) */
    q30_t n[2];     /* contact normal estimate, unit, Q1.30 (only with cfg.along_n) */
} mode_in_t;

/* Telemetry of one tick: every intermediate term (unused ones are 0). */
typedef struct {
    q24_t pe[2];       /* end-effector position p_e [m] */
    q24_t ve[2];       /* ṗ_e = J q̇ [m/s] */
    q24_t dp[2];       /* position error used by the law (p_d − p_e, or p_c − p_e) [m] */
    q24_t pc[2];       /* compliant frame / force-loop position p_c [m] (absolute in S11, offset
                        in S17/S18/S20, p_c0 in S14/S15) */
    q24_t pcd[2];      /* ṗ_c [m/s] */
    q16_t pcdd[2];     /* p̈_c [m/s²] */
    q16_t df[2];       /* Δf = f_d − f as used (projected on n if along_n) [N] */
    q16_t fi[2];       /* integral action term K_Ip ∫Δf [N] (S14/S16) or [m/s²] (S15/S17) */
    q16_t ucmd[2];     /* task command: γ [N] (Jᵀ laws) or a_p [m/s²] (inverse-dynamics laws) */
    dyn_id_terms_t id; /* inverse-dynamics terms (inverse-dynamics laws only) */
    q16_t tau[2];      /* joint torques [N·m] */
    int32_t eps_hat;   /* S20: compliance estimate ε̂ [m/N] Q40 */
    q16_t psi[2];      /* S20: ψ [N·s] */
    q16_t fc[2];       /* S20: f_c [N] */
    q24_t phi[2];      /* S20: φ [m] */
    uint32_t status;   /* MODE_ST_* of this tick */
} mode_tm_t;

/* Status bits returned by every mode step (and kept in tm.status). */
#define MODE_ST_OK 0x0U
#define MODE_ST_SINGULAR 0x1U  /* |det J| clamped (dyn_jsolve) or |sin q2| < kin sing_s2 */
#define MODE_ST_INT_SAT 0x2U   /* an integrator hit its limit */
#define MODE_ST_EPS_CLAMP 0x4U /* S20: ε̂ held at eps_min/eps_max */
#define MODE_ST_ACC_SAT 0x8U /* α = J⁻¹(a_p − J̇q̇) saturated (Q15.16 range): τ is not the law's */

/* mode_dt_q32_from_us: period [µs] → [s] Q0.32, rounded; 1000 µs → 4294967 (error 2.3e-10 s).
 * Scaling and overflow: 64-bit product, exact for period_us < 10^6 (result < 2^32). */
uint32_t mode_dt_q32_from_us(uint32_t period_us);

/* mode_arm_check: 0 if the arm is usable; −1 kin l1/l2 ≤ 0, −2 dyn.l1 ≠ kin.l1, −3 dt = 0,
 * −10 + dyn_config_check code (−11 … −14) for the dynamics constants. */
int mode_arm_check(const mode_arm_t *arm);

/* Pose, p_e and ṗ_e of one tick. */
typedef struct {
    kin_pose_t pose;
    q24_t pe[2];
    q24_t ve[2];
} mode_sense_t;

/* mode_sense: kin_fk at q, p_e = (x, y), ṗ_e = J q̇ (dyn_jv) when use_qd, else ṗ_e = 0 and
 * in->qd is never read (S25, S26: no velocity measurement). When tm is not NULL, also writes
 * p_e and ṗ_e to tm->pe, tm->ve. Returns MODE_ST_SINGULAR when |sin q2| < kin.sing_s2.
 * Scaling and overflow: as kin_fk and dyn_jv. */
uint32_t mode_sense(const mode_arm_t *arm, const mode_in_t *in, bool use_qd, mode_sense_t *s,
                    mode_tm_t *tm);

/* mode_force_error: Δf = f_d − f [N] Q16, saturating; with along_n, Δf ← n (nᵀ Δf) (only the
 * normal component acts; not in the book, see docs/modes.md §3).
 * Scaling and overflow: nᵀΔf as Q30×Q16 summed in int64, rounded to Q16; n_i·s rounded to
 * Q16; error ≤ 1 LSB. */
void mode_force_error(const mode_in_t *in, bool along_n, q16_t df[2]);

/* 64-bit integrators in Q16.48 (acc). mode_integ: acc + rate·dt for rate in Q<rate_q>
 * (rate_q ∈ {16, 24}), saturating at ±lim (lim > 0, Q48; returns true when it clamped).
 * Scaling and overflow: rate·dt_q32 is exact in int64 (< 2^63), shifted to Q48 with rounding
 * (rate_q = 24: 8 bits, error ≤ 0.5 LSB of Q48); the sum saturates at ±lim. */
bool mode_integ(int64_t *acc, int32_t rate, unsigned rate_q, uint32_t dt_q32, int64_t lim);

/* Read an accumulator (Q48) as Q24 / Q16 / Q20, rounded, saturating to int32. */
int32_t mode_acc_to(int64_t acc, unsigned q);

/* Largest accumulator magnitude: 2^62 (±16384 in the quantity's unit). */
#define MODE_ACC_LIM ((int64_t)1 << 62)

/* mode_kx: K·x for a 2×2 gain K in Q<kq> and a vector x in Q<xq>, result in Q<outq>.
 * Scaling and overflow: exact int64 dot products (saturating at ±2^63), one rounding (shift
 * kq + xq − outq ≥ 0), saturation to int32. Error ≤ 0.5 LSB. */
void mode_kx(const int32_t k[2][2], unsigned kq, const int32_t x[2], unsigned xq, unsigned outq,
             int32_t out[2]);

/* mode_kx_diag: diag(k)·x, as mode_kx with a diagonal gain. */
void mode_kx_diag(const int32_t k[2], unsigned kq, const int32_t x[2], unsigned xq, unsigned outq,
                  int32_t out[2]);

/* mode_inner_accel: the resolved-acceleration law of the inner motion loop,
 *   a_p = p̈_r + K_Dp (ṗ_r − ṗ_e) + K_Pp (p_r − p_e)         ((2.33), (3.26), (4.20), (4.31))
 * kpp [1/s²], kdp [1/s] Q15.16 (diagonal); positions/velocities Q24, accelerations Q16.
 * Writes p_r − p_e to dp. Scaling and overflow: errors saturate at ±128 m (m/s); gain
 * products Q16×Q24 → Q16 rounded, sums saturate at ±32768 m/s². Error ≤ 2 LSB. */
void mode_inner_accel(const q16_t kpp[2], const q16_t kdp[2], const q24_t pr[2], const q24_t prd[2],
                      const q16_t prdd[2], const mode_sense_t *s, q24_t dp[2], q16_t ap[2]);

/* mode_idyn: τ = B J⁻¹(a − J̇q̇) + C q̇ + F q̇ + Jᵀ f (f = in->f, or none if with_f is false),
 * terms into tm->id, τ into tm->tau and tau. Returns MODE_ST_SINGULAR if J⁻¹ was damped,
 * MODE_ST_ACC_SAT if α saturated.
 * Scaling and overflow: dyn_invdyn. */
uint32_t mode_idyn(const mode_arm_t *arm, const mode_sense_t *s, const mode_in_t *in,
                   const q16_t a[2], bool with_f, mode_tm_t *tm, q16_t tau[2]);

#ifdef __cplusplus
}
#endif

#endif /* SCARA_MODE_COMMON_H */
