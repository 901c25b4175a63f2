/*
 * modes_ref_rand.h — test-only: the default arm and gains of each book mode for this SCARA (the
 * values of docs/modes.md §5), and a seeded random input sequence for the fixed-point vs
 * double-precision comparisons (tests/unit/test_mode_*.c). C only.
 */
#ifndef SCARA_MODES_REF_RAND_H
#define SCARA_MODES_REF_RAND_H

#include <math.h>
#include <stdint.h>
#include <string.h>

#include "dyn_model_gen.h"
#include "fixconv.h"
#include "modes_ref.h"

/* deterministic xorshift64* so that a failure can be reproduced */
typedef struct {
    uint64_t s;
} mrr_rng_t;
static inline double mrr_uniform(mrr_rng_t *r, double lo, double hi)
{
    r->s ^= r->s >> 12;
    r->s ^= r->s << 25;
    r->s ^= r->s >> 27;
    const uint64_t v = r->s * 2685821657736338717ULL;
    return lo + (hi - lo) * ((double)(v >> 11) * (1.0 / 9007199254740992.0));
}

/* the plant's arm, from the generated header (the same constants the firmware gets) */
static inline dynref_model_t mrr_model(void)
{
    const dyn_config_t d = dyn_model_default();
    dynref_model_t m;
    m.l1 = fixconv_from_q24(d.l1);
    m.l2 = fixconv_from_q24(dyn_model_l2());
    m.pa = fixconv_from_q24(d.pi_a);
    m.pb = fixconv_from_q24(d.pi_b);
    m.pc = fixconv_from_q24(d.pi_c);
    m.pd = fixconv_from_q24(d.pi_d);
    m.pe = fixconv_from_q24(d.pi_e);
    m.pek = fixconv_from_q24(d.pi_ek);
    m.pf1 = fixconv_from_q24(d.pi_f1);
    m.pf2 = fixconv_from_q24(d.pi_f2);
    return m;
}

/* The gains of docs/modes.md §5 for this arm (book values where they are arm-independent). */
static inline void mrr_default_cfg(moderef_cfg_t *c, int scheme)
{
    memset(c, 0, sizeof(*c));
    c->m = mrr_model();
    c->dt = 1e-3;
    c->scheme = scheme;
    /* S8 */
    c->kp[0][0] = c->kp[1][1] = 2000.0;
    c->kd[0] = 40.0;
    c->kd[1] = 15.0;
    /* S10 / S11 impedance (book Ch.3 §2.4) and the inner loop (book: 2500, 90) */
    c->mp[0] = c->mp[1] = 10.0;
    c->dp[0][0] = c->dp[1][1] = 255.0;
    c->kpi[0][0] = c->kpi[1][1] = 500.0;
    c->kpp[0] = c->kpp[1] = 2500.0;
    c->kdp[0] = c->kdp[1] = 90.0;
    /* S14 / S16: Jᵀ laws (book 3e5 / 3000 / 150 are for the Comau) */
    if (scheme == 14 || scheme == 16) {
        c->kp_nm = 20000.0;
        c->kd[0] = 150.0;
        c->kd[1] = 50.0;
        c->kfp = 0.0;
        c->kip = 30.0;
    }
    /* S15 / S17: inverse dynamics (book K_Ip 37.5 is unstable above 8571 N/m) */
    if (scheme == 15 || scheme == 17) {
        c->kfp = 0.125;
        c->kip = 15.0;
    }
    c->int_max = 200.0;
    /* S18 (book) */
    if (scheme == 18) {
        c->kap = 8.0;
        c->kvp = 480.0;
    }
    /* S20 (book, designed for 15000 N/m) */
    if (scheme == 20) {
        c->kap = 0.005;
        c->kvp = 0.15;
        c->lambda = 20.0;
        c->gamma = 1e-4;
        c->eps0 = 1.0 / 15000.0;
        c->eps_min = 1.0 / 200000.0;
        c->eps_max = 1.0 / 1000.0;
        c->adapt = true;
    }
}

/* A random but smooth input sequence: joints on sinusoids (|sin q2| ≥ 0.3), forces and
 * set-points on bounded random walks. */
typedef struct {
    mrr_rng_t rng;
    double t, a[2], w[2], ph[2], q0[2];
    moderef_in_t in;
} mrr_seq_t;

static inline void mrr_seq_init(mrr_seq_t *s, uint64_t seed, const dynref_model_t *m)
{
    memset(s, 0, sizeof(*s));
    s->rng.s = seed * 0x9E3779B97F4A7C15ULL + 1U;
    s->q0[0] = mrr_uniform(&s->rng, -2.0, 2.0);
    s->q0[1] = mrr_uniform(&s->rng, 0.6, 2.2) * (mrr_uniform(&s->rng, 0, 1) < 0.5 ? -1 : 1);
    for (int i = 0; i < 2; ++i) {
        s->a[i] = mrr_uniform(&s->rng, 0.05, 0.25);
        s->w[i] = mrr_uniform(&s->rng, 0.5, 6.0);
        s->ph[i] = mrr_uniform(&s->rng, 0, 6.28);
    }
    double p[2];
    dynref_fk(m, s->q0, p);
    for (int i = 0; i < 2; ++i) {
        s->in.pd[i] = p[i];
        s->in.f[i] = mrr_uniform(&s->rng, -20, 20);
        s->in.fd[i] = mrr_uniform(&s->rng, -20, 20);
    }
    s->in.n[0] = 1.0;
}

static inline double mrr_walk(mrr_rng_t *r, double x, double step, double lim)
{
    x += mrr_uniform(r, -step, step);
    return x > lim ? lim : (x < -lim ? -lim : x);
}

static inline void mrr_seq_next(mrr_seq_t *s, double dt)
{
    s->t += dt;
    moderef_in_t *in = &s->in;
    for (int i = 0; i < 2; ++i) {
        const double arg = s->w[i] * s->t + s->ph[i];
        in->q[i] = s->q0[i] + s->a[i] * sin(arg);
        in->qd[i] = s->a[i] * s->w[i] * cos(arg) + mrr_uniform(&s->rng, -0.01, 0.01);
        in->f[i] = mrr_walk(&s->rng, in->f[i], 1.0, 60.0);
        in->fd[i] = mrr_walk(&s->rng, in->fd[i], 0.2, 40.0);
        in->fd_d[i] = mrr_walk(&s->rng, in->fd_d[i], 5.0, 100.0);
        in->fd_dd[i] = mrr_walk(&s->rng, in->fd_dd[i], 20.0, 500.0);
        in->pd[i] += 0.05 * dt * mrr_uniform(&s->rng, -1, 1);
        in->pd_d[i] = mrr_walk(&s->rng, in->pd_d[i], 0.01, 0.2);
        in->pd_dd[i] = mrr_walk(&s->rng, in->pd_dd[i], 0.2, 3.0);
    }
    const double th = atan2(in->n[1], in->n[0]) + mrr_uniform(&s->rng, -0.01, 0.01);
    in->n[0] = cos(th);
    in->n[1] = sin(th);
}

#endif /* SCARA_MODES_REF_RAND_H */
