/* transport.c — transport selection by name, shared helpers; see transport.h. */
#define _GNU_SOURCE
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "transport_backends.h"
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
int hil_transport_bursts_whole(const hil_transport_t *t) { return t->ops->send_many != NULL; }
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

int hil_transport_send_many(hil_transport_t *t, const hil_can_frame_t *f, int n)
{
    for (int k = 0; k < n; k++) {
        if (f[k].id > 0x7FFu || !hil_can_valid_len(f[k].len, f[k].flags)) {
            return hil_transport_send(t, &f[k]); /* the same refusal and message */
        }
    }
    if (t->ops->send_many == NULL) {
        for (int k = 0; k < n; k++) {
            if (hil_transport_send(t, &f[k]) != 0) {
                return -1;
            }
        }
        return 0;
    }
    const int rc = t->ops->send_many(t, f, n);
    if (rc == 0) {
        t->stats.tx += (uint64_t)n;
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

/* Formatted by hand: snprintf made this a fifth of a lockstep tick's instructions (callgrind,
 * docs/bus.md).  Same text as "(%lld.%06lld) %s %03X#" [#%X] %02X... */
void hil_candump_format(char *out, size_t outlen, const char *iface, const hil_can_frame_t *f)
{
    static const char hex[] = "0123456789ABCDEF";
    char buf[64 + 2 * HIL_CAN_MAX_LEN + 32];
    size_t pos = 0;
    if (outlen == 0) {
        return;
    }
    int64_t s = f->t_us / 1000000, us = f->t_us % 1000000;
    if (us < 0) {
        /* keep "%lld.%06lld" semantics for negative times (not used by the nodes) */
        (void)snprintf(out, outlen, "(%lld.%06lld) %s %03X#", (long long)s, (long long)us, iface,
                       (unsigned)f->id);
        return;
    }
    buf[pos++] = '(';
    char dig[24];
    int nd = 0;
    do {
        dig[nd++] = (char)('0' + s % 10);
        s /= 10;
    } while (s > 0 && nd < 20);
    while (nd > 0) {
        buf[pos++] = dig[--nd];
    }
    buf[pos++] = '.';
    for (int k = 5; k >= 0; k--) {
        buf[pos + (size_t)k] = (char)('0' + us % 10);
        us /= 10;
    }
    pos += 6;
    buf[pos++] = ')';
    buf[pos++] = ' ';
    for (size_t k = 0; iface[k] != '\0' && k < 31; k++) {
        buf[pos++] = iface[k];
    }
    buf[pos++] = ' ';
    const uint32_t id = f->id;
    if (id > 0xFFFu) {
        for (int sh = 28; sh >= 0; sh -= 4) {
            if ((id >> sh) != 0u || sh < 12) {
                buf[pos++] = hex[(id >> sh) & 15u];
            }
        }
    } else {
        buf[pos++] = hex[(id >> 8) & 15u];
        buf[pos++] = hex[(id >> 4) & 15u];
        buf[pos++] = hex[id & 15u];
    }
    buf[pos++] = '#';
    if (f->flags & HIL_CAN_FD) {
        /* candump: '#' then the FD flags nibble (bit 0 = BRS, bit 1 = ESI) */
        buf[pos++] = '#';
        buf[pos++] = (f->flags & HIL_CAN_BRS) ? '1' : '0';
    }
    for (unsigned k = 0; k < f->len && k < HIL_CAN_MAX_LEN; k++) {
        buf[pos++] = hex[f->data[k] >> 4];
        buf[pos++] = hex[f->data[k] & 15u];
    }
    const size_t n = pos < outlen - 1 ? pos : outlen - 1;
    memcpy(out, buf, n);
    out[n] = '\0';
}
