/* test_ret.c — the retracing return (ret.h) against a double-precision outline.
 *
 * A probe ball of radius 4 mm (the plant's) traces a partial contour of (1) the disk C (radius
 * 45 mm) and (2) a concave outline: a disk of radius 60 mm with a circular notch of radius
 * 20 mm cut at its edge (a concave arc between two sharp inside corners). The traced path is
 * the true ball-centre locus (distance exactly 4 mm from the outline, found by bisection along
 * rays, the normal towards the nearest outline point), sampled at 1 kHz at 30 mm/s, after an
 * approach from a start pose 5 mm off the surface. ret_record lays the waypoints as ctl does
 * (the approach's first `clear` not laid), the retract leaves 10 mm along −n, then ret_begin /
 * ret_ref run the return to its end. Checked on every tick of the commanded reference (the
 * ball centre at the forward kinematics of q_ref, in double):
 *   - it never comes closer to the outline than ball radius + clear / 2 (the ball never
 *     touches the part), and it ends at the start pose;
 *   - its speed never exceeds ret_vmax (+2 %: the joint-linear curve over a chord);
 * and, so that the check can fail: the joint-space straight line from the retract's end to the
 * start pose (what the quintic return commands) does enter the outline on both partial
 * contours. A full lap takes the shortcut (the return is short); six laps of the disk thin the
 * buffer (256 waypoints) and the return still keeps out. */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <cmocka.h>
#include <math.h>
#include <string.h>

#include "ctl.h"
#include "ctl_ref.h"
#include "fixconv.h"
#include "ret.h"

#define BALL 0.004
#define PI 3.14159265358979323846

typedef struct {
    double cx, cy, R; /* the disk */
    int notch;        /* 1: minus the notch disk (nx, ny, nr) */
    double nx, ny, nr;
} outline_t;

static double hyp(double a, double b) { return sqrt(a * a + b * b); }

static int inside(const outline_t *o, double x, double y)
{
    if (hyp(x - o->cx, y - o->cy) > o->R) {
        return 0;
    }
    return !(o->notch && hyp(x - o->nx, y - o->ny) < o->nr);
}

/* distance from (x, y) outside the part to the part, and the nearest point */
static double dist(const outline_t *o, double x, double y, double *px, double *py)
{
    if (inside(o, x, y)) {
        *px = x;
        *py = y;
        return 0.0;
    }
    double best = 1e9;
    double cand[4][2];
    int nc = 0;
    double d = hyp(x - o->cx, y - o->cy);
    cand[nc][0] = o->cx + o->R * (x - o->cx) / d;
    cand[nc][1] = o->cy + o->R * (y - o->cy) / d;
    if (!o->notch || hyp(cand[nc][0] - o->nx, cand[nc][1] - o->ny) >= o->nr) {
        nc++;
    }
    if (o->notch) {
        d = hyp(x - o->nx, y - o->ny);
        cand[nc][0] = o->nx + o->nr * (x - o->nx) / d;
        cand[nc][1] = o->ny + o->nr * (y - o->ny) / d;
        if (hyp(cand[nc][0] - o->cx, cand[nc][1] - o->cy) <= o->R) {
            nc++;
        }
        /* the two inside corners: the circles' intersections */
        const double dx = o->nx - o->cx, dy = o->ny - o->cy, D = hyp(dx, dy);
        const double a = (o->R * o->R - o->nr * o->nr + D * D) / (2 * D);
        const double h = sqrt(o->R * o->R - a * a);
        const double mx = o->cx + a * dx / D, my = o->cy + a * dy / D;
        for (int s = -1; s <= 1; s += 2) {
            cand[nc][0] = mx + s * h * (-dy) / D;
            cand[nc][1] = my + s * h * dx / D;
            nc++;
        }
    }
    for (int k = 0; k < nc; k++) {
        const double e = hyp(x - cand[k][0], y - cand[k][1]);
        if (e < best) {
            best = e;
            *px = cand[k][0];
            *py = cand[k][1];
        }
    }
    return best;
}

/* the ball centre at distance BALL from the part along the ray from the disk centre at φ */
static void ball_at(const outline_t *o, double phi, double *x, double *y)
{
    double lo = 0.0, hi = o->R + 0.05;
    for (int k = 0; k < 60; k++) {
        const double m = 0.5 * (lo + hi);
        double px, py;
        if (dist(o, o->cx + m * cos(phi), o->cy + m * sin(phi), &px, &py) < BALL) {
            lo = m;
        } else {
            hi = m;
        }
    }
    *x = o->cx + hi * cos(phi);
    *y = o->cy + hi * sin(phi);
}

typedef struct {
    ret_config_t cfg;
    ret_state_t st;
    params_t p;
    double l1, l2;
    int elbow;
    double home[2]; /* joint angles */
    double q_end[2], x_end, y_end; /* the retract's end */
} rig_t;

