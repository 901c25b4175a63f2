/*
 * fw_cli.c — scara-fc's command line (see fw_cli.h, docs/scenarios.md).
 */
#define _GNU_SOURCE
#include "fw_cli.h"

#include <errno.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "affinity.h"
#include "canmsg.h"
#include "transport.h"

/* Controller modes by name (ctl_mode_name, facts_gen.h), index = the firmware parameter `mode`
 * (ctl_inputs_t.mode); the scenario key controller.mode takes the same names (firmware/facts/
 * modes.csv).  Which of them the control core implements is the core's business: it refuses the
 * others at START. */
#define N_MODES FW_N_MODES

const char *fw_mode_name(int mode)
{
    return mode >= 0 ? ctl_mode_name((unsigned)mode) : "?";
}

/* ---- command line ---------------------------------------------------------------------------- */

static void usage(FILE *f, const char *prog)
{
    fprintf(f,
            "usage: %s --transport SPEC [options]\n"
            "The scara-fc firmware as a Linux process on the CAN bus of hil/bus/scara.dbc.\n\n"
            "  --transport SPEC      bus transport (required), one of:\n%s"
            "  --timing MODE         lockstep (default: SYNC k+1 as soon as tick k is done) or\n"
            "                        realtime (1 kHz wall clock, deadline misses counted)\n"
            "  --params FILE         parameter file (name = value; docs/parameters.md)\n"
            "  --check-params FILE   load FILE as --params does (ranges, the controller's own\n"
            "                        cross-checks, the mode, tick_us for --timing), print\n"
            "                        'FILE: ok' and exit 0, or the error and exit 2; no bus\n"
            "  --repetitions N       tracking runs (approach, track, retract) before the end (1)\n"
            "  --ilc-table FILE      ILC table file: loaded at start if it exists (a refused file\n"
            "                        is moved aside, learning starts from zero), saved after\n"
            "                        each repetition (atomic)\n"
            "  --mode NAME           controller mode (overrides the parameter 'mode'; default\n"
            "                        hybrid), latched at each start (idle), refused by the\n"
            "                        controller if it lacks the mode; its index or one of:\n"
            "                        " CTL_MODE_NAMES_TEXT "\n"
            "  --telemetry-log FILE  LCM log of the per-tick telemetry (channel " FW_CH_TELEMETRY ")\n"
            "  --publish URL         also publish the telemetry live on this LCM URL (channel\n"
            "                        " FW_CH_TELEMETRY "; the log keeps every tick)\n"
            "  --publish-every N     publish only the ticks that are multiples of N (1; lockstep\n"
            "                        runs faster than real time: docs/live-view.md)\n"
            "  --candump FILE        candump -L log of every frame sent and received\n"
            "  --log-epoch-us US     lockstep: the candump's time base, microseconds since the\n"
            "                        epoch (default: the wall clock at start); tick k's frames\n"
            "                        are stamped US + k ms (+ 1 us per frame in the tick)\n"
            "  --fault SPEC          inject KIND:FRAME:every=N:count=M:from=T_S into sent frames\n"
            "  --seed N              accepted for the common command line (the firmware is\n"
            "                        deterministic and uses no randomness)\n"
            "  --wait-ms MS          lockstep: wait this long for a tick's sensor frames (2000)\n"
            "  --rt-deadline-us US   realtime: sensor frames later than this after SYNC are stale\n"
            "                        (600)\n"
            "  --rt-priority P       realtime: run under SCHED_FIFO priority P (1..99) where the\n"
            "                        system grants it (root or CAP_SYS_NICE); real time always\n"
            "                        locks memory and pins --cpu where granted, and prints what\n"
            "                        was requested and granted (docs/realtime.md)\n"
            "  --cpu N               run on CPU N only (as taskset -c N); give the plant the\n"
            "                        same one in lockstep: the hand-over of each tick is then a\n"
            "                        context switch, not a wake-up on another CPU (docs/bus.md)\n"
            "  --rep-timeout-s S     simulated seconds one run may take before giving up (600)\n"
            "  --max-ticks N         stop after N ticks (0 = no limit)\n"
            "  --pil CMD             processor-in-the-loop: the control core runs on a target\n"
            "                        started as /bin/sh -c CMD, its serial link on CMD's\n"
            "                        stdin/stdout (docs/pil.md); the bus stays here\n"
            "  --pil-stats FILE      with --pil: the target's instruction counts as JSON\n"
            "  --help                this text\n"
            "Exit status: 0 normal end, 1 failure, 2 bad command line or configuration.\n",
            prog, hil_transport_usage());
}

