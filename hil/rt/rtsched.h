/* rtsched.h — real-time set-up and wake-up latency statistics for the processes of a real-time
 * session (scara-fc, scara-plant, scara-sil): SCHED_FIFO, locked memory and the CPU, each
 * requested and each granted or not with the system's reason, printed on one line the runner
 * reads (hil/runner/realtime.py); and a fixed histogram of per-tick wake-up latencies (no heap)
 * for p50/p99/max.  docs/realtime.md.  Not part of the firmware core. */
#ifndef SCARA_HIL_RTSCHED_H
#define SCARA_HIL_RTSCHED_H

#include <stdint.h>
#include <stdio.h>

#ifdef __cplusplus
extern "C" {
#endif

typedef struct {
    int want_priority; /* SCHED_FIFO priority requested (1..99), 0: none */
    int want_lock;     /* mlockall(MCL_CURRENT | MCL_FUTURE) requested */
    int want_cpu;      /* CPU requested (--cpu), -1: none */
    int priority;      /* SCHED_FIFO priority granted, 0: not (SCHED_OTHER) */
    int locked;        /* memory locked */
    int cpu;           /* pinned to this CPU, -1: not pinned */
    char why[320];     /* what was not granted and why ("" when all was) */
} hil_rt_grant_t;

/* the ring of each log a real-time process writes (logwriter.h): 8 MiB, ~6 s of telemetry */
#define HIL_RT_LOG_RING ((size_t)8 << 20)

/* hil_rt_setup: for the calling thread (and the threads it starts afterwards): lock memory if
 * want_lock, SCHED_FIFO at priority if > 0, pin to cpu if >= 0 (hil_pin_cpu).  Best effort:
 * what the system refuses is recorded in g->why and the rest still applies.  The logs opened
 * afterwards are written by a thread of their own (hil_logwriter_enable).  Returns 0 when
 * everything requested was granted, else 1. */
int hil_rt_setup(int priority, int want_lock, int cpu, hil_rt_grant_t *g);

/* hil_rt_print: "<prog>: realtime: requested <...>; granted <...>[; not granted: <why>]" on f,
 * with key=value fields (policy, priority, mlock, cpu) hil/runner/realtime.py parses. */
void hil_rt_print(FILE *f, const char *prog, const hil_rt_grant_t *g);

/* Wake-up latency histogram: 1 µs bins below HIL_LAT_FINE_US, then 1 ms bins up to
 * HIL_LAT_FINE_US + HIL_LAT_COARSE ms; above that, only the maximum (and the count). */
#define HIL_LAT_FINE_US 10000
#define HIL_LAT_COARSE 1000
typedef struct {
    uint32_t fine[HIL_LAT_FINE_US];
    uint32_t coarse[HIL_LAT_COARSE];
    uint64_t n, over; /* samples; samples above the coarse range */
    int64_t max_us;
    uint64_t late;    /* samples ≥ one period late (hil_lat_add's late_us) */
} hil_lat_t;

void hil_lat_init(hil_lat_t *h);
/* one latency sample [µs] (negative values count as 0); late_us > 0: also count it as late
 * when lat_us >= late_us */
void hil_lat_add(hil_lat_t *h, int64_t lat_us, int64_t late_us);
/* the q-quantile (0 < q <= 1) in µs: the smallest bin value with at least q·n samples at or
 * below it (a coarse bin gives its upper edge); -1 without samples */
int64_t hil_lat_quantile(const hil_lat_t *h, double q);
/* "<prog>: <what>: n=N p50_us=A p99_us=B max_us=C late=L" on f */
void hil_lat_print(FILE *f, const char *prog, const char *what, const hil_lat_t *h);

#ifdef __cplusplus
}
#endif

#endif
