/*
 * sup.h — supervisor: limits, stale inputs, watchdog. The first violation latches a fault code
 * and the value that tripped it; ctl_step then commands zero torque with the drives disabled in
 * the same tick. Only sup_reset clears the latch.
 */
#ifndef SCARA_SUP_H
#define SCARA_SUP_H

#include <stdbool.h>
#include <stdint.h>

#include "fix.h"

/* Fault codes (the bus carries them as one byte). Keep the values stable. */
typedef enum {
    SUP_FAULT_NONE = 0,
    SUP_FAULT_FORCE = 1,     /* |F| > f_max; value = |F| [N] Q15.16 */
    SUP_FAULT_TORQUE = 2,    /* |τ_j| > tau_max_j; joint j; value = τ_j [N·m] Q15.16 */
    SUP_FAULT_VELOCITY = 3,  /* |q̇_j| > qd_max; joint j; value = q̇_j [rad/s] Q7.24 */
    SUP_FAULT_WORKSPACE = 4, /* q_j outside [min, max]; joint j; value = q_j (2^31 = π) */
    SUP_FAULT_STALE_ENC = 5, /* no fresh encoder sample for > stale ticks; joint j; value = ticks */
    SUP_FAULT_STALE_FORCE = 6, /* no fresh force sample for > stale ticks; value = ticks */
    SUP_FAULT_WATCHDOG = 7,    /* tick did not advance by 1..wd_ticks; value = increment */
    SUP_FAULT_DRIVE = 8,       /* a drive reported not-ready while enabled; joint j */
    SUP_FAULT_TARE = 9,        /* |bias| > tare_max at tare; value = |bias| [N] Q15.16 */
    SUP_FAULT_MODE_SINGULAR =
        10, /* book mode: J⁻¹ damped / |sin q2| < kin_sing_s2 (MODE_ST_SINGULAR);
                                     value = the law's MODE_ST_* bits */
    SUP_FAULT_MODE_SAT = 11,  /* book mode: joint acceleration α beyond Q15.16 (MODE_ST_ACC_SAT):
                                     τ is not the law's; value = MODE_ST_* bits */
    SUP_FAULT_DRIVE_OFF = 12, /* a drive commanded on reports Enabled = 0 in more than
                                 drive_off_ticks consecutive fresh samples (lost commands: the
                                 drive's own watchdog switched it off); joint j; value = ticks */
} sup_fault_t;

typedef struct {
    q16_t f_max;      /* [N] */
    q16_t tau_max[2]; /* [N·m] */
    int32_t qd_max;   /* [rad/s] Q7.24 */
    int32_t q_min[2]; /* signed binary angles (2^31 = π) */
    int32_t q_max[2];
    uint32_t stale_ticks;     /* ≥ 1 */
    uint32_t wd_ticks;        /* ≥ 1 */
    uint32_t drive_off_ticks; /* ≥ 1: fresh drive samples reporting Enabled = 0 while commanded
                                 on that are tolerated (the drive's answer lags the command by
                                 one tick; a late command may cost one more) */
} sup_config_t;

typedef struct {
    sup_fault_t fault;   /* latched code */
    uint8_t joint;       /* joint of the fault (0, 1), 0 when not joint-specific */
    int32_t value;       /* the value that tripped (format per code above) */
    uint32_t tick_fault; /* tick of the trip */
    uint32_t last_tick;
    bool have_tick;
    uint32_t stale[3];     /* consecutive ticks without a fresh sample: enc1, enc2, force */
    uint32_t drive_off[2]; /* consecutive fresh samples of drive j reporting Enabled = 0 while
                              it was commanded on */
} sup_state_t;

void sup_reset(sup_state_t *st);       /* clears the latch and the counters */
void sup_clear_fault(sup_state_t *st); /* clears only the latch (fault reset command) */

/* sup_trip: latch `code` (only if no fault is latched yet). Returns true if latched now. */
bool sup_trip(sup_state_t *st, sup_fault_t code, unsigned joint, int32_t value, uint32_t tick);

/*
 * sup_check_inputs: watchdog (tick increment must be 1..wd_ticks) and staleness (fresh bits:
 * bit 0 enc1, bit 1 enc2, bit 2 force). Runs every tick in every phase.
 * Scaling and overflow: counters saturate at UINT32_MAX; tick increments are unsigned
 * modulo 2^32 (a counter wrap is a normal increment).
 */
void sup_check_inputs(const sup_config_t *cfg, sup_state_t *st, uint32_t tick, uint8_t fresh);

/* sup_check_limits: force magnitude, joint velocities, workspace. Comparisons only. */
void sup_check_limits(const sup_config_t *cfg, sup_state_t *st, uint32_t tick, q16_t fmag,
                      const bang_t q[2], const int32_t qd_q24[2]);

/* sup_check_torque: the joint torque commands. Comparisons only. */
void sup_check_torque(const sup_config_t *cfg, sup_state_t *st, uint32_t tick, const q16_t tau[2]);

/*
 * sup_check_drive_on: a drive that was commanded on in the previous tick (cmd_prev: bit j) must
 * report Enabled (reported: bit j) in this tick's feedback (fresh: bit j = its sample arrived;
 * a missing sample neither counts nor clears: staleness is sup_check_inputs' job). More than
 * drive_off_ticks consecutive samples reporting off trip SUP_FAULT_DRIVE_OFF (value = that
 * count). A drive not commanded on clears its count. Comparisons only; counters saturate.
 */
void sup_check_drive_on(const sup_config_t *cfg, sup_state_t *st, uint32_t tick, uint8_t cmd_prev,
                        uint8_t reported, uint8_t fresh);

#endif /* SCARA_SUP_H */
