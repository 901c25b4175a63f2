/* test_ctl_equiv.c — the fixed-point controller against the double-precision reference
 * (tests/ref/ctl_ref.cc) over 120 000 ticks of scripted + randomized inputs, and the hash of
 * every output for the determinism check across builds (make test-ctl-determinism).
 *
 * Bound: the joint torque commands agree within one PWM duty step of their joint
 * (τ_full_scale / 32768: 3.3e-3 N·m for joint 1, 1.5e-3 N·m for joint 2 at the defaults), and
 * the quantised duties within 1 LSB. One duty step is the smallest change the amplifier can
 * apply, so a smaller difference cannot change what the motor does by more than the rounding
 * the fixed-point duty itself has; the phase, the fault code and every discrete decision must
 * be identical in every tick.
 *
 * The sequence runs three times: (1) at the parameter table's defaults (the tuned gains, f̂ from
 * the commanded joint velocity: J⁻¹ v̄, the return's q̇_ref); (2) f̂ from the measured velocity
 * at the first sweep's gains (pinned: fc 2/1 N·m, fv 4/2 N·m·s/rad, eps 0.02 rad/s, kp_v 400,
 * ki_v 4000, kp_f 0.3, ki_f 15, kvfb 800, 100 Hz velocity filter); (3) the defaults' gains
 * without friction compensation. The hash covers the three runs.
 *
 * The inputs react to the controller's phase (contact appears some time into the approach,
 * lasts a random time with corners, noise, dropouts and contact losses, then a stop; now and
 * then a force spike trips the supervisor and a reset follows), so every phase and transition
 * is visited many times. The joint trajectories cross the 32-bit encoder counter wrap. */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <cmocka.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "ctl.h"
#include "ctl_ref.h"
#include "fixconv.h"

#define N_TICKS 120000
#define CPR 800000.0

static uint64_t rng_s = 0x243F6A8885A308D3ULL;
static uint64_t rnd(void)
{
    rng_s ^= rng_s << 13;
    rng_s ^= rng_s >> 7;
    rng_s ^= rng_s << 17;
    return rng_s;
}
static double urand(void) { return (double)(rnd() >> 11) / 9007199254740992.0; }
static double nrand(void)
{
    /* sum of 4 uniforms: cheap, bounded, roughly normal (σ ≈ 0.577) */
    return (urand() + urand() + urand() + urand() - 2.0) * 1.732;
}

static uint64_t fnv(uint64_t h, const void *p, size_t n)
{
    const unsigned char *b = p;
    for (size_t i = 0; i < n; i++) {
        h ^= b[i];
        h *= 0x100000001B3ULL;
    }
    return h;
}

static int16_t fcount(double f)
{
    const double c = round(f / 65.0 * 32768.0);
    return (int16_t)(c > 32767 ? 32767 : (c < -32768 ? -32768 : c));
}

static uint64_t hash = 0xCBF29CE484222325ULL;

