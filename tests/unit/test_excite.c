/* test_excite.c — the loop-analysis excitation (firmware/core/excite.h): its lines, amplitude,
 * phases and window against a double-precision oracle and a DFT; its configuration errors; and
 * in the controller: off leaves every output bit unchanged whatever the other exc_* values,
 * set-point mode adds exactly r to fn_ref, disturbance mode adds d along n to the force command. */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <cmocka.h>
#include <math.h>
#include <string.h>

#include "ctl.h"
#include "excite.h"
#include "fixconv.h"

#define P EXC_PERIOD

static exc_config_t cfg_band(double amp, double f0, double f1, double dur, double delay)
{
    exc_config_t c;
    assert_int_equal(exc_config_init(&c, EXC_SETPOINT, fixconv_q16(amp), fixconv_q16(f0),
                                     fixconv_q16(f1), fixconv_q16(dur), fixconv_q16(delay), 1000U),
                     EXC_CFG_OK);
    return c;
}

/* The oracle: Σ a sin(2π k_i m / P − π i (i+1) / L) in double, with the stored a. */
static double oracle(const exc_config_t *c, uint32_t m)
{
    const double a = fixconv_from_q16(c->a_line);
    double s = 0;
    for (unsigned i = 0; i < c->n_lines; i++) {
        const double k = c->k_lo + (double)i * c->stride;
        s += a * sin(2 * FIXCONV_PI * k * m / P - FIXCONV_PI * i * (i + 1.0) / c->n_lines);
    }
    return s;
}

static void lines_and_spectrum(void **state)
{
    (void)state;
    const exc_config_t c = cfg_band(2.0, 2.0, 60.0, 4.0, 0.5);
    /* harmonics of 1000/1024 Hz in [2, 60] Hz: 3 (2.93 Hz) … 61 (59.6 Hz) */
    assert_int_equal(c.k_lo, 3);
    assert_int_equal(c.stride, 1);
    assert_int_equal(c.n_lines, 59);
    assert_int_equal(c.delay_ticks, 500);
    assert_int_equal(c.dur_ticks, 4U * P);
    static double e[P];
    double worst = 0, peak = 0, ss = 0;
    for (uint32_t m = 0; m < P; m++) {
        e[m] = fixconv_from_q16(exc_value(&c, c.delay_ticks + m));
        worst = fmax(worst, fabs(e[m] - oracle(&c, m)));
        peak = fmax(peak, fabs(e[m]));
        ss += e[m] * e[m];
    }
    const double rms = sqrt(ss / P);
    print_message("excite: 59 lines, worst error vs oracle %.3g N, RMS %.4f N, crest %.2f\n", worst,
                  rms, peak / rms);
    assert_true(worst < 2e-5);           /* one rounding of the Q16 sum, sin error 4e-9 */
    assert_true(fabs(rms - 2.0) < 2e-3); /* a = amp √(2/L) */
    assert_true(peak / rms < 2.0);       /* Schroeder phases (equal phases: √(2L) = 10.9) */
    /* DFT over one period: the lines have amplitude a, every other bin is empty (no leakage) */
    const double a = fixconv_from_q16(c.a_line);
    double off_line = 0, on_line = 0;
    for (unsigned k = 1; k < P / 2U; k++) {
        double re = 0, im = 0;
        for (uint32_t m = 0; m < P; m++) {
            re += e[m] * cos(2 * FIXCONV_PI * k * m / P);
            im += e[m] * sin(2 * FIXCONV_PI * k * m / P);
        }
        const double amp = 2.0 * hypot(re, im) / P;
        if (k >= 3U && k <= 61U) {
            on_line = fmax(on_line, fabs(amp - a));
        } else {
            off_line = fmax(off_line, amp);
        }
    }
    print_message("excite: line amplitude error %.2g N, largest bin outside the band %.2g N\n",
                  on_line, off_line);
    assert_true(on_line < 1e-5);
    assert_true(off_line < 1e-5);
}

static void window_and_period(void **state)
{
    (void)state;
    const exc_config_t c = cfg_band(1.0, 5.0, 40.0, 2.2, 1.0); /* 2.2 s → 2 periods */
    assert_int_equal(c.dur_ticks, 2U * P);
    for (uint32_t n = 0; n < c.delay_ticks; n++) {
        assert_int_equal(exc_value(&c, n), 0);
    }
    for (uint32_t m = 0; m < P; m++) {
        assert_int_equal(exc_value(&c, c.delay_ticks + m), exc_value(&c, c.delay_ticks + P + m));
    }
    for (uint32_t n = c.delay_ticks + c.dur_ticks; n < c.delay_ticks + c.dur_ticks + 3000U; n++) {
        assert_int_equal(exc_value(&c, n), 0);
    }
    assert_int_equal(exc_value(&c, UINT32_MAX), 0);
    /* the bound of the header: |e| ≤ L a */
    const double bound = c.n_lines * fixconv_from_q16(c.a_line);
    for (uint32_t m = 0; m < P; m++) {
        assert_true(fabs(fixconv_from_q16(exc_value(&c, c.delay_ticks + m))) <= bound);
    }
    /* a duration below half a period still gives one whole period */
    const exc_config_t c1 = cfg_band(1.0, 5.0, 40.0, 0.0, 0.0);
    assert_int_equal(c1.dur_ticks, P);
}

