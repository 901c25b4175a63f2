/*
 * fw_node.c — the firmware process: ctl_step on the bus of hil/bus/scara.dbc.  See fw_node.h,
 * docs/bus.md (protocol, counters) and docs/scenarios.md (the process contract).  The bus
 * protocol itself (start-up, heartbeats, SYNC, E2E, samples, frame counters) is the portable
 * node of firmware/node (docs/node.md); this file gives it the transport, the clock, the logs
 * and files, and runs the session (repetitions, the ILC table).  The command line is
 * fw_cli.c, the telemetry record fw_telemetry.c.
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
#include "fw_cli.h"
#include "fw_node.h"
#include "fw_telemetry.h"
#include "ilc_file.h"
#include "node.h"
#include "params_file.h"
#include "params_gen.h"
#include "pil_link.h"
#include "rtsched.h"
#include "scara_telemetry_t.h"
#include "transport.h"

#define ANSWER_GRACE_US 20000 /* lockstep: wait for the rest of a tick's answers once one is in */
#define STOPPED_WAIT_MS 200   /* end: wait this long for the nodes' stopped heartbeats */
#define FW_BATCH_MAX 8

static volatile sig_atomic_t g_stop = 0;
void fw_node_request_stop(void) { g_stop = 1; }
static void on_signal(int sig)
{
    g_stop = sig;
}

/* the process around the bus node (firmware/node): transport, logs, files, clock */
typedef struct {
    opts_t o;
    hil_transport_t *bus;
    hil_candump_t *candump;
    hil_lcmlog_t *tlog;
    void *pub;         /* lcm_t * for live telemetry, or NULL */
    node_state_t node; /* the bus protocol: E2E, samples, NMT states, frame counters */
    uint64_t tick;
    uint32_t frame_in_tick; /* orders the log time stamps within a tick (lockstep) */
    int64_t log_epoch_us;   /* candump time base (lockstep): tick k's frames at base + k ms */
    int bringup;            /* before tick 0: lockstep log stamps in the ms before the base */
    int log_hold;           /* lockstep bring-up: frames kept aside, not logged as they come */
    int bursts_whole;       /* the transport delivers a send_many burst together */
    /* what the log keeps of a lockstep bring-up (end_bringup_log) */
    hil_can_frame_t hb_pre[NODE_IDS]; /* each node's last heartbeat before its operational one */
    hil_can_frame_t hb_op[NODE_IDS];  /* each node's first operational heartbeat */
    hil_can_frame_t nmt_tx, hb_tx;    /* the last NMT start and own heartbeat sent */
    int batching, n_batch;            /* frames held for flush_frames */
    hil_can_frame_t batch[FW_BATCH_MAX];
    int ilc_io;           /* the ILC table file is loaded and saved */
    int ilc_save_pending; /* a repetition ended: save once its merge is done */
    int64_t ilc_save_errors;
    /* counters (the bus node's are in node.c) */
    int64_t transport_dropped, transport_malformed;
    int64_t tx, deadline_misses;
    double exec_us, jitter_us, exec_max_us, jitter_max_us;
    double exec_sum_us;
    hil_lat_t wake;  /* real time: wake-up latency of each tick against its ideal instant */
    pil_link_t *pil; /* --pil: the tick's bus node and ctl_step run on the target (docs/pil.md) */
    int in_tick;     /* --pil: the frames received now belong to the tick (forwarded) */
    unsigned pil_n_rx;
    hil_can_frame_t pil_rx[PIL_LINK_MAX_RX];
    node_frame_t pil_tx[2]; /* --pil: the frames the target's node sends after its step */
    uint32_t pil_n_tx;
} fw_t;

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
static int64_t log_time_us(fw_t *n)
{
    if (n->o.lockstep) {
        const int64_t i = (int64_t)(n->frame_in_tick < 999u ? n->frame_in_tick++ : 999u);
        return n->log_epoch_us + (n->bringup ? -1000 : (int64_t)n->tick * 1000) + i;
    }
    return now_real_us();
}

static int emit_frame(void *ctx, const hil_can_frame_t *fp);

static int send_frame(fw_t *n, const node_frame_t *nf)
{
    hil_can_frame_t f;
    memset(&f, 0, sizeof f);
    f.id = nf->id;
    f.len = nf->len;
    f.flags = HIL_CAN_FD | HIL_CAN_BRS;
    memcpy(f.data, nf->data, nf->len);
    /* through the frame faults (dropped, spoiled, held and sent later: fault_inject.h) */
    return hil_fault_send(n->o.faults, n->o.n_faults, &f, n->tick, emit_frame, n);
}

