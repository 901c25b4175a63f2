/*
 * pil_link.c — processor-in-the-loop, the host's end: see pil_link.h and docs/pil.md.
 */
#define _GNU_SOURCE
#include "pil_link.h"

#include <errno.h>
#include <fcntl.h>
#include <inttypes.h>
#include <poll.h>
#include <signal.h>
#include <stdint.h>
#include <stdlib.h>
#include <string.h>
#include <sys/wait.h>
#include <time.h>
#include <unistd.h>

#include "../pil/pil_codec.h"
#include "../pil/pil_proto.h"
#include "ilc_persist.h"

_Static_assert(PIL_LINK_MAX_RX == PIL_NODE_MAX_RX, "pil_link.h and pil_proto.h: the frames of a tick");

#define REPLY_TIMEOUT_MS 30000 /* a reply not begun within this is a dead target */
#define HBINS 4096U            /* histogram of SysTick counts per step */
/* rows of the statistics: the phases (ctl_phase_name, facts_gen.h), then tracking with a non-zero
 * ILC correction, the ticks while the end of a repetition is merged, all */
#define ROW_ILC CTL_PHASE_COUNT
#define ROW_MERGE (CTL_PHASE_COUNT + 1U)
#define ROW_ALL (CTL_PHASE_COUNT + 2U)
#define NROWS (CTL_PHASE_COUNT + 3U)
static const char *const k_extra_names[3] = {"track, ILC correcting", "ILC merge", "all"};
static const char *const k_extra_keys[3] = {"track_ilc", "ilc_merge", "all"};
static const char *row_name(unsigned i)
{
    return i < CTL_PHASE_COUNT ? ctl_phase_name(i) : k_extra_names[i - CTL_PHASE_COUNT];
}
static const char *row_key(unsigned i)
{
    return i < CTL_PHASE_COUNT ? ctl_phase_name(i) : k_extra_keys[i - CTL_PHASE_COUNT];
}

typedef struct {
    uint64_t n, sum, worst, worst_tick;
    uint32_t hist[HBINS];
} row_t;

struct pil_link {
    pid_t pid;
    int to_fd, from_fd;
    uint32_t cpu_hz;
    bool committing;
    uint64_t steps, bytes_in, bytes_out; /* step frames' bytes to / from the target */
    int64_t t_open_ns, io_ns;
    row_t rows[NROWS];
    /* the previous structures of each direction (pil_codec.h) */
    uint8_t prev_req[sizeof(pil_node_req_t)];
    uint8_t prev_out[sizeof(ctl_outputs_t) + sizeof(ctl_inputs_t) + sizeof(pil_step_extra_t)];
    uint8_t coded[2 * sizeof(pil_node_req_t)];
    uint8_t buf[PIL_HDR_LEN + PIL_MAX_PAYLOAD + PIL_CRC_LEN];
};

static int64_t now_ns(void)
{
    struct timespec t;
    clock_gettime(CLOCK_MONOTONIC, &t);
    return (int64_t)t.tv_sec * 1000000000 + t.tv_nsec;
}

static int write_all(int fd, const uint8_t *b, size_t n)
{
    while (n > 0) {
        const ssize_t w = write(fd, b, n);
        if (w < 0 && errno == EINTR) {
            continue;
        }
        if (w <= 0) {
            return -1;
        }
        b += w;
        n -= (size_t)w;
    }
    return 0;
}

/* n bytes within timeout_ms of silence: 0, or -1 (timeout), -2 (end of stream or error) */
static int read_all(int fd, uint8_t *b, size_t n, int timeout_ms)
{
    while (n > 0) {
        struct pollfd p = {.fd = fd, .events = POLLIN};
        const int r = poll(&p, 1, timeout_ms);
        if (r < 0 && errno == EINTR) {
            continue;
        }
        if (r == 0) {
            return -1;
        }
        const ssize_t got = read(fd, b, n);
        if (got < 0 && errno == EINTR) {
            continue;
        }
        if (got <= 0) {
            return -2;
        }
        b += got;
        n -= (size_t)got;
    }
    return 0;
}

