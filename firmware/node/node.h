/*
 * node.h — the controller's bus protocol as a pure state machine (docs/node.md, docs/bus.md):
 * CANopen start-up (NMT start, heartbeats), SYNC, the sensor frames' E2E bookkeeping (CRC,
 * alive counter, lost frames), stale-input detection, and the frames of hil/bus/scara.dbc decoded
 * into ctl_inputs_t and encoded from ctl_outputs_t.  Portable C11 with the core's rules: no
 * heap, no float, no globals, no recursion, bounded loops.  It knows no transport, no clock and
 * no file: the port hands it each received frame (node_rx), the time where the start-up needs
 * one (microseconds of any monotonic clock), and sends the frames it writes into the port's
 * arrays (node_tx_*).
 *
 * One tick k (the port's loop):
 *   node_tick_begin(st, k);  send node_tx_sync(k);
 *   node_rx(st, frame) for each frame received until node_tick_complete() or the deadline;
 *   node_tick(st, &in) → ctl_inputs_t (stale inputs counted); the port sets in.cmd;
 *   ctl_step;  send the frames of node_tx(st, &in, &out, …) (Drive_Command, the heartbeat).
 * Start-up: node_startup_begin, then node_startup(now) and node_rx until NODE_SU_DONE; the end:
 * node_tx_torque_off, node_tx_nmt(STOP), node_tx_heartbeat(STOPPED), node_rx until
 * node_all_in_state(STOPPED).
 */
#ifndef SCARA_NODE_H
#define SCARA_NODE_H

#include <stdint.h>

#include "can_e2e.h"
#include "canmsg.h"
#include "ctl.h"

/* CiA 301 heartbeat states */
#define NODE_NMT_BOOT_UP 0u
#define NODE_NMT_STOPPED 4u
#define NODE_NMT_OPERATIONAL 5u
#define NODE_NMT_PREOP 127u

#define NODE_HEARTBEAT_TICKS 100u  /* the controller's heartbeat: every 100 ticks */
#define NODE_SYNC_COUNTER_MAX 240u /* CANopen synchronous counter overflow value (1..240) */
#define NODE_FIRST_ID 2u           /* node ids of Drive1, Drive2, FTSensor: 2, 3, 4 */
#define NODE_LAST_ID 4u
#define NODE_IDS 5u /* arrays by node id 0..4 */
/* start-up timing [us] (docs/bus.md "Start-up") */
#define NODE_STARTUP_TIMEOUT_US 10000000 /* the nodes must be operational within 10 s */
#define NODE_LISTEN_MAX_US 8000000       /* listen this long for pre-operational heartbeats first */
#define NODE_NMT_RETRY_US 100000         /* NMT start again every 100 ms */
#define NODE_NMT_MIN_GAP_US 10000        /* NMT is an event frame sent at most every 10 ms */
#define NODE_STARTUP_POLL_US 10000       /* the longest wait for a frame during the start-up */

/* the three sensor frames of a tick: bits of got / answered */
#define NODE_S_D1 1u
#define NODE_S_D2 2u
#define NODE_S_FT 4u
#define NODE_S_ALL 7u

typedef struct {
    uint32_t id;
    uint8_t len;
    uint8_t data[CANMSG_MAX_LEN];
} node_frame_t;

typedef struct {
    uint8_t mode; /* ctl_mode_t passed in every ctl_inputs_t */
} node_config_t;

/* counters (telemetry frames_rx, crc_errors, alive_errors, stale, lost, malformed) */
typedef struct {
    int64_t rx, crc_errors, alive_errors, stale, lost, malformed;
} node_counters_t;

/* what node_rx made of a frame */
typedef enum {
    NODE_RX_OK = 0,     /* accepted: a sample of this tick or a heartbeat */
    NODE_RX_INVALID,    /* accepted, but the F/T sensor says its sample is not valid */
    NODE_RX_UNKNOWN_ID, /* not a frame of the DBC */
    NODE_RX_MALFORMED,  /* wrong length or a signal out of range */
    NODE_RX_E2E,        /* rejected by the E2E check (node_rx_result_t.e2e says why) */
    NODE_RX_OTHER_TICK, /* a good frame, but the sample of another tick */
    NODE_RX_OWN_FRAME   /* a frame this node sends itself: a second controller? */
} node_rx_status_t;

typedef struct {
    node_rx_status_t status;
    can_e2e_status_t e2e;
} node_rx_result_t;

typedef enum { NODE_SU_BUSY = 0, NODE_SU_DONE, NODE_SU_TIMEOUT } node_su_t;
/* the start-up's phase (node_state_t.su_phase) */
enum { NODE_SUP_OFF = 0, NODE_SUP_LISTEN = 1, NODE_SUP_START = 2 };

