/*
 * g4_node.h — the minimal bus node of the STM32G474 image: the controller's side of the tick of
 * docs/bus.md on FDCAN1, around ctl_step. Plain C on top of the FDCAN driver and the project's
 * codec (canmsg.h, in the core), so the host tests run it against the FDCAN register model.
 *
 * Per tick k (two TIM2 events, g4_tim.h):
 *   g4_node_tick_start (update):   RX FIFO 0 emptied (frames after the last deadline: late);
 *                                  SYNC k; NMT start (node 0) every 100 ticks until all three
 *                                  sensors answered one tick; the heartbeat every 100 ticks;
 *   g4_node_tick_step (deadline):  bus health; drain RX FIFO 0 (sensor frames: E2E-checked
 *                                  decode, samples of tick k only) and RX FIFO 1 (heartbeats:
 *                                  the nodes' NMT states); ctl_inputs_t; ctl_step;
 *                                  Drive_Command.
 * What it does NOT do yet, against firmware/port/posix/fw_node.c (issue 16 makes that node
 * portable): heartbeat timeouts (a node's state is its last heartbeat's), the real-time deadline
 * statistics, the 20 ms grace for rejected frames, telemetry, the repetition bookkeeping of a
 * HIL session. START is issued after G4_NODE_START_TICKS consecutive ticks with all samples
 * fresh, the drives ready and all three nodes Operational by their heartbeats, and again after
 * each repetition ended in idle once the port has cleared hold_start; a fault stays latched
 * (no RESET from the node: a person resets the board).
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
    uint32_t tick;             /* k */
    can_e2e_state_t e2e[3];    /* Drive1_Feedback, Drive2_Feedback, FT_Data */
    can_e2e_state_t e2e_hb[3]; /* their heartbeats (CANopen: the codec checks the length only) */
    uint8_t node_state[3];     /* NMT state from the heartbeats of Drive1, Drive2, FTSensor */
    uint8_t have_hb;           /* bit j: a heartbeat of node j arrived */
    uint32_t enc[2];           /* last good encoder counts */
    int16_t force[2];          /* last good Fx, Fy raw */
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
    uint32_t late; /* sensor frames still in RX FIFO 0 at the next tick's start (dropped) */
    fdcan_health_t health;
    uint8_t last_alive; /* alive counter of the last Drive_Command (fault handler) */
} g4_node_t;

void g4_node_init(g4_node_t *n, fdcan_regs_t *can, uint32_t *mram);
void g4_node_tick_start(g4_node_t *n);
void g4_node_tick_step(g4_node_t *n, const ctl_config_t *cfg, ctl_state_t *ctl, ctl_outputs_t *out);

/* The ids the controller receives: the frames of hil/bus/scara.dbc (the generated codec's table)
 * whose sender is not the controller; every_tick ≠ 0: those sent every tick (the sensor frames,
 * for RX FIFO 0), else the others (the heartbeats, for RX FIFO 1: on the G4 each FIFO has only
 * 3 elements, and a heartbeat tick brings 6 frames). Writes at most max ids, returns how many. */
uint32_t g4_node_accept_ids(uint16_t *ids, uint32_t max, int every_tick);

/* 1 once each of the three nodes' last heartbeat said Operational. */
int g4_node_all_operational(const g4_node_t *n);

/* A Drive_Command with both drives disabled and zero duty (fault handler, shutdown). */
fdcan_status_t g4_node_send_torque_off(fdcan_regs_t *can, uint32_t *mram, uint8_t alive);

#endif /* SCARA_G4_NODE_H */
