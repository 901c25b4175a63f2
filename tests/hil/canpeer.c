/*
 * canpeer — send, receive or probe protocol frames on any scara-fc transport.
 *
 *   canpeer probe SPEC
 *   canpeer send SPEC --count N [--period-us P]
 *   canpeer recv SPEC --count N [--timeout-ms T] [--candump FILE]
 *   canpeer selftest loopback --count N      (sender and receiver threads in one process)
 *   canpeer pong SPEC [--count N]            answer each SYNC with 3 sensor-sized frames
 *   canpeer ping SPEC --count N              N lockstep ticks against a pong: SYNC, wait for
 *                                            the 3 answers, send a command; prints the time
 *                                            per tick (the bus's share of a lockstep tick)
 *
 * send: N FT_Data frames made with the generated codec (E2E-protected), SampleIndex = n mod
 * 2^16, Fx = n mod 2^15, paced every P µs (absolute clock_nanosleep).
 * recv: prints "ready" once subscribed, then receives until N frames arrived or the timeout;
 * checks every frame with the codec's decode (CRC, alive counter) and the sequence; prints
 * one summary line; exit 0 only if all N arrived in order with no error.
 * Used by tests/hil/test_transport.py.  Exit status: 0 ok, 1 failure, 2 usage error.
 */
#define _GNU_SOURCE
#include <errno.h>
#include <inttypes.h>
#include <pthread.h>
#include <signal.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "canmsg.h"
#include "transport.h"

static volatile sig_atomic_t stop_flag = 0;
static void on_signal(int sig)
{
    (void)sig;
    stop_flag = 1;
}

static void usage(FILE *f)
{
    fprintf(f,
            "usage: canpeer probe SPEC\n"
            "       canpeer send SPEC --count N [--period-us P]\n"
            "       canpeer recv SPEC --count N [--timeout-ms T] [--candump FILE]\n"
            "       canpeer selftest loopback --count N\n"
            "       canpeer pong SPEC [--count N]    /    canpeer ping SPEC --count N\n"
            "SPEC is one of:\n%s",
            hil_transport_usage());
}

static int64_t now_us(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (int64_t)ts.tv_sec * 1000000 + ts.tv_nsec / 1000;
}

static int make_frame(uint32_t n, hil_can_frame_t *f)
{
    canmsg_ft_data_t m = {.alive = (uint8_t)(n & 15u), .valid = 1, .saturated = 0, .fault = 0,
                          .fx = (int16_t)(n & 0x7FFFu), .fy = (int16_t)(-(int32_t)(n & 0x3FFFu)),
                          .sample_index = (uint16_t)(n & 0xFFFFu)};
    memset(f, 0, sizeof *f);
    f->id = CANMSG_FT_DATA_ID;
    f->len = CANMSG_FT_DATA_LEN;
    f->flags = HIL_CAN_FD | HIL_CAN_BRS;
    return canmsg_ft_data_encode(f->data, sizeof f->data, &m) == CANMSG_OK ? 0 : -1;
}

static int do_send(hil_transport_t *t, long count, long period_us)
{
    struct timespec next;
    clock_gettime(CLOCK_MONOTONIC, &next);
    for (long n = 0; n < count && !stop_flag; n++) {
        hil_can_frame_t f;
        if (make_frame((uint32_t)n, &f) != 0 || hil_transport_send(t, &f) != 0) {
            fprintf(stderr, "canpeer: send: %s\n", hil_transport_error(t));
            return 1;
        }
        if (period_us > 0) {
            next.tv_nsec += period_us * 1000;
            while (next.tv_nsec >= 1000000000L) {
                next.tv_nsec -= 1000000000L;
                next.tv_sec++;
            }
            clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &next, NULL);
        }
    }
    printf("sent %ld frames on %s\n", count, hil_transport_name(t));
    return 0;
}

