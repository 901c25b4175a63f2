/* rtsched.c — see rtsched.h. */
#define _GNU_SOURCE
#include <errno.h>
#include <inttypes.h>
#include <sched.h>
#include <string.h>
#include <sys/mman.h>
#include <sys/resource.h>
#include <unistd.h>

#include "affinity.h"
#include "logwriter.h"
#include "rtsched.h"

static void add_why(hil_rt_grant_t *g, const char *what, const char *reason)
{
    const size_t len = strlen(g->why);
    (void)snprintf(g->why + len, sizeof g->why - len, "%s%s (%s)", len ? ", " : "", what, reason);
}

int hil_rt_setup(int priority, int want_lock, int cpu, hil_rt_grant_t *g)
{
    memset(g, 0, sizeof *g);
    g->want_priority = priority;
    g->want_lock = want_lock;
    g->want_cpu = cpu;
    g->cpu = -1;
    /* the logs this process opens from now on are written by a thread of their own, so that a
     * slow disk never stalls the tick (logwriter.h) */
    hil_logwriter_enable(HIL_RT_LOG_RING);
    struct rlimit ml;
    const int limited = geteuid() != 0 && getrlimit(RLIMIT_MEMLOCK, &ml) == 0 && ml.rlim_cur != RLIM_INFINITY;
    if (want_lock && limited) {
        /* without root (CAP_IPC_LOCK) MCL_FUTURE would hold every later mapping to the limit:
         * a thread stack or the log rings would then fail to allocate */
        char r[128];
        (void)snprintf(r, sizeof r, "not tried: RLIMIT_MEMLOCK is %llu KiB and this process is not root",
                       (unsigned long long)(ml.rlim_cur / 1024));
        add_why(g, "mlockall", r);
    } else if (want_lock) {
        if (mlockall(MCL_CURRENT | MCL_FUTURE) == 0) {
            g->locked = 1;
        } else {
            add_why(g, "mlockall", strerror(errno));
        }
    }
    if (priority > 0) {
        const struct sched_param sp = {.sched_priority = priority};
        if (sched_setscheduler(0, SCHED_FIFO, &sp) == 0) {
            g->priority = priority;
        } else {
            char r[160];
            (void)snprintf(r, sizeof r, "sched_setscheduler: %s; needs root or CAP_SYS_NICE and an "
                                        "RLIMIT_RTPRIO >= %d",
                           strerror(errno), priority);
            add_why(g, "SCHED_FIFO", r);
        }
    }
    if (cpu >= 0) {
        char err[256];
        if (hil_pin_cpu(cpu, err, sizeof err) == 0) {
            g->cpu = cpu;
        } else {
            add_why(g, "CPU pinning", err);
        }
    }
    return g->why[0] ? 1 : 0;
}

void hil_rt_print(FILE *f, const char *prog, const hil_rt_grant_t *g)
{
    fprintf(f,
            "%s: realtime: requested policy=%s priority=%d mlock=%d cpu=%d; granted policy=%s "
            "priority=%d mlock=%d cpu=%d",
            prog, g->want_priority > 0 ? "SCHED_FIFO" : "SCHED_OTHER", g->want_priority,
            g->want_lock, g->want_cpu, g->priority > 0 ? "SCHED_FIFO" : "SCHED_OTHER", g->priority,
            g->locked, g->cpu);
    if (g->why[0]) {
        fprintf(f, "; not granted: %s", g->why);
    }
    fprintf(f, "\n");
    fflush(f);
}

void hil_lat_init(hil_lat_t *h)
{
    memset(h, 0, sizeof *h);
}

void hil_lat_add(hil_lat_t *h, int64_t lat_us, int64_t late_us)
{
    const int64_t v = lat_us < 0 ? 0 : lat_us;
    h->n++;
    if (v > h->max_us) {
        h->max_us = v;
    }
    if (late_us > 0 && v >= late_us) {
        h->late++;
    }
    if (v < HIL_LAT_FINE_US) {
        h->fine[v]++;
        return;
    }
    const int64_t c = (v - HIL_LAT_FINE_US) / 1000;
    if (c < HIL_LAT_COARSE) {
        h->coarse[c]++;
    } else {
        h->over++;
    }
}

int64_t hil_lat_quantile(const hil_lat_t *h, double q)
{
    if (h->n == 0) {
        return -1;
    }
    /* the rank of the quantile: ceil(q·n), at least 1 */
    uint64_t rank = (uint64_t)(q * (double)h->n);
    if ((double)rank < q * (double)h->n) {
        rank++;
    }
    rank = rank < 1 ? 1 : rank > h->n ? h->n : rank;
    uint64_t seen = 0;
    for (int64_t i = 0; i < HIL_LAT_FINE_US; i++) {
        seen += h->fine[i];
        if (seen >= rank) {
            return i;
        }
    }
    for (int64_t i = 0; i < HIL_LAT_COARSE; i++) {
        seen += h->coarse[i];
        if (seen >= rank) {
            const int64_t top = HIL_LAT_FINE_US + (i + 1) * 1000 - 1;
            return top < h->max_us ? top : h->max_us;
        }
    }
    return h->max_us;
}

void hil_lat_print(FILE *f, const char *prog, const char *what, const hil_lat_t *h)
{
    fprintf(f, "%s: %s: n=%" PRIu64 " p50_us=%" PRId64 " p99_us=%" PRId64 " max_us=%" PRId64
               " late=%" PRIu64 "\n",
            prog, what, h->n, hil_lat_quantile(h, 0.5), hil_lat_quantile(h, 0.99),
            h->n ? h->max_us : -1, h->late);
    fflush(f);
}
