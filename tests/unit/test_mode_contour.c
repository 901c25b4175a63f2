/* test_mode_contour.c — the contour reference of the book modes (mode_contour.h): the tangent from
 * the measured force (through tframe), the inward offset, a corner (the tangent turns at the task
 * frame's rate limit), the bounded lead, contact loss, and the configuration's refusals. */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <cmocka.h>
#include <math.h>

#include "fixconv.h"
#include "mode_common.h"
#include "mode_contour.h"
#include "tframe.h"

#define K_IRON 250000
#define PI 3.14159265358979323846
#define DS (168.0 / 16777216.0) /* ≈ 10 mm/s at 1 kHz [m per tick], exact in Q24 */

static mode_contour_config_t cfg(double lead)
{
    mode_contour_config_t c;
    assert_int_equal(mode_contour_config(&c, K_IRON, fixconv_q24(lead)), 0);
    return c;
}

/* on 3 N, off 1.5 N, 10 rad/s at 1 kHz (ctl's defaults) */
static tframe_config_t tf_cfg(void)
{
    tframe_config_t c = {fixconv_q16(3.0), fixconv_q16(1.5), (int32_t)fixconv_bang(0.01)};
    return c;
}

/* one tick of a perfect servo: the probe sits where the reference puts it, f_n/k into the
 * surface (p_e = c + (f/k) n, in the module's own rounding: f·(1/k) Q16×Q40 → Q24, then along
 * n Q24×Q30 → Q24), with the force f along the task frame's normal */
static mode_contour_in_t servo_in(const mode_contour_state_t *st, const tframe_state_t *tf,
                                  double f, double ds, double depth)
{
    q30_t sn, cn;
    fix_sincos(tf->theta, &sn, &cn);
    const mode_contour_config_t c = cfg(0.002);
    const q24_t pen = (q24_t)fix_rshift_round64((int64_t)fixconv_q16(f) * c.inv_k, 32U);
    mode_contour_in_t in = {
        .pe = {st->c[0] + fix_mul(pen, cn, 30U), st->c[1] + fix_mul(pen, sn, 30U)},
        .fn = fixconv_q16(f),
        .cn = cn,
        .sn = sn,
        .contact = tf->contact,
        .ds = fixconv_q24(ds),
        .depth = fixconv_q24(depth)};
    return in;
}

/* In contact with a face of normal n = +x (t = −y) at p_e = (0.45, 0) m, 20 N. */
static void on_face_x(const mode_contour_config_t *c, const tframe_config_t *tc, tframe_state_t *tf,
                      mode_contour_state_t *st)
{
    tframe_reset(tf, 0);
    (void)tframe_step(tc, tf, fixconv_q16(20), 0);
    const q24_t pe0[2] = {fixconv_q24(0.45), 0};
    mode_contour_reset(c, st, pe0, fixconv_q16(20), FIX_Q30_ONE, 0);
}

/* The reference advances along t = (sin θ, −cos θ), θ = atan2 of the measured force, by Δs a
 * tick (the accepted advance = Δs while the probe follows), and p_d = c + d n. */