static void run(const params_t *pp, const char *name)
{
    params_t p = *pp;
    /* The ILC correction is an input of the reference (either index). This script's runs do not
     * retrace one contour, so on the path index (the default ilc_index = 1) it never corrects
     * (measured: largest correction 0 N): the paper's index is pinned so that a correction
     * enters the force loop (worst_ilc > 0.1 below). */
    p.ilc_index = 0;
    rng_s = 0x243F6A8885A308D3ULL; /* the same script for every parameter set */
    ctl_config_t cfg;
    ctl_cfg_error_t e;
    assert_int_equal(ctl_config_from_params(&p, &cfg, &e), 0);
    static ctl_state_t st;
    ctl_init(&cfg, &st);
    ctl_ref_t *ref = ctl_ref_new(&p);
    assert_non_null(ref);
    const double tau_fs[2] = {100 * fixconv_from_q16(p.mot1_kt) * fixconv_from_q16(p.amp1_i_max),
                              100 * fixconv_from_q16(p.mot2_kt) * fixconv_from_q16(p.amp2_i_max)};
    const double bound[2] = {tau_fs[0] / 32768.0, tau_fs[1] / 32768.0};

    /* joint trajectory: q1 crosses 0 (the 32-bit counter wraps there), q2 stays in its range */
    double q[2] = {0.05, 1.2};
    double qv[2] = {0, 0};
    double fdir = 0.0, fmag = 0.0;
    const double bias[2] = {0.8, -0.5};
    int contact_at = -1, stop_at = -1, lost_until = -1, idle_wait = 50, fault_reset_at = -1;
    uint8_t last_phase = CTL_PHASE_IDLE;
    double worst[2] = {0, 0}, worst_duty = 0, worst_theta = 0, worst_fn = 0, worst_ilc = 0;
    long mismatch_phase = 0, visits[6] = {0, 0, 0, 0, 0, 0}, transitions = 0, faults = 0;
    int drop_run = 0;
    int ret_follow = 0; /* this return: the joints follow its reference (else they wander) */
    double q_ref_last[2] = {0, 0};
    for (long t = 0; t < N_TICKS; t++) {
        ctl_outputs_t out;
        ctl_ref_out_t ro;
        ctl_inputs_t in;
        memset(&in, 0, sizeof in);
        in.tick = (uint32_t)(0xFFFF0000U + (uint32_t)t); /* the tick counter wraps too */
        const uint8_t ph = last_phase;
        /* --- the script --- */
        uint8_t cmd = CTL_CMD_NONE;
        if (ph == CTL_PHASE_IDLE) {
            contact_at = stop_at = lost_until = -1;
            fmag = 0;
            if (--idle_wait <= 0) {
                cmd = CTL_CMD_START;
                idle_wait = 50 + (int)(urand() * 300);
                fdir = urand() * 2 * FIXCONV_PI;
            }
        } else if (ph == CTL_PHASE_APPROACH) {
            if (st.sub == 1 && contact_at < 0) {
                contact_at = (int)t + 30 + (int)(urand() * 400);
            }
            if (contact_at >= 0 && t >= contact_at) {
                fmag = fmin(fmag + 0.4, 21.0); /* the force builds up at contact */
            }
            if (urand() < 0.0003) {
                cmd = CTL_CMD_STOP; /* now and then a stop during the tare or the guarded move */
            }
        } else if (ph == CTL_PHASE_TRACK) {
            if (stop_at < 0) {
                stop_at = (int)t + 500 + (int)(urand() * 6000);
            }
            if (t == stop_at) {
                cmd = CTL_CMD_STOP;
            }
            if (lost_until < 0 && urand() < 0.0005) {
                lost_until = (int)t + 20 + (int)(urand() * 100); /* sometimes longer than 50 */
            }
            if (lost_until >= 0 && t < lost_until) {
                fmag = 0.3 * urand();
            } else {
                lost_until = -1;
                fmag = 20.0 + 2.0 * nrand();
                fdir += 0.002 * nrand() + 0.0008;
                if (urand() < 0.0008) {
                    fdir += (urand() < 0.5 ? -1 : 1) * FIXCONV_PI / 2; /* a corner */
                }
            }
            if (urand() < 0.00005) {
                fmag = 70.0; /* a spike: force-limit fault */
            }
            if (urand() < 0.001) {
                cmd = CTL_CMD_START; /* refused while tracking */
            }
        } else if (ph == CTL_PHASE_RETRACT) {
            fmag = fmax(fmag - 0.5, 0.0);
            ret_follow = urand() < 0.6;
        } else if (ph == CTL_PHASE_RETURN) {
            fmag = 0;
            if (urand() < 0.0002) {
                cmd = CTL_CMD_STOP; /* now and then a stop during the return */
            }
        } else {
            if (fault_reset_at < 0) {
                fault_reset_at = (int)t + 100 + (int)(urand() * 200);
                faults++;
            }
            fmag = 0;
            if (t >= fault_reset_at) {
                cmd = CTL_CMD_RESET;
                fault_reset_at = -1;
            }
        }
        /* joint motion: a bounded random walk in velocity (|q̇| < 0.8 rad/s) */
        for (int j = 0; j < 2; j++) {
            qv[j] = 0.995 * qv[j] + 0.01 * nrand();
            qv[j] = fmax(-0.8, fmin(0.8, qv[j]));
            q[j] += qv[j] * 1e-3;
        }
        if (q[1] < 0.4 || q[1] > 2.7) {
            qv[1] = -qv[1];
        }
        if (fabs(q[0]) > 0.5) {
            qv[0] = -qv[0];
        }
        if (ph == CTL_PHASE_RETURN && ret_follow) {
            /* the arm follows the return's reference (ends within home_tol: idle); else it
             * keeps wandering and the return ends by its timeout */
            for (int j = 0; j < 2; j++) {
                q[j] = q_ref_last[j];
                qv[j] = 0;
            }
        }
        in.enc_raw[0] = (uint32_t)(int64_t)llround(q[0] * CPR / (2 * FIXCONV_PI));
        in.enc_raw[1] = (uint32_t)(int64_t)llround(q[1] * CPR / (2 * FIXCONV_PI));
        const double fe[2] = {fmag * cos(fdir), fmag * sin(fdir)};
        in.force_raw[0] = fcount(-fe[0] + bias[0] + 0.03 * nrand());
        in.force_raw[1] = fcount(-fe[1] + bias[1] + 0.03 * nrand());
        in.fresh = CTL_FRESH_ALL;
        if (drop_run < 2 && urand() < 0.01) {
            in.fresh &= (uint8_t)~(1U << (rnd() % 3U)); /* a lost frame now and then */
            drop_run++;
        } else {
            drop_run = 0;
        }
        in.drive_ready = CTL_DRIVE1 | CTL_DRIVE2;
        in.drive_on = CTL_DRIVE1 | CTL_DRIVE2;
        in.cmd = cmd;
        in.mode = CTL_MODE_HYBRID;
        /* --- both controllers --- */
        const int ret_done = st.ret.done;
        const uint32_t ret_done_ticks = st.ret.done_ticks;
        ctl_step(&cfg, &st, &in, &out);
        /* the retrace's reference is an input of the reference (test_ret has its oracle) */
        const double rq[2] = {fixconv_rad_s32((int32_t)out.tm.q_ref[0]),
                              fixconv_rad_s32((int32_t)out.tm.q_ref[1])};
        const double rqd[2] = {fixconv_from_q24(out.tm.qd_ref[0]),
                               fixconv_from_q24(out.tm.qd_ref[1])};
        ctl_ref_set_ret(ref, ret_done, ret_done_ticks, rq, rqd);
        /* the ILC correction is an input of the reference (the ILC has its own references) */
        ctl_ref_set_ilc(ref, fixconv_from_q16(out.tm.fn_ilc));
        ctl_ref_step(ref, &in, &ro);
        worst_ilc = fmax(worst_ilc, fabs(fixconv_from_q16(out.tm.fn_ilc)));
        hash = fnv(hash, &out, sizeof out);
        if (out.phase != last_phase) {
            transitions++;
        }
        last_phase = out.phase;
        visits[out.phase]++;
        if (out.phase == CTL_PHASE_RETURN) {
            for (int j = 0; j < 2; j++) {
                q_ref_last[j] = fixconv_rad_s32((int32_t)out.tm.q_ref[j]); /* [−π, π) */
            }
        }
        if (out.phase != ro.phase || out.fault != ro.fault || out.drive_enable != ro.drive_enable) {
            if (mismatch_phase < 5) {
                print_message("tick %ld: phase %d/%d fault %d/%d (fixed/ref)\n", t, out.phase,
                              ro.phase, out.fault, ro.fault);
            }
            mismatch_phase++;
            continue;
        }
        for (int j = 0; j < 2; j++) {
            const double d = fabs(fixconv_from_q16(out.tm.tau[j]) - ro.tau[j]);
            if (d > worst[j]) {
                worst[j] = d;
                if (getenv("CTL_EQUIV_DEBUG") != NULL && d > 1e-3) {
                    print_message("t %ld j %d d %.4g phase %d qd %.6f/%.6f tau %.5f/%.5f fric %.5f "
                                  "theta %.7f/%.7f u_t %.5f/%.5f u_n %.5f/%.5f gs %.5f/%.5f\n",
                                  t, j, d, out.phase, fixconv_from_q24(out.tm.qd[j]), ro.qd[j],
                                  fixconv_from_q16(out.tm.tau[j]), ro.tau[j],
                                  fixconv_from_q16(out.tm.tau_fric[j]), fixconv_rad(out.tm.theta),
                                  ro.theta, fixconv_from_q16(out.tm.u_t), ro.u_t,
                                  fixconv_from_q16(out.tm.u_n), ro.u_n,
                                  fixconv_from_q16(out.tm.gs_t), ro.gs_t);
                }
            }
            const double dq = fabs((double)out.duty[j] - round(ro.duty[j] * 32768.0));
            worst_duty = fmax(worst_duty, dq);
        }
        if (out.status & CTL_ST_CONTACT) {
            worst_theta = fmax(worst_theta, fabs(fixconv_angle_err(fixconv_rad(out.tm.theta), ro.theta)));
        }
        if (out.phase == CTL_PHASE_TRACK) {
            worst_fn = fmax(worst_fn, fabs(fixconv_from_q16(out.tm.fn) - ro.fn));
        }
    }
    ctl_ref_free(ref);
    print_message("[%s] ticks %d, transitions %ld, faults %ld; ticks idle %ld approach %ld track %ld "
                  "retract %ld fault %ld return %ld\n", name, N_TICKS, transitions, faults, visits[0],
                  visits[1], visits[2], visits[3], visits[4], visits[5]);
    print_message("max |tau_fixed - tau_ref|: j1 %.3g N.m (bound %.3g), j2 %.3g N.m (bound %.3g); "
                  "max duty diff %.0f LSB; theta %.3g rad; fn %.3g N; phase mismatches %ld\n",
                  worst[0], bound[0], worst[1], bound[1], worst_duty, worst_theta, worst_fn,
                  mismatch_phase);
    print_message("largest ILC correction applied: %.3g N\n", worst_ilc);
    assert_int_equal(mismatch_phase, 0);
    assert_true(worst[0] < bound[0]);
    assert_true(worst[1] < bound[1]);
    assert_true(worst_duty <= 1.0);
    /* the script must have exercised everything */
    assert_true(transitions > 50 && faults >= 1);
    for (int k = 0; k < 6; k++) {
        assert_true(visits[k] > 100);
    }
    assert_true(worst_ilc > 0.1); /* the ILC was active in later runs */
}

