/*
 * loop_common.h — shared set-up of the closed-loop mode tests: the start pose, the wall
 * geometry (normal 30° from x, 5 mm ahead of the start), the controller's arm (the generated
 * plant model) and the conversion of the docs/modes.md gains to the firmware configs.
 */
#ifndef SCARA_LOOP_COMMON_H
#define SCARA_LOOP_COMMON_H

#include <math.h>
#include <stdio.h>

#include "armsim.h"
#include "modes_ref_conv.h"
#include "modes_ref_rand.h"

static const double LOOP_Q0[2] = {0.3, 1.6}; /* start pose [rad]: |sin q2| ≈ 1 */
static const double LOOP_NDEG = 30.0;        /* wall normal direction [deg] */
static const double LOOP_GAP = 0.005;        /* wall 5 mm ahead of the start [m] */

typedef struct {
    double n[2], t[2], po[2], p0[2];
} loop_geom_t;

static inline loop_geom_t loop_geom(const dynref_model_t *m)
{
    loop_geom_t g;
    const double a = LOOP_NDEG * 3.14159265358979323846 / 180.0;
    g.n[0] = cos(a);
    g.n[1] = sin(a);
    g.t[0] = -g.n[1];
    g.t[1] = g.n[0];
    dynref_fk(m, LOOP_Q0, g.p0);
    for (int i = 0; i < 2; ++i) {
        g.po[i] = g.p0[i] + LOOP_GAP * g.n[i];
    }
    return g;
}

static inline double dot2d(const double a[2], const double b[2])
{
    return a[0] * b[0] + a[1] * b[1];
}

/* set n in the inputs (the task-frame normal the modes may use) */
static inline void loop_set_n(mode_in_t *in, const loop_geom_t *g)
{
    in->n[0] = fixconv_q30(g->n[0]);
    in->n[1] = fixconv_q30(g->n[1]);
}

#endif /* SCARA_LOOP_COMMON_H */