static rig_t G;

static void rig_init(void)
{
    memset(&G, 0, sizeof G);
    params_defaults(&G.p);
    ctl_config_t c;
    ctl_cfg_error_t e;
    assert_int_equal(ctl_config_from_params(&G.p, &c, &e), 0);
    G.cfg = c.ret;
    G.l1 = fixconv_from_q24(G.p.l1);
    G.l2 = fixconv_from_q24(G.p.l2);
    G.elbow = G.p.elbow;
}

static bang_t bng(double rad) { return fixconv_bang(rad); }

/* record as ctl does at p with normal angle th (n = (cos th, sin th) into the part) */
static void record(double x, double y, double th)
{
    (void)ret_record(&G.cfg, &G.st, fixconv_q24(x), fixconv_q24(y), (q30_t)llround(cos(th) * 1073741824.0),
                     (q30_t)llround(sin(th) * 1073741824.0));
}

/* approach from 5 mm off the surface at φ0, trace φ0 → φ1 (laps may exceed 2π) at 30 mm/s,
 * retract 10 mm along −n */
static void trace(const outline_t *o, double phi0, double phi1)
{
    double x, y, px, py;
    ball_at(o, phi0, &x, &y);
    (void)dist(o, x, y, &px, &py);
    double th = atan2(py - y, px - x);
    const double hx = x - 0.005 * cos(th), hy = y - 0.005 * sin(th);
    assert_int_equal(ctl_ref_ik(G.l1, G.l2, hx, hy, G.elbow, &G.home[0], &G.home[1]), 0);
    const bang_t hq[2] = {bng(G.home[0]), bng(G.home[1])};
    ret_path_start(&G.cfg, &G.st, hq, fixconv_q24(hx), fixconv_q24(hy));
    const double clear = fixconv_from_q24(G.cfg.clear);
    for (double s = 0; s <= 0.005; s += 0.00001) { /* the guarded move at 10 mm/s */
        if (s >= clear) {
            record(hx + s * cos(th), hy + s * sin(th), th);
        }
    }
    const double dphi = 0.00003 / (o->R + BALL); /* ≈ 30 mm/s on the disk's part */
    double lx = x, ly = y;
    for (double phi = phi0; phi < phi1; phi += dphi) {
        ball_at(o, phi, &x, &y);
        (void)dist(o, x, y, &px, &py);
        th = atan2(py - y, px - x);
        record(x, y, th);
        lx = x;
        ly = y;
    }
    G.x_end = lx - 0.010 * cos(th);
    G.y_end = ly - 0.010 * sin(th);
    assert_int_equal(ctl_ref_ik(G.l1, G.l2, G.x_end, G.y_end, G.elbow, &G.q_end[0], &G.q_end[1]), 0);
}

/* run the return; returns the smallest clearance of the ball centre to the part minus BALL */
static double run_return(const outline_t *o, int *ticks)
{
    const bang_t q0[2] = {bng(G.q_end[0]), bng(G.q_end[1])};
    ret_begin(&G.cfg, &G.st, q0, fixconv_q24(G.x_end), fixconv_q24(G.y_end));
    double worst = 1e9, vmax_seen = 0, lx = G.x_end, ly = G.y_end;
    int k = 0;
    for (; k < 200000 && !G.st.done; k++) {
        bang_t qr[2];
        int32_t qdr[2];
        ret_ref(&G.cfg, &G.st, qr, qdr);
        double x, y, jj[2][2], px, py;
        ctl_ref_fk(G.l1, G.l2, fixconv_rad_s32((int32_t)qr[0]), fixconv_rad_s32((int32_t)qr[1]), &x,
                   &y, jj);
        const double d = dist(o, x, y, &px, &py) - BALL;
        worst = fmin(worst, d);
        vmax_seen = fmax(vmax_seen, hyp(x - lx, y - ly) * 1000.0);
        lx = x;
        ly = y;
    }
    assert_true(G.st.done);
    bang_t qr[2];
    int32_t qdr[2];
    ret_ref(&G.cfg, &G.st, qr, qdr);
    for (int j = 0; j < 2; j++) {
        assert_true(fabs(fixconv_angle_err(fixconv_rad_s32((int32_t)qr[j]), G.home[j])) < 1e-6);
        assert_int_equal(qdr[j], 0);
    }
    /* +2 %: joint-linear between two waypoints, the Cartesian curve is a little longer than the
     * chord the speed is planned on (the first segment, 8 mm from the retract's end) */
    if (vmax_seen > fixconv_from_q24(G.cfg.vmax) * 1.02) {
        print_message("reference speed %.4f m/s\n", vmax_seen);
    }
    assert_true(vmax_seen <= fixconv_from_q24(G.cfg.vmax) * 1.02);
    *ticks = k;
    return worst;
}