static int request(pil_link_t *l, uint8_t type, const void *a, size_t na, const void *b, size_t nb,
                   char *err, size_t errlen)
{
    const size_t n = na + nb;
    uint8_t *f = l->buf;
    f[0] = PIL_SYNC0;
    f[1] = PIL_SYNC1;
    f[2] = type;
    f[3] = (uint8_t)(n & 0xFFu);
    f[4] = (uint8_t)(n >> 8);
    if (na) {
        memcpy(f + PIL_HDR_LEN, a, na);
    }
    if (nb) {
        memcpy(f + PIL_HDR_LEN + na, b, nb);
    }
    const uint32_t crc = ilc_crc32(f + 2, 3 + n);
    for (unsigned k = 0; k < 4; k++) {
        f[PIL_HDR_LEN + n + k] = (uint8_t)(crc >> (8 * k));
    }
    if (write_all(l->to_fd, f, PIL_HDR_LEN + n + PIL_CRC_LEN) != 0) {
        snprintf(err, errlen, "PIL: writing request '%c' to the target failed: %s", type,
                 strerror(errno));
        return -1;
    }
    return 0;
}

/* the reply into l->buf; its payload length, or -1 with err filled */
static int reply(pil_link_t *l, uint8_t want, char *err, size_t errlen)
{
    uint8_t *f = l->buf;
    int r = read_all(l->from_fd, f, PIL_HDR_LEN, REPLY_TIMEOUT_MS);
    if (r == 0 && (f[0] != PIL_SYNC0 || f[1] != PIL_SYNC1)) {
        snprintf(err, errlen, "PIL: reply starts with 0x%02X 0x%02X, expected 0x%02X 0x%02X", f[0],
                 f[1], PIL_SYNC0, PIL_SYNC1);
        return -1;
    }
    const size_t n = (size_t)f[3] | ((size_t)f[4] << 8);
    if (r == 0 && n > PIL_MAX_PAYLOAD) {
        snprintf(err, errlen, "PIL: reply payload %zu bytes, expected at most %u", n,
                 PIL_MAX_PAYLOAD);
        return -1;
    }
    if (r == 0) {
        r = read_all(l->from_fd, f + PIL_HDR_LEN, n + PIL_CRC_LEN, REPLY_TIMEOUT_MS);
    }
    if (r != 0) {
        snprintf(err, errlen, "PIL: no reply '%c' from the target within %d ms (%s)", want,
                 REPLY_TIMEOUT_MS, r == -1 ? "timeout" : "the target's output ended");
        return -1;
    }
    uint32_t got = 0;
    for (unsigned k = 0; k < 4; k++) {
        got |= (uint32_t)f[PIL_HDR_LEN + n + k] << (8 * k);
    }
    const uint32_t crc = ilc_crc32(f + 2, 3 + n);
    if (got != crc) {
        snprintf(err, errlen, "PIL: reply '%c': CRC-32 0x%08" PRIX32 ", computed 0x%08" PRIX32,
                 f[2], got, crc);
        return -1;
    }
    if (f[2] == 'e') {
        f[PIL_HDR_LEN + (n ? n - 1 : 0)] = 0;
        snprintf(err, errlen, "PIL: the target refused the request: %s",
                 n ? (const char *)(f + PIL_HDR_LEN) : "(no reason)");
        return -1;
    }
    if (f[2] != want) {
        snprintf(err, errlen, "PIL: reply type '%c', expected '%c'", f[2], want);
        return -1;
    }
    return (int)n;
}

static void kill_target(pil_link_t *l)
{
    if (l->pid > 0) {
        kill(l->pid, SIGTERM);
        (void)waitpid(l->pid, NULL, 0);
        l->pid = -1;
    }
}