static void wide_band_stride(void **state)
{
    (void)state;
    /* 1 … 400 Hz: 409 harmonics → every 7th, 59 lines, at most EXC_MAX_LINES */
    const exc_config_t c = cfg_band(3.0, 1.0, 400.0, 1.0, 0.0);
    assert_true(c.n_lines <= EXC_MAX_LINES);
    assert_int_equal(c.k_lo, 2);
    assert_int_equal(c.stride, 7);
    assert_true(c.k_lo + (c.n_lines - 1U) * c.stride <= 409U);
    double ss = 0;
    for (uint32_t m = 0; m < P; m++) {
        const double v = fixconv_from_q16(exc_value(&c, m));
        ss += v * v;
        assert_true(fabs(v - oracle(&c, m)) < 2e-5);
    }
    assert_true(fabs(sqrt(ss / P) - 3.0) < 5e-3);
}

static void config_errors(void **state)
{
    (void)state;
    exc_config_t c;
    const q16_t one = FIX_Q16_ONE;
    /* off: all zero, whatever else is given */
    assert_int_equal(exc_config_init(&c, EXC_OFF, 5 * one, 7 * one, one, -one, -one, 0U),
                     EXC_CFG_OK);
    const exc_config_t zero = {0};
    assert_memory_equal(&c, &zero, sizeof c);
    assert_int_equal(exc_value(&c, 12345U), 0);
    assert_int_equal(exc_config_init(&c, 3U, one, 2 * one, 60 * one, one, 0, 1000U),
                     EXC_CFG_TARGET);
    assert_int_equal(exc_config_init(&c, EXC_SETPOINT, one, 60 * one, 60 * one, one, 0, 1000U),
                     EXC_CFG_BAND);
    assert_int_equal(exc_config_init(&c, EXC_DISTURB, one, 70 * one, 60 * one, one, 0, 1000U),
                     EXC_CFG_BAND);
    /* [2.1, 2.5] Hz holds no harmonic of 0.977 Hz */
    assert_int_equal(
        exc_config_init(&c, EXC_SETPOINT, one, fixconv_q16(2.1), fixconv_q16(2.5), one, 0, 1000U),
        EXC_CFG_BAND);
    assert_int_equal(exc_config_init(&c, EXC_SETPOINT, one, 2 * one, 500 * one, one, 0, 1000U),
                     EXC_CFG_NYQUIST);
    assert_int_equal(exc_config_init(&c, EXC_SETPOINT, one, 2 * one, 499 * one, one, 0, 1000U),
                     EXC_CFG_OK);
}

/* ---- in the controller ------------------------------------------------------------------------ */

typedef struct {
    ctl_config_t cfg;
    ctl_state_t st;
    ctl_outputs_t out;
} ctl_rig_t;

static ctl_rig_t RIG[4];

/* Scripted inputs: the arm at rest at (0.3, 1.6) rad, no force during the tare, then a contact
 * force along 40° that varies (so the loop's terms move); START at tick 0. */
static void rig_step(ctl_rig_t *r, uint32_t k)
{
    ctl_inputs_t in;
    memset(&in, 0, sizeof in);
    in.tick = 1000U + k;
    const double q[2] = {0.3, 1.6};
    for (int j = 0; j < 2; j++) {
        in.enc_raw[j] = (uint32_t)(int64_t)llround(q[j] * 800000.0 / (2 * FIXCONV_PI));
    }
    const double f = (k < 300U) ? 0.0 : 18.0 + 3.0 * sin(0.013 * k);
    const double fr[2] = {-f * cos(0.7), -f * sin(0.7)}; /* the sensor: force ON the probe */
    for (int j = 0; j < 2; j++) {
        in.force_raw[j] = (int16_t)lround(fr[j] / 65.0 * 32768.0);
    }
    in.fresh = CTL_FRESH_ALL;
    in.drive_ready = CTL_DRIVE1 | CTL_DRIVE2;
    in.drive_on = CTL_DRIVE1 | CTL_DRIVE2;
    in.cmd = (k == 0U) ? (uint8_t)CTL_CMD_START : (uint8_t)CTL_CMD_NONE;
    ctl_step(&r->cfg, &r->st, &in, &r->out);
}

static void rig_init(ctl_rig_t *r, const params_t *p)
{
    ctl_cfg_error_t e;
    assert_int_equal(ctl_config_from_params(p, &r->cfg, &e), 0);
    ctl_init(&r->cfg, &r->st);
}

