/*
 * g4_node.h — the bus node of the STM32G474 image: the portable bus node of firmware/node
 * (node.h: E2E-checked decode, stale inputs, SYNC, Drive_Command, heartbeat; docs/node.md) on
 * FDCAN1, around ctl_step. Plain C on top of the FDCAN driver, so the host tests run it against
 * the FDCAN register model.
 *
 * Start-up: node_startup on the tick's clock (tick_us per TIM2 tick): each tick start sends
 * what it asks for (NMT start to node 0 with the pre-operational heartbeat), each tick step
 * takes the heartbeats; no SYNC and no ctl_step (drives off) until all three nodes are
 * operational; a start-up that times out (10 s) begins again. Then, per tick k (two TIM2
 * events, g4_tim.h):
 *   g4_node_tick_start (update):   RX FIFO 0 emptied (frames after the last deadline: late);
 *                                  SYNC k;
 *   g4_node_tick_step (deadline):  bus health; drain RX FIFO 0 (sensor frames) and RX FIFO 1
 *                                  (heartbeats: the nodes' NMT states) into node_rx; node_tick
 *                                  → ctl_inputs_t; ctl_step; node_tx: Drive_Command and, every
 *                                  100 ticks, the heartbeat.
 * Not here (docs/node.md): heartbeat timeouts (a node's state is its last heartbeat's), the
 * 20 ms grace for rejected frames, telemetry, the repetition bookkeeping of a HIL session. START is issued after G4_NODE_START_TICKS consecutive ticks
 * with all samples fresh, the drives ready and all three nodes Operational by their
 * heartbeats, and again after each repetition ended in idle once the port has cleared
 * hold_start; a fault stays latched (no RESET from the node: a person resets the board).
 */
#ifndef SCARA_G4_NODE_H
#define SCARA_G4_NODE_H

#include <stdint.h>

#include "can_e2e.h"
#include "canmsg.h"
#include "ctl.h"
#include "g4_fdcan.h"
#include "node.h"

#define G4_NODE_START_TICKS 100U
#define G4_NODE_HEARTBEAT_TICKS NODE_HEARTBEAT_TICKS

typedef struct {
    fdcan_regs_t *can;
    uint32_t *mram;
    node_state_t node;         /* the bus protocol: samples, E2E, NMT states, counters (node.h) */
    uint32_t tick;             /* k */
    uint32_t tick_us;          /* the tick's period (parameter tick_us): the start-up's clock */
    int64_t su_now_us;         /* start-up: time since g4_node_init */
    uint8_t operational;       /* the start-up is done: ticks (SYNC, ctl_step) run */
    uint32_t startup_timeouts; /* start-ups that timed out (begun again) */
    uint8_t running;           /* a repetition is in progress (START given, not yet idle) */
    uint8_t seen_active;
    uint32_t fresh_run; /* consecutive ticks with everything fresh and ready */
    uint32_t starts;    /* START commands given */
    uint32_t reps_done; /* repetitions that ended (idle or fault) */
    uint8_t rep_ended;  /* set when a repetition ended this tick (save the ILC table) */
    uint8_t hold_start; /* set with rep_ended; no START while set: the port clears it
                                  once the ILC table is saved (the tables do not change while
                                  idle, so thread mode may serialise them meanwhile) */
    uint32_t tx_errors;
    uint32_t late; /* sensor frames still in RX FIFO 0 at the next tick's start (dropped) */
    fdcan_health_t health;
    uint8_t last_alive; /* alive counter of the last Drive_Command (fault handler) */
} g4_node_t;

void g4_node_init(g4_node_t *n, fdcan_regs_t *can, uint32_t *mram, uint32_t tick_us);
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