pil_link_t *pil_open(const char *cmd, const params_t *p, char *err, size_t errlen)
{
    pil_link_t *l = calloc(1, sizeof *l);
    if (l == NULL) {
        snprintf(err, errlen, "PIL: out of memory");
        return NULL;
    }
    int to[2], from[2];
    if (pipe2(to, O_CLOEXEC) != 0 || pipe2(from, O_CLOEXEC) != 0) {
        snprintf(err, errlen, "PIL: pipe: %s", strerror(errno));
        free(l);
        return NULL;
    }
    signal(SIGPIPE, SIG_IGN); /* a target that died is reported by the write, not a signal */
    l->t_open_ns = now_ns();
    l->pid = fork();
    if (l->pid < 0) {
        snprintf(err, errlen, "PIL: fork: %s", strerror(errno));
        free(l);
        return NULL;
    }
    if (l->pid == 0) {
        dup2(to[0], 0);
        dup2(from[1], 1);
        execl("/bin/sh", "sh", "-c", cmd, (char *)NULL);
        _exit(127);
    }
    close(to[0]);
    close(from[1]);
    l->to_fd = to[1];
    l->from_fd = from[0];
    char e2[512];
    int n;
    if (request(l, 'C', p, sizeof *p, NULL, 0, e2, sizeof e2) != 0 ||
        (n = reply(l, 'c', e2, sizeof e2)) < 0) {
        snprintf(err, errlen, "--pil '%s': %s", cmd, e2);
        kill_target(l);
        free(l);
        return NULL;
    }
    pil_cfg_reply_t r;
    if ((size_t)n < sizeof r) {
        snprintf(err, errlen, "--pil '%s': configuration reply of %d bytes, expected >= %zu", cmd,
                 n, sizeof r);
        kill_target(l);
        free(l);
        return NULL;
    }
    memcpy(&r, l->buf + PIL_HDR_LEN, sizeof r);
    l->buf[PIL_HDR_LEN + (size_t)n - 1] = 0;
    const char *reason = (const char *)(l->buf + PIL_HDR_LEN + sizeof r);
    ctl_state_t *dummy = NULL;
    const size_t learner =
        sizeof dummy->ilc > sizeof dummy->ilc_path ? sizeof dummy->ilc : sizeof dummy->ilc_path;
    if (r.size_params != sizeof(params_t) || r.size_inputs != sizeof(ctl_inputs_t) ||
        r.size_outputs != sizeof(ctl_outputs_t) || r.size_learner != learner) {
        snprintf(err, errlen,
                 "--pil '%s': the target's structures differ from the host's: "
                 "params_t %" PRIu32 "/%zu, ctl_inputs_t %" PRIu32 "/%zu, ctl_outputs_t %" PRIu32
                 "/%zu, learner %" PRIu32 "/%zu bytes (target/host): rebuild both from one tree",
                 cmd, r.size_params, sizeof(params_t), r.size_inputs, sizeof(ctl_inputs_t),
                 r.size_outputs, sizeof(ctl_outputs_t), r.size_learner, learner);
        kill_target(l);
        free(l);
        return NULL;
    }
    if (r.rc != 0) {
        const param_meta_t *m = r.param >= 0 ? params_meta((unsigned)r.param) : NULL;
        snprintf(err, errlen,
                 "--pil: the target refused the parameters: parameter '%s' (stored "
                 "value %" PRId32 "): %s",
                 m ? m->name : "?", r.value, reason);
        kill_target(l);
        free(l);
        return NULL;
    }
    l->cpu_hz = r.cpu_hz ? r.cpu_hz : 25000000u;
    return l;
}

/* the statistics rows of one step */
static void count_step(pil_link_t *l, uint32_t tick, const ctl_outputs_t *out, uint32_t counts,
                       uint8_t merging)
{
    const unsigned ph = out->phase < CTL_PHASE_COUNT ? out->phase : (unsigned)CTL_PHASE_FAULT;
    const unsigned rows[4] = {
        ph, ROW_ALL, (out->phase == CTL_PHASE_TRACK && out->tm.fn_ilc != 0) ? ROW_ILC : NROWS,
        merging ? ROW_MERGE : NROWS};
    for (unsigned k = 0; k < 4; k++) {
        if (rows[k] >= NROWS) {
            continue;
        }
        row_t *r = &l->rows[rows[k]];
        r->n++;
        r->sum += counts;
        r->hist[counts < HBINS ? counts : HBINS - 1]++;
        if (counts > r->worst) {
            r->worst = counts;
            r->worst_tick = tick;
        }
    }
    l->steps++;
}

