/*
 * fw_telemetry.c — the telemetry record of one tick (see fw_telemetry.h).
 */
#define _GNU_SOURCE
#include "fw_telemetry.h"
#include "telemetry_gen.h"

#include <math.h>
#include <stddef.h>
#include <string.h>

static double q16d(int32_t v) { return (double)v / 65536.0; }
static double q24d(int32_t v) { return (double)v / 16777216.0; }
static double bangd(uint32_t v)
{
    /* signed interpretation without implementation-defined conversion */
    const int64_t s = v >= 0x80000000u ? (int64_t)v - 4294967296LL : (int64_t)v;
    return (double)s * (M_PI / 2147483648.0);
}

/* ctl_telemetry_t → telemetry_t: the fields converted one to one, as a table (LCM field, ctl
 * field, format; telemetry_gen.h from firmware/facts/telemetry.csv) rather than one assignment per field. TEL checks at compile time that the ctl
 * field has one 32-bit value per double of the LCM field (a negative array size otherwise). */
enum { TEL_Q16, TEL_Q24, TEL_BANG };
typedef struct {
    size_t dst;  /* offsetof(scara_telemetry_t, …): double[n] */
    size_t src;  /* offsetof(ctl_telemetry_t, …): int32_t / bang_t [n] */
    uint8_t n;   /* values */
    uint8_t fmt; /* TEL_* */
} tel_copy_t;
#define TEL_N(lcm) (sizeof(((scara_telemetry_t *)0)->lcm) / sizeof(double))
#define TEL_SAME(lcm, ctl)                                                                         \
    (sizeof(char[(sizeof(((ctl_telemetry_t *)0)->ctl) == 4U * TEL_N(lcm)) ? 1 : -1]) - 1U)
#define TEL(lcm, ctl, fmt)                                                                         \
    {offsetof(scara_telemetry_t, lcm), offsetof(ctl_telemetry_t, ctl),                             \
     (uint8_t)(TEL_N(lcm) + TEL_SAME(lcm, ctl)), fmt}
/* the table is generated from firmware/facts/telemetry.csv (format q16 / q24 / bang); the members
 * of format port are set below, and check-facts checks that exactly those are */
static const tel_copy_t k_tel_copy[] = {FW_TEL_COPY_TABLE};

void fw_telemetry_fill(const fw_tm_ctx_t *x, const ctl_inputs_t *in, const ctl_outputs_t *out,
                       scara_telemetry_t *t)
{
    const ctl_telemetry_t *m = &out->tm;
    memset(t, 0, sizeof *t);
    for (size_t i = 0; i < sizeof k_tel_copy / sizeof k_tel_copy[0]; i++) {
        const tel_copy_t *c = &k_tel_copy[i];
        for (size_t k = 0; k < c->n; k++) {
            uint32_t raw;
            memcpy(&raw, (const char *)m + c->src + 4U * k, sizeof raw);
            const double v = c->fmt == TEL_BANG ? bangd(raw)
                             : c->fmt == TEL_Q24 ? q24d((int32_t)raw)
                                                 : q16d((int32_t)raw);
            memcpy((char *)t + c->dst + sizeof(double) * k, &v, sizeof v);
        }
    }
    t->utime = x->lockstep ? (int64_t)x->tick * 1000 : x->now_real_us;
    t->tick = (int64_t)x->tick;
    t->rep = (int32_t)x->rep;
    t->phase = (int8_t)out->phase;
    t->fault = (int8_t)out->fault;
    t->fault_joint = (int8_t)m->fault_joint;
    t->fault_value = m->fault_value;
    t->fault_tick = m->fault_tick;
    t->status = out->status;
    t->drive_enable = (int8_t)out->drive_enable;
    for (int j = 0; j < 2; j++) {
        t->duty[j] = (double)out->duty[j] / 32768.0;
        t->enc_raw[j] = in->enc_raw[j];
        t->force_raw[j] = in->force_raw[j];
    }
    t->fresh = (int8_t)in->fresh;
    t->reapproaches = (int8_t)m->reapproaches;
    t->sub = (int8_t)m->sub;
    t->mode = (int8_t)m->mode;
    t->md_status = (int32_t)m->md.mstat;
    /* S20: ε̂ [m/N] Q40 and the stiffness estimate 1/ε̂ */
    t->md_eps_hat = (double)m->md.law.eps_hat / 1099511627776.0;
    t->md_k_hat = m->md.law.eps_hat > 0 ? 1.0 / t->md_eps_hat : 0.0;
    /* the bus and timing counters, published as they are */
    const node_counters_t *bc = x->bus;
    t->frames_rx = bc->rx;
    t->frames_tx = x->tx;
    t->crc_errors = bc->crc_errors;
    t->alive_errors = bc->alive_errors;
    t->stale_frames = bc->stale;
    t->frames_lost = bc->lost;
    t->malformed = bc->malformed;
    t->deadline_misses = x->deadline_misses;
    /* timing figures are wall-clock: only in real time, so lockstep logs stay reproducible */
    t->exec_us = x->lockstep ? 0.0 : x->exec_us;
    t->jitter_us = x->lockstep ? 0.0 : x->jitter_us;
}
