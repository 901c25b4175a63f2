/* affinity.c — see affinity.h. */
#define _GNU_SOURCE
#include <errno.h>
#include <sched.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "affinity.h"

#define HIL_MAX_CPU 1023

int hil_parse_cpu(const char *text, int *cpu, char *err, size_t errlen)
{
    char *end = NULL;
    errno = 0;
    const long v = strtol(text, &end, 10);
    if (errno != 0 || end == text || *end != '\0' || v < 0 || v > HIL_MAX_CPU) {
        snprintf(err, errlen, "--cpu '%s': expected a CPU number 0..%d", text, HIL_MAX_CPU);
        return -1;
    }
    *cpu = (int)v;
    return 0;
}

/* "0-1,3" style list of the CPUs in s */
static void cpu_list(const cpu_set_t *s, char *out, size_t len)
{
    size_t pos = 0;
    out[0] = '\0';
    for (size_t c = 0; c < CPU_SETSIZE && pos + 16 < len; c++) {
        if (!CPU_ISSET(c, s)) {
            continue;
        }
        size_t e = c;
        while (e + 1 < CPU_SETSIZE && CPU_ISSET(e + 1, s)) {
            e++;
        }
        pos += (size_t)snprintf(out + pos, len - pos, pos ? ",%zu" : "%zu", c);
        if (e > c) {
            pos += (size_t)snprintf(out + pos, len - pos, "-%zu", e);
        }
        c = e;
    }
}

int hil_pin_cpu(int cpu, char *err, size_t errlen)
{
    cpu_set_t allowed;
    char list[256] = "?";
    const int have = sched_getaffinity(0, sizeof allowed, &allowed) == 0;
    if (have) {
        cpu_list(&allowed, list, sizeof list);
    }
    cpu_set_t one;
    CPU_ZERO(&one);
    if (cpu < 0 || cpu >= CPU_SETSIZE || (have && !CPU_ISSET((size_t)cpu, &allowed))) {
        snprintf(err, errlen, "--cpu %d: no such CPU (this process may use CPUs %s)", cpu, list);
        return -1;
    }
    CPU_SET((size_t)cpu, &one);
    if (sched_setaffinity(0, sizeof one, &one) != 0) {
        snprintf(err, errlen, "--cpu %d: %s (this process may use CPUs %s)", cpu, strerror(errno),
                 list);
        return -1;
    }
    return 0;
}