static int emit_frame(void *ctx, const hil_can_frame_t *fp)
{
    fw_t *n = ctx;
    const hil_can_frame_t f = *fp;
    if (n->batching && n->n_batch < FW_BATCH_MAX) {
        n->batch[n->n_batch++] = f; /* sent by flush_frames */
    } else if (hil_transport_send(n->bus, &f) != 0) {
        fprintf(stderr, "scara-fc: %s\n", hil_transport_error(n->bus));
        return -1;
    }
    n->tx++;
    if (n->log_hold) {
        /* lockstep bring-up: the last NMT start and heartbeat sent are logged at its end */
        if (f.id == CANMSG_NMT_ID) {
            n->nmt_tx = f;
        } else if (f.id == CANMSG_HEARTBEAT_CONTROLLER_ID) {
            n->hb_tx = f;
        }
    } else if (n->candump != NULL) {
        hil_candump_write(n->candump, &f, log_time_us(n));
    }
    return 0;
}

/* the frames the bus node wrote, in order; a frame it could not encode (never) fails */
static int send_frames(fw_t *n, const node_frame_t *tx, uint32_t k, uint32_t want)
{
    for (uint32_t i = 0; i < k; i++) {
        if (send_frame(n, &tx[i]) != 0) {
            return -1;
        }
    }
    return k == want ? 0 : -1;
}

/* The frames of the end of a tick (command, heartbeat, next SYNC) go out together: on loopback
 * the plant is woken once for all of them. */
static int flush_frames(fw_t *n)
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

static int send_one(fw_t *n, int encoded, const node_frame_t *f)
{
    return encoded == 0 ? send_frame(n, f) : -1;
}

static int send_nmt(fw_t *n, uint8_t command)
{
    node_frame_t f;
    return send_one(n, node_tx_nmt(command, &f), &f);
}

static int send_heartbeat(fw_t *n, uint8_t state)
{
    node_frame_t f;
    return send_one(n, node_tx_heartbeat(state, &f), &f);
}

static int send_sync(fw_t *n)
{
    node_frame_t f;
    return send_one(n, node_tx_sync((uint32_t)n->tick, &f), &f);
}

static void report_bad_frame(fw_t *n, const hil_can_frame_t *f, const char *why)
{
    /* one line per bad frame would flood a log under a fault storm: the first 20 are shown */
    static const int64_t max_lines = 20;
    const int64_t bad = n->node.c.crc_errors + n->node.c.alive_errors + n->node.c.malformed;
    if (bad <= max_lines) {
        char line[256];
        hil_can_frame_t g = *f;
        g.t_us = (int64_t)n->tick * 1000;
        hil_candump_format(line, sizeof line, hil_transport_iface(n->bus), &g);
        fprintf(stderr, "scara-fc: tick %" PRIu64 ": frame rejected (%s): %s%s\n", n->tick, why,
                line, bad == max_lines ? " (further rejections only counted)" : "");
    }
}

/* lockstep bring-up: of each node, its last heartbeat before the operational one and the first
 * operational one are kept, logged at the end of the bring-up (end_bringup_log) */
static void hold_bringup_frame(fw_t *n, const hil_can_frame_t *f)
{
    const unsigned node = node_heartbeat_node(f->id);
    if (node != 0u && f->len == 1u && n->hb_op[node].len == 0u) {
        if (f->data[0] == NODE_NMT_OPERATIONAL) {
            n->hb_op[node] = *f;
        } else {
            n->hb_pre[node] = *f;
        }
    }
}

/* one received frame: logged, then to the bus node (E2E check, decode, this tick's samples) */
static void handle_frame(fw_t *n, const hil_can_frame_t *f)
{
    if (n->log_hold) {
        hold_bringup_frame(n, f);
    } else if (n->candump != NULL) {
        hil_candump_write(n->candump, f, log_time_us(n));
    }
    if (n->pil != NULL && n->in_tick) {
        /* the target's node takes the tick's frames too (pil_node_step refuses too many) */
        if (n->pil_n_rx < PIL_LINK_MAX_RX) {
            n->pil_rx[n->pil_n_rx] = *f;
        }
        n->pil_n_rx++;
    }
    const node_rx_result_t r = node_rx(&n->node, f->id, f->data, f->len);
    if (node_rx_rejected(r)) {
        report_bad_frame(n, f, node_rx_reason(r));
    }
}

/* ---- telemetry --------------------------------------------------------------------------------- */

