/*
 * pil_proto.h — the serial protocol of processor-in-the-loop (docs/pil.md).
 *
 * The bus node runs on the host (firmware/port/posix/fw_node.c with --pil CMD); the control core
 * (ctl_config_from_params, ctl_step) runs on an emulated Cortex-M4 (qemu-system-arm -M mps2-an386,
 * firmware/port/pil/pil_target.c) behind the board's CMSDK UART0. Lockstep: the host sends one
 * request and waits for its reply before the next.
 *
 * Frame (both directions):  0xA5 0x5A | type u8 | len u16 LE | payload[len] | CRC-32 u32 LE
 * The CRC-32 (ilc_crc32: IEEE, reflected) covers type, len and payload.
 *
 *   host → target                         target → host
 *   'C' params_t (raw)                    'c' pil_cfg_reply_t + reason text (NUL-terminated)
 *   'S' ctl_inputs_t (raw)                's' ctl_outputs_t (raw) | pil_step_extra_t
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
#define PIL_MAX_PAYLOAD 2048U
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

typedef struct {
    uint32_t counts;    /* SysTick counts of this ctl_step (24-bit down-counter, processor clock) */
    uint8_t committing; /* ctl_ilc_committing after the step */
    uint8_t pad[3];
} pil_step_extra_t;

#endif /* SCARA_PIL_PROTO_H */