static void tangent_from_force(void **state)
{
    (void)state;
    const mode_contour_config_t c = cfg(0.002);
    const tframe_config_t tc = tf_cfg();
    tframe_state_t tf;
    tframe_reset(&tf, fixconv_bang(0.7));
    const double th = 0.7;
    for (int i = 0; i < 5; i++) { /* settle the gate on a 20 N force at θ = 0.7 rad */
        (void)tframe_step(&tc, &tf, fixconv_q16(20 * cos(th)), fixconv_q16(20 * sin(th)));
    }
    assert_true(tf.contact);
    q30_t sn, cn;
    fix_sincos(tf.theta, &sn, &cn);
    mode_contour_state_t st;
    const q24_t pe0[2] = {fixconv_q24(0.4), fixconv_q24(0.1)};
    mode_contour_reset(&c, &st, pe0, fixconv_q16(20), cn, sn);
    const double x0 = fixconv_from_q24(st.c[0]), y0 = fixconv_from_q24(st.c[1]);
    /* the surface point is 20 N / 2.5e5 N/m = 0.08 mm behind the probe along n */
    assert_true(fabs(x0 - (0.4 - 8e-5 * cos(th))) < 1e-7);
    assert_true(fabs(y0 - (0.1 - 8e-5 * sin(th))) < 1e-7);
    q24_t pd[2];
    double acc = 0;
    for (int i = 0; i < 200; i++) {
        (void)tframe_step(&tc, &tf, fixconv_q16(20 * cos(th)), fixconv_q16(20 * sin(th)));
        const mode_contour_in_t in = servo_in(&st, &tf, 20, DS, 0.001);
        acc += fixconv_from_q24(mode_contour_step(&c, &st, &in, pd));
        assert_int_equal(st.st, 0U);
    }
    const double dx = fixconv_from_q24(st.c[0]) - x0, dy = fixconv_from_q24(st.c[1]) - y0;
    /* 2 mm within the Q24 rounding of each step's components (≤ 0.5 LSB each, 200 steps) */
    assert_true(fabs(hypot(dx, dy) - 200 * DS) < 200 * 0.71 / 16777216.0);
    assert_true(fabs(fixconv_angle_err(atan2(dy, dx), th - PI / 2)) <
                1.0 / 168);                   /* along t, within 1 LSB of a step */
    assert_true(fabs(acc - 200 * DS) < 1e-9); /* every advance accepted */
    assert_true(fabs(fixconv_from_q24(mode_acc_to(st.path, 24U)) - 200 * DS) < 1e-9);
    /* p_d = c + 1 mm n */
    assert_true(fabs(fixconv_from_q24(pd[0]) - fixconv_from_q24(st.c[0]) - 0.001 * cos(th)) < 1e-7);
    assert_true(fabs(fixconv_from_q24(pd[1]) - fixconv_from_q24(st.c[1]) - 0.001 * sin(th)) < 1e-7);
    /* the other direction: Δs < 0 goes back along −t */
    const double xb = fixconv_from_q24(st.c[0]);
    const mode_contour_in_t back = servo_in(&st, &tf, 20, -DS, 0.001);
    assert_true(fabs(fixconv_from_q24(mode_contour_step(&c, &st, &back, pd)) + DS) < 1e-7);
    assert_true(fabs(fixconv_from_q24(st.c[0]) - xb + DS * sin(th)) < 1e-7);
}

/* The inward offset f (1/k + 1/K): a law of stiffness K (S8's K_P = 2000 N/m) needs
 * 20 N (1/2.5e5 + 1/2000) = 10.08 mm; a force law (no K) 0.08 mm; capped; no force, no offset. */
static void inward_offset(void **state)
{
    (void)state;
    const mode_contour_config_t c = cfg(0.002);
    const int32_t kp_q12 = 2000 * 4096;
    const q24_t cap = fixconv_q24(0.05);
    assert_true(fabs(fixconv_from_q24(mode_contour_depth(&c, fixconv_q16(20), kp_q12, cap)) -
                     (20.0 / K_IRON + 20.0 / 2000)) < 1e-7);
    assert_true(fabs(fixconv_from_q24(mode_contour_depth(&c, fixconv_q16(20), 0, cap)) -
                     20.0 / K_IRON) < 1e-7);
    assert_int_equal(mode_contour_depth(&c, fixconv_q16(20), 500 * 4096, fixconv_q24(0.01)),
                     fixconv_q24(0.01)); /* 40 mm capped at 10 mm */
    assert_int_equal(mode_contour_depth(&c, 0, kp_q12, cap), 0);
    assert_int_equal(mode_contour_depth(&c, fixconv_q16(-5), kp_q12, cap), 0);
    /* wood: a softer expected surface gives a deeper offset (20 N / 4e4 N/m = 0.5 mm) */
    mode_contour_config_t w;
    assert_int_equal(mode_contour_config(&w, 40000, fixconv_q24(0.002)), 0);
    assert_true(fabs(fixconv_from_q24(mode_contour_depth(&w, fixconv_q16(20), 0, cap)) - 5e-4) <
                1e-7);
    /* p_d is the surface point plus d along n: with p_e and f_n given, nᵀ(p_d − p_e) = d − f/k */
    mode_contour_state_t st;
    const q24_t pe[2] = {fixconv_q24(0.3), fixconv_q24(-0.2)};
    const q30_t cn = fixconv_q30(0.6), sn = fixconv_q30(0.8);
    mode_contour_reset(&c, &st, pe, fixconv_q16(10), cn, sn);
    const q24_t d = mode_contour_depth(&c, fixconv_q16(20), kp_q12, cap);
    const mode_contour_in_t in = {.pe = {pe[0], pe[1]},
                                  .fn = fixconv_q16(10),
                                  .cn = cn,
                                  .sn = sn,
                                  .contact = true,
                                  .ds = 0,
                                  .depth = d};
    q24_t pd[2];
    assert_int_equal(mode_contour_step(&c, &st, &in, pd), 0);
    const double along_n =
        0.6 * (fixconv_from_q24(pd[0]) - 0.3) + 0.8 * (fixconv_from_q24(pd[1]) + 0.2);
    const double along_t =
        0.8 * (fixconv_from_q24(pd[0]) - 0.3) - 0.6 * (fixconv_from_q24(pd[1]) + 0.2);
    assert_true(fabs(along_n - (fixconv_from_q24(d) - 10.0 / K_IRON)) < 2e-7);
    assert_true(fabs(along_t) < 2e-7);
}