int pil_node_step(pil_link_t *l, uint32_t tick, uint8_t cmd, const hil_can_frame_t *rx,
                  unsigned n_rx, ctl_inputs_t *in, ctl_outputs_t *out, node_frame_t *tx,
                  uint32_t *n_tx, char *err, size_t errlen)
{
    const uint8_t merging = l->committing;
    static pil_node_req_t req;
    memset(&req, 0, sizeof req);
    if (n_rx > PIL_NODE_MAX_RX) {
        snprintf(err, errlen, "PIL: %u frames received in tick %" PRIu32 ": the link carries at "
                 "most %u a tick (PIL_NODE_MAX_RX)", n_rx, tick, PIL_NODE_MAX_RX);
        return -1;
    }
    req.tick = tick;
    req.cmd = cmd;
    req.n_rx = (uint8_t)n_rx;
    for (unsigned i = 0; i < n_rx; i++) {
        const size_t len = rx[i].len < PIL_FRAME_DATA ? rx[i].len : PIL_FRAME_DATA;
        req.rx[i].id = rx[i].id;
        req.rx[i].len = rx[i].len;
        memcpy(req.rx[i].data, rx[i].data, len);
    }
    const int64_t t0 = now_ns();
    int n;
    const size_t nc = pil_pack((const uint8_t *)&req, l->prev_req, sizeof l->prev_req, l->coded);
    if (request(l, 'N', l->coded, nc, NULL, 0, err, errlen) != 0 ||
        (n = reply(l, 'n', err, errlen)) < 0) {
        return -1;
    }
    l->io_ns += now_ns() - t0;
    l->bytes_in += nc + PIL_HDR_LEN + PIL_CRC_LEN;
    l->bytes_out += (uint64_t)n + PIL_HDR_LEN + PIL_CRC_LEN;
    pil_step_extra_t x;
    static uint8_t whole[sizeof l->prev_out];
    if (pil_unpack(l->buf + PIL_HDR_LEN, (size_t)n, l->prev_out, sizeof l->prev_out, whole) != 0) {
        snprintf(err, errlen,
                 "PIL: step reply of %d bytes does not decode to ctl_outputs_t + ctl_inputs_t + "
                 "pil_step_extra_t (%zu bytes)",
                 n, sizeof whole);
        return -1;
    }
    memcpy(out, whole, sizeof *out);
    memcpy(in, whole + sizeof *out, sizeof *in);
    memcpy(&x, whole + sizeof *out + sizeof *in, sizeof x);
    if (x.n_tx > PIL_NODE_MAX_TX) {
        snprintf(err, errlen, "PIL: the target's node sent %u frames (at most %u)",
                 (unsigned)x.n_tx, PIL_NODE_MAX_TX);
        return -1;
    }
    *n_tx = x.n_tx;
    for (unsigned i = 0; i < x.n_tx; i++) {
        tx[i].id = x.tx[i].id;
        tx[i].len = x.tx[i].len <= CANMSG_MAX_LEN ? x.tx[i].len : (uint8_t)CANMSG_MAX_LEN;
        memcpy(tx[i].data, x.tx[i].data, tx[i].len);
    }
    l->committing = x.committing != 0;
    count_step(l, tick, out, x.counts, merging);
    return 0;
}

bool pil_committing(const pil_link_t *l)
{
    return l != NULL && l->committing;
}

int pil_learner_put(pil_link_t *l, const void *buf, size_t len, char *err, size_t errlen)
{
    const uint8_t *b = buf;
    for (size_t off = 0; off < len; off += PIL_CHUNK) {
        const size_t k = len - off < PIL_CHUNK ? len - off : PIL_CHUNK;
        const uint32_t o = (uint32_t)off;
        if (request(l, 'W', &o, sizeof o, b + off, k, err, errlen) != 0 ||
            reply(l, 'w', err, errlen) < 0) {
            return -1;
        }
    }
    return 0;
}

int pil_learner_get(pil_link_t *l, void *buf, size_t len, char *err, size_t errlen)
{
    uint8_t *b = buf;
    for (size_t off = 0; off < len; off += PIL_CHUNK) {
        const size_t k = len - off < PIL_CHUNK ? len - off : PIL_CHUNK;
        uint8_t q[6] = {(uint8_t)off,         (uint8_t)(off >> 8), (uint8_t)(off >> 16),
                        (uint8_t)(off >> 24), (uint8_t)k,          (uint8_t)(k >> 8)};
        int n;
        if (request(l, 'R', q, sizeof q, NULL, 0, err, errlen) != 0 ||
            (n = reply(l, 'r', err, errlen)) < 0) {
            return -1;
        }
        if ((size_t)n != k) {
            snprintf(err, errlen, "PIL: learner read of %zu bytes at %zu returned %d", k, off, n);
            return -1;
        }
        memcpy(b + off, l->buf + PIL_HDR_LEN, k);
    }
    return 0;
}

static uint64_t pct(const row_t *r, uint64_t q)
{
    const uint64_t want = (r->n * q + 99) / 100;
    uint64_t c = 0;
    for (unsigned b = 0; b < HBINS; b++) {
        c += r->hist[b];
        if (c >= want) {
            return b;
        }
    }
    return HBINS - 1;
}

