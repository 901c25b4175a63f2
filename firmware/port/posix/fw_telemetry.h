/*
 * fw_telemetry.h — scara-fc's telemetry record (hil/lcm/telemetry_t.lcm) of one tick: the
 * controller's fixed-point telemetry converted to SI doubles, the bus node's counters, timing.
 */
#ifndef SCARA_FW_TELEMETRY_H
#define SCARA_FW_TELEMETRY_H

#include <stdint.h>

#include "ctl.h"
#include "node.h"
#include "scara_telemetry_t.h"

/* what the record takes from the process besides ctl_step's inputs and outputs */
typedef struct {
    int lockstep; /* lockstep: simulated time stamps, no wall-clock timing figures */
    uint64_t tick;
    uint32_t rep;
    int64_t now_real_us; /* real time: the wall clock of the record */
    const node_counters_t *bus;
    int64_t tx, deadline_misses;
    double exec_us, jitter_us;
} fw_tm_ctx_t;

void fw_telemetry_fill(const fw_tm_ctx_t *x, const ctl_inputs_t *in, const ctl_outputs_t *out,
                       scara_telemetry_t *t);

#endif /* SCARA_FW_TELEMETRY_H */