static int do_recv(hil_transport_t *t, long count, long timeout_ms, const char *candump)
{
    FILE *log = NULL;
    if (candump != NULL) {
        log = fopen(candump, "w");
        if (log == NULL) {
            fprintf(stderr, "canpeer: %s: %s\n", candump, strerror(errno));
            return 1;
        }
    }
    printf("ready %s\n", hil_transport_name(t));
    fflush(stdout);
    can_e2e_state_t e2e;
    can_e2e_init(&e2e);
    long got = 0, out_of_order = 0, decode_errors = 0, other_ids = 0;
    uint32_t expect = 0;
    const int64_t t0 = now_us(), deadline = t0 + (int64_t)timeout_ms * 1000;
    int64_t first = -1, last = 0;
    while (got < count && !stop_flag) {
        const int64_t left = deadline - now_us();
        if (left <= 0) {
            break;
        }
        hil_can_frame_t f;
        const int rc = hil_transport_recv(t, &f, left < 100000 ? left : 100000);
        if (rc < 0) {
            fprintf(stderr, "canpeer: recv: %s\n", hil_transport_error(t));
            return 1;
        }
        if (rc == 0) {
            continue;
        }
        if (log != NULL) {
            char line[256];
            hil_candump_format(line, sizeof line, hil_transport_iface(t), &f);
            fprintf(log, "%s\n", line);
        }
        if (f.id != CANMSG_FT_DATA_ID) {
            other_ids++;
            continue;
        }
        if (first < 0) {
            first = now_us();
        }
        last = now_us();
        canmsg_ft_data_t m;
        can_e2e_status_t es;
        if (canmsg_ft_data_decode(&m, f.data, f.len, &e2e, &es) != CANMSG_OK) {
            decode_errors++;
        } else if (m.sample_index != (uint16_t)(expect & 0xFFFFu)) {
            out_of_order++;
        }
        expect = (uint32_t)m.sample_index + 1u;
        got++;
    }
    if (log != NULL) {
        fclose(log);
    }
    const hil_transport_stats_t st = hil_transport_stats(t);
    const double span_ms = first >= 0 ? (double)(last - first) / 1000.0 : 0.0;
    printf("received %ld of %ld frames on %s in %.1f ms: out-of-order %ld, e2e/decode errors "
           "%ld (crc %" PRIu32 ", repeated %" PRIu32 ", lost %" PRIu32 "), transport dropped %"
           PRIu64 ", malformed %" PRIu64 ", other ids %ld\n",
           got, count, hil_transport_name(t), span_ms, out_of_order, decode_errors,
           e2e.crc_errors, e2e.repeated, e2e.lost, st.rx_dropped, st.rx_malformed, other_ids);
    return (got == count && out_of_order == 0 && decode_errors == 0 && st.rx_dropped == 0) ? 0 : 1;
}

static int do_pong(hil_transport_t *t, long count)
{
    printf("ready %s\n", hil_transport_name(t));
    fflush(stdout);
    long n = 0;
    while (!stop_flag && (count == 0 || n < count)) {
        hil_can_frame_t f;
        const int rc = hil_transport_recv(t, &f, 100000);
        if (rc < 0) {
            fprintf(stderr, "canpeer: recv: %s\n", hil_transport_error(t));
            return 1;
        }
        if (rc == 0 || f.id != CANMSG_SYNC_ID) {
            continue;
        }
        for (uint32_t k = 0; k < 3; k++) {
            hil_can_frame_t a;
            if (make_frame((uint32_t)n, &a) != 0) {
                return 1;
            }
            a.id = CANMSG_DRIVE1_FEEDBACK_ID + k;
            if (hil_transport_send(t, &a) != 0) {
                fprintf(stderr, "canpeer: send: %s\n", hil_transport_error(t));
                return 1;
            }
        }
        n++;
    }
    return 0;
}

static int do_ping(hil_transport_t *t, long count)
{
    hil_can_frame_t sync, cmd;
    memset(&sync, 0, sizeof sync);
    sync.id = CANMSG_SYNC_ID;
    sync.len = CANMSG_SYNC_LEN;
    sync.flags = HIL_CAN_FD | HIL_CAN_BRS;
    cmd = sync;
    cmd.id = CANMSG_DRIVE_COMMAND_ID;
    cmd.len = CANMSG_DRIVE_COMMAND_LEN;
    const int64_t t0 = now_us();
    for (long n = 0; n < count && !stop_flag; n++) {
        if (hil_transport_send(t, &sync) != 0) {
            fprintf(stderr, "canpeer: send: %s\n", hil_transport_error(t));
            return 1;
        }
        int got = 0;
        while (got < 3) {
            hil_can_frame_t f;
            const int rc = hil_transport_recv(t, &f, 2000000);
            if (rc <= 0) {
                fprintf(stderr, "canpeer: tick %ld: no answer from a pong within 2 s\n", n);
                return 1;
            }
            got += f.id >= CANMSG_DRIVE1_FEEDBACK_ID && f.id <= CANMSG_FT_DATA_ID;
        }
        if (hil_transport_send(t, &cmd) != 0) {
            return 1;
        }
    }
    const double us = (double)(now_us() - t0) / (double)count;
    printf("lockstep ticks on %s: %ld, %.1f us per tick (SYNC -> 3 answers -> command)\n",
           hil_transport_name(t), count, us);
    return 0;
}