int pil_close(pil_link_t *l, FILE *f, const char *json_path, uint32_t tick_us)
{
    if (l == NULL) {
        return -1;
    }
    char err[256];
    int status = -1;
    if (l->pid > 0 && request(l, 'Q', NULL, 0, NULL, 0, err, sizeof err) == 0) {
        close(l->to_fd);
        for (int i = 0; i < 500; i++) { /* 5 s */
            int ws;
            const pid_t w = waitpid(l->pid, &ws, WNOHANG);
            if (w == l->pid) {
                status = WIFEXITED(ws) ? WEXITSTATUS(ws) : -1;
                l->pid = -1;
                break;
            }
            usleep(10000);
        }
    } else {
        close(l->to_fd);
    }
    kill_target(l);
    close(l->from_fd);
    const double wall = (double)(now_ns() - l->t_open_ns) * 1e-9;
    const double sim = (double)l->steps * tick_us * 1e-6;
    /* one SysTick count = 1e9 / cpu_hz instructions under -icount shift=0 (1 instruction = 1 ns) */
    const uint64_t ipc = 1000000000ull / l->cpu_hz;
    if (f != NULL) {
        fprintf(f,
                "scara-fc: PIL: %" PRIu64 " steps on the target, %.1f s simulated in %.1f s wall "
                "(%.3fx real time; round trips %.1f s, mean %.0f us, %.1f bytes to and %.1f from "
                "the target per step); target exit %d\n",
                l->steps, sim, wall, wall > 0 ? sim / wall : 0.0, (double)l->io_ns * 1e-9,
                l->steps ? (double)l->io_ns * 1e-3 / (double)l->steps : 0.0,
                l->steps ? (double)l->bytes_in / (double)l->steps : 0.0,
                l->steps ? (double)l->bytes_out / (double)l->steps : 0.0, status);
        fprintf(f,
                "scara-fc: PIL: Cortex-M4 instructions per ctl_step (SysTick, %" PRIu64
                " per count):\n",
                ipc);
        for (unsigned i = 0; i < NROWS; i++) {
            const row_t *r = &l->rows[i];
            if (r->n == 0) {
                continue;
            }
            fprintf(f,
                    "scara-fc: PIL:   %-22s steps %7" PRIu64 "  worst %6" PRIu64 " (tick %" PRIu64
                    ")  p99 %6" PRIu64 "  median %6" PRIu64 "  mean %6.0f\n",
                    row_name(i), r->n, r->worst * ipc, r->worst_tick, pct(r, 99) * ipc,
                    pct(r, 50) * ipc, (double)r->sum * (double)ipc / (double)r->n);
        }
        fflush(f);
    }
    int rc = status;
    if (json_path != NULL) {
        FILE *j = fopen(json_path, "w");
        if (j == NULL) {
            rc = -1;
        } else {
            fprintf(j,
                    "{\n  \"steps\": %" PRIu64 ",\n  \"simulated_s\": %.3f,\n  \"wall_s\": %.3f,\n"
                    "  \"real_time_factor\": %.4f,\n  \"round_trip_mean_us\": %.1f,\n  "
                    "\"bytes_to_target_per_step\": %.1f,\n"
                    "  \"bytes_from_target_per_step\": %.1f,\n"
                    "  \"instructions_per_count\": %" PRIu64 ",\n  \"target_exit\": %d,\n"
                    "  \"instructions\": {",
                    l->steps, sim, wall, wall > 0 ? sim / wall : 0.0,
                    l->steps ? (double)l->io_ns * 1e-3 / (double)l->steps : 0.0,
                    l->steps ? (double)l->bytes_in / (double)l->steps : 0.0,
                    l->steps ? (double)l->bytes_out / (double)l->steps : 0.0, ipc, status);
            int first = 1;
            for (unsigned i = 0; i < NROWS; i++) {
                const row_t *r = &l->rows[i];
                if (r->n == 0) {
                    continue;
                }
                fprintf(j,
                        "%s\n    \"%s\": {\"steps\": %" PRIu64 ", \"worst\": %" PRIu64
                        ", \"worst_tick\": %" PRIu64 ", \"p99\": %" PRIu64 ", \"median\": %" PRIu64
                        ", \"mean\": %.1f}",
                        first ? "" : ",", row_key(i), r->n, r->worst * ipc, r->worst_tick,
                        pct(r, 99) * ipc, pct(r, 50) * ipc,
                        (double)r->sum * (double)ipc / (double)r->n);
                first = 0;
            }
            fprintf(j, "\n  }\n}\n");
            if (fclose(j) != 0) {
                rc = -1;
            }
        }
    }
    free(l);
    return rc;
}
