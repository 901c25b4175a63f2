/*
 * fw_node.c — the firmware process: ctl_step on the bus of hil/scara.dbc.  See fw_node.h,
 * docs/bus.md (protocol, counters) and docs/scenarios.md (the process contract).
 *
 * One tick k:
 *   send SYNC(k) → collect Drive1_Feedback, Drive2_Feedback, FT_Data answering SYNC k
 *   (Alive == k mod 16, E2E checked) until all three are in or the tick's deadline passes →
 *   ctl_step → send Drive_Command (applied by the drives at SYNC k+1) → telemetry, logs.
 * Lockstep: SYNC k+1 follows as soon as tick k is done; a missing answer is waited for up to
 * --wait-ms (then the plant is declared gone).  Real time: SYNC at absolute 1 ms instants
 * (clock_nanosleep TIMER_ABSTIME); the answers are waited for until --rt-deadline-us after
 * the SYNC; later ones are stale.  Deadline misses and wake-up jitter are counted.
 */
#define _GNU_SOURCE
#include <errno.h>
#include <inttypes.h>
#include <math.h>
#include <sched.h>
#include <sys/mman.h>
#include <signal.h>
#include <stddef.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "affinity.h"
#include "buslog.h"
#include "canmsg.h"
#include "ctl.h"
#include "fault_inject.h"
#include "fw_node.h"
#include "ilc_file.h"
#include "params_file.h"
#include "params_gen.h"
#include "pil_link.h"
#include "rtsched.h"
#include "scara_telemetry_t.h"
#include "transport.h"

#define CH_TELEMETRY "SCARA_TELEMETRY"
#define HEARTBEAT_TICKS 100u
#define STARTUP_TIMEOUT_MS 10000
#define NMT_RETRY_MS 100
#define NMT_MIN_GAP_MS 10 /* NMT is an event frame sent at most every 10 ms (hil/scara.dbc) */
#define ANSWER_GRACE_US 20000 /* lockstep: wait for the rest of a tick's answers once one is in */
/* bring-up: listen this long for the nodes before NMT start (only nodes left operational by an
 * earlier controller stay silent; a plant slow to start, e.g. in the emulated vcan guest, must
 * not meet NMT retries: their repeated answers can land in tick 0) */
#define LISTEN_MAX_MS 8000
#define STOPPED_WAIT_MS 200   /* end: wait this long for the nodes' stopped heartbeats */
#define SYNC_COUNTER_MAX 240u /* CANopen synchronous counter overflow value (1..240) */
#define NMT_STATE_STOPPED 4u  /* CiA 301 heartbeat states */
#define NMT_STATE_OPERATIONAL 5u
#define NMT_STATE_PREOP 127u
#define FW_BATCH_MAX 8

static volatile sig_atomic_t g_stop = 0;
void fw_node_request_stop(void) { g_stop = 1; }
static void on_signal(int sig)
{
    g_stop = sig;
}

/* Controller modes by name, index = the firmware parameter `mode` (ctl_inputs_t.mode); the same
 * list as the scenario key controller.mode (hil/runner/scenario.py CONTROLLER_MODES).  Which
 * of them the control core implements is the core's business: it refuses the others at START. */
static const char *const k_mode_names[] = {"hybrid",         "compliance",    "impedance",
                                           "force_regulation", "parallel",    "force_tracking",
                                           "passivity",      "adaptive",      "output_feedback",
                                           "regulator",      "output_feedback_linear"};
#define N_MODES ((int)(sizeof k_mode_names / sizeof k_mode_names[0]))