static int write_telemetry(fw_t *n, const scara_telemetry_t *t)
{
    static uint8_t buf[4096];
    const int len = scara_telemetry_t_encoded_size(t);
    if (len <= 0 || len > (int)sizeof buf || scara_telemetry_t_encode(buf, 0, len, t) != len) {
        fprintf(stderr, "scara-fc: telemetry encoding failed (%d bytes)\n", len);
        return -1;
    }
    if (n->tlog != NULL &&
        hil_lcmlog_write(n->tlog, FW_CH_TELEMETRY, buf, len, (int64_t)n->tick * 1000) != 0) {
        fprintf(stderr, "scara-fc: %s: write failed: %s\n", n->o.telemetry_log, strerror(errno));
        return -1;
    }
    /* live view: the bytes just encoded, every publish_every-th tick */
    if (n->pub != NULL && n->tick % n->o.publish_every == 0U) {
        (void)lcm_publish((lcm_t *)n->pub, FW_CH_TELEMETRY, buf, (unsigned)len);
    }
    return 0;
}

/* ---- the run ----------------------------------------------------------------------------------- */

/* the names of ctl_phase_t and sup_fault_t (firmware/facts/, facts_gen.h) */
static const char *phase_name(uint8_t p)
{
    return ctl_phase_name(p);
}

static const char *fault_name(uint8_t f)
{
    return sup_fault_text(f);
}

/* The bring-up's end: every node is operational, but answers to an NMT start sent just before
 * (a node that is already operational says so again with its heartbeat) may still be on the
 * way. They are received here, until the bus has been quiet for SETTLE_QUIET_MS (at most
 * SETTLE_MAX_MS), so that they do not land in the first ticks: how many there are depends on
 * wall-clock timing, and the session's counters (frames_rx) must not (docs/bus.md). */
#define SETTLE_QUIET_MS 30
#define SETTLE_MAX_MS 500
static int settle(fw_t *n)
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
static void end_bringup_log(fw_t *n)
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

/* Bring-up (docs/bus.md "Start-up"): the bus node's start-up sequence (node_startup, node.h:
 * listen for the pre-operational heartbeats, at most 8 s; NMT start with our heartbeat every
 * 100 ms, and at once, at most every 10 ms, for a node that reports it is not operational yet),
 * here on the transport and the monotonic clock, until the three report operational; then
 * settle.
 * How many heartbeats and NMT starts that takes depends on when each process started and on
 * the scheduler: in lockstep the candump log keeps only the bring-up's outcome
 * (end_bringup_log), the same for every session of a scenario. */
static int bring_up(fw_t *n)
{
    n->bringup = 1;
    n->log_hold = n->o.lockstep;
    node_startup_begin(&n->node, now_mono_us());
    for (;;) {
        if (g_stop) {
            end_bringup_log(n);
            return -1;
        }
        node_frame_t tx[2];
        uint32_t k = 0;
        const node_su_t su = node_startup(&n->node, now_mono_us(), tx, 2, &k);
        if (su == NODE_SU_DONE) {
            const int r = settle(n);
            end_bringup_log(n);
            return r;
        }
        if (su == NODE_SU_TIMEOUT) {
            fprintf(stderr,
                    "scara-fc: the bus nodes did not become operational within %d ms on %s "
                    "(heartbeat states: Drive1 %s, Drive2 %s, FTSensor %s): is the plant "
                    "running on the same transport?\n",
                    NODE_STARTUP_TIMEOUT_US / 1000, hil_transport_name(n->bus),
                    n->node.have_hb[2] ? "seen" : "none", n->node.have_hb[3] ? "seen" : "none",
                    n->node.have_hb[4] ? "seen" : "none");
            end_bringup_log(n);
            return -1;
        }
        if (send_frames(n, tx, k, k) != 0) {
            return -1;
        }
        hil_can_frame_t f;
        const int rc =
            hil_transport_recv(n->bus, &f, node_startup_wait_us(&n->node, now_mono_us()));
        if (rc < 0) {
            fprintf(stderr, "scara-fc: %s\n", hil_transport_error(n->bus));
            return -1;
        }
        if (rc == 1) {
            handle_frame(n, &f);
        }
    }
}

/* ---- the ILC table file ------------------------------------------------------------------------ */

/* --pil: the learner's state (ctl_state_t's union) travels to and from the target */
#define LEARNER_SIZE(st) (sizeof (st)->ilc > sizeof (st)->ilc_path ? sizeof (st)->ilc : sizeof (st)->ilc_path)

/* ctl_ilc_committing, of the target's state under --pil */
static bool committing(const fw_t *n, const ctl_config_t *cfg, const ctl_state_t *st)
{
    return n->pil != NULL ? pil_committing(n->pil) : ctl_ilc_committing(cfg, st);
}

/* At start, after ctl_init: an absent file → learning starts from zero; a refused one is moved
 * aside by ilc_file_load (state left empty, learning starts from zero) and the reason printed. */