typedef struct {
    node_config_t cfg;
    uint32_t tick; /* k: the sensors answer SYNC k with alive counter k mod 16 */
    can_e2e_state_t e2e[CANMSG_COUNT];
    uint8_t node_state[NODE_IDS]; /* the last heartbeat's NMT state by node id */
    uint8_t have_hb[NODE_IDS];    /* a heartbeat of the node arrived */
    /* latest accepted samples */
    uint32_t enc[2];
    int16_t force[2];
    uint8_t drive_fault[2];
    uint8_t drive_on[2]; /* the feedback's Enabled bit */
    uint8_t got;         /* NODE_S_* fresh in this tick */
    uint8_t answered;    /* NODE_S_* of which a frame arrived in this tick (good or not) */
    /* lost-frame accounting per frame since its last fresh sample */
    uint32_t rx_since_fresh[CANMSG_COUNT];  /* frames received, good or rejected */
    uint32_t acc_since_fresh[CANMSG_COUNT]; /* of them accepted by the E2E check */
    uint32_t lost_at_fresh[CANMSG_COUNT];   /* e2e[].lost at the last fresh sample */
    node_counters_t c;
    /* start-up */
    int64_t su_t0, su_last_nmt;
    uint8_t su_phase;           /* NODE_SUP_*: off, listening, sending NMT start */
    uint8_t su_not_operational; /* a heartbeat said so since the last NMT start */
} node_state_t;

void node_init(const node_config_t *cfg, node_state_t *st);

/* One received frame: E2E check, decode, keep what belongs to the current tick; counts rx and
 * the rejections.  Heartbeats set the node's NMT state. */
node_rx_result_t node_rx(node_state_t *st, uint32_t id, const uint8_t *data, uint8_t len);

/* A short constant text for a rejection (the port's log line), "" for NODE_RX_OK/INVALID. */
const char *node_rx_reason(node_rx_result_t r);

/* 1 when the result is a rejection the port may report (not OK, not INVALID). */
int node_rx_rejected(node_rx_result_t r);

/* The start of tick k: no sample fresh yet. */
void node_tick_begin(node_state_t *st, uint32_t tick);

/* 1 once all three samples of the tick are in. */
int node_tick_complete(const node_state_t *st);

/* The end of the receive window: each sample not fresh counts as stale; writes the inputs of
 * ctl_step (cmd CTL_CMD_NONE: the session's commands are the port's). */
void node_tick(node_state_t *st, ctl_inputs_t *in);

/* Frames the transport knows it dropped (lost) or could not decode (malformed). */
void node_count_transport(node_state_t *st, int64_t dropped, int64_t malformed);

/* The frames after ctl_step of the tick: Drive_Command (fault reset with a RESET command) and,
 * every NODE_HEARTBEAT_TICKS ticks, the operational heartbeat.  Returns how many (≤ max). */
uint32_t node_tx(const node_state_t *st, const ctl_inputs_t *in, const ctl_outputs_t *out,
                 node_frame_t *tx, uint32_t max);

/* single frames in CANopen's layouts; 0 ok, -1 the codec refused (cannot happen) */
int node_tx_sync(uint32_t tick, node_frame_t *f);
int node_tx_nmt(uint8_t command, node_frame_t *f);
int node_tx_heartbeat(uint8_t state, node_frame_t *f);
int node_tx_torque_off(uint32_t tick, node_frame_t *f);

/* Start-up (docs/bus.md): 1. listen until each node says pre-operational (at most
 * NODE_LISTEN_MAX_US); 2. NMT start with the pre-operational heartbeat every NODE_NMT_RETRY_US,
 * and at once (at most every NODE_NMT_MIN_GAP_US) when a node reports that it is not
 * operational yet; DONE when all three are operational, TIMEOUT after NODE_STARTUP_TIMEOUT_US.
 * node_startup writes the frames to send now (NMT, heartbeat: max ≥ 2) into tx, *n_tx of them. */
void node_startup_begin(node_state_t *st, int64_t now_us);
node_su_t node_startup(node_state_t *st, int64_t now_us, node_frame_t *tx, uint32_t max,
                       uint32_t *n_tx);
/* how long the port may wait for the next frame at now_us */
int64_t node_startup_wait_us(const node_state_t *st, int64_t now_us);

/* 1 when the three nodes' last heartbeats all said `state` */
int node_all_in_state(const node_state_t *st, uint8_t state);

/* The node id (2..4) of a sensor node's heartbeat frame id, else 0. */
unsigned node_heartbeat_node(uint32_t id);

#endif /* SCARA_NODE_H */
