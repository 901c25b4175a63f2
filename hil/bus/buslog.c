/* buslog.c — see buslog.h. */
#define _GNU_SOURCE
#include <errno.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include <lcm/eventlog.h>

#include "buslog.h"
#include "logwriter.h"

/* Logs are written per frame / per tick and flushed by the caller every few hundred ticks
 * (docs/scenarios.md): a large stdio buffer makes that one write(2) per flush instead of one
 * per 4 KiB. */
#define LOG_BUF_SIZE (1u << 20)

/* real time (hil_logwriter_enable): the file written by a thread of its own (logwriter.h); if
 * that cannot be set up, directly */
static FILE *async_file(FILE *f)
{
    FILE *w = hil_logwriter_ring() > 0 ? hil_logwriter_wrap(f, hil_logwriter_ring()) : NULL;
    return w != NULL ? w : f;
}

struct hil_candump {
    FILE *f;
    char iface[32];
};

struct hil_lcmlog {
    lcm_eventlog_t *log;
    int64_t n;
};

hil_candump_t *hil_candump_open(const char *path, const char *iface, char *err, size_t errlen)
{
    hil_candump_t *c = calloc(1, sizeof *c);
    if (c == NULL) {
        snprintf(err, errlen, "%s: out of memory", path);
        return NULL;
    }
    c->f = fopen(path, "w");
    if (c->f == NULL) {
        snprintf(err, errlen, "%s: cannot open for writing: %s", path, strerror(errno));
        free(c);
        return NULL;
    }
    c->f = async_file(c->f);
    (void)setvbuf(c->f, NULL, _IOFBF, LOG_BUF_SIZE);
    snprintf(c->iface, sizeof c->iface, "%s", iface);
    return c;
}

int hil_candump_write(hil_candump_t *c, const hil_can_frame_t *f, int64_t t_us)
{
    hil_can_frame_t g = *f;
    g.t_us = t_us;
    char line[256];
    hil_candump_format(line, sizeof line - 1, c->iface, &g);
    size_t n = strlen(line);
    line[n++] = '\n';
    return fwrite(line, 1, n, c->f) == n ? 0 : -1;
}

void hil_candump_flush(hil_candump_t *c)
{
    if (c != NULL) {
        fflush(c->f);
    }
}

void hil_candump_close(hil_candump_t *c)
{
    if (c != NULL) {
        fclose(c->f);
        free(c);
    }
}

hil_lcmlog_t *hil_lcmlog_open(const char *path, char *err, size_t errlen)
{
    hil_lcmlog_t *l = calloc(1, sizeof *l);
    if (l == NULL) {
        snprintf(err, errlen, "%s: out of memory", path);
        return NULL;
    }
    errno = 0;
    l->log = lcm_eventlog_create(path, "w");
    if (l->log == NULL) {
        snprintf(err, errlen, "%s: cannot open the LCM log for writing%s%s", path,
                 errno ? ": " : "", errno ? strerror(errno) : "");
        free(l);
        return NULL;
    }
    l->log->f = async_file(l->log->f);
    (void)setvbuf(l->log->f, NULL, _IOFBF, LOG_BUF_SIZE); /* nothing written yet */
    return l;
}

int hil_lcmlog_write(hil_lcmlog_t *l, const char *channel, const void *data, int32_t len,
                     int64_t t_us)
{
    lcm_eventlog_event_t ev = {
        .eventnum = l->n++,
        .timestamp = t_us,
        .channellen = (int32_t)strlen(channel),
        .datalen = len,
        .channel = (char *)channel,
        .data = (void *)data,
    };
    return lcm_eventlog_write_event(l->log, &ev);
}

void hil_lcmlog_flush(hil_lcmlog_t *l)
{
    if (l != NULL) {
        fflush(l->log->f);
    }
}

void hil_lcmlog_close(hil_lcmlog_t *l)
{
    if (l != NULL) {
        lcm_eventlog_destroy(l->log);
        free(l);
    }
}