typedef struct {
    const char *transport, *timing, *params, *ilc_table, *telemetry_log, *candump, *publish;
    int mode; /* --mode: index into k_mode_names, or -1 (parameter file / default) */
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

/* the three sensor frames of a tick */
enum { S_D1 = 0, S_D2 = 1, S_FT = 2, S_N = 3 };

typedef struct {
    opts_t o;
    hil_transport_t *bus;
    hil_candump_t *candump;
    hil_lcmlog_t *tlog;
    void *pub; /* lcm_t * for live telemetry, or NULL */
    can_e2e_state_t e2e[CANMSG_COUNT];
    uint8_t node_state[5]; /* heartbeat states by node id */
    uint8_t have_hb[5];
    /* latest accepted samples */
    uint32_t enc[2];
    int16_t force[2];
    uint8_t drive_fault[2];
    uint8_t drive_on[2]; /* the feedback's Enabled bit */
    uint8_t got;      /* S_* bits fresh in this tick */
    uint8_t answered; /* S_* bits of which a frame arrived in this tick (good or not) */
    /* lost-frame accounting per frame since its last fresh sample (account()) */
    uint32_t rx_since_fresh[CANMSG_COUNT];  /* frames received, good or rejected */
    uint32_t acc_since_fresh[CANMSG_COUNT]; /* of them accepted by the E2E check */
    uint32_t lost_at_fresh[CANMSG_COUNT];   /* e2e[].lost at the last fresh sample */
    uint64_t tick;
    uint32_t frame_in_tick; /* orders the log time stamps within a tick (lockstep) */
    int64_t log_epoch_us;   /* candump time base (lockstep): tick k's frames at base + k ms */
    int bringup;            /* before tick 0: lockstep log stamps in the ms before the base */
    int log_hold;           /* lockstep bring-up: frames kept aside, not logged as they come */
    int bursts_whole;       /* the transport delivers a send_many burst together */
    /* what the log keeps of a lockstep bring-up (end_bringup_log) */
    hil_can_frame_t hb_pre[5];     /* each node's last heartbeat before its operational one */
    hil_can_frame_t hb_op[5];      /* each node's first operational heartbeat */
    hil_can_frame_t nmt_tx, hb_tx; /* the last NMT start and own heartbeat sent */
    uint8_t mode;          /* ctl_mode_t passed with every START */
    int batching, n_batch; /* frames held for flush_frames */
    hil_can_frame_t batch[FW_BATCH_MAX];
    int ilc_io;            /* the ILC table file is loaded and saved */
    int ilc_save_pending;  /* a repetition ended: save once its merge is done */
    int64_t ilc_save_errors;
    /* counters */
    int64_t transport_dropped, transport_malformed;
    int64_t rx, tx, crc_errors, alive_errors, stale, lost, malformed, deadline_misses;
    double exec_us, jitter_us, exec_max_us, jitter_max_us;
    double exec_sum_us;
    hil_lat_t wake; /* real time: wake-up latency of each tick against its ideal instant */
    pil_link_t *pil; /* --pil: the control core runs on the target (docs/pil.md) */
} node_t;

/* ---- command line ---------------------------------------------------------------------------- */

static void usage(FILE *f, const char *prog)
{
    fprintf(f,
            "usage: %s --transport SPEC [options]\n"
            "The scara-fc firmware as a Linux process on the CAN bus of hil/scara.dbc.\n\n"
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
            "  --mode NAME           controller mode (overrides the parameter 'mode'), one of:\n"
            "                        hybrid (default), compliance, impedance, force_regulation,\n"
            "                        parallel, force_tracking, passivity, adaptive,\n"
            "                        output_feedback, regulator, output_feedback_linear, or\n"
            "                        its index 0..10; latched at each start\n"
            "                        (idle), refused by the controller if it lacks the mode\n"
            "  --telemetry-log FILE  LCM log of the per-tick telemetry (channel " CH_TELEMETRY ")\n"
            "  --publish URL         also publish the telemetry live on this LCM URL (channel\n"
            "                        " CH_TELEMETRY "; the log keeps every tick)\n"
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
static int parse_args(int argc, char **argv, const char *const *foreign, opts_t *o)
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
                if (strcmp(v, k_mode_names[m]) == 0) {
                    o->mode = m;
                }
            }
            if (o->mode < 0 && parse_u64(v, (uint64_t)N_MODES - 1u, &u) == 0) {
                o->mode = (int)u;
            }
            if (o->mode < 0) {
                fprintf(stderr, "%s: --mode '%s': expected one of hybrid, compliance, impedance, "
                                "force_regulation, parallel, force_tracking, passivity, adaptive, "
                                "output_feedback, regulator, output_feedback_linear "
                                "(or 0..%d)\n", prog, v, N_MODES - 1);
                return 2;
            }
        } else if (strcmp(a, "--telemetry-log") == 0) {
            o->telemetry_log = v;
        } else if (strcmp(a, "--publish") == 0) {
            o->publish = v;
        } else if (strcmp(a, "--publish-every") == 0) {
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
        } else if (is_foreign(a, foreign)) {
            /* an option of the other program on a shared command line */
        } else {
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

/* ---- bus I/O ----------------------------------------------------------------------------------- */

static int64_t now_real_us(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_REALTIME, &ts);
    return (int64_t)ts.tv_sec * 1000000 + ts.tv_nsec / 1000;
}

static int64_t now_mono_us(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (int64_t)ts.tv_sec * 1000000 + ts.tv_nsec / 1000;
}

/* candump time stamp (docs/bus.md "Logs"): the wall clock in real time; in lockstep the
 * session's time base + simulated time, reproducible: tick k's frames at base + k ms + i us
 * (the i-th frame logged in the tick), the bring-up's in the millisecond before tick 0.  Never
 * decreasing (i stops at 999). */
static int64_t log_time_us(node_t *n)
{
    if (n->o.lockstep) {
        const int64_t i = (int64_t)(n->frame_in_tick < 999u ? n->frame_in_tick++ : 999u);
        return n->log_epoch_us + (n->bringup ? -1000 : (int64_t)n->tick * 1000) + i;
    }
    return now_real_us();
}

static int send_frame(node_t *n, uint32_t id, const uint8_t *data, uint8_t len)
{
    hil_can_frame_t f;
    memset(&f, 0, sizeof f);
    f.id = id;
    f.len = len;
    f.flags = HIL_CAN_FD | HIL_CAN_BRS;
    memcpy(f.data, data, len);
    if (!hil_fault_apply(n->o.faults, n->o.n_faults, &f, n->tick)) {
        return 0;
    }
    if (n->batching && n->n_batch < FW_BATCH_MAX) {
        n->batch[n->n_batch++] = f; /* sent by flush_frames */
    } else if (hil_transport_send(n->bus, &f) != 0) {
        fprintf(stderr, "scara-fc: %s\n", hil_transport_error(n->bus));
        return -1;
    }
    n->tx++;
    if (n->log_hold) {
        /* lockstep bring-up: the last NMT start and heartbeat sent are logged at its end */
        if (id == CANMSG_NMT_ID) {
            n->nmt_tx = f;
        } else if (id == CANMSG_HEARTBEAT_CONTROLLER_ID) {
            n->hb_tx = f;
        }
    } else if (n->candump != NULL) {
        hil_candump_write(n->candump, &f, log_time_us(n));
    }
    return 0;
}

/* The frames of the end of a tick (command, heartbeat, next SYNC) go out together: on loopback
 * the plant is woken once for all of them. */
static int flush_frames(node_t *n)
{
    const int k = n->n_batch;
    n->batching = 0;
    n->n_batch = 0;
    if (k > 0 && hil_transport_send_many(n->bus, n->batch, k) != 0) {
        fprintf(stderr, "scara-fc: %s\n", hil_transport_error(n->bus));
        return -1;
    }
    return 0;
}

/* CANopen NMT node control, to all nodes (node id 0) */
static int send_nmt(node_t *n, uint8_t command)
{
    canmsg_nmt_t m = {.command = command, .node = 0};
    uint8_t b[CANMSG_NMT_LEN];
    if (canmsg_nmt_encode(b, sizeof b, &m) != CANMSG_OK) {
        return -1;
    }
    return send_frame(n, CANMSG_NMT_ID, b, CANMSG_NMT_LEN);
}

static int send_heartbeat(node_t *n, uint8_t state)
{
    canmsg_heartbeat_controller_t m = {.state = state};
    uint8_t b[CANMSG_HEARTBEAT_CONTROLLER_LEN];
    if (canmsg_heartbeat_controller_encode(b, sizeof b, &m) != CANMSG_OK) {
        return -1;
    }
    return send_frame(n, CANMSG_HEARTBEAT_CONTROLLER_ID, b, CANMSG_HEARTBEAT_CONTROLLER_LEN);
}

static void count_e2e(node_t *n, can_e2e_status_t es, canmsg_status_t cs)
{
    if (cs == CANMSG_ERR_LENGTH || cs == CANMSG_ERR_RANGE) {
        n->malformed++;
    } else if (es == CAN_E2E_BAD_CRC) {
        n->crc_errors++;
    } else if (es == CAN_E2E_REPEATED || es == CAN_E2E_WRONG_SEQUENCE) {
        n->alive_errors++;
    }
}

static void report_bad_frame(node_t *n, const hil_can_frame_t *f, const char *why)
{
    /* one line per bad frame would flood a log under a fault storm: the first 20 are shown */
    static const int64_t max_lines = 20;
    const int64_t bad = n->crc_errors + n->alive_errors + n->malformed;
    if (bad <= max_lines) {
        char line[256];
        hil_can_frame_t g = *f;
        g.t_us = (int64_t)n->tick * 1000;
        hil_candump_format(line, sizeof line, hil_transport_iface(n->bus), &g);
        fprintf(stderr, "scara-fc: tick %" PRIu64 ": frame rejected (%s): %s%s\n", n->tick, why,
                line, bad == max_lines ? " (further rejections only counted)" : "");
    }
}

static int slot_of(int idx)
{
    return idx == CANMSG_IDX_DRIVE1_FEEDBACK   ? S_D1
           : idx == CANMSG_IDX_DRIVE2_FEEDBACK ? S_D2
           : idx == CANMSG_IDX_FT_DATA         ? S_FT
                                               : -1;
}

/* Frames lost, counted at each fresh sample (accepted, of this tick): how far its counter moved
 * since the last fresh sample (one per accepted frame plus the gaps inside accepted jumps) less
 * the frames that arrived meanwhile, good or rejected.  A rejected frame (bad CRC, repeated
 * counter) and a good one of another tick (after a repeated counter the next frames are one
 * behind) each stand for a frame that was not lost. */
static void account(node_t *n, int idx, can_e2e_status_t es, int answers_this_tick)
{
    n->rx_since_fresh[idx]++;
    if (can_e2e_accepted(es)) {
        n->acc_since_fresh[idx]++;
        if (answers_this_tick) {
            const uint32_t moved =
                n->acc_since_fresh[idx] + (n->e2e[idx].lost - n->lost_at_fresh[idx]);
            const uint32_t rx = n->rx_since_fresh[idx];
            n->lost += moved > rx ? (int64_t)(moved - rx) : 0;
            n->rx_since_fresh[idx] = 0;
            n->acc_since_fresh[idx] = 0;
            n->lost_at_fresh[idx] = n->e2e[idx].lost;
        }
    }
    const int s = slot_of(idx);
    if (s >= 0) {
        n->answered |= (uint8_t)(1u << s); /* the plant answered, whatever the frame's worth */
    }
}

/* a sensor frame: E2E check, decode, and whether it is the sample of this tick */
static void handle_sensor(node_t *n, const hil_can_frame_t *f, int idx, uint8_t want)
{
    can_e2e_state_t *e2e = &n->e2e[idx];
    can_e2e_status_t es = CAN_E2E_OK;
    canmsg_status_t cs;
    switch (idx) {
    case CANMSG_IDX_DRIVE1_FEEDBACK:
    case CANMSG_IDX_DRIVE2_FEEDBACK: {
        /* identical layouts: decode through drive 1's struct type after the E2E check with
         * the right frame's data id */
        canmsg_drive1_feedback_t m;
        if (idx == CANMSG_IDX_DRIVE1_FEEDBACK) {
            cs = canmsg_drive1_feedback_decode(&m, f->data, f->len, e2e, &es);
        } else {
            canmsg_drive2_feedback_t m2;
            cs = canmsg_drive2_feedback_decode(&m2, f->data, f->len, e2e, &es);
            m = (canmsg_drive1_feedback_t){m2.crc, m2.alive, m2.enabled, m2.fault,
                                           m2.current_limit, m2.encoder_error,
                                           m2.encoder_count, m2.current};
        }
        if (cs != CANMSG_OK) {
            account(n, idx, es, 1);
            count_e2e(n, es, cs);
            report_bad_frame(n, f, cs == CANMSG_ERR_E2E ? can_e2e_status_name(es) : "malformed");
            return;
        }
        const int j = idx == CANMSG_IDX_DRIVE1_FEEDBACK ? 0 : 1;
        /* a good frame of another tick (late) does not answer this tick's SYNC */
        account(n, idx, es, m.alive == want);
        if (m.alive != want) {
            n->alive_errors++;
            report_bad_frame(n, f, "sample of another tick");
            return;
        }
        n->enc[j] = m.encoder_count;
        n->drive_fault[j] = (uint8_t)(m.fault | m.encoder_error);
        n->drive_on[j] = (uint8_t)m.enabled;
        n->got |= (uint8_t)(1u << (j == 0 ? S_D1 : S_D2));
        break;
    }
    case CANMSG_IDX_FT_DATA: {
        canmsg_ft_data_t m;
        cs = canmsg_ft_data_decode(&m, f->data, f->len, e2e, &es);
        if (cs != CANMSG_OK) {
            account(n, idx, es, 1);
            count_e2e(n, es, cs);
            report_bad_frame(n, f, cs == CANMSG_ERR_E2E ? can_e2e_status_name(es) : "malformed");
            return;
        }
        /* a good frame of another tick (late) does not answer this tick's SYNC */
        account(n, idx, es, m.alive == want);
        if (m.alive != want) {
            n->alive_errors++;
            report_bad_frame(n, f, "sample of another tick");
            return;
        }
        if (!m.valid || m.fault) {
            return; /* the sensor says its output is not valid: not fresh */
        }
        n->force[0] = m.fx;
        n->force[1] = m.fy;
        n->got |= 1u << S_FT;
        break;
    }
    default:
        return;
    }
}

/* one received frame: E2E check, decode, keep what belongs to this tick */
static void handle_frame(node_t *n, const hil_can_frame_t *f)
{
    n->rx++;
    const int idx = canmsg_find(f->id);
    if (n->log_hold) {
        /* lockstep bring-up: of each node, its last heartbeat before the operational one and
         * the first operational one are kept, logged at the end of the bring-up */
        if ((idx == CANMSG_IDX_HEARTBEAT_DRIVE1 || idx == CANMSG_IDX_HEARTBEAT_DRIVE2 ||
             idx == CANMSG_IDX_HEARTBEAT_FT_SENSOR) &&
            f->len == 1u) {
            const unsigned node = idx == CANMSG_IDX_HEARTBEAT_DRIVE1   ? 2u
                                  : idx == CANMSG_IDX_HEARTBEAT_DRIVE2 ? 3u
                                                                       : 4u;
            if (n->hb_op[node].len == 0u) {
                if (f->data[0] == NMT_STATE_OPERATIONAL) {
                    n->hb_op[node] = *f;
                } else {
                    n->hb_pre[node] = *f;
                }
            }
        }
    } else if (n->candump != NULL) {
        hil_candump_write(n->candump, f, log_time_us(n));
    }
    if (idx < 0) {
        n->malformed++;
        report_bad_frame(n, f, "unknown id");
        return;
    }
    can_e2e_state_t *e2e = &n->e2e[idx];
    can_e2e_status_t es = CAN_E2E_OK;
    canmsg_status_t cs;
    const uint8_t want = (uint8_t)(n->tick & 15u);
    if (slot_of(idx) >= 0) {
        handle_sensor(n, f, idx, want);
        return;
    }
    switch (idx) {
    case CANMSG_IDX_HEARTBEAT_DRIVE1:
    case CANMSG_IDX_HEARTBEAT_DRIVE2:
    case CANMSG_IDX_HEARTBEAT_FT_SENSOR: {
        /* CANopen heartbeats (no E2E): one byte, the node's NMT state; the three layouts are
         * identical */
        canmsg_heartbeat_drive1_t m;
        if (idx == CANMSG_IDX_HEARTBEAT_DRIVE1) {
            cs = canmsg_heartbeat_drive1_decode(&m, f->data, f->len, e2e, &es);
        } else if (idx == CANMSG_IDX_HEARTBEAT_DRIVE2) {
            canmsg_heartbeat_drive2_t h;
            cs = canmsg_heartbeat_drive2_decode(&h, f->data, f->len, e2e, &es);
            m = (canmsg_heartbeat_drive1_t){h.state};
        } else {
            canmsg_heartbeat_ft_sensor_t h;
            cs = canmsg_heartbeat_ft_sensor_decode(&h, f->data, f->len, e2e, &es);
            m = (canmsg_heartbeat_drive1_t){h.state};
        }
        if (cs != CANMSG_OK) {
            count_e2e(n, es, cs);
            report_bad_frame(n, f, "malformed");
            return;
        }
        const unsigned node = idx == CANMSG_IDX_HEARTBEAT_DRIVE1   ? 2u
                              : idx == CANMSG_IDX_HEARTBEAT_DRIVE2 ? 3u
                                                                   : 4u;
        n->node_state[node] = m.state;
        n->have_hb[node] = 1;
        break;
    }
    default:
        /* controller frames (NMT, SYNC, Drive_Command, our heartbeat) from another controller */
        n->malformed++;
        report_bad_frame(n, f, "frame this node sends itself: a second controller on the bus?");
        break;
    }
}

/* ---- telemetry --------------------------------------------------------------------------------- */

static double q16d(int32_t v) { return (double)v / 65536.0; }
static double q24d(int32_t v) { return (double)v / 16777216.0; }
static double bangd(uint32_t v)
{
    /* signed interpretation without implementation-defined conversion */
    const int64_t s = v >= 0x80000000u ? (int64_t)v - 4294967296LL : (int64_t)v;
    return (double)s * (M_PI / 2147483648.0);
}

/* ctl_telemetry_t → telemetry_t: the fields converted one to one, as a table (LCM field, ctl
 * field, format) rather than one assignment per field. TEL checks at compile time that the ctl
 * field has one 32-bit value per double of the LCM field (a negative array size otherwise). */
enum { TEL_Q16, TEL_Q24, TEL_BANG };
typedef struct {
    size_t dst;  /* offsetof(scara_telemetry_t, …): double[n] */
    size_t src;  /* offsetof(ctl_telemetry_t, …): int32_t / bang_t [n] */
    uint8_t n;   /* values */
    uint8_t fmt; /* TEL_* */
} tel_copy_t;
#define TEL_N(lcm) (sizeof(((scara_telemetry_t *)0)->lcm) / sizeof(double))
#define TEL_SAME(lcm, ctl)                                                                         \
    (sizeof(char[(sizeof(((ctl_telemetry_t *)0)->ctl) == 4U * TEL_N(lcm)) ? 1 : -1]) - 1U)
#define TEL(lcm, ctl, fmt)                                                                         \
    {offsetof(scara_telemetry_t, lcm), offsetof(ctl_telemetry_t, ctl),                             \
     (uint8_t)(TEL_N(lcm) + TEL_SAME(lcm, ctl)), fmt}
static const tel_copy_t k_tel_copy[] = {
    TEL(q, q, TEL_BANG),          TEL(qd, qd, TEL_Q24),           TEL(qd_raw, qd_raw, TEL_Q24),
    TEL(x, x, TEL_Q24),           TEL(y, y, TEL_Q24),             TEL(vx, vx, TEL_Q24),
    TEL(vy, vy, TEL_Q24),         TEL(fx, fx, TEL_Q16),           TEL(fy, fy, TEL_Q16),
    TEL(fmag, fmag, TEL_Q16),     TEL(theta, theta, TEL_BANG),    TEL(theta_r, theta_r, TEL_BANG),
    TEL(ft, ft, TEL_Q16),         TEL(fn, fn, TEL_Q16),           TEL(vt, vt, TEL_Q24),
    TEL(vn, vn, TEL_Q24),         TEL(vt_ref, vt_ref, TEL_Q24),   TEL(vn_ref, vn_ref, TEL_Q24),
    TEL(fn_ref, fn_ref, TEL_Q16), TEL(fn_ilc, fn_ilc, TEL_Q16),   TEL(uv_p, uv_p, TEL_Q16),
    TEL(uv_i, uv_i, TEL_Q16),     TEL(uv_d, uv_d, TEL_Q16),       TEL(uv, uv, TEL_Q16),
    TEL(uf_p, uf_p, TEL_Q16),     TEL(uf_i, uf_i, TEL_Q16),       TEL(uf, uf, TEL_Q16),
    TEL(un_vfb, un_vfb, TEL_Q16), TEL(un_app, un_app, TEL_Q16),   TEL(ff_t, ff_t, TEL_Q16),
    TEL(ff_n, ff_n, TEL_Q16),     TEL(u_t, u_t, TEL_Q16),         TEL(u_n, u_n, TEL_Q16),
    TEL(f_cmd, f_cmd, TEL_Q16),   TEL(tau_task, tau_task, TEL_Q16),
    TEL(tau_fric, tau_fric, TEL_Q16), TEL(tau, tau, TEL_Q16),     TEL(gs_t, gs_t, TEL_Q16),
    TEL(gs_n, gs_n, TEL_Q16),     TEL(path, path, TEL_Q24),
    /* the book modes (ctl_modes_tm_t, mode_tm_t) */
    TEL(md_pd, md.pd, TEL_Q24),   TEL(md_pd_d, md.pd_d, TEL_Q24), TEL(md_fd, md.fd, TEL_Q16),
    TEL(md_s, md.s, TEL_Q24),     TEL(md_vhat, md.vhat, TEL_Q24), TEL(md_pe, md.law.pe, TEL_Q24),
    TEL(md_ve, md.law.ve, TEL_Q24), TEL(md_dp, md.law.dp, TEL_Q24), TEL(md_pc, md.law.pc, TEL_Q24),
    TEL(md_pcd, md.law.pcd, TEL_Q24), TEL(md_df, md.law.df, TEL_Q16),
    TEL(md_fi, md.law.fi, TEL_Q16), TEL(md_ucmd, md.law.ucmd, TEL_Q16),
    TEL(md_tau, md.law.tau, TEL_Q16), TEL(md_psi, md.law.psi, TEL_Q16),
    TEL(md_fc, md.law.fc, TEL_Q16), TEL(md_pi, md.pi, TEL_Q24),
    TEL(exc, exc, TEL_Q16), /* loop-analysis excitation (excite.h) */
};

/* node_t's counters rx … deadline_misses are telemetry_t's frames_rx … deadline_misses */
#define TEL_COUNTERS 8U
_Static_assert(offsetof(node_t, deadline_misses) - offsetof(node_t, rx) ==
                   (TEL_COUNTERS - 1U) * sizeof(int64_t),
               "node_t counters rx..deadline_misses must be 8 consecutive int64_t");
_Static_assert(offsetof(scara_telemetry_t, deadline_misses) -
                       offsetof(scara_telemetry_t, frames_rx) ==
                   (TEL_COUNTERS - 1U) * sizeof(int64_t),
               "telemetry_t frames_rx..deadline_misses must be 8 consecutive int64_t");

static void fill_telemetry(const node_t *n, uint32_t rep, const ctl_inputs_t *in,
                           const ctl_outputs_t *out, scara_telemetry_t *t)
{
    const ctl_telemetry_t *m = &out->tm;
    memset(t, 0, sizeof *t);
    for (size_t i = 0; i < sizeof k_tel_copy / sizeof k_tel_copy[0]; i++) {
        const tel_copy_t *c = &k_tel_copy[i];
        for (size_t k = 0; k < c->n; k++) {
            uint32_t raw;
            memcpy(&raw, (const char *)m + c->src + 4U * k, sizeof raw);
            const double v = c->fmt == TEL_BANG ? bangd(raw)
                             : c->fmt == TEL_Q24 ? q24d((int32_t)raw)
                                                 : q16d((int32_t)raw);
            memcpy((char *)t + c->dst + sizeof(double) * k, &v, sizeof v);
        }
    }
    t->utime = n->o.lockstep ? (int64_t)n->tick * 1000 : now_real_us();
    t->tick = (int64_t)n->tick;
    t->rep = (int32_t)rep;
    t->phase = (int8_t)out->phase;
    t->fault = (int8_t)out->fault;
    t->fault_joint = (int8_t)m->fault_joint;
    t->fault_value = m->fault_value;
    t->fault_tick = m->fault_tick;
    t->status = out->status;
    t->drive_enable = (int8_t)out->drive_enable;
    for (int j = 0; j < 2; j++) {
        t->duty[j] = (double)out->duty[j] / 32768.0;
        t->enc_raw[j] = in->enc_raw[j];
        t->force_raw[j] = in->force_raw[j];
    }
    t->fresh = (int8_t)in->fresh;
    t->reapproaches = (int8_t)m->reapproaches;
    t->sub = (int8_t)m->sub;
    t->mode = (int8_t)m->mode;
    t->md_status = (int32_t)m->md.mstat;
    /* S20: ε̂ [m/N] Q40 and the stiffness estimate 1/ε̂ */
    t->md_eps_hat = (double)m->md.law.eps_hat / 1099511627776.0;
    t->md_k_hat = m->md.law.eps_hat > 0 ? 1.0 / t->md_eps_hat : 0.0;
    /* the bus and timing counters, published as they are (same order, checked below) */
    memcpy(&t->frames_rx, &n->rx, TEL_COUNTERS * sizeof(int64_t));
    /* timing figures are wall-clock: only in real time, so lockstep logs stay reproducible */
    t->exec_us = n->o.lockstep ? 0.0 : n->exec_us;
    t->jitter_us = n->o.lockstep ? 0.0 : n->jitter_us;
}

static int write_telemetry(node_t *n, const scara_telemetry_t *t)
{
    static uint8_t buf[4096];
    const int len = scara_telemetry_t_encoded_size(t);
    if (len <= 0 || len > (int)sizeof buf || scara_telemetry_t_encode(buf, 0, len, t) != len) {
        fprintf(stderr, "scara-fc: telemetry encoding failed (%d bytes)\n", len);
        return -1;
    }
    if (n->tlog != NULL &&
        hil_lcmlog_write(n->tlog, CH_TELEMETRY, buf, len, (int64_t)n->tick * 1000) != 0) {
        fprintf(stderr, "scara-fc: %s: write failed: %s\n", n->o.telemetry_log, strerror(errno));
        return -1;
    }
    /* live view: the bytes just encoded, every publish_every-th tick */
    if (n->pub != NULL && n->tick % n->o.publish_every == 0U) {
        (void)lcm_publish((lcm_t *)n->pub, CH_TELEMETRY, buf, (unsigned)len);
    }
    return 0;
}

/* ---- the run ----------------------------------------------------------------------------------- */

static const char *phase_name(uint8_t p)
{
    /* the values of ctl_phase_t (ctl.h) */
    static const char *const names[] = {"idle", "approach", "track", "retract", "fault", "return"};
    return p < sizeof names / sizeof names[0] ? names[p] : "?";
}

static const char *fault_name(uint8_t f)
{
    static const char *const names[] = {"none",        "force",       "torque",
                                        "velocity",    "workspace",   "stale encoder",
                                        "stale force", "watchdog",    "drive",
                                        "tare",        "mode singular", "mode saturation",
                                        "drive off",   "force sensor saturated",
                                        "encoder jump", "collision",  "force predicted",
                                        "contact lost",  "return force"};
    /* the values of sup_fault_t (sup.h) */
    return f < sizeof names / sizeof names[0] ? names[f] : "?";
}

/* The bring-up's end: every node is operational, but answers to an NMT start sent just before
 * (a node that is already operational says so again with its heartbeat) may still be on the
 * way. They are received here, until the bus has been quiet for SETTLE_QUIET_MS (at most
 * SETTLE_MAX_MS), so that they do not land in the first ticks: how many there are depends on
 * wall-clock timing, and the session's counters (frames_rx) must not (docs/bus.md). */
#define SETTLE_QUIET_MS 30
#define SETTLE_MAX_MS 500
static int settle(node_t *n)
{
    const int64_t t0 = now_mono_us();
    while (now_mono_us() - t0 < (int64_t)SETTLE_MAX_MS * 1000) {
        if (g_stop) {
            return -1;
        }
        hil_can_frame_t f;
        const int rc = hil_transport_recv(n->bus, &f, SETTLE_QUIET_MS * 1000);
        if (rc < 0) {
            fprintf(stderr, "scara-fc: %s\n", hil_transport_error(n->bus));
            return -1;
        }
        if (rc == 0) {
            return 0;
        }
        handle_frame(n, &f);
    }
    return 0; /* a bus that is never quiet: the run goes on, the counters may differ */
}

/* The end of a lockstep bring-up: what the log keeps of it, in this order: each node's last
 * heartbeat before its operational one (pre-operational), the last NMT start and heartbeat
 * the firmware sent, each node's first operational heartbeat. */
static void end_bringup_log(node_t *n)
{
    if (!n->log_hold) {
        return;
    }
    n->log_hold = 0;
    const hil_can_frame_t *keep[8] = {&n->hb_pre[2], &n->hb_pre[3], &n->hb_pre[4], &n->nmt_tx,
                                      &n->hb_tx,     &n->hb_op[2],  &n->hb_op[3],  &n->hb_op[4]};
    for (unsigned i = 0; i < 8u; i++) {
        if (n->candump != NULL && keep[i]->len > 0u) {
            hil_candump_write(n->candump, keep[i], log_time_us(n));
        }
    }
}

/* Bring-up (docs/bus.md "Start-up"): 1. listen until each node has said in its heartbeat that
 * it is pre-operational (a node sends its boot-up heartbeat, then a pre-operational one every
 * 100 ms), at most LISTEN_MAX_MS (8 s: nodes left operational by an earlier controller are silent);
 * 2. NMT start with our heartbeat, every 100 ms, and at once (at most every 10 ms) when a node
 * reports that it is not operational yet (a node that boots after an NMT start is started on
 * its boot-up heartbeat, not 100 ms later), until the three report operational; 3. settle.
 * How many heartbeats and NMT starts that takes depends on when each process started and on
 * the scheduler: in lockstep the candump log keeps only the bring-up's outcome
 * (end_bringup_log), the same for every session of a scenario. */
static int bring_up(node_t *n)
{
    const int64_t t0 = now_mono_us();
    int64_t last_nmt = -1000000;
    int not_operational = 0; /* a heartbeat said so since the last NMT start */
    int listening = 1;
    n->bringup = 1;
    n->log_hold = n->o.lockstep;
    for (;;) {
        if (g_stop) {
            end_bringup_log(n);
            return -1;
        }
        const int64_t now = now_mono_us();
        if (n->node_state[2] == NMT_STATE_OPERATIONAL && n->node_state[3] == NMT_STATE_OPERATIONAL &&
            n->node_state[4] == NMT_STATE_OPERATIONAL) {
            const int r = settle(n);
            end_bringup_log(n);
            return r;
        }
        if (listening && ((n->node_state[2] == NMT_STATE_PREOP &&
                           n->node_state[3] == NMT_STATE_PREOP &&
                           n->node_state[4] == NMT_STATE_PREOP) ||
                          now - t0 >= (int64_t)LISTEN_MAX_MS * 1000)) {
            listening = 0;
        }
        if (now - t0 > (int64_t)STARTUP_TIMEOUT_MS * 1000) {
            fprintf(stderr,
                    "scara-fc: the bus nodes did not become operational within %d ms on %s "
                    "(heartbeat states: Drive1 %s, Drive2 %s, FTSensor %s): is the plant "
                    "running on the same transport?\n",
                    STARTUP_TIMEOUT_MS, hil_transport_name(n->bus),
                    n->have_hb[2] ? "seen" : "none", n->have_hb[3] ? "seen" : "none",
                    n->have_hb[4] ? "seen" : "none");
            end_bringup_log(n);
            return -1;
        }
        if (!listening && (now - last_nmt >= NMT_RETRY_MS * 1000 ||
                           (not_operational && now - last_nmt >= NMT_MIN_GAP_MS * 1000))) {
            if (send_nmt(n, CANMSG_NMT_COMMAND_START) != 0 ||
                send_heartbeat(n, NMT_STATE_PREOP) != 0) {
                return -1;
            }
            last_nmt = now;
            not_operational = 0;
        }
        hil_can_frame_t f;
        const int64_t gap_left = last_nmt + NMT_MIN_GAP_MS * 1000 - now_mono_us();
        const int rc =
            hil_transport_recv(n->bus, &f, not_operational && gap_left > 0 ? gap_left : 10000);
        if (rc < 0) {
            fprintf(stderr, "scara-fc: %s\n", hil_transport_error(n->bus));
            return -1;
        }
        if (rc == 1) {
            handle_frame(n, &f);
            for (unsigned node = 2; node <= 4; node++) {
                if (n->have_hb[node] && n->node_state[node] != NMT_STATE_OPERATIONAL) {
                    not_operational = 1;
                }
            }
        }
    }
}

/* ---- the ILC table file ------------------------------------------------------------------------ */

/* --pil: the learner's state (ctl_state_t's union) travels to and from the target */
#define LEARNER_SIZE(st) (sizeof (st)->ilc > sizeof (st)->ilc_path ? sizeof (st)->ilc : sizeof (st)->ilc_path)

/* ctl_ilc_committing, of the target's state under --pil */
static bool committing(const node_t *n, const ctl_config_t *cfg, const ctl_state_t *st)
{
    return n->pil != NULL ? pil_committing(n->pil) : ctl_ilc_committing(cfg, st);
}

/* At start, after ctl_init: an absent file → learning starts from zero; a refused one is moved
 * aside by ilc_file_load (state left empty, learning starts from zero) and the reason printed. */
static void ilc_table_load(node_t *n, const ctl_config_t *cfg, ctl_state_t *st)
{
    if (n->o.ilc_table == NULL) {
        return;
    }
    if (!cfg->ilc_enable) {
        printf("scara-fc: ILC off (parameter ilc_enable = 0): ILC table %s neither loaded nor "
               "saved\n", n->o.ilc_table);
        return;
    }
    char msg[1024];
    const ilc_file_status_t s =
        (cfg->ilc_index == (uint8_t)CTL_ILC_INDEX_PATH)
            ? ilc_path_file_load(n->o.ilc_table, &cfg->ilc_path, &st->ilc_path, msg, sizeof msg)
            : ilc_file_load(n->o.ilc_table, &cfg->ilc, &st->ilc, msg, sizeof msg);
    if (s == ILC_FILE_OK || s == ILC_FILE_ABSENT) {
        printf("scara-fc: %s\n", msg);
    } else {
        fprintf(stderr, "scara-fc: %s\n", msg);
    }
    fflush(stdout);
    n->ilc_io = 1;
    if (n->pil != NULL && pil_learner_put(n->pil, &st->ilc, LEARNER_SIZE(st), msg, sizeof msg) != 0) {
        fprintf(stderr, "scara-fc: ILC table %s: %s\n", n->o.ilc_table, msg);
        n->ilc_io = 0;
    }
}

/* After a repetition, once its end is merged (never while ilc_committing). */
static void ilc_table_save(node_t *n, const ctl_config_t *cfg, ctl_state_t *st, uint32_t rep)
{
    char msg[1024];
    n->ilc_save_pending = 0;
    if (n->pil != NULL && pil_learner_get(n->pil, &st->ilc, LEARNER_SIZE(st), msg, sizeof msg) != 0) {
        fprintf(stderr, "scara-fc: repetition %u: ILC table not saved: %s\n", rep, msg);
        n->ilc_save_errors++;
        return;
    }
    const bool path = cfg->ilc_index == (uint8_t)CTL_ILC_INDEX_PATH;
    const ilc_file_status_t s =
        path ? ilc_path_file_save(n->o.ilc_table, &cfg->ilc_path, &st->ilc_path, msg, sizeof msg)
             : ilc_file_save(n->o.ilc_table, &cfg->ilc, &st->ilc, msg, sizeof msg);
    if (s == ILC_FILE_OK) {
        printf("scara-fc: repetition %u: %s, %" PRIu32 " repetitions learned, %" PRIu32
               " faulted\n", rep, msg, path ? st->ilc_path.reps_learned : st->ilc.reps_learned,
               path ? st->ilc_path.reps_faulted : st->ilc.reps_faulted);
        fflush(stdout);
    } else {
        fprintf(stderr, "scara-fc: repetition %u: %s\n", rep, msg);
        n->ilc_save_errors++;
    }
}

static void timespec_add_us(struct timespec *t, long us)
{
    t->tv_nsec += us * 1000;
    while (t->tv_nsec >= 1000000000L) {
        t->tv_nsec -= 1000000000L;
        t->tv_sec++;
    }
}

static int64_t ts_us(const struct timespec *t)
{
    return (int64_t)t->tv_sec * 1000000 + t->tv_nsec / 1000;
}

static int send_sync(node_t *n)
{
    /* CANopen SYNC counter 1..240: (k mod 240) + 1; k mod 16 = (counter - 1) mod 16 */
    canmsg_sync_t sync = {.counter = (uint8_t)(n->tick % SYNC_COUNTER_MAX + 1u)};
    uint8_t b[CANMSG_MAX_LEN];
    if (canmsg_sync_encode(b, sizeof b, &sync) != CANMSG_OK) {
        return -1;
    }
    return send_frame(n, CANMSG_SYNC_ID, b, CANMSG_SYNC_LEN);
}

/* After NMT stop: the nodes' stopped heartbeats (in the log), at most STOPPED_WAIT_MS. */
static void await_stopped(node_t *n)
{
    const int64_t t0 = now_mono_us();
    for (;;) {
        if (n->node_state[2] == NMT_STATE_STOPPED && n->node_state[3] == NMT_STATE_STOPPED &&
            n->node_state[4] == NMT_STATE_STOPPED) {
            return;
        }
        const int64_t left = t0 + (int64_t)STOPPED_WAIT_MS * 1000 - now_mono_us();
        hil_can_frame_t f;
        if (left <= 0 || hil_transport_recv(n->bus, &f, left) != 1) {
            return; /* a plant that is gone or does not say so: nothing else to do */
        }
        handle_frame(n, &f);
    }
}

/* st: initialised (ctl_init) and the ILC table loaded by the caller */
static int run(node_t *n, const ctl_config_t *cfg, ctl_state_t *st)
{
    uint32_t rep = 0;
    int running = 0, seen_active = 0, reported_fault = 0, pending_reset = 0, finishing = 0;
    int quit = 0, sync_sent = 0;
    uint32_t sync_fit = 0; /* log order within the tick after an early SYNC */
    uint64_t rep_start = 0, idle_after_start = 0;
    uint8_t last_phase = CTL_PHASE_IDLE;
    /* the frames of the bring-up depend on wall-clock timing: count from tick 0 on, so that
     * lockstep telemetry is reproducible */
    n->rx = n->tx = 0;
    n->bringup = 0;
    struct timespec next;
    clock_gettime(CLOCK_MONOTONIC, &next);
    if (!n->o.lockstep) {
        /* the 1 kHz grid on whole milliseconds of CLOCK_MONOTONIC: the plant, on the same
         * machine, measures each SYNC's arrival against the same ideal instants */
        next.tv_nsec = (next.tv_nsec / 1000000L) * 1000000L;
    }
    const long period_us = (long)cfg->tick_us;
    int rc = 0;
    char err[512];
    for (n->tick = 0;; n->tick++) {
        if (g_stop) {
            fprintf(stderr, "scara-fc: stopped by signal at tick %" PRIu64 "\n", n->tick);
            rc = 1;
            break;
        }
        if (n->o.max_ticks && n->tick >= n->o.max_ticks) {
            fprintf(stderr, "scara-fc: --max-ticks %" PRIu64 " reached in repetition %u (%s)\n",
                    n->o.max_ticks, rep, phase_name(last_phase));
            break;
        }
        n->frame_in_tick = 0;
        int64_t t_sync;
        if (!n->o.lockstep) {
            timespec_add_us(&next, period_us);
            clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &next, NULL);
            t_sync = now_mono_us();
            n->jitter_us = (double)(t_sync - ts_us(&next));
            hil_lat_add(&n->wake, t_sync - ts_us(&next), period_us);
            if (n->jitter_us > n->jitter_max_us) {
                n->jitter_max_us = n->jitter_us;
            }
        } else {
            t_sync = now_mono_us();
        }
        /* 1. SYNC (lockstep: already sent at the end of the tick before) */
        uint8_t b[CANMSG_MAX_LEN];
        if (sync_sent) {
            n->frame_in_tick = sync_fit;
            sync_sent = 0;
        } else if (send_sync(n) != 0) {
            rc = 1;
            break;
        }
        /* 2. the sensor frames of this tick */
        n->got = 0;
        n->answered = 0;
        int64_t deadline =
            t_sync + (n->o.lockstep ? (int64_t)n->o.wait_ms * 1000 : n->o.rt_deadline_us);
        int graced = 0;
        while (n->got != 7u && !g_stop) {
            /* the plant has answered this SYNC: on a transport that delivers its answers (one
             * burst) together, what is still missing was dropped, or answered by a rejected frame
             * or one of another tick (a good one may still come: the rejected one may be an
             * intruder), and is not waited for long (docs/bus.md, 20 ms); on SocketCAN, where the
             * answers are three frames and a loaded machine may deliver them far apart, only
             * once each missing sample was answered by some frame */
            if (!graced && (n->bursts_whole ? (n->got | n->answered) != 0u
                                            : (n->got | n->answered) == 7u)) {
                const int64_t g = now_mono_us() + ANSWER_GRACE_US;
                deadline = g < deadline ? g : deadline;
                graced = 1;
            }
            int64_t left = deadline - now_mono_us();
            if (left <= 0 && !n->o.lockstep) {
                break;
            }
            /* lockstep: the deadline is only a liveness bound, frames already queued are still
             * taken (a process descheduled past it, e.g. in an emulated guest, would otherwise
             * leave a burst's last frame for the next tick) */
            left = left > 0 ? left : 0;
            hil_can_frame_t f;
            const int r = hil_transport_recv(n->bus, &f, left);
            if (r < 0) {
                fprintf(stderr, "scara-fc: %s\n", hil_transport_error(n->bus));
                rc = 1;
                break;
            }
            if (r == 1) {
                handle_frame(n, &f);
            } else if (left == 0) {
                break; /* past the deadline and nothing queued */
            }
        }
        if (rc != 0) {
            break;
        }
        for (int s = 0; s < S_N; s++) {
            if (!(n->got & (1u << s))) {
                n->stale++;
            }
        }
        if (n->o.lockstep && (n->got | n->answered) == 0 && !g_stop) {
            fprintf(stderr, "scara-fc: tick %" PRIu64 ": no sensor frame within %ld ms on %s: "
                            "the plant has stopped answering\n",
                    n->tick, n->o.wait_ms, hil_transport_name(n->bus));
            rc = 1;
            break;
        }
        /* frames the transport knows it dropped count as lost too */
        const hil_transport_stats_t ts = hil_transport_stats(n->bus);
        n->lost += (int64_t)ts.rx_dropped - n->transport_dropped;
        n->transport_dropped = (int64_t)ts.rx_dropped;
        /* and tunnel messages that did not decode as malformed */
        n->malformed += (int64_t)ts.rx_malformed - n->transport_malformed;
        n->transport_malformed = (int64_t)ts.rx_malformed;
        /* 3. step */
        const int64_t t_step = now_mono_us();
        ctl_inputs_t in = {.tick = (uint32_t)n->tick,
                           .enc_raw = {n->enc[0], n->enc[1]},
                           .force_raw = {n->force[0], n->force[1]},
                           .fresh = (uint8_t)(((n->got & (1u << S_D1)) ? CTL_FRESH_ENC1 : 0u) |
                                              ((n->got & (1u << S_D2)) ? CTL_FRESH_ENC2 : 0u) |
                                              ((n->got & (1u << S_FT)) ? CTL_FRESH_FORCE : 0u)),
                           .drive_ready = (uint8_t)((n->drive_fault[0] ? 0u : CTL_DRIVE1) |
                                                    (n->drive_fault[1] ? 0u : CTL_DRIVE2)),
                           .drive_on = (uint8_t)((n->drive_on[0] ? CTL_DRIVE1 : 0u) |
                                                 (n->drive_on[1] ? CTL_DRIVE2 : 0u)),
                           .cmd = CTL_CMD_NONE,
                           .mode = n->mode};
        if (pending_reset) {
            in.cmd = CTL_CMD_RESET;
            pending_reset = 0;
        } else if (!running && last_phase == CTL_PHASE_IDLE && rep < n->o.reps) {
            in.cmd = CTL_CMD_START;
            rep++;
            running = 1;
            seen_active = 0;
            reported_fault = 0;
            rep_start = n->tick;
            idle_after_start = 0;
            printf("scara-fc: repetition %u/%u started at tick %" PRIu64 "\n", rep, n->o.reps,
                   n->tick);
            fflush(stdout);
        }
        ctl_outputs_t out;
        if (n->pil == NULL) {
            ctl_step(cfg, st, &in, &out);
        } else if (pil_step(n->pil, &in, &out, err, sizeof err) != 0) {
            fprintf(stderr, "scara-fc: tick %" PRIu64 ": %s\n", n->tick, err);
            rc = 1;
            break;
        }
        n->exec_us = (double)(now_mono_us() - t_step);
        n->exec_sum_us += n->exec_us;
        if (n->exec_us > n->exec_max_us) {
            n->exec_max_us = n->exec_us;
        }
        /* 4. actuation for the next tick */
        n->batching = 1;
        canmsg_drive_command_t cmd = {.alive = (uint8_t)(n->tick & 15u),
                                      .enable1 = (uint8_t)((out.drive_enable & CTL_DRIVE1) ? 1 : 0),
                                      .enable2 = (uint8_t)((out.drive_enable & CTL_DRIVE2) ? 1 : 0),
                                      .fault_reset = (uint8_t)(in.cmd == CTL_CMD_RESET),
                                      .duty1 = out.duty[0],
                                      .duty2 = out.duty[1]};
        if (canmsg_drive_command_encode(b, sizeof b, &cmd) != CANMSG_OK ||
            send_frame(n, CANMSG_DRIVE_COMMAND_ID, b, CANMSG_DRIVE_COMMAND_LEN) != 0) {
            rc = 1;
            break;
        }
        if (n->tick % HEARTBEAT_TICKS == 0 && send_heartbeat(n, NMT_STATE_OPERATIONAL) != 0) {
            rc = 1;
            break;
        }
        /* 5. telemetry of this tick (filled now: its frame counters are this tick's) */
        scara_telemetry_t tm;
        fill_telemetry(n, rep, &in, &out, &tm);
        /* 6. the session: repetitions */
        if (out.phase == CTL_PHASE_FAULT && !reported_fault) {
            fprintf(stderr, "scara-fc: repetition %u: FAULT %s (joint %u, value %" PRId32
                            ") at tick %" PRIu32 "\n",
                    rep, fault_name(out.fault), (unsigned)out.tm.fault_joint, out.tm.fault_value,
                    out.tm.fault_tick);
            reported_fault = 1;
        }
        if (running) {
            if (out.phase != CTL_PHASE_IDLE) {
                seen_active = 1;
            } else if (in.cmd == CTL_CMD_START && (out.status & CTL_ST_REFUSED) &&
                       n->mode != (uint8_t)CTL_MODE_HYBRID) {
                fprintf(stderr, "scara-fc: repetition %u: the controller refused mode '%s' "
                                "(parameter mode = %u) at the start command: this control core "
                                "does not implement it (ctl.h ctl_mode_t)\n",
                        rep, k_mode_names[n->mode], (unsigned)n->mode);
                rc = 2;
                quit = 1;
            } else if (!seen_active && ++idle_after_start > 10) {
                fprintf(stderr, "scara-fc: repetition %u: the controller refused the start "
                                "command (status 0x%04X)\n", rep, (unsigned)out.status);
                rc = 1;
                quit = 1;
            }
            const int ended = (seen_active && out.phase == CTL_PHASE_IDLE) ||
                              out.phase == CTL_PHASE_FAULT;
            if (ended) {
                running = 0;
                printf("scara-fc: repetition %u/%u ended at tick %" PRIu64 " (%.3f s)%s%s\n", rep,
                       n->o.reps, n->tick, (double)(n->tick - rep_start) / 1000.0,
                       out.phase == CTL_PHASE_FAULT ? ": fault " : "",
                       out.phase == CTL_PHASE_FAULT ? fault_name(out.fault) : "");
                fflush(stdout);
                if (out.phase == CTL_PHASE_FAULT && rep < n->o.reps) {
                    pending_reset = 1;
                }
                n->ilc_save_pending = n->ilc_io;
                finishing = rep >= n->o.reps;
            } else if ((double)(n->tick - rep_start) / 1000.0 > n->o.rep_timeout_s) {
                fprintf(stderr, "scara-fc: repetition %u did not end within %.0f s (phase %s)\n",
                        rep, n->o.rep_timeout_s, phase_name(out.phase));
                rc = 1;
                quit = 1;
            }
        }
        last_phase = out.phase;
        /* the ILC table after each repetition, once its end is merged into the tables */
        const int save_now = n->ilc_save_pending && !committing(n, cfg, st);
        /* after the last repetition: as soon as its table is saved (the merge of its end takes
         * a few idle ticks when it ended in a fault) */
        const int last = quit || (finishing && (!n->ilc_save_pending || save_now)) ||
                         (n->o.max_ticks && n->tick + 1 >= n->o.max_ticks);
        /* lockstep: SYNC k+1 right after the command of tick k (the plant advances on the
         * command and answers the SYNC at once, one wake-up for both), and this tick's logs
         * are written while the plant computes */
        if (n->o.lockstep && !last && !g_stop) {
            n->tick++;
            n->frame_in_tick = 0;
            const int sr = send_sync(n);
            sync_fit = n->frame_in_tick; /* 0 if the SYNC was dropped by a --fault */
            n->tick--;
            if (sr != 0) {
                rc = 1;
                break;
            }
            sync_sent = 1;
        }
        if (flush_frames(n) != 0) {
            rc = 1;
            break;
        }
        /* real time: a deadline miss = this tick's Drive_Command handed to the transport after
         * the ideal instant of SYNC k+1 (the drives apply it at SYNC k+1: a later one acts a
         * tick late); counted in this tick's own telemetry, so the log's last record and the
         * console agree (docs/realtime.md) */
        if (!n->o.lockstep) {
            struct timespec next_start = next;
            timespec_add_us(&next_start, period_us);
            if (now_mono_us() > ts_us(&next_start)) {
                n->deadline_misses++;
            }
            tm.deadline_misses = n->deadline_misses;
        }
        if (write_telemetry(n, &tm) != 0) {
            rc = 1;
            break;
        }
        if (n->tick % 200 == 0) {
            hil_candump_flush(n->candump);
            hil_lcmlog_flush(n->tlog);
        }
        if (save_now) {
            ilc_table_save(n, cfg, st, rep);
        }
        if (quit) {
            break;
        }
        if (finishing && !n->ilc_save_pending) {
            n->tick++;
            break;
        }
    }
    if (n->ilc_save_pending) {
        if (!committing(n, cfg, st)) {
            ilc_table_save(n, cfg, st, rep);
        } else {
            fprintf(stderr, "scara-fc: ILC table %s not saved: the end of repetition %u was still "
                            "being merged when the session stopped (the file keeps the tables "
                            "of the repetitions before)\n", n->o.ilc_table, rep);
        }
    }
    (void)flush_frames(n); /* what a tick that broke off still held */
    /* the end: drives off, nodes stopped */
    canmsg_drive_command_t off = {.alive = (uint8_t)(n->tick & 15u)};
    uint8_t b[CANMSG_MAX_LEN];
    if (canmsg_drive_command_encode(b, sizeof b, &off) == CANMSG_OK) {
        (void)send_frame(n, CANMSG_DRIVE_COMMAND_ID, b, CANMSG_DRIVE_COMMAND_LEN);
    }
    if (send_nmt(n, CANMSG_NMT_COMMAND_STOP) == 0 && send_heartbeat(n, NMT_STATE_STOPPED) == 0) {
        await_stopped(n);
    }
    return rc;
}

