/*
 * fw_cli.h — scara-fc's command line (fw_cli.c): the options, their checks, --help.
 */
#ifndef SCARA_FW_CLI_H
#define SCARA_FW_CLI_H

#include <stdint.h>

#include "facts_gen.h"
#include "fault_inject.h"

#define FW_CH_TELEMETRY "SCARA_TELEMETRY"
#define FW_N_MODES ((int)CTL_MODE_COUNT) /* ctl_mode_t (firmware/facts/modes.csv) */

typedef struct {
    const char *transport, *timing, *params, *ilc_table, *telemetry_log, *candump, *publish;
    int mode; /* --mode: index into the mode names (fw_mode_name), or -1 (parameter file / default) */
    uint64_t seed;
    uint32_t reps;
    long wait_ms, rt_deadline_us, rt_priority;
    int cpu; /* --cpu: the CPU to run on, or -1 (any) */
    double rep_timeout_s;
    uint64_t max_ticks;
    uint64_t publish_every; /* --publish-every: publish every N-th tick's telemetry (1) */
    int64_t log_epoch_us; /* --log-epoch-us: lockstep candump time base, or -1 (the start) */
    int lockstep;
    int check_params; /* --check-params: validate the parameter file and exit */
    const char *pil, *pil_stats; /* --pil CMD: ctl_step on a target (pil_link.h), --pil-stats */
    hil_fault_t faults[HIL_MAX_FAULTS];
    int n_faults;
} opts_t;

/* 0 ok, 1 --help printed, 2 usage error (message printed); foreign: options of another
 * program on a shared command line (scara-sil), skipped with their value */
int fw_parse_args(int argc, char **argv, const char *const *foreign, opts_t *o);

/* the controller mode's name (the parameter `mode`, 0..FW_N_MODES-1), or "?" */
const char *fw_mode_name(int mode);

#endif /* SCARA_FW_CLI_H */
