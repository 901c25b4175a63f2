/*
 * ctl_replay — replays the inputs a HIL session recorded through ctl_step, for instruction
 * counting under valgrind callgrind (tools/compare/compare.py, `make report-compare`).
 *
 *   ctl_replay PARAMS INPUTS [PHASE]
 *
 * PARAMS: the session's firmware.params (loaded on the defaults with params_file_load, as
 * scara-fc does). INPUTS: one line per tick, from the session's telemetry log:
 *   tick enc1 enc2 force1 force2 fresh cmd mode phase duty1 duty2
 * (ctl_inputs_t fields; cmd = the command scara-fc gave in that tick; phase, duty1/2 = what the
 * firmware answered, duty as Q0.15 counts). The controller starts as scara-fc does with no ILC
 * table file (ctl_init: learning from zero) and both drives ready.
 *
 * Every tick's phase and duty are compared with the recorded ones: the replay is the session's
 * own computation, bit for bit, or the program stops with the first tick that differs (exit 1).
 * Each ctl_step (with PHASE: each step whose recorded phase is PHASE) is bracketed by
 * CALLGRIND_ZERO_STATS / CALLGRIND_DUMP_STATS (run with --toggle-collect=ctl_step
 * --combine-dumps=yes: one profile part per such step; a dump is ≈ 9 KB, so a long session
 * dumps only the phase it measures); stdout gets one line per dumped step, its phase.
 * Outside valgrind the client requests are no-ops. Exit 0 = replayed, 1 = diverged or I/O
 * error, 2 = usage or bad parameters.
 */
#include <inttypes.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <valgrind/callgrind.h>

#include "ctl.h"
#include "params_file.h"

int main(int argc, char **argv)
{
    if (argc == 2 && strcmp(argv[1], "--help") == 0) {
        printf("usage: ctl_replay PARAMS INPUTS [PHASE]\n");
        return 0;
    }
    if (argc != 3 && argc != 4) {
        fprintf(stderr, "usage: ctl_replay PARAMS INPUTS [PHASE]\n");
        return 2;
    }
    int only = -1; /* dump every step */
    if (argc == 4) {
        char *end = NULL;
        const long v = strtol(argv[3], &end, 10);
        if (end == argv[3] || *end != '\0' || v < 0 || v > 255) {
            fprintf(stderr, "ctl_replay: PHASE '%s': expected a phase number 0..255\n", argv[3]);
            return 2;
        }
        only = (int)v;
    }
    static params_t p;
    params_defaults(&p);
    char err[1024];
    if (params_file_load(argv[1], &p, err, sizeof err) != 0) {
        fprintf(stderr, "ctl_replay: %s\n", err);
        return 2;
    }
    static ctl_config_t cfg;
    ctl_cfg_error_t ce;
    if (ctl_config_from_params(&p, &cfg, &ce) != 0) {
        fprintf(stderr, "ctl_replay: %s: configuration refused (parameter %d, value %" PRId32
                        "): %s\n",
                argv[1], ce.param, ce.value, ce.reason ? ce.reason : "?");
        return 2;
    }
    FILE *f = fopen(argv[2], "r");
    if (f == NULL) {
        perror(argv[2]);
        return 1;
    }
    static ctl_state_t st;
    ctl_init(&cfg, &st);
    long line = 0;
    unsigned long tick;
    uint32_t e1, e2;
    int f1, f2, fresh, cmd, mode, phase, d1, d2;
    int n;
    while ((n = fscanf(f, "%lu %" SCNu32 " %" SCNu32 " %d %d %d %d %d %d %d %d", &tick, &e1, &e2,
                       &f1, &f2, &fresh, &cmd, &mode, &phase, &d1, &d2)) == 11) {
        ++line;
        const ctl_inputs_t in = {.tick = (uint32_t)tick,
                                 .enc_raw = {e1, e2},
                                 .force_raw = {(int16_t)f1, (int16_t)f2},
                                 .fresh = (uint8_t)fresh,
                                 .drive_ready = (uint8_t)(CTL_DRIVE1 | CTL_DRIVE2),
                                 .drive_on = (uint8_t)(CTL_DRIVE1 | CTL_DRIVE2),
                                 .cmd = (uint8_t)cmd,
                                 .mode = (uint8_t)mode};
        ctl_outputs_t out;
        const int dump = only < 0 || phase == only;
        if (dump) {
            CALLGRIND_ZERO_STATS;
        }
        ctl_step(&cfg, &st, &in, &out);
        if (dump) {
            CALLGRIND_DUMP_STATS;
        }
        if ((int)out.phase != phase || out.duty[0] != d1 || out.duty[1] != d2) {
            fprintf(stderr, "ctl_replay: %s line %ld (tick %lu): replay gives phase %d duty %d %d, "
                            "the session recorded phase %d duty %d %d\n",
                    argv[2], line, tick, (int)out.phase, (int)out.duty[0], (int)out.duty[1], phase,
                    d1, d2);
            fclose(f);
            return 1;
        }
        if (dump) {
            printf("%d\n", phase);
        }
    }
    const int bad = n != EOF || ferror(f);
    fclose(f);
    if (bad) {
        fprintf(stderr, "ctl_replay: %s line %ld: expected 11 integers\n", argv[2], line + 1);
        return 1;
    }
    if (line == 0) {
        fprintf(stderr, "ctl_replay: %s: no ticks\n", argv[2]);
        return 1;
    }
    return 0;
}