static int parse_u64(const char *s, uint64_t max, uint64_t *out)
{
    char *end;
    errno = 0;
    if (s[0] == '-' || s[0] == '\0') {
        return -1;
    }
    const unsigned long long v = strtoull(s, &end, 10);
    if (errno || *end != '\0' || v > max) {
        return -1;
    }
    *out = v;
    return 0;
}

static int is_foreign(const char *a, const char *const *foreign)
{
    for (int i = 0; foreign != NULL && foreign[i] != NULL; i++) {
        if (strcmp(a, foreign[i]) == 0) {
            return 1;
        }
    }
    return 0;
}

/* 0 ok, 1 --help printed, 2 usage error (message printed) */
/* the options that name things (files, transport, timing, mode); 0 taken, 1 not one of them,
 * 2 a bad value (printed) */
static int parse_option_names(const char *prog, const char *a, const char *v, opts_t *o)
{
    uint64_t u = 0;
    if (strcmp(a, "--transport") == 0) {
        o->transport = v;
    } else if (strcmp(a, "--timing") == 0) {
        if (strcmp(v, "lockstep") && strcmp(v, "realtime")) {
            fprintf(stderr, "%s: --timing '%s': expected lockstep or realtime\n", prog, v);
            return 2;
        }
        o->timing = v;
    } else if (strcmp(a, "--check-params") == 0) {
        o->params = v;
        o->check_params = 1;
    } else if (strcmp(a, "--params") == 0) {
        o->params = v;
    } else if (strcmp(a, "--ilc-table") == 0) {
        o->ilc_table = v;
    } else if (strcmp(a, "--mode") == 0) {
        o->mode = -1;
        for (int m = 0; m < N_MODES; m++) {
            if (strcmp(v, fw_mode_name(m)) == 0) {
                o->mode = m;
            }
        }
        if (o->mode < 0 && parse_u64(v, (uint64_t)N_MODES - 1u, &u) == 0) {
            o->mode = (int)u;
        }
        if (o->mode < 0) {
            fprintf(stderr, "%s: --mode '%s': expected one of " CTL_MODE_NAMES_TEXT " (or 0..%d)\n",
                    prog, v, N_MODES - 1);
            return 2;
        }
    } else if (strcmp(a, "--telemetry-log") == 0) {
        o->telemetry_log = v;
    } else if (strcmp(a, "--publish") == 0) {
        o->publish = v;
    } else {
        return 1;
    }
    return 0;
}