/* the joint-space straight line retract end → start pose: smallest clearance (as above) */
static double joint_line(const outline_t *o)
{
    double worst = 1e9;
    for (int k = 0; k <= 1000; k++) {
        const double s = k / 1000.0;
        double x, y, jj[2][2], px, py;
        ctl_ref_fk(G.l1, G.l2, G.q_end[0] + s * (G.home[0] - G.q_end[0]),
                   G.q_end[1] + s * (G.home[1] - G.q_end[1]), &x, &y, jj);
        worst = fmin(worst, dist(o, x, y, &px, &py) - BALL);
    }
    return worst;
}

static const outline_t DISK = {0.300, -0.340, 0.045, 0, 0, 0, 0};

static void partial_disk(void **state)
{
    (void)state;
    rig_init();
    const double phi0 = PI - 0.3; /* the side facing the base, as disk C's start pose */
    trace(&DISK, phi0, phi0 + 150.0 * PI / 180.0);
    int ticks;
    const double worst = run_return(&DISK, &ticks);
    const double line = joint_line(&DISK);
    print_message("disk, 150 deg: %u waypoints (%u skipped), return %d ticks, smallest clearance "
                  "%.3f mm (joint-space line: %.3f mm)\n", (unsigned)G.st.n, (unsigned)G.st.skipped,
                  ticks, worst * 1e3, line * 1e3);
    assert_true(worst >= 0.5 * fixconv_from_q24(G.cfg.clear));
    assert_true(line < 0.0); /* the quintic's path goes through the part */
}

static void partial_concave(void **state)
{
    (void)state;
    rig_init();
    /* a disk of 60 mm with a 20 mm notch at its edge, at φ = π (facing the base) */
    const outline_t o = {0.330, -0.300, 0.060, 1, 0.330 - 0.060, -0.300, 0.020};
    const double phi0 = PI - 0.9;
    trace(&o, phi0, phi0 + 1.5); /* in, across the notch and its two inside corners, out */
    int ticks;
    const double worst = run_return(&o, &ticks);
    const double line = joint_line(&o);
    print_message("concave, 86 deg: %u waypoints, return %d ticks, smallest clearance %.3f mm "
                  "(joint-space line: %.3f mm)\n", (unsigned)G.st.n, ticks, worst * 1e3,
                  line * 1e3);
    assert_true(worst >= 0.5 * fixconv_from_q24(G.cfg.clear));
    assert_true(line < 0.0);
}

static void full_lap_shortcut(void **state)
{
    (void)state;
    rig_init();
    const double phi0 = PI - 0.3;
    trace(&DISK, phi0, phi0 + 2 * PI + 0.05);
    const bang_t q0[2] = {bng(G.q_end[0]), bng(G.q_end[1])};
    ret_begin(&G.cfg, &G.st, q0, fixconv_q24(G.x_end), fixconv_q24(G.y_end));
    const double rem = fixconv_from_q24(ret_remaining(&G.st));
    int ticks;
    const double worst = run_return(&DISK, &ticks);
    print_message("disk, full lap: shortcut to waypoint %u of %u, path %.1f mm, %d ticks, "
                  "clearance %.3f mm\n", (unsigned)G.st.shortcut, (unsigned)G.st.n, rem * 1e3, ticks,
                  worst * 1e3);
    assert_true(rem < 0.040); /* not the 300 mm lap back */
    assert_true(worst >= 0.5 * fixconv_from_q24(G.cfg.clear));
}

static void many_laps_thinned(void **state)
{
    (void)state;
    rig_init();
    const double phi0 = PI - 0.3;
    /* 2.2 laps without the end near the start would be long: stop 0.5 rad short of a lap */
    trace(&DISK, phi0, phi0 + 2 * PI * 2 - 0.5);
    assert_true(G.st.halvings >= 1U);
    assert_true(G.st.n <= RET_PATH_MAX);
    int ticks;
    const double worst = run_return(&DISK, &ticks);
    print_message("disk, 1.9 laps: %u halvings, %u waypoints, step %.2f mm, %d ticks, clearance "
                  "%.3f mm\n", (unsigned)G.st.halvings, (unsigned)G.st.n,
                  fixconv_from_q24(G.st.step) * 1e3, ticks, worst * 1e3);
    assert_true(worst >= 0.5 * fixconv_from_q24(G.cfg.clear));
}


/* The one-shot halving ret.c did before its copies were spread over ticks (kept here as the
 * reference): keep 0, 2, …, RET_PATH_MAX − 2 and the newest. */
typedef struct {
    ret_point_t pt[RET_PATH_MAX];
    uint32_t n;
} model_t;