int fw_node_main(int argc, char **argv, const char *const *foreign)
{
    static node_t node; /* large; one per process (the SIL runs one firmware) */
    node_t *n = &node;
    memset(n, 0, sizeof *n);
    const int pa = parse_args(argc, argv, foreign, &n->o);
    if (pa == 1) {
        return 0;
    }
    if (pa != 0) {
        return 2;
    }
    if (foreign == NULL) {
        struct sigaction sa;
        memset(&sa, 0, sizeof sa);
        sa.sa_handler = on_signal;
        sigaction(SIGINT, &sa, NULL);
        sigaction(SIGTERM, &sa, NULL);
    }
    /* parameters */
    static params_t p;
    params_defaults(&p);
    char err[1024];
    if (n->o.params != NULL && params_file_load(n->o.params, &p, err, sizeof err) != 0) {
        fprintf(stderr, "scara-fc: %s\n", err);
        return 2;
    }
    /* the mode: --mode (it sets the parameter 'mode', so the controller's own checks apply),
     * else the parameter file's 'mode', else hybrid */
    int mode = CTL_MODE_HYBRID;
    const char *mode_from = "default";
    const int pm = params_find("mode");
    if (n->o.mode >= 0) {
        mode = n->o.mode;
        mode_from = "--mode";
        if (pm >= 0) {
            params_set(&p, (unsigned)pm, (int32_t)mode);
        }
    } else if (pm >= 0) {
        mode = (int)params_get(&p, (unsigned)pm);
        mode_from = n->o.params != NULL ? n->o.params : "default parameters";
    }
    if (mode < 0 || mode >= N_MODES) {
        fprintf(stderr, "scara-fc: %s: parameter 'mode' = %d: expected 0..%d (hybrid, compliance, "
                        "impedance, force_regulation, parallel, force_tracking, passivity, "
                        "adaptive, output_feedback, regulator, output_feedback_linear)\n",
                mode_from, mode, N_MODES - 1);
        return 2;
    }
    n->mode = (uint8_t)mode;
    static ctl_config_t cfg;
    ctl_cfg_error_t ce;
    if (ctl_config_from_params(&p, &cfg, &ce) != 0) {
        const param_meta_t *m = ce.param >= 0 ? params_meta((unsigned)ce.param) : NULL;
        const int by_option = pm >= 0 && ce.param == pm && n->o.mode >= 0;
        fprintf(stderr, "scara-fc: %s: parameter '%s' (stored value %" PRId32 "%s%s): %s\n",
                by_option ? "--mode" : n->o.params ? n->o.params : "default parameters",
                m ? m->name : "?", ce.value, by_option ? " = " : "",
                by_option ? k_mode_names[n->mode] : "", ce.reason ? ce.reason : "refused");
        return 2;
    }
    if (n->o.lockstep && cfg.tick_us != 1000u) {
        fprintf(stderr, "scara-fc: parameter 'tick_us' = %" PRIu32 ": lockstep needs 1000 (the "
                        "plant advances 1 ms per SYNC)\n", cfg.tick_us);
        return 2;
    }
    if (n->o.check_params) {
        printf("%s: ok (mode %s, tick_us %" PRIu32 ")\n", n->o.params, k_mode_names[n->mode],
               cfg.tick_us);
        return 0;
    }
    if (n->o.rt_priority > 0 && n->o.lockstep) {
        fprintf(stderr, "scara-fc: --rt-priority applies to --timing realtime only\n");
        return 2;
    }
    /* real time: memory locked, SCHED_FIFO (--rt-priority) and the CPU (--cpu) where the system
     * grants them, and a line saying what was requested and granted (docs/realtime.md); before
     * the transport: its threads (liblcm's receive thread) inherit policy and CPU */
    if (!n->o.lockstep) {
        hil_rt_grant_t g;
        (void)hil_rt_setup((int)n->o.rt_priority, 1, n->o.cpu, &g);
        hil_rt_print(stdout, "scara-fc", &g);
    } else if (n->o.cpu >= 0 && hil_pin_cpu(n->o.cpu, err, sizeof err) != 0) {
        fprintf(stderr, "scara-fc: %s\n", err);
        return 2;
    }
    /* the controller, and the ILC tables it learned before */
    static ctl_state_t st; /* large (the ILC tables) */
    ctl_init(&cfg, &st);
    if (n->o.pil != NULL) {
        /* the control core on the target, configured from the same parameters (docs/pil.md) */
        if ((n->pil = pil_open(n->o.pil, &p, err, sizeof err)) == NULL) {
            fprintf(stderr, "scara-fc: %s\n", err);
            return 1;
        }
        printf("scara-fc: PIL: ctl_step on the target (%s)\n", n->o.pil);
        fflush(stdout);
    }
    ilc_table_load(n, &cfg, &st);
    /* bus */
    n->bus = hil_transport_open(n->o.transport, err, sizeof err);
    if (n->bus == NULL) {
        fprintf(stderr, "scara-fc: %s\n", err);
        return strncmp(err, "transport '", 11) == 0 ? 2 : 1;
    }
    n->bursts_whole = hil_transport_bursts_whole(n->bus);
    printf("scara-fc: transport %s, timing %s, mode %s (%s), %u repetition(s)\n",
           hil_transport_name(n->bus), n->o.timing, k_mode_names[n->mode], mode_from, n->o.reps);
    fflush(stdout);
    int rc = 0;
    if (n->o.candump != NULL &&
        (n->candump = hil_candump_open(n->o.candump, hil_transport_iface(n->bus), err,
                                       sizeof err)) == NULL) {
        fprintf(stderr, "scara-fc: --candump %s\n", err);
        rc = 2;
    }
    if (rc == 0 && n->o.telemetry_log != NULL &&
        (n->tlog = hil_lcmlog_open(n->o.telemetry_log, err, sizeof err)) == NULL) {
        fprintf(stderr, "scara-fc: --telemetry-log %s\n", err);
        rc = 2;
    }
    if (rc == 0 && n->o.publish != NULL && (n->pub = lcm_create(n->o.publish)) == NULL) {
        fprintf(stderr, "scara-fc: --publish %s: lcm_create failed\n", n->o.publish);
        rc = 2;
    }
    for (uint32_t i = 0; i < CANMSG_COUNT; i++) {
        can_e2e_init(&n->e2e[i]);
    }
    /* the candump's time base (lockstep): the session's start, unless given */
    n->log_epoch_us = n->o.log_epoch_us >= 0 ? n->o.log_epoch_us : now_real_us();
    if (rc == 0 && n->candump != NULL) {
        if (n->o.lockstep) {
            printf("scara-fc: candump %s: time base %" PRId64 " us since the epoch (tick k at "
                   "base + k ms; the bring-up in the ms before)\n", n->o.candump, n->log_epoch_us);
        } else {
            printf("scara-fc: candump %s: wall-clock time stamps\n", n->o.candump);
        }
        fflush(stdout);
    }
    if (rc == 0) {
        rc = bring_up(n) == 0 ? run(n, &cfg, &st) : 1;
    }
    if (n->ilc_save_errors > 0) {
        fprintf(stderr, "scara-fc: the ILC table %s could not be saved %" PRId64 " time(s) (see "
                        "above): learning is not persisted\n", n->o.ilc_table, n->ilc_save_errors);
        rc = rc == 0 ? 1 : rc;
    }
    const hil_transport_stats_t ts = hil_transport_stats(n->bus);
    printf("scara-fc: %" PRIu64 " ticks; frames rx %" PRId64 " tx %" PRId64 "; crc errors %" PRId64
           ", alive errors %" PRId64 ", stale %" PRId64 ", lost %" PRId64 ", malformed %" PRId64
           ", transport dropped %" PRIu64 "; step time mean %.1f us max %.1f us",
           n->tick, n->rx, n->tx, n->crc_errors, n->alive_errors, n->stale, n->lost,
           n->malformed, ts.rx_dropped, n->tick ? n->exec_sum_us / (double)n->tick : 0.0,
           n->exec_max_us);
    if (!n->o.lockstep) {
        printf("; deadline misses %" PRId64 ", max jitter %.1f us", n->deadline_misses,
               n->jitter_max_us);
    }
    printf("\n");
    if (!n->o.lockstep) {
        hil_lat_print(stdout, "scara-fc", "wake-up latency", &n->wake);
    }
    if (n->pil != NULL && pil_close(n->pil, stdout, n->o.pil_stats, cfg.tick_us) != 0) {
        fprintf(stderr, "scara-fc: PIL: the target did not end cleanly\n");
        rc = rc == 0 ? 1 : rc;
    }
    hil_candump_close(n->candump);
    hil_lcmlog_close(n->tlog);
    if (n->pub != NULL) {
        lcm_destroy((lcm_t *)n->pub);
    }
    hil_transport_close(n->bus);
    return rc;
}