typedef struct {
    hil_transport_t *t;
    long count;
    int rc;
} sender_arg_t;

static void *sender_thread(void *p)
{
    sender_arg_t *a = p;
    a->rc = do_send(a->t, a->count, 0);
    return NULL;
}

static int parse_long(const char *s, const char *what, long *out)
{
    char *end = NULL;
    errno = 0;
    const long v = strtol(s, &end, 0);
    if (errno != 0 || end == s || *end != '\0' || v < 0) {
        fprintf(stderr, "canpeer: %s '%s': expected a non-negative integer\n", what, s);
        return -1;
    }
    *out = v;
    return 0;
}

int main(int argc, char **argv)
{
    if (argc >= 2 && (strcmp(argv[1], "--help") == 0 || strcmp(argv[1], "-h") == 0)) {
        usage(stdout);
        return 0;
    }
    if (argc < 3) {
        usage(stderr);
        return 2;
    }
    const char *cmd = argv[1], *spec = argv[2], *candump = NULL;
    long count = 1000, period_us = 0, timeout_ms = 10000;
    for (int i = 3; i < argc; i++) {
        if (i + 1 >= argc) {
            fprintf(stderr, "canpeer: option %s needs a value\n", argv[i]);
            return 2;
        }
        long *dst = NULL;
        if (strcmp(argv[i], "--count") == 0) {
            dst = &count;
        } else if (strcmp(argv[i], "--period-us") == 0) {
            dst = &period_us;
        } else if (strcmp(argv[i], "--timeout-ms") == 0) {
            dst = &timeout_ms;
        } else if (strcmp(argv[i], "--candump") == 0) {
            candump = argv[++i];
            continue;
        } else {
            fprintf(stderr, "canpeer: unknown option '%s'\n", argv[i]);
            usage(stderr);
            return 2;
        }
        if (parse_long(argv[i + 1], argv[i], dst) != 0) {
            return 2;
        }
        i++;
    }
    if (strcmp(cmd, "probe") && strcmp(cmd, "send") && strcmp(cmd, "recv") &&
        strcmp(cmd, "selftest") && strcmp(cmd, "ping") && strcmp(cmd, "pong")) {
        fprintf(stderr, "canpeer: unknown command '%s' (expected probe, send, recv, selftest, "
                        "ping, pong)\n",
                cmd);
        return 2;
    }
    signal(SIGINT, on_signal);
    signal(SIGTERM, on_signal);
    char err[1024];
    hil_transport_t *t = hil_transport_open(spec, err, sizeof err);
    if (t == NULL) {
        fprintf(stderr, "canpeer: %s\n", err);
        return 1;
    }
    fprintf(stderr, "canpeer: transport %s\n", hil_transport_name(t));
    int rc = 0;
    if (strcmp(cmd, "probe") == 0) {
        printf("transport %s ok\n", hil_transport_name(t));
    } else if (strcmp(cmd, "send") == 0) {
        rc = do_send(t, count, period_us);
    } else if (strcmp(cmd, "recv") == 0) {
        rc = do_recv(t, count, timeout_ms, candump);
    } else if (strcmp(cmd, "pong") == 0) {
        rc = do_pong(t, count);
    } else if (strcmp(cmd, "ping") == 0) {
        rc = do_ping(t, count);
    } else {
        hil_transport_t *tx = hil_transport_open(spec, err, sizeof err);
        if (tx == NULL) {
            fprintf(stderr, "canpeer: %s\n", err);
            hil_transport_close(t);
            return 1;
        }
        sender_arg_t a = {tx, count, 0};
        pthread_t th;
        pthread_create(&th, NULL, sender_thread, &a);
        rc = do_recv(t, count, timeout_ms, candump);
        pthread_join(th, NULL);
        rc |= a.rc;
        hil_transport_close(tx);
    }
    hil_transport_close(t);
    return rc;
}
