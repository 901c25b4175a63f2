/*
 * pil_link.h — processor-in-the-loop, the host's end (docs/pil.md): the control core's step
 * forwarded to a target over a byte stream (firmware/port/pil/pil_proto.h). fw_node.c uses it
 * with --pil CMD: CMD (run by /bin/sh) is the target, e.g. qemu-system-arm running
 * scara-fc-pil.elf with its UART0 on stdio; the link writes requests to CMD's stdin and reads
 * the replies from its stdout. Lockstep: one request, then its reply.
 */
#ifndef SCARA_PIL_LINK_H
#define SCARA_PIL_LINK_H

#include <stdbool.h>
#include <stddef.h>
#include <stdio.h>

#include "ctl.h"
#include "node.h"
#include "transport.h"
#include "params_gen.h"

typedef struct pil_link pil_link_t;

#define PIL_LINK_MAX_RX 16u /* frames of one tick the link forwards (pil_proto.h PIL_NODE_MAX_RX) */

/* Starts CMD and configures the target with p (ctl_config_from_params on the target).
 * NULL on failure with err filled: the command, the target's refusal (parameter, value, reason
 * as ctl_cfg_error_t), a size mismatch of the shared structures, or a timeout. */
pil_link_t *pil_open(const char *cmd, const params_t *p, char *err, size_t errlen);

/* One tick on the target: the bus node of firmware/node takes the n_rx frames received in tick
 * `tick` (node_tick_begin, node_rx each, node_tick), ctl_step with the session's command `cmd`,
 * node_tx. Returns the target's inputs and outputs of the step and the frames to send (*n_tx of
 * them, at most 2): 0, or -1 with err filled (the link is then unusable). */
int pil_node_step(pil_link_t *l, uint32_t tick, uint8_t cmd, const hil_can_frame_t *rx,
                  unsigned n_rx, ctl_inputs_t *in, ctl_outputs_t *out, node_frame_t *tx,
                  uint32_t *n_tx, char *err, size_t errlen);

/* ctl_ilc_committing on the target, as of the last step (false before the first). */
bool pil_committing(const pil_link_t *l);

/* The learner's state (the ILC tables, ctl_state_t's union) to / from the target:
 * len = its size (sizeof either member of the union, whichever the host's is). 0 or -1. */
int pil_learner_put(pil_link_t *l, const void *buf, size_t len, char *err, size_t errlen);
int pil_learner_get(pil_link_t *l, void *buf, size_t len, char *err, size_t errlen);

/* Ends the target ('Q', then waits for CMD), prints the instruction counts per tick to f
 * (worst, p99, median, mean per phase, with the ILC correcting and while it merges) and the
 * speed against real time, and writes them as JSON to json_path (NULL: none). Returns the exit
 * status of CMD (0 clean), or -1. l may be NULL. */
int pil_close(pil_link_t *l, FILE *f, const char *json_path, uint32_t tick_us);

#endif /* SCARA_PIL_LINK_H */