/* A corner: the measured force turns by 90° at once; the tangent the reference follows turns
 * at the task frame's rate limit (0.01 rad a tick): each tick c advances along the rate-limited
 * t (within the direction resolution of a 168-LSB step, 1 LSB = 1/168 rad), and after
 * ⌈(π/2)/0.01⌉ = 158 ticks it runs along the new face. */
static void corner(void **state)
{
    (void)state;
    const mode_contour_config_t c = cfg(0.002);
    const tframe_config_t tc = tf_cfg();
    tframe_state_t tf;
    mode_contour_state_t st;
    on_face_x(&c, &tc, &tf, &st);
    q24_t pd[2];
    double prev_dir = NAN;
    int limited = 0;
    int ticks_to_turn = -1;
    for (int i = 0; i < 300; i++) {
        const double ang = (i < 50) ? 0.0 : PI / 2; /* past the corner n = +y */
        (void)tframe_step(&tc, &tf, fixconv_q16(20 * cos(ang)), fixconv_q16(20 * sin(ang)));
        limited += tf.rate_limited ? 1 : 0;
        const double x = fixconv_from_q24(st.c[0]), y = fixconv_from_q24(st.c[1]);
        const mode_contour_in_t in = servo_in(&st, &tf, 20, DS, 0);
        (void)mode_contour_step(&c, &st, &in, pd);
        const double dir = atan2(fixconv_from_q24(st.c[1]) - y, fixconv_from_q24(st.c[0]) - x);
        const double th = fixconv_rad(tf.theta);
        assert_true(fabs(fixconv_angle_err(dir, th - PI / 2)) < 1.0 / 168);
        if (!isnan(prev_dir)) {
            assert_true(fabs(fixconv_angle_err(th, prev_dir + PI / 2)) < 0.01 + 1e-6);
        }
        prev_dir = th - PI / 2;
        if (ticks_to_turn < 0 && fabs(fixconv_angle_err(th - PI / 2, 0.0)) < 1e-6) {
            ticks_to_turn = i - 50 + 1; /* t = (sin θ, −cos θ) = +x after the corner */
        }
    }
    assert_int_equal(limited, 157); /* 157 clipped ticks, the 158th lands */
    assert_int_equal(ticks_to_turn, 158);
    /* along the new face: the last 100 ticks went +x by 100 Δs, y unchanged */
    assert_true(fabs(fixconv_from_q24(pd[1]) - fixconv_from_q24(st.c[1])) < 1e-9);
}

/* A probe that does not follow: the lead grows by Δs a tick up to lead_max, then the advance is
 * cut (MODE_CT_LEAD_LIM, accepted 0) and the path stops at lead_max; when the probe moves again
 * the reference goes on. */
static void lead_bounded(void **state)
{
    (void)state;
    const mode_contour_config_t c = cfg(0.001);
    mode_contour_state_t st;
    const q24_t pe[2] = {fixconv_q24(0.45), 0};
    mode_contour_reset(&c, &st, pe, fixconv_q16(20), FIX_Q30_ONE, 0);
    mode_contour_in_t in = {.pe = {pe[0], pe[1]},
                            .fn = fixconv_q16(20),
                            .cn = FIX_Q30_ONE,
                            .sn = 0,
                            .contact = true,
                            .ds = fixconv_q24(DS),
                            .depth = 0};
    q24_t pd[2];
    int cut = 0;
    for (int i = 0; i < 300; i++) {
        const q24_t a = mode_contour_step(&c, &st, &in, pd);
        if ((st.st & MODE_CT_LEAD_LIM) != 0U) {
            cut++;
            assert_true(a < fixconv_q24(DS));
        }
    }
    assert_int_equal(cut, 201); /* 99 whole steps of 168 LSB fit in 1 mm = 16777 LSB */
    assert_int_equal(st.lead, fixconv_q24(0.001));
    assert_true(fabs(fixconv_from_q24(mode_acc_to(st.path, 24U)) - 0.001) < 2e-7);
    assert_true(fabs(fixconv_from_q24(pd[1]) + 0.001) < 2e-7); /* 1 mm ahead along t = −y */
    /* the probe moves 0.5 mm on: the lead is 0.5 mm, so this tick's Δs is accepted again */
    in.pe[1] = fixconv_q24(-0.0005);
    assert_int_equal(mode_contour_step(&c, &st, &in, pd), fixconv_q24(DS));
    assert_int_equal(st.st, 0U);
    assert_true(fabs(fixconv_from_q24(pd[1]) + 0.001 + DS) < 2e-7);
    assert_true(fabs(fixconv_from_q24(mode_acc_to(st.path, 24U)) - 0.001 - DS) < 2e-7);
}