/* The parameter table's defaults. */
static void equivalence_defaults(void **state)
{
    (void)state;
    params_t p;
    params_defaults(&p);
    run(&p, "defaults");
}

/* Friction compensation on, with the first sweep's gains (pinned: the compensation is what this
 * run compares, whatever the defaults are). */
static void equivalence_friction(void **state)
{
    (void)state;
    params_t p;
    params_defaults(&p);
    p.fc1 = fixconv_q16(2.0);
    p.fc2 = fixconv_q16(1.0);
    p.fv1 = fixconv_q16(4.0);
    p.fv2 = fixconv_q16(2.0);
    p.fric_eps = fixconv_q16(0.02);
    p.fric_src = FRIC_SRC_MEASURED;
    p.kp_v = fixconv_q16(400.0);
    p.ki_v = fixconv_q16(4000.0);
    p.kp_f = fixconv_q16(0.3);
    p.ki_f = fixconv_q16(15.0);
    p.kvfb = fixconv_q16(800.0);
    p.vel_lp_fc = fixconv_q16(100.0);
    run(&p, "friction measured");
}

/* The defaults with the Stribeck hump of the friction compensation on (fh = the plant's
 * fs − fc: 1.5 / 0.75 N·m over 0.02 rad/s): the firmware's exp(−(q̇/vs)²) against exp. */
