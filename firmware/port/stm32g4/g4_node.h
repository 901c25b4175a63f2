/*
 * g4_node.h — the minimal bus node of the STM32G474 image: the controller's side of the tick of
 * docs/bus.md on FDCAN1, around ctl_step. Plain C on top of the FDCAN driver and the project's
 * codec (canmsg.h, in the core), so the host tests run it against the FDCAN register model.
 *
 * Per tick k (two TIM2 events, g4_tim.h):
 *   g4_node_tick_start (update):   SYNC k; NMT start (node 0) every 100 ticks until all three
 *                                  sensors answered one tick; the heartbeat every 100 ticks;
 *   g4_node_tick_step (deadline):  bus health; drain RX FIFO 0 (E2E-checked decode, samples
 *                                  of tick k only); ctl_inputs_t; ctl_step; Drive_Command.
 * What it does NOT do yet, against firmware/port/posix/fw_node.c (issue 16 makes that node
 * portable): the heartbeat consumer (node states), the real-time deadline statistics, the
 * 20 ms grace for rejected frames, telemetry, the repetition bookkeeping of a HIL session.
 * START is issued after G4_NODE_START_TICKS consecutive ticks with all samples fresh and the
 * drives ready, and again after each repetition ended in idle once the port has cleared
 * hold_start; a fault stays latched (no RESET from the node: a person resets the board).
 */
#ifndef SCARA_G4_NODE_H
#define SCARA_G4_NODE_H

#include <stdint.h>

#include "can_e2e.h"
#include "canmsg.h"
#include "ctl.h"
#include "g4_fdcan.h"

#define G4_NODE_START_TICKS 100U
#define G4_NODE_HEARTBEAT_TICKS 100U

typedef struct {
    fdcan_regs_t *can;
    uint32_t *mram;
    uint32_t tick;          /* k */
    can_e2e_state_t e2e[3]; /* Drive1_Feedback, Drive2_Feedback, FT_Data */
    uint32_t enc[2];        /* last good encoder counts */
    int16_t force[2];       /* last good Fx, Fy raw */
    uint8_t drive_fault[2];
    uint8_t drive_on[2];
    uint8_t got;      /* CTL_FRESH_* of this tick */
    uint8_t seen_all; /* all three sensors answered once: NMT start no longer sent */
    uint8_t running;  /* a repetition is in progress (START given, not yet idle) */
    uint8_t seen_active;
    uint32_t fresh_run; /* consecutive ticks with everything fresh and ready */
    uint32_t starts;    /* START commands given */
    uint32_t reps_done; /* repetitions that ended (idle or fault) */
    uint8_t rep_ended;  /* set when a repetition ended this tick (save the ILC table) */
    uint8_t hold_start; /* set with rep_ended; no START while set: the port clears it
                                  once the ILC table is saved (the tables do not change while
                                  idle, so thread mode may serialise them meanwhile) */
    /* counters */
    uint32_t rx, crc_errors, alive_errors, malformed, stale, tx_errors;
    fdcan_health_t health;
    uint8_t last_alive; /* alive counter of the last Drive_Command (fault handler) */
} g4_node_t;

void g4_node_init(g4_node_t *n, fdcan_regs_t *can, uint32_t *mram);
void g4_node_tick_start(g4_node_t *n);
void g4_node_tick_step(g4_node_t *n, const ctl_config_t *cfg, ctl_state_t *ctl, ctl_outputs_t *out);

/* The ids the controller receives: every frame of hil/scara.dbc (the generated codec's table)
 * whose sender is not the controller. Writes at most max ids, returns how many. */
uint32_t g4_node_accept_ids(uint16_t *ids, uint32_t max);

/* A Drive_Command with both drives disabled and zero duty (fault handler, shutdown). */
fdcan_status_t g4_node_send_torque_off(fdcan_regs_t *can, uint32_t *mram, uint8_t alive);

#endif /* SCARA_G4_NODE_H */