/* Contact loss (tframe's gate open): c and p_d are held wherever the probe goes, nothing is
 * accepted, MODE_CT_LOST and the count of lost ticks; back in contact the reference re-anchors
 * to the surface under the probe and advances again. */
static void contact_loss(void **state)
{
    (void)state;
    const mode_contour_config_t c = cfg(0.002);
    const tframe_config_t tc = tf_cfg();
    tframe_state_t tf;
    mode_contour_state_t st;
    on_face_x(&c, &tc, &tf, &st);
    q24_t pd[2];
    for (int i = 0; i < 50; i++) {
        (void)tframe_step(&tc, &tf, fixconv_q16(20), 0);
        const mode_contour_in_t in = servo_in(&st, &tf, 20, DS, 0.0005);
        (void)mode_contour_step(&c, &st, &in, pd);
    }
    const q24_t held[2] = {pd[0], pd[1]};
    const int64_t path = st.path;
    /* the force drops below tf_f_off: the gate opens, θ is held */
    (void)tframe_step(&tc, &tf, fixconv_q16(1.0), fixconv_q16(0.5));
    assert_false(tf.contact);
    for (int i = 0; i < 20; i++) {
        (void)tframe_step(&tc, &tf, fixconv_q16(1.0), fixconv_q16(0.5));
        mode_contour_in_t in = {.pe = {fixconv_q24(0.44), fixconv_q24(0.003)}, /* off the part */
                                .fn = fixconv_q16(0.5),
                                .cn = FIX_Q30_ONE,
                                .sn = 0,
                                .contact = tf.contact,
                                .ds = fixconv_q24(DS),
                                .depth = fixconv_q24(0.0005)};
        assert_int_equal(mode_contour_step(&c, &st, &in, pd), 0);
        assert_int_equal(st.st & MODE_CT_LOST, MODE_CT_LOST);
        assert_int_equal(pd[0], held[0]);
        assert_int_equal(pd[1], held[1]);
    }
    assert_int_equal(st.lost, 20U);
    assert_true(st.path == path);
    /* contact again: the probe at (0.4502, −0.0006) pressing 20 N: c = p_e − 0.08 mm n, + Δs t */
    (void)tframe_step(&tc, &tf, fixconv_q16(20), 0);
    assert_true(tf.contact);
    const mode_contour_in_t in = {.pe = {fixconv_q24(0.4502), fixconv_q24(-0.0006)},
                                  .fn = fixconv_q16(20),
                                  .cn = FIX_Q30_ONE,
                                  .sn = 0,
                                  .contact = true,
                                  .ds = fixconv_q24(DS),
                                  .depth = 0};
    const q24_t a = mode_contour_step(&c, &st, &in, pd);
    assert_int_equal(st.lost, 0U);
    assert_int_equal(st.st, 0U);
    assert_true(a > 0);
    assert_true(fabs(fixconv_from_q24(st.c[0]) - (0.4502 - 8e-5)) < 2e-7);
}

/* Refusals: k below 513 N/m (1/k does not fit Q40 in 32 bits), lead_max ≤ 0. */
static void config_refused(void **state)
{
    (void)state;
    mode_contour_config_t c;
    assert_int_equal(mode_contour_config(&c, 512, fixconv_q24(0.002)), -1);
    assert_int_equal(mode_contour_config(&c, 0, fixconv_q24(0.002)), -1);
    assert_int_equal(mode_contour_config(&c, 40000, 0), -2);
    assert_int_equal(mode_contour_config(&c, 40000, -1), -2);
    assert_int_equal(mode_contour_config(&c, 513, 1), 0);
    assert_true(c.inv_k > 0);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(tangent_from_force),
        cmocka_unit_test(inward_offset),
        cmocka_unit_test(corner),
        cmocka_unit_test(lead_bounded),
        cmocka_unit_test(contact_loss),
        cmocka_unit_test(config_refused),
    };
    return cmocka_run_group_tests_name("mode_contour", tests, NULL, NULL);
}
