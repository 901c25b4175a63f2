/* transport.c — transport selection by name, shared helpers; see transport.h. */
#define _GNU_SOURCE
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "transport_impl.h"

const char *hil_transport_usage(void)
{
    return "  socketcan:IFACE     SocketCAN CAN_RAW with CAN FD frames, e.g. socketcan:vcan0\n"
           "  lcm:URL             LCM tunnel, e.g. lcm:udpm://239.255.76.67:7667?ttl=0\n"
           "  loopback            in-process bus (plant and firmware in one process)\n";
}

hil_transport_t *hil_transport_open(const char *spec, char *err, size_t errlen)
{
    if (errlen > 0) {
        err[0] = '\0';
    }
    if (spec == NULL || spec[0] == '\0') {
        snprintf(err, errlen, "transport: empty name (expected one of:\n%s)", hil_transport_usage());
        return NULL;
    }
    hil_transport_t *t = calloc(1, sizeof *t);
    if (t == NULL) {
        snprintf(err, errlen, "transport %s: out of memory", spec);
        return NULL;
    }
    int rc;
    if (strncmp(spec, "socketcan:", 10) == 0) {
        rc = hil_socketcan_open(t, spec + 10, err, errlen);
        snprintf(t->name, sizeof t->name, "socketcan:%s", spec + 10);
    } else if (strncmp(spec, "lcm:", 4) == 0) {
        rc = hil_lcm_open(t, spec + 4, err, errlen);
        snprintf(t->name, sizeof t->name, "lcm:%s", spec + 4);
    } else if (strcmp(spec, "loopback") == 0) {
        rc = hil_loopback_open(t, err, errlen);
        snprintf(t->name, sizeof t->name, "loopback");
    } else {
        snprintf(err, errlen, "transport '%s': unknown (expected one of:\n%s)", spec,
                 hil_transport_usage());
        rc = -1;
    }
    if (rc != 0) {
        free(t);
        return NULL;
    }
    return t;
}

const char *hil_transport_name(const hil_transport_t *t) { return t->name; }
const char *hil_transport_iface(const hil_transport_t *t) { return t->iface; }
const char *hil_transport_error(const hil_transport_t *t) { return t->error; }
hil_transport_stats_t hil_transport_stats(const hil_transport_t *t) { return t->stats; }

int hil_can_valid_len(uint8_t len, uint8_t flags)
{
    if (!(flags & HIL_CAN_FD)) {
        return len <= 8u;
    }
    return len <= 8u || len == 12u || len == 16u || len == 20u || len == 24u || len == 32u ||
           len == 48u || len == 64u;
}

int hil_transport_send(hil_transport_t *t, const hil_can_frame_t *f)
{
    if (f->id > 0x7FFu || !hil_can_valid_len(f->len, f->flags)) {
        hil_set_error(t, "%s: refusing to send frame id 0x%X length %u (expected an 11-bit id "
                         "and a %s length)", t->name, (unsigned)f->id, (unsigned)f->len,
                      (f->flags & HIL_CAN_FD) ? "CAN FD" : "classic CAN (0..8)");
        return -1;
    }
    const int rc = t->ops->send(t, f);
    if (rc == 0) {
        t->stats.tx++;
    }
    return rc;
}

int hil_transport_recv(hil_transport_t *t, hil_can_frame_t *f, int64_t timeout_us)
{
    const int rc = t->ops->recv(t, f, timeout_us < 0 ? 0 : timeout_us);
    if (rc == 1) {
        t->stats.rx++;
    }
    return rc;
}

void hil_transport_close(hil_transport_t *t)
{
    if (t == NULL) {
        return;
    }
    t->ops->close(t);
    free(t);
}

void hil_set_error(hil_transport_t *t, const char *fmt, ...)
{
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(t->error, sizeof t->error, fmt, ap);
    va_end(ap);
}

int64_t hil_now_realtime_us(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_REALTIME, &ts);
    return (int64_t)ts.tv_sec * 1000000 + ts.tv_nsec / 1000;
}

int64_t hil_now_monotonic_us(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (int64_t)ts.tv_sec * 1000000 + ts.tv_nsec / 1000;
}

void hil_candump_format(char *out, size_t outlen, const char *iface, const hil_can_frame_t *f)
{
    const int64_t s = f->t_us / 1000000, us = f->t_us % 1000000;
    int n = snprintf(out, outlen, "(%lld.%06lld) %s %03X#", (long long)s, (long long)us, iface,
                     (unsigned)f->id);
    if (n < 0) {
        return;
    }
    size_t pos = (size_t)n;
    if (f->flags & HIL_CAN_FD) {
        /* candump: '#' then the FD flags nibble (bit 0 = BRS, bit 1 = ESI) */
        n = snprintf(out + pos, pos < outlen ? outlen - pos : 0, "#%X",
                     (unsigned)((f->flags & HIL_CAN_BRS) ? 1u : 0u));
        pos += (size_t)(n > 0 ? n : 0);
    }
    for (unsigned i = 0; i < f->len && pos + 3 < outlen; i++) {
        snprintf(out + pos, outlen - pos, "%02X", (unsigned)f->data[i]);
        pos += 2;
    }
}