static void in_controller(void **state)
{
    (void)state;
    params_t p;
    params_defaults(&p);
    p.exc_delay = fixconv_q16(0.1);
    rig_init(&RIG[0], &p); /* defaults: off */
    params_t p_off = p;    /* off, with every other exc_* changed */
    p_off.exc_amp = fixconv_q16(7.0);
    p_off.exc_f0 = fixconv_q16(3.0);
    p_off.exc_f1 = fixconv_q16(30.0);
    p_off.exc_dur = fixconv_q16(9.0);
    rig_init(&RIG[1], &p_off);
    params_t p_r = p;
    p_r.exc_mode = EXC_SETPOINT;
    rig_init(&RIG[2], &p_r);
    params_t p_d = p;
    p_d.exc_mode = EXC_DISTURB;
    rig_init(&RIG[3], &p_d);
    unsigned track = 0, excited = 0;
    for (uint32_t k = 0; k < 3000U; k++) {
        for (int i = 0; i < 4; i++) {
            rig_step(&RIG[i], k);
        }
        assert_memory_equal(&RIG[0].out, &RIG[1].out, sizeof RIG[0].out);
        assert_int_equal(RIG[0].out.tm.exc, 0);
        assert_int_equal(RIG[0].out.phase, RIG[2].out.phase);
        if (RIG[2].out.phase != CTL_PHASE_TRACK) {
            assert_int_equal(RIG[2].out.tm.exc, 0);
            assert_int_equal(RIG[3].out.tm.exc, 0);
            /* before the first tracking tick the excited controllers are the plain one */
            if (track == 0U) {
                assert_memory_equal(&RIG[0].out, &RIG[2].out, sizeof RIG[0].out);
                assert_memory_equal(&RIG[0].out, &RIG[3].out, sizeof RIG[0].out);
            }
            continue;
        }
        const uint32_t n = RIG[2].st.phase_ticks - 1U; /* the step has advanced it */
        const q16_t want = exc_value(&RIG[2].cfg.exc, n);
        assert_int_equal(RIG[2].out.tm.exc, want);
        assert_int_equal(RIG[3].out.tm.exc, want);
        /* the inputs are scripted (no closed loop), so the ramp and the ILC's correction are the
         * plain controller's: r adds exactly to fn_ref; d leaves fn_ref alone */
        assert_int_equal(RIG[2].out.tm.fn_ref, RIG[0].out.tm.fn_ref + want);
        assert_int_equal(RIG[3].out.tm.fn_ref, RIG[0].out.tm.fn_ref);
        assert_int_equal(RIG[3].out.tm.u_n, RIG[0].out.tm.u_n);
        /* d is along n at the plant input only: u_n without it, f_cmd = u_t t + (u_n + d) n */
        const ctl_telemetry_t *t = &RIG[3].out.tm;
        const double th = fixconv_rad(t->theta);
        const double un = fixconv_from_q16(t->u_n) + fixconv_from_q16(t->exc);
        const double ut = fixconv_from_q16(t->u_t);
        assert_true(fabs(fixconv_from_q16(t->f_cmd[0]) - (ut * sin(th) + un * cos(th))) < 1e-4);
        assert_true(fabs(fixconv_from_q16(t->f_cmd[1]) - (-ut * cos(th) + un * sin(th))) < 1e-4);
        excited += (want != 0) ? 1U : 0U;
        track++;
    }
    print_message("excite in ctl: %u tracking ticks, %u excited\n", track, excited);
    assert_true(track > 2000U);
    assert_true(excited > 1900U);
}

/* A band the controller cannot make is refused naming the parameter. */
static void ctl_refuses(void **state)
{
    (void)state;
    params_t p;
    params_defaults(&p);
    p.exc_mode = EXC_SETPOINT;
    p.exc_f0 = fixconv_q16(50.0);
    p.exc_f1 = fixconv_q16(40.0);
    ctl_cfg_error_t e;
    assert_int_equal(ctl_config_from_params(&p, &RIG[0].cfg, &e), -1);
    assert_int_equal(e.param, PARAM_EXC_F0);
    assert_int_equal(e.param2, PARAM_EXC_F1);
    assert_non_null(strstr(e.reason, "exc_f1"));
    /* off: the same band is not checked */
    p.exc_mode = EXC_OFF;
    assert_int_equal(ctl_config_from_params(&p, &RIG[0].cfg, &e), 0);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(lines_and_spectrum), cmocka_unit_test(window_and_period),
        cmocka_unit_test(wide_band_stride),   cmocka_unit_test(config_errors),
        cmocka_unit_test(in_controller),      cmocka_unit_test(ctl_refuses),
    };
    return cmocka_run_group_tests_name("excite", tests, NULL, NULL);
}