static void equivalence_stribeck(void **state)
{
    (void)state;
    params_t p;
    params_defaults(&p);
    p.fh1 = fixconv_q16(1.5);
    p.fh2 = fixconv_q16(0.75);
    p.fric_vs = fixconv_q16(0.02);
    run(&p, "friction with Stribeck hump");
}

/* The defaults' gains without friction compensation (the tuned set of docs/tuning.md §3): the
 * path without f̂. */
static void equivalence_no_friction(void **state)
{
    (void)state;
    params_t p;
    params_defaults(&p);
    p.fc1 = 0;
    p.fc2 = 0;
    p.fv1 = 0;
    p.fv2 = 0;
    run(&p, "no friction compensation");
}

/* The defaults with the joint-space quintic return instead of the retrace (ret_retrace = 0):
 * the reference's own trajectory, not an input. */
static void equivalence_quintic_return(void **state)
{
    (void)state;
    params_t p;
    params_defaults(&p);
    p.ret_retrace = 0;
    run(&p, "quintic return");
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(equivalence_defaults),
        cmocka_unit_test(equivalence_friction),
        cmocka_unit_test(equivalence_stribeck),
        cmocka_unit_test(equivalence_no_friction),
        cmocka_unit_test(equivalence_quintic_return),
    };
    const int rc = cmocka_run_group_tests_name("ctl_equiv", tests, NULL, NULL);
    print_message("ctl_equiv hash 0x%016llx\n", (unsigned long long)hash);
    const char *hf = getenv("CTL_HASH_FILE");
    if (hf != NULL) {
        FILE *f = fopen(hf, "w");
        if (f == NULL) {
            perror(hf);
            return 1;
        }
        fprintf(f, "0x%016llx\n", (unsigned long long)hash);
        fclose(f);
    }
    return rc;
}
