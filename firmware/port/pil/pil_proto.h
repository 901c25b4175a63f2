/*
 * pil_proto.h — the serial protocol of processor-in-the-loop (docs/pil.md).
 *
 * The transport, the session and the start-up run on the host (firmware/port/posix/fw_node.c
 * with --pil CMD); the bus node of the tick (firmware/node: E2E-checked decode, stale inputs,
 * Drive_Command, heartbeat) and the control core (ctl_config_from_params, ctl_step) run on an
 * emulated Cortex-M4 (qemu-system-arm -M mps2-an386, firmware/port/pil/pil_target.c) behind the
 * board's CMSDK UART0: each tick the host forwards the CAN frames it received in the tick, the
 * target answers with the frames to send. Lockstep: the host sends one request and waits for
 * its reply before the next.
 *
 * Frame (both directions):  0xA5 0x5A | type u8 | len u16 LE | payload[len] | CRC-32 u32 LE
 * The CRC-32 (ilc_crc32: IEEE, reflected) covers type, len and payload.
 *
 *   host → target                         target → host
 *   'C' params_t (raw)                    'c' pil_cfg_reply_t + reason text (NUL-terminated)
 *   'N' pil_node_req_t, coded             'n' ctl_outputs_t | ctl_inputs_t | pil_step_extra_t,
 *       (tick k, the session's command,       coded (the node's inputs of the step, the frames
 *       the frames received in tick k)        to send, SysTick counts of node + ctl_step)
 *   'W' u32 offset | bytes                'w' (empty): bytes written into the learner's state
 *   'R' u32 offset | u16 len              'r' bytes of the learner's state
 *   'Q' (empty)                           (the emulation ends: semihosting exit 0)
 *   anything wrong                        'e' text: what was wrong (bad CRC, length, type)
 *
 * Structures travel as their bytes: the host and the target lay out these structures the same
 * way (AAPCS and SysV x86-64 align every scalar type here to its size); the 'c' reply carries the
 * target's sizeof of each, and the host refuses a target that differs.
 */
#ifndef SCARA_PIL_PROTO_H
#define SCARA_PIL_PROTO_H

#include <stdint.h>

#define PIL_SYNC0 0xA5U
#define PIL_SYNC1 0x5AU
#define PIL_HDR_LEN 5U /* sync0 sync1 type len(2) */
#define PIL_CRC_LEN 4U
#define PIL_MAX_PAYLOAD 4096U
#define PIL_CHUNK 1024U /* learner-state bytes per 'W' / 'R' */

typedef struct {
    int32_t rc;    /* ctl_config_from_params: 0 or -1 */
    int32_t param; /* ctl_cfg_error_t */
    int32_t param2;
    int32_t value;
    uint32_t size_params; /* the target's sizeof of each structure */
    uint32_t size_inputs;
    uint32_t size_outputs;
    uint32_t size_learner; /* sizeof the state's learner union (ilc / ilc_path) */
    uint32_t cpu_hz;       /* SysTick clock: one count = 1e9 / cpu_hz instructions (icount 0) */
} pil_cfg_reply_t;

#define PIL_NODE_MAX_RX 16U /* frames of one tick forwarded to the target's node */
#define PIL_NODE_MAX_TX 2U  /* Drive_Command and the heartbeat */
#define PIL_FRAME_DATA 64U  /* CAN FD payload */

typedef struct {
    uint32_t id;
    uint8_t len;
    uint8_t pad[3];
    uint8_t data[PIL_FRAME_DATA];
} pil_frame_t;

typedef struct {
    uint32_t tick; /* k: node_tick_begin */
    uint8_t cmd;   /* ctl_inputs_t.cmd of the session (START, RESET) */
    uint8_t n_rx;  /* frames received in the tick, in order: node_rx each */
    uint8_t pad[2];
    pil_frame_t rx[PIL_NODE_MAX_RX];
} pil_node_req_t;

typedef struct {
    uint32_t counts;    /* SysTick counts of node_rx.. + node_tick + ctl_step + node_tx */
    uint8_t committing; /* ctl_ilc_committing after the step */
    uint8_t n_tx;       /* frames to send (node_tx) */
    uint8_t pad[2];
    pil_frame_t tx[PIL_NODE_MAX_TX];
} pil_step_extra_t;

#endif /* SCARA_PIL_PROTO_H */