/* the options with numbers (and --fault); 0 taken, 1 not one of them, 2 a bad value (printed) */
static int parse_option_numbers(const char *prog, const char *a, const char *v, opts_t *o)
{
    uint64_t u = 0;
    if (strcmp(a, "--publish-every") == 0) {
        if (parse_u64(v, 1000000, &o->publish_every) != 0 || o->publish_every == 0) {
            fprintf(stderr, "%s: --publish-every '%s': expected an integer 1..1000000\n", prog, v);
            return 2;
        }
    } else if (strcmp(a, "--candump") == 0) {
        o->candump = v;
    } else if (strcmp(a, "--log-epoch-us") == 0) {
        /* up to the year 2100 */
        if (parse_u64(v, 4102444800000000ULL, &u) != 0 || u < 1000000u) {
            fprintf(stderr, "%s: --log-epoch-us '%s': expected microseconds since the epoch "
                            "(1000000..4102444800000000)\n", prog, v);
            return 2;
        }
        o->log_epoch_us = (int64_t)u;
    } else if (strcmp(a, "--fault") == 0) {
        char err[512];
        if (o->n_faults >= HIL_MAX_FAULTS) {
            fprintf(stderr, "%s: more than %d --fault options\n", prog, HIL_MAX_FAULTS);
            return 2;
        }
        if (hil_fault_parse(v, &o->faults[o->n_faults], err, sizeof err) != 0) {
            fprintf(stderr, "%s: --fault: %s\n", prog, err);
            return 2;
        }
        const int idx = canmsg_find(o->faults[o->n_faults].can_id);
        if (strcmp(canmsg_info((uint32_t)idx)->sender, "Controller") != 0) {
            fprintf(stderr, "%s: --fault %s: frame %s is sent by %s, not by the controller\n",
                    prog, v, canmsg_info((uint32_t)idx)->name, canmsg_info((uint32_t)idx)->sender);
            return 2;
        }
        o->n_faults++;
    } else if (strcmp(a, "--seed") == 0) {
        if (parse_u64(v, UINT64_MAX, &o->seed) != 0) {
            fprintf(stderr, "%s: --seed '%s': expected a non-negative integer\n", prog, v);
            return 2;
        }
    } else if (strcmp(a, "--repetitions") == 0) {
        if (parse_u64(v, 100000, &u) != 0 || u == 0) {
            fprintf(stderr, "%s: --repetitions '%s': expected an integer 1..100000\n", prog, v);
            return 2;
        }
        o->reps = (uint32_t)u;
    } else if (strcmp(a, "--wait-ms") == 0) {
        if (parse_u64(v, 600000, &u) != 0 || u == 0) {
            fprintf(stderr, "%s: --wait-ms '%s': expected an integer 1..600000\n", prog, v);
            return 2;
        }
        o->wait_ms = (long)u;
    } else if (strcmp(a, "--rt-deadline-us") == 0) {
        if (parse_u64(v, 950, &u) != 0 || u < 50) {
            fprintf(stderr, "%s: --rt-deadline-us '%s': expected an integer 50..950\n", prog, v);
            return 2;
        }
        o->rt_deadline_us = (long)u;
    } else if (strcmp(a, "--rt-priority") == 0) {
        if (parse_u64(v, 99, &u) != 0 || u < 1) {
            fprintf(stderr, "%s: --rt-priority '%s': expected an integer 1..99\n", prog, v);
            return 2;
        }
        o->rt_priority = (long)u;
    } else if (strcmp(a, "--cpu") == 0) {
        char msg[128];
        if (hil_parse_cpu(v, &o->cpu, msg, sizeof msg) != 0) {
            fprintf(stderr, "%s: %s\n", prog, msg);
            return 2;
        }
    } else if (strcmp(a, "--rep-timeout-s") == 0) {
        char *end;
        errno = 0;
        const double d = strtod(v, &end);
        if (errno || *end != '\0' || !(d >= 1.0 && d <= 1e6)) {
            fprintf(stderr, "%s: --rep-timeout-s '%s': expected seconds 1..1e6\n", prog, v);
            return 2;
        }
        o->rep_timeout_s = d;
    } else if (strcmp(a, "--pil") == 0) {
        o->pil = v;
    } else if (strcmp(a, "--pil-stats") == 0) {
        o->pil_stats = v;
    } else if (strcmp(a, "--max-ticks") == 0) {
        if (parse_u64(v, UINT64_MAX, &o->max_ticks) != 0) {
            fprintf(stderr, "%s: --max-ticks '%s': expected a non-negative integer\n", prog, v);
            return 2;
        }
    } else {
        return 1;
    }
    return 0;
}

int fw_parse_args(int argc, char **argv, const char *const *foreign, opts_t *o)
{
    memset(o, 0, sizeof *o);
    o->timing = "lockstep";
    o->reps = 1;
    o->wait_ms = 2000;
    o->cpu = -1;
    o->publish_every = 1;
    o->rt_deadline_us = 600;
    o->rep_timeout_s = 600.0;
    o->mode = -1;
    o->log_epoch_us = -1;
    const char *prog = "scara-fc";
    for (int i = 1; i < argc; i++) {
        const char *a = argv[i];
        if (strcmp(a, "--help") == 0 || strcmp(a, "-h") == 0) {
            usage(stdout, prog);
            return 1;
        }
        if (strncmp(a, "--", 2) != 0) {
            fprintf(stderr, "%s: unexpected argument '%s' (see --help)\n", prog, a);
            return 2;
        }
        if (i + 1 >= argc) {
            fprintf(stderr, "%s: option %s needs a value (see --help)\n", prog, a);
            return 2;
        }
        const char *v = argv[++i];
        int r = parse_option_names(prog, a, v, o);
        if (r == 1) {
            r = parse_option_numbers(prog, a, v, o);
        }
        if (r == 2) {
            return 2;
        }
        if (r == 1 && !is_foreign(a, foreign)) {
            /* (a foreign option: one of the other program's on a shared command line) */
            fprintf(stderr, "%s: unknown option '%s' (see --help)\n", prog, a);
            return 2;
        }
    }
    if (o->transport == NULL && !o->check_params) {
        fprintf(stderr, "%s: --transport is required (see --help)\n", prog);
        return 2;
    }
    o->lockstep = strcmp(o->timing, "lockstep") == 0;
    if (o->log_epoch_us >= 0 && !o->lockstep) {
        fprintf(stderr, "%s: --log-epoch-us applies to --timing lockstep (real-time logs carry "
                        "the wall clock)\n", prog);
        return 2;
    }
    return 0;
}
