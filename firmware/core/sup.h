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

/* Fault codes (the bus carries them as one byte): sup_fault_t, SUP_FAULT_NONE … generated from
 * firmware/facts/faults.csv, which keeps the values and says each code's tripping value and its
 * format (docs/facts.md). */
#include "facts_gen.h"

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
    uint32_t enc_jump;        /* largest joint step between two fresh samples (2^31 = π) */
    q16_t rate_max;           /* largest filtered d|F|/dt [N/tick] Q15.16 */
    uint16_t fs_sat;          /* raw force counts: |raw| ≥ this trips FORCE_SAT (1..32768) */
    uint16_t rate_shift;      /* the rate filter: first-order, time constant 2^rate_shift ticks */
    uint16_t rate_settle;     /* watched ticks before the rate and the prediction are armed */
    uint16_t horizon;         /* prediction horizon [ticks] (0: no prediction) */
    q24_t lost_dist;          /* tracking travel without contact that trips CONTACT_LOST [m] */
    q16_t ret_f_max;          /* largest |F| during the return [N] */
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
    bang_t q_prev[2];      /* the last fresh joint angle (enc_jump) */
    bool have_q[2];
    q16_t f_prev; /* |F| of the previous tick */
    bool have_f;
    int32_t rate_acc; /* the rate filter's state: rate · 2^rate_shift [N/tick] Q15.16 */
    q16_t rate;       /* filtered d|F|/dt [N/tick] Q15.16 (0 while not watched) */
    uint32_t watched; /* consecutive ticks watched (saturates) */
    q24_t lost;       /* tracking travel without contact so far [m] */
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

/*
 * sup_check_force_sensor: the raw counts of a fresh force sample (fresh: the force bit) must be
 * below fs_sat in magnitude (a saturated sensor hides the true force). Every phase.
 */
void sup_check_force_sensor(const sup_config_t *cfg, sup_state_t *st, uint32_t tick,
                            const int16_t raw[2], bool fresh);

/*
 * sup_check_enc_jump: a fresh joint angle (fresh: bit j) must lie within enc_jump of the
 * previous fresh one; the first sample after sup_reset only initialises. Every phase.
 * Scaling and overflow: the step is the signed binary-angle difference (modulo one turn).
 */
void sup_check_enc_jump(const sup_config_t *cfg, sup_state_t *st, uint32_t tick, const bang_t q[2],
                        uint8_t fresh);

/*
 * sup_check_force_rate: collision and prediction. The per-tick change of |F| is filtered
 * (rate_acc += d − rate_acc >> rate_shift; rate = rate_acc >> rate_shift) in every watched
 * tick (watch: the caller's phases, tracking, retract, return); an unwatched tick clears the
 * filter and the count. From rate_settle watched ticks on: rate > rate_max trips COLLISION,
 * fmag + rate·horizon > f_max trips FORCE_PRED (a falling force predicts nothing).
 * Scaling and overflow: saturating Q15.16 sums; rate·horizon in 64 bits, clamped.
 */
void sup_check_force_rate(const sup_config_t *cfg, sup_state_t *st, uint32_t tick, q16_t fmag,
                          bool watch);

/*
 * sup_check_contact: while tracking without contact the tip's travel (step: this tick's, m
 * Q7.24, ≥ 0) is summed; contact or another phase clears it; more than lost_dist trips
 * CONTACT_LOST. Saturating sum.
 */
void sup_check_contact(const sup_config_t *cfg, sup_state_t *st, uint32_t tick, bool tracking,
                       bool contact, q24_t step);

/* sup_check_return_force: in the return (in_return) |F| above ret_f_max trips RETURN_FORCE. */
void sup_check_return_force(const sup_config_t *cfg, sup_state_t *st, uint32_t tick, bool in_return,
                            q16_t fmag);

#endif /* SCARA_SUP_H */