static void model_add(model_t *m, const ret_point_t *p)
{
    if (m->n >= RET_PATH_MAX) {
        const ret_point_t newest = m->pt[RET_PATH_MAX - 1U];
        for (uint32_t k = 1U; k < RET_PATH_MAX / 2U; k++) {
            m->pt[k] = m->pt[2U * k];
        }
        m->pt[RET_PATH_MAX / 2U] = newest;
        m->n = RET_PATH_MAX / 2U + 1U;
    }
    m->pt[m->n++] = *p;
}

static void assert_point(const ret_point_t *a, const ret_point_t *b, uint32_t i)
{
    if (memcmp(a, b, sizeof *a) != 0) {
        fail_msg("waypoint %u differs from the one-shot halving's: x %d / %d, y %d / %d, s %d / %d",
                 (unsigned)i, (int)a->x, (int)b->x, (int)a->y, (int)b->y, (int)a->s, (int)b->s);
    }
}

static uint64_t rng_state;
static double urand(void)
{
    rng_state = rng_state * 6364136223846793005ULL + 1442695040888963407ULL;
    return (double)(rng_state >> 11) / 9007199254740992.0;
}

/* random paths (laps of a wobbling circle, random normals, random lengths so that ret_begin
 * falls before, during and after a pending halving): the incremental halving's buffer equals
 * the one-shot halving's point for point, after every call where it is final and all of it
 * after ret_begin */
static void halving_incremental_same_points(void **state)
{
    (void)state;
    rig_init();
    static model_t m;
    unsigned pending_begins = 0U;
    for (unsigned seed = 1U; seed <= 40U; seed++) {
        rng_state = seed;
        double x0, y0, px, py;
        ball_at(&DISK, PI - 0.3, &x0, &y0);
        (void)dist(&DISK, x0, y0, &px, &py);
        double q0[2];
        assert_int_equal(ctl_ref_ik(G.l1, G.l2, x0, y0, G.elbow, &q0[0], &q0[1]), 0);
        const bang_t hq[2] = {bng(q0[0]), bng(q0[1])};
        ret_path_start(&G.cfg, &G.st, hq, fixconv_q24(x0), fixconv_q24(y0));
        memset(&m, 0, sizeof m);
        model_add(&m, &G.st.pt[0]);
        const unsigned calls = 2000U + (unsigned)(urand() * 120000.0);
        const double r0 = 0.005 + 0.02 * urand();
        const double dt = 0.0005 + 0.02 * urand(); /* waypoints every call or every few */
        double t = 0.0;
        for (unsigned c = 0; c < calls; c++) {
            if (seed % 2U == 0U && G.st.compact != 0U && G.st.halvings >= 1U + seed % 3U &&
                urand() < 0.2) {
                break; /* ret_begin with the halving pending */
            }
            t += urand() * dt;
            const double r = r0 * (1.0 + 0.3 * sin(7.0 * t) * urand());
            const double x = x0 + r * (cos(t) - 1.0), y = y0 + r * sin(t);
            const double th = urand() * 2.0 * PI;
            if (ret_record(&G.cfg, &G.st, fixconv_q24(x), fixconv_q24(y),
                           (q30_t)llround(cos(th) * 1073741824.0),
                           (q30_t)llround(sin(th) * 1073741824.0))) {
                model_add(&m, &G.st.pt[G.st.n - 1U]);
            }
            assert_int_equal(G.st.n, m.n);
            for (uint32_t i = 0; i < m.n; i++) {
                const bool moving = G.st.compact != 0U && i >= G.st.compact && i <= RET_PATH_MAX / 2U;
                if (!moving) {
                    assert_point(&G.st.pt[i], &m.pt[i], i);
                }
            }
        }
        pending_begins += (G.st.compact != 0U) ? 1U : 0U;
        const bang_t qe[2] = {bng(q0[0]), bng(q0[1])};
        ret_begin(&G.cfg, &G.st, qe, fixconv_q24(x0), fixconv_q24(y0));
        assert_int_equal(G.st.compact, 0U);
        assert_int_equal(G.st.n, m.n);
        for (uint32_t i = 0; i < m.n; i++) {
            assert_point(&G.st.pt[i], &m.pt[i], i);
        }
        
    }
    assert_true(pending_begins >= 5U);
    print_message("40 random paths: incremental halving = one-shot, %u ret_begin with one pending\n",
                  pending_begins);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(partial_disk),
        cmocka_unit_test(partial_concave),
        cmocka_unit_test(full_lap_shortcut),
        cmocka_unit_test(many_laps_thinned),
        cmocka_unit_test(halving_incremental_same_points),
    };
    return cmocka_run_group_tests_name("ret", tests, NULL, NULL);
}
