/* cyclic.c — rt-cyclic: the machine's own wake-up latency, without the session (a cyclictest
 * in miniature, for `make bench-rt-soak`, docs/realtime.md): a thread set up as the session's
 * processes are (hil_rt_setup: memory locked, SCHED_FIFO, one CPU) sleeps to absolute 1 ms
 * instants (clock_nanosleep TIMER_ABSTIME, CLOCK_MONOTONIC) and measures how late it wakes.
 *
 * usage: rt-cyclic SECONDS PRIORITY CPU      (PRIORITY 0: SCHED_OTHER; CPU -1: not pinned)
 * Prints the grant line and "rt-cyclic: wake-up latency: n=.. p50_us=.. p99_us=.. max_us=..
 * late=.." (late: a whole period or more).  Exit 0, or 2 for a bad command line. */
#define _GNU_SOURCE
#include <stdio.h>
#include <stdlib.h>
#include <time.h>

#include "rtsched.h"

static hil_lat_t g_lat; /* large: not on the stack */

int main(int argc, char **argv)
{
    char *e1 = NULL, *e2 = NULL, *e3 = NULL;
    const long secs = argc == 4 ? strtol(argv[1], &e1, 10) : -1;
    const long prio = argc == 4 ? strtol(argv[2], &e2, 10) : -1;
    const long cpu = argc == 4 ? strtol(argv[3], &e3, 10) : -2;
    if (argc != 4 || *e1 || *e2 || *e3 || secs < 1 || secs > 3600 || prio < 0 || prio > 99 ||
        cpu < -1 || cpu > 1023) {
        fprintf(stderr, "usage: rt-cyclic SECONDS(1..3600) PRIORITY(0..99) CPU(-1..1023)\n");
        return 2;
    }
    hil_rt_grant_t g;
    (void)hil_rt_setup((int)prio, 1, (int)cpu, &g);
    hil_rt_print(stdout, "rt-cyclic", &g);
    hil_lat_init(&g_lat);
    struct timespec t;
    clock_gettime(CLOCK_MONOTONIC, &t);
    for (long i = 0; i < secs * 1000; i++) {
        t.tv_nsec += 1000000;
        if (t.tv_nsec >= 1000000000) {
            t.tv_nsec -= 1000000000;
            t.tv_sec++;
        }
        clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &t, NULL);
        struct timespec u;
        clock_gettime(CLOCK_MONOTONIC, &u);
        hil_lat_add(&g_lat, (int64_t)(u.tv_sec - t.tv_sec) * 1000000 + (u.tv_nsec - t.tv_nsec) / 1000,
                    1000);
    }
    hil_lat_print(stdout, "rt-cyclic", "wake-up latency", &g_lat);
    return 0;
}