static void ilc_table_load(fw_t *n, const ctl_config_t *cfg, ctl_state_t *st)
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
static void ilc_table_save(fw_t *n, const ctl_config_t *cfg, ctl_state_t *st, uint32_t rep)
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

/* After NMT stop: the nodes' stopped heartbeats (in the log), at most STOPPED_WAIT_MS. */
static void await_stopped(fw_t *n)
{
    const int64_t t0 = now_mono_us();
    for (;;) {
        if (node_all_in_state(&n->node, NODE_NMT_STOPPED)) {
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

/* the session around the ticks: repetitions, the real-time grid, the early SYNC of lockstep */
typedef struct {
    uint32_t rep;
    int running, seen_active, reported_fault, pending_reset, finishing, quit, sync_sent;
    uint32_t sync_fit; /* log order within the tick after an early SYNC */
    uint64_t rep_start, idle_after_start;
    uint8_t last_phase;
    struct timespec next; /* real time: the ideal instant of this tick's SYNC */
    long period_us;
    int64_t t_sync;
} session_t;

/* the start of a tick: the real-time wake-up (jitter) and SYNC k (lockstep: already sent at
 * the end of the tick before) */
static int tick_start(fw_t *n, session_t *s)
{
    n->frame_in_tick = 0;
    if (!n->o.lockstep) {
        timespec_add_us(&s->next, s->period_us);
        clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &s->next, NULL);
        s->t_sync = now_mono_us();
        n->jitter_us = (double)(s->t_sync - ts_us(&s->next));
        hil_lat_add(&n->wake, s->t_sync - ts_us(&s->next), s->period_us);
        if (n->jitter_us > n->jitter_max_us) {
            n->jitter_max_us = n->jitter_us;
        }
    } else {
        s->t_sync = now_mono_us();
    }
    node_tick_begin(&n->node, (uint32_t)n->tick);
    n->in_tick = 1;
    n->pil_n_rx = 0;
    if (s->sync_sent) {
        n->frame_in_tick = s->sync_fit;
        s->sync_sent = 0;
        return 0;
    }
    return send_sync(n);
}

/* the sensor frames of this tick, until all three are in or the deadline passes */
static int receive_tick(fw_t *n, int64_t t_sync)
{
    const node_state_t *nd = &n->node;
    int64_t deadline =
        t_sync + (n->o.lockstep ? (int64_t)n->o.wait_ms * 1000 : n->o.rt_deadline_us);
    int graced = 0;
    while (!node_tick_complete(nd) && !g_stop) {
        /* the plant has answered this SYNC: on a transport that delivers its answers (one
         * burst) together, what is still missing was dropped, or answered by a rejected frame
         * or one of another tick (a good one may still come: the rejected one may be an
         * intruder), and is not waited for long (docs/bus.md, 20 ms); on SocketCAN, where the
         * answers are three frames and a loaded machine may deliver them far apart, only
         * once each missing sample was answered by some frame */
        const uint8_t seen = (uint8_t)(nd->got | nd->answered);
        if (!graced && (n->bursts_whole ? seen != 0u : seen == NODE_S_ALL)) {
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
            return -1;
        }
        if (r == 1) {
            handle_frame(n, &f);
        } else if (left == 0) {
            break; /* past the deadline and nothing queued */
        }
    }
    return 0;
}

/* ctl_step's inputs: the bus node's samples (stale ones counted), the session's command */
static int tick_inputs(fw_t *n, session_t *s, ctl_inputs_t *in)
{
    node_tick(&n->node, in);
    if (n->o.lockstep && (n->node.got | n->node.answered) == 0 && !g_stop) {
        fprintf(stderr, "scara-fc: tick %" PRIu64 ": no sensor frame within %ld ms on %s: "
                        "the plant has stopped answering\n",
                n->tick, n->o.wait_ms, hil_transport_name(n->bus));
        return -1;
    }
    /* frames the transport knows it dropped count as lost too, and tunnel messages that did
     * not decode as malformed */
    const hil_transport_stats_t ts = hil_transport_stats(n->bus);
    node_count_transport(&n->node, (int64_t)ts.rx_dropped - n->transport_dropped,
                         (int64_t)ts.rx_malformed - n->transport_malformed);
    n->transport_dropped = (int64_t)ts.rx_dropped;
    n->transport_malformed = (int64_t)ts.rx_malformed;
    if (s->pending_reset) {
        in->cmd = CTL_CMD_RESET;
        s->pending_reset = 0;
    } else if (!s->running && s->last_phase == CTL_PHASE_IDLE && s->rep < n->o.reps) {
        in->cmd = CTL_CMD_START;
        s->rep++;
        s->running = 1;
        s->seen_active = 0;
        s->reported_fault = 0;
        s->rep_start = n->tick;
        s->idle_after_start = 0;
        printf("scara-fc: repetition %u/%u started at tick %" PRIu64 "\n", s->rep, n->o.reps,
               n->tick);
        fflush(stdout);
    }
    return 0;
}

/* ctl_step, in process or on the target (--pil), timed */
static int tick_step(fw_t *n, const ctl_config_t *cfg, ctl_state_t *st, const ctl_inputs_t *in,
                     ctl_outputs_t *out)
{
    n->in_tick = 0;
    const int64_t t_step = now_mono_us();
    char err[512];
    if (n->pil == NULL) {
        ctl_step(cfg, st, in, out);
    } else {
        /* the target's node on the same frames: its inputs must be the host's node's */
        ctl_inputs_t tin;
        if (pil_node_step(n->pil, (uint32_t)n->tick, in->cmd, n->pil_rx, n->pil_n_rx, &tin, out,
                          n->pil_tx, &n->pil_n_tx, err, sizeof err) != 0) {
            fprintf(stderr, "scara-fc: tick %" PRIu64 ": %s\n", n->tick, err);
            return -1;
        }
        if (memcmp(&tin, in, sizeof tin) != 0) {
            fprintf(stderr, "scara-fc: tick %" PRIu64 ": PIL: the target's bus node made other "
                            "inputs of the tick than the host's (fresh 0x%02X vs 0x%02X)\n",
                    n->tick, (unsigned)tin.fresh, (unsigned)in->fresh);
            return -1;
        }
    }
    n->exec_us = (double)(now_mono_us() - t_step);
    n->exec_sum_us += n->exec_us;
    if (n->exec_us > n->exec_max_us) {
        n->exec_max_us = n->exec_us;
    }
    return 0;
}

/* the repetitions: a start the controller refused, a fault, the end of a run, its time-out;
 * returns the exit status to keep (0: none) */
static int session_outputs(fw_t *n, session_t *s, const ctl_inputs_t *in,
                           const ctl_outputs_t *out)
{
    int rc = 0;
    if (out->phase == CTL_PHASE_FAULT && !s->reported_fault) {
        fprintf(stderr, "scara-fc: repetition %u: FAULT %s (joint %u, value %" PRId32
                        ") at tick %" PRIu32 "\n",
                s->rep, fault_name(out->fault), (unsigned)out->tm.fault_joint,
                out->tm.fault_value, out->tm.fault_tick);
        s->reported_fault = 1;
    }
    if (s->running) {
        if (out->phase != CTL_PHASE_IDLE) {
            s->seen_active = 1;
        } else if (in->cmd == CTL_CMD_START && (out->status & CTL_ST_REFUSED) &&
                   n->node.cfg.mode != (uint8_t)CTL_MODE_HYBRID) {
            fprintf(stderr, "scara-fc: repetition %u: the controller refused mode '%s' "
                            "(parameter mode = %u) at the start command: this control core "
                            "does not implement it (ctl.h ctl_mode_t)\n",
                    s->rep, fw_mode_name(n->node.cfg.mode), (unsigned)n->node.cfg.mode);
            rc = 2;
            s->quit = 1;
        } else if (!s->seen_active && ++s->idle_after_start > 10) {
            fprintf(stderr, "scara-fc: repetition %u: the controller refused the start "
                            "command (status 0x%04X)\n", s->rep, (unsigned)out->status);
            rc = 1;
            s->quit = 1;
        }
        const int ended = (s->seen_active && out->phase == CTL_PHASE_IDLE) ||
                          out->phase == CTL_PHASE_FAULT;
        if (ended) {
            s->running = 0;
            printf("scara-fc: repetition %u/%u ended at tick %" PRIu64 " (%.3f s)%s%s\n", s->rep,
                   n->o.reps, n->tick, (double)(n->tick - s->rep_start) / 1000.0,
                   out->phase == CTL_PHASE_FAULT ? ": fault " : "",
                   out->phase == CTL_PHASE_FAULT ? fault_name(out->fault) : "");
            fflush(stdout);
            if (out->phase == CTL_PHASE_FAULT && s->rep < n->o.reps) {
                s->pending_reset = 1;
            }
            n->ilc_save_pending = n->ilc_io;
            s->finishing = s->rep >= n->o.reps;
        } else if ((double)(n->tick - s->rep_start) / 1000.0 > n->o.rep_timeout_s) {
            fprintf(stderr, "scara-fc: repetition %u did not end within %.0f s (phase %s)\n",
                    s->rep, n->o.rep_timeout_s, phase_name(out->phase));
            rc = 1;
            s->quit = 1;
        }
    }
    s->last_phase = out->phase;
    return rc;
}

/* lockstep: SYNC k+1 right after the command of tick k (the plant advances on the command and
 * answers the SYNC at once, one wake-up for both), and this tick's logs are written while the
 * plant computes */
static int send_early_sync(fw_t *n, session_t *s)
{
    n->tick++;
    n->frame_in_tick = 0;
    const int sr = send_sync(n);
    s->sync_fit = n->frame_in_tick; /* 0 if the SYNC was dropped by a --fault */
    n->tick--;
    s->sync_sent = sr == 0;
    return sr;
}

/* the end of a tick: the frames out, the deadline, telemetry and logs, the ILC table */
static int tick_end(fw_t *n, session_t *s, const ctl_config_t *cfg, ctl_state_t *st,
                    scara_telemetry_t *tm)
{
    /* the ILC table after each repetition, once its end is merged into the tables */
    const int save_now = n->ilc_save_pending && !committing(n, cfg, st);
    /* after the last repetition: as soon as its table is saved (the merge of its end takes
     * a few idle ticks when it ended in a fault) */
    const int last = s->quit || (s->finishing && (!n->ilc_save_pending || save_now)) ||
                     (n->o.max_ticks && n->tick + 1 >= n->o.max_ticks);
    if (n->o.lockstep && !last && !g_stop && send_early_sync(n, s) != 0) {
        return -1;
    }
    if (flush_frames(n) != 0) {
        return -1;
    }
    /* real time: a deadline miss = this tick's Drive_Command handed to the transport after
     * the ideal instant of SYNC k+1 (the drives apply it at SYNC k+1: a later one acts a
     * tick late); counted in this tick's own telemetry, so the log's last record and the
     * console agree (docs/realtime.md) */
    if (!n->o.lockstep) {
        struct timespec next_start = s->next;
        timespec_add_us(&next_start, s->period_us);
        if (now_mono_us() > ts_us(&next_start)) {
            n->deadline_misses++;
        }
        tm->deadline_misses = n->deadline_misses;
    }
    if (write_telemetry(n, tm) != 0) {
        return -1;
    }
    if (n->tick % 200 == 0) {
        hil_candump_flush(n->candump);
        hil_lcmlog_flush(n->tlog);
    }
    if (save_now) {
        ilc_table_save(n, cfg, st, s->rep);
    }
    return 0;
}

static int same_frames(const node_frame_t *a, uint32_t na, const node_frame_t *b, uint32_t nb)
{
    for (uint32_t i = 0; i < na && na == nb; i++) {
        if (a[i].id != b[i].id || a[i].len != b[i].len || memcmp(a[i].data, b[i].data, a[i].len)) {
            return 0;
        }
    }
    return na == nb;
}

/* one tick k; 0 go on, 1 the session is over (rc says how), -1 failure (rc = 1) */
static int tick(fw_t *n, session_t *s, const ctl_config_t *cfg, ctl_state_t *st, int *rc)
{
    ctl_inputs_t in;
    ctl_outputs_t out;
    if (tick_start(n, s) != 0 || receive_tick(n, s->t_sync) != 0 || tick_inputs(n, s, &in) != 0 ||
        tick_step(n, cfg, st, &in, &out) != 0) {
        return -1;
    }
    /* actuation for the next tick: Drive_Command, the heartbeat every 100 ticks */
    n->batching = 1;
    node_frame_t tx[2];
    uint32_t k = node_tx(&n->node, &in, &out, tx, 2);
    if (n->pil != NULL) {
        /* under PIL the target's node's frames go out; the host's must be the same */
        if (!same_frames(tx, k, n->pil_tx, n->pil_n_tx)) {
            fprintf(stderr, "scara-fc: tick %" PRIu64 ": PIL: the target's bus node sent other "
                            "frames than the host's\n", n->tick);
            return -1;
        }
        memcpy(tx, n->pil_tx, sizeof tx);
        k = n->pil_n_tx;
    }
    if (send_frames(n, tx, k, n->tick % NODE_HEARTBEAT_TICKS == 0 ? 2u : 1u) != 0) {
        return -1;
    }
    /* telemetry of this tick (filled now: its frame counters are this tick's) */
    scara_telemetry_t tm;
    const fw_tm_ctx_t x = {n->o.lockstep, n->tick, s->rep, n->o.lockstep ? 0 : now_real_us(),
                           &n->node.c, n->tx, n->deadline_misses, n->exec_us, n->jitter_us};
    fw_telemetry_fill(&x, &in, &out, &tm);
    const int r = session_outputs(n, s, &in, &out);
    if (r != 0) {
        *rc = r;
    }
    if (tick_end(n, s, cfg, st, &tm) != 0) {
        return -1;
    }
    if (s->quit) {
        return 1;
    }
    if (s->finishing && !n->ilc_save_pending) {
        n->tick++;
        return 1;
    }
    return 0;
}

/* the end: the ILC table still to save, drives off, nodes stopped */
static void run_end(fw_t *n, const ctl_config_t *cfg, ctl_state_t *st, uint32_t rep)
{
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
    node_frame_t off;
    if (node_tx_torque_off((uint32_t)n->tick, &off) == 0) {
        (void)send_frame(n, &off);
    }
    n->node.tick = (uint32_t)n->tick;
    if (send_nmt(n, CANMSG_NMT_COMMAND_STOP) == 0 && send_heartbeat(n, NODE_NMT_STOPPED) == 0) {
        await_stopped(n);
    }
}

/* st: initialised (ctl_init) and the ILC table loaded by the caller */
static int run(fw_t *n, const ctl_config_t *cfg, ctl_state_t *st)
{
    session_t s;
    memset(&s, 0, sizeof s);
    s.last_phase = CTL_PHASE_IDLE;
    s.period_us = (long)cfg->tick_us;
    /* the frames of the bring-up depend on wall-clock timing: count from tick 0 on, so that
     * lockstep telemetry is reproducible */
    n->node.c.rx = n->tx = 0;
    n->bringup = 0;
    clock_gettime(CLOCK_MONOTONIC, &s.next);
    if (!n->o.lockstep) {
        /* the 1 kHz grid on whole milliseconds of CLOCK_MONOTONIC: the plant, on the same
         * machine, measures each SYNC's arrival against the same ideal instants */
        s.next.tv_nsec = (s.next.tv_nsec / 1000000L) * 1000000L;
    }
    int rc = 0;
    for (n->tick = 0;; n->tick++) {
        if (g_stop) {
            fprintf(stderr, "scara-fc: stopped by signal at tick %" PRIu64 "\n", n->tick);
            rc = 1;
            break;
        }
        if (n->o.max_ticks && n->tick >= n->o.max_ticks) {
            fprintf(stderr, "scara-fc: --max-ticks %" PRIu64 " reached in repetition %u (%s)\n",
                    n->o.max_ticks, s.rep, phase_name(s.last_phase));
            break;
        }
        const int t = tick(n, &s, cfg, st, &rc);
        if (t < 0) {
            rc = 1;
        }
        if (t != 0) {
            break;
        }
    }
    run_end(n, cfg, st, s.rep);
    return rc;
}

/* the mode: --mode (it sets the parameter 'mode', so the controller's own checks apply), else
 * the parameter file's 'mode', else hybrid; then the controller's configuration.  0 ok, 2 an
 * error (printed) */
static int configure(fw_t *n, params_t *p, ctl_config_t *cfg, const char **mode_from)
{
    int mode = CTL_MODE_HYBRID;
    *mode_from = "default";
    const int pm = params_find("mode");
    if (n->o.mode >= 0) {
        mode = n->o.mode;
        *mode_from = "--mode";
        if (pm >= 0) {
            params_set(p, (unsigned)pm, (int32_t)mode);
        }
    } else if (pm >= 0) {
        mode = (int)params_get(p, (unsigned)pm);
        *mode_from = n->o.params != NULL ? n->o.params : "default parameters";
    }
    if (mode < 0 || mode >= FW_N_MODES) {
        fprintf(stderr,
                "scara-fc: %s: parameter 'mode' = %d: expected 0..%d (" CTL_MODE_NAMES_TEXT ")\n",
                *mode_from, mode, FW_N_MODES - 1);
        return 2;
    }
    const node_config_t ncfg = {.mode = (uint8_t)mode};
    node_init(&ncfg, &n->node);
    ctl_cfg_error_t ce;
    if (ctl_config_from_params(p, cfg, &ce) != 0) {
        const param_meta_t *m = ce.param >= 0 ? params_meta((unsigned)ce.param) : NULL;
        const int by_option = pm >= 0 && ce.param == pm && n->o.mode >= 0;
        fprintf(stderr, "scara-fc: %s: parameter '%s' (stored value %" PRId32 "%s%s): %s\n",
                by_option ? "--mode" : n->o.params ? n->o.params : "default parameters",
                m ? m->name : "?", ce.value, by_option ? " = " : "",
                by_option ? fw_mode_name(mode) : "", ce.reason ? ce.reason : "refused");
        return 2;
    }
    if (n->o.lockstep && cfg->tick_us != 1000u) {
        fprintf(stderr, "scara-fc: parameter 'tick_us' = %" PRIu32 ": lockstep needs 1000 (the "
                        "plant advances 1 ms per SYNC)\n", cfg->tick_us);
        return 2;
    }
    return 0;
}

/* real time: memory locked, SCHED_FIFO (--rt-priority) and the CPU (--cpu) where the system
 * grants them, and a line saying what was requested and granted (docs/realtime.md); before
 * the transport: its threads (liblcm's receive thread) inherit policy and CPU */
static int setup_scheduling(const fw_t *n)
{
    char err[512];
    if (n->o.rt_priority > 0 && n->o.lockstep) {
        fprintf(stderr, "scara-fc: --rt-priority applies to --timing realtime only\n");
        return 2;
    }
    if (!n->o.lockstep) {
        hil_rt_grant_t g;
        (void)hil_rt_setup((int)n->o.rt_priority, 1, n->o.cpu, &g);
        hil_rt_print(stdout, "scara-fc", &g);
    } else if (n->o.cpu >= 0 && hil_pin_cpu(n->o.cpu, err, sizeof err) != 0) {
        fprintf(stderr, "scara-fc: %s\n", err);
        return 2;
    }
    return 0;
}

/* the logs and the live view; 0 ok, 2 an error (printed) */
static int open_outputs(fw_t *n)
{
    char err[1024];
    if (n->o.candump != NULL &&
        (n->candump = hil_candump_open(n->o.candump, hil_transport_iface(n->bus), err,
                                       sizeof err)) == NULL) {
        fprintf(stderr, "scara-fc: --candump %s\n", err);
        return 2;
    }
    if (n->o.telemetry_log != NULL &&
        (n->tlog = hil_lcmlog_open(n->o.telemetry_log, err, sizeof err)) == NULL) {
        fprintf(stderr, "scara-fc: --telemetry-log %s\n", err);
        return 2;
    }
    if (n->o.publish != NULL && (n->pub = lcm_create(n->o.publish)) == NULL) {
        fprintf(stderr, "scara-fc: --publish %s: lcm_create failed\n", n->o.publish);
        return 2;
    }
    return 0;
}

static void print_summary(const fw_t *n)
{
    const hil_transport_stats_t ts = hil_transport_stats(n->bus);
    const node_counters_t *c = &n->node.c;
    printf("scara-fc: %" PRIu64 " ticks; frames rx %" PRId64 " tx %" PRId64 "; crc errors %" PRId64
           ", alive errors %" PRId64 ", stale %" PRId64 ", lost %" PRId64 ", malformed %" PRId64
           ", transport dropped %" PRIu64 "; step time mean %.1f us max %.1f us",
           n->tick, c->rx, n->tx, c->crc_errors, c->alive_errors, c->stale, c->lost,
           c->malformed, ts.rx_dropped, n->tick ? n->exec_sum_us / (double)n->tick : 0.0,
           n->exec_max_us);
    if (!n->o.lockstep) {
        printf("; deadline misses %" PRId64 ", max jitter %.1f us", n->deadline_misses,
               n->jitter_max_us);
    }
    printf("\n");
    if (!n->o.lockstep) {
        hil_lat_print(stdout, "scara-fc", "wake-up latency", &n->wake);
    }
}

/* the session on an open transport: logs, bring-up, run, the summary; the exit status */
static int session(fw_t *n, const ctl_config_t *cfg, ctl_state_t *st)
{
    int rc = open_outputs(n);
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
        rc = bring_up(n) == 0 ? run(n, cfg, st) : 1;
    }
    if (n->ilc_save_errors > 0) {
        fprintf(stderr, "scara-fc: the ILC table %s could not be saved %" PRId64 " time(s) (see "
                        "above): learning is not persisted\n", n->o.ilc_table, n->ilc_save_errors);
        rc = rc == 0 ? 1 : rc;
    }
    print_summary(n);
    if (n->pil != NULL && pil_close(n->pil, stdout, n->o.pil_stats, cfg->tick_us) != 0) {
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

int fw_node_main(int argc, char **argv, const char *const *foreign)
{
    static fw_t node; /* large; one per process (the SIL runs one firmware) */
    fw_t *n = &node;
    memset(n, 0, sizeof *n);
    const int pa = fw_parse_args(argc, argv, foreign, &n->o);
    if (pa != 0) {
        return pa == 1 ? 0 : 2;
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
    static ctl_config_t cfg;
    const char *mode_from = NULL;
    if (configure(n, &p, &cfg, &mode_from) != 0) {
        return 2;
    }
    const char *mode_name = fw_mode_name(n->node.cfg.mode);
    if (n->o.check_params) {
        printf("%s: ok (mode %s, tick_us %" PRIu32 ")\n", n->o.params, mode_name, cfg.tick_us);
        return 0;
    }
    if (setup_scheduling(n) != 0) {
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
           hil_transport_name(n->bus), n->o.timing, mode_name, mode_from, n->o.reps);
    fflush(stdout);
    return session(n, &cfg, &st);
}
