/* test_ctl.c — the controller step: every phase transition (incl. contact loss during tracking,
 * re-approach and giving up), bumpless transfer, commands, and each supervisor limit tripping in
 * the very tick it is exceeded with zero duty and the drives disabled.
 *
 * The inputs are scripted (a tiny kinematic harness moves the joints and sets the contact
 * force); the closed loop with the real plant is the HIL's job. */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <cmocka.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "ctl.h"
#include "ctl_ref.h"
#include "fixconv.h"

#define CPR 800000.0

typedef struct {
    params_t p;
    ctl_config_t cfg;
    ctl_state_t st;
    ctl_outputs_t out, prev;
    uint32_t tick;
    double q[2];       /* joint angles the harness reports [rad] */
    double f_env[2];   /* force of the probe on the workpiece [N] */
    double bias[2];    /* sensor bias [N] (sensor frame: force on the probe) */
    uint8_t fresh;
    uint8_t drive_ready;
    uint8_t drive_on; /* Enabled bits the drives report */
    uint8_t mode; /* ctl_inputs_t.mode sent every tick */
} rig_t;

static rig_t R;

static void rig_init(rig_t *r, const params_t *p)
{
    memset(r, 0, sizeof *r);
    r->p = *p;
    ctl_cfg_error_t e;
    assert_int_equal(ctl_config_from_params(&r->p, &r->cfg, &e), 0);
    ctl_init(&r->cfg, &r->st);
    r->tick = 1000;
    r->q[0] = 0.3;
    r->q[1] = 1.6;
    r->bias[0] = 0.8;
    r->bias[1] = -0.5;
    r->fresh = CTL_FRESH_ALL;
    r->drive_ready = CTL_DRIVE1 | CTL_DRIVE2;
    r->drive_on = CTL_DRIVE1 | CTL_DRIVE2;
}

static void rig_defaults(void)
{
    params_t p;
    params_defaults(&p);
    rig_init(&R, &p);
}

/* The defaults with the joint-space quintic return (ret_retrace = 0) instead of the retrace. */
static void rig_quintic(void)
{
    params_t p;
    params_defaults(&p);
    p.ret_retrace = 0;
    rig_init(&R, &p);
}

static int16_t fcount(double f)
{
    const double c = round(f / 65.0 * 32768.0);
    return (int16_t)(c > 32767 ? 32767 : (c < -32768 ? -32768 : c));
}

static void step(uint8_t cmd)
{
    ctl_inputs_t in;
    memset(&in, 0, sizeof in);
    in.tick = R.tick++;
    for (int j = 0; j < 2; j++) {
        in.enc_raw[j] = (uint32_t)(int64_t)llround(R.q[j] * CPR / (2 * FIXCONV_PI));
        /* the sensor reports the force ON the probe: −f_env, plus its bias */
        in.force_raw[j] = fcount(-R.f_env[j] + R.bias[j]);
    }
    in.fresh = R.fresh;
    in.drive_ready = R.drive_ready;
    in.drive_on = R.drive_on;
    in.cmd = cmd;
    in.mode = R.mode;
    R.prev = R.out;
    ctl_step(&R.cfg, &R.st, &in, &R.out);
}

static void steps(int n)
{
    for (int k = 0; k < n; k++) {
        step(CTL_CMD_NONE);
    }
}

/* Move the joints to q at most 2 mrad a tick (2 rad/s, under sup_qd_max) until there or a fault
 * latches: a joint that is set somewhere else in one tick is an encoder jump (ENC_JUMP). */
static void glide_to(double q0, double q1)
{
    const double q[2] = {q0, q1};
    for (int k = 0; k < 100000 && (fabs(R.q[0] - q0) > 1e-12 || fabs(R.q[1] - q1) > 1e-12); k++) {
        for (int j = 0; j < 2; j++) {
            const double d = q[j] - R.q[j];
            R.q[j] += d > 0.002 ? 0.002 : (d < -0.002 ? -0.002 : d);
        }
        step(CTL_CMD_NONE);
        if (R.out.fault != SUP_FAULT_NONE) {
            break;
        }
    }
}

/* Move the tip by (dx, dy) [m] over n ticks (IK, elbow +1). */
static void move_tip(double dx, double dy, int n)
{
    double x, y, j[2][2];
    ctl_ref_fk(0.33, 0.33, R.q[0], R.q[1], &x, &y, j);
    for (int k = 1; k <= n; k++) {
        ctl_ref_ik(0.33, 0.33, x + dx * k / n, y + dy * k / n, 1, &R.q[0], &R.q[1]);
        step(CTL_CMD_NONE);
    }
}

static void set_force_dir(double mag, double ang)
{
    R.f_env[0] = mag * cos(ang);
    R.f_env[1] = mag * sin(ang);
}

/* START → approach (tare) → guarded move → track. */
static void to_track(void)
{
    step(CTL_CMD_START);
    assert_int_equal(R.out.phase, CTL_PHASE_APPROACH);
    assert_true(R.out.status & CTL_ST_TARING);
    /* the tare averages the fs_tare_ticks samples after the START tick */
    steps((int)R.p.fs_tare_ticks - 1);
    assert_int_equal(R.out.tm.sub, 0);
    step(CTL_CMD_NONE);
    assert_int_equal(R.out.phase, CTL_PHASE_APPROACH);
    assert_int_equal(R.out.tm.sub, 1); /* the tare completed in this tick */
    /* the bias was removed: the tared force is ~0 */
    assert_true(fabs(fixconv_from_q16(R.out.tm.fmag)) < 0.01);
    steps(20);
    assert_int_equal(R.out.phase, CTL_PHASE_APPROACH);
    assert_int_equal(R.out.drive_enable, CTL_DRIVE1 | CTL_DRIVE2);
    assert_true(R.out.tm.u_n > 0); /* pushing along the approach direction */
    set_force_dir(6.0, 0.0);       /* contact along app_dir = +x */
    steps((int)R.p.app_contact_ticks - 1);
    assert_int_equal(R.out.phase, CTL_PHASE_APPROACH);
    step(CTL_CMD_NONE);
    assert_int_equal(R.out.phase, CTL_PHASE_TRACK);
}

/* The arm follows the return's reference (one tick behind, at most 1 rad/s) until the phase
 * changes. */
static void follow_return(int max_ticks)
{
    for (int n = 0; n < max_ticks && R.out.phase == CTL_PHASE_RETURN; n++) {
        for (int j = 0; j < 2; j++) {
            const double d = fixconv_rad_s32((int32_t)(R.out.tm.q_ref[j] - fixconv_bang(R.q[j])));
            R.q[j] += fmax(-1e-3, fmin(1e-3, d));
        }
        step(CTL_CMD_NONE);
    }
}

/* The arm backs away along −x (the contact normal of these rigs) at 20 mm/s for as long as the
 * retract runs, as the arm would follow the retract's command, and stops when the retract ends
 * (moving on would drag the joints away from the return's reference one tick behind, an
 * artefact of the rig that stiff return gains answer with a torque fault). */
static void retract_until_return(void)
{
    for (int k = 0; k < 1000 && R.out.phase == CTL_PHASE_RETRACT; k++) {
        move_tip(-0.00002, 0, 1);
    }
}

static void full_cycle(void **state)
{
    (void)state;
    rig_defaults();
    step(CTL_CMD_NONE);
    assert_int_equal(R.out.phase, CTL_PHASE_IDLE);
    assert_int_equal(R.out.drive_enable, 0);
    assert_int_equal(R.out.duty[0], 0);
    to_track();
    /* bumpless approach → track: the normal command continues (within one PI increment) */
    assert_true(fabs(fixconv_from_q16(R.out.tm.u_n) - fixconv_from_q16(R.prev.tm.u_n)) < 0.05);
    /* the force set-point ramps from the contact force up to fn_set */
    assert_true(fabs(fixconv_from_q16(R.out.tm.fn_ref) - 6.0) < 0.3);
    set_force_dir(20.0, 0.0);
    steps(200);
    assert_int_equal(R.out.phase, CTL_PHASE_TRACK);
    assert_true(fabs(fixconv_from_q16(R.out.tm.fn_ref) - 20.0) < 1e-3);
    assert_true(fabs(fixconv_from_q16(R.out.tm.fn) - 20.0) < 0.01);
    assert_true(R.out.status & CTL_ST_CONTACT);
    /* the tangential set-point ramps to vt_set */
    assert_true(fabs(fixconv_from_q24(R.out.tm.vt_ref) - 0.02) < 1e-6);
    /* STOP → retract (bumpless), then the arm moves 11 mm away along −n → idle, drives off */
    step(CTL_CMD_STOP);
    assert_int_equal(R.out.phase, CTL_PHASE_RETRACT);
    assert_true(fabs(fixconv_from_q16(R.out.tm.u_n) - fixconv_from_q16(R.prev.tm.u_n)) < 0.5);
    set_force_dir(0, 0);
    move_tip(-0.0095, 0, 500);
    assert_int_equal(R.out.phase, CTL_PHASE_RETRACT);
    move_tip(-0.001, 0, 50);
    /* the retract ends in the return to the start pose (home_enable = 1 by default) */
    assert_int_equal(R.out.phase, CTL_PHASE_RETURN);
    follow_return(100000);
    assert_int_equal(R.out.phase, CTL_PHASE_IDLE);
    assert_int_equal(R.out.drive_enable, 0);
    assert_int_equal(R.out.duty[0], 0);
    assert_int_equal(R.out.duty[1], 0);
    /* and it can start again */
    step(CTL_CMD_START);
    assert_int_equal(R.out.phase, CTL_PHASE_APPROACH);
}

/* Start → track → STOP → retract (tip moved 11 mm back) → RETURN. */
static void to_return(void)
{
    to_track();
    set_force_dir(20.0, 0.0);
    steps(50);
    step(CTL_CMD_STOP);
    assert_int_equal(R.out.phase, CTL_PHASE_RETRACT);
    set_force_dir(0, 0);
    retract_until_return();
    assert_int_equal(R.out.phase, CTL_PHASE_RETURN);
}

/* The retrace wired into the phases: tracking runs 40 mm along −y against a wall along +x (the
 * contact normal), STOP, retract 11 mm along −x, return. The return's reference (forward
 * kinematics of tm.q_ref) comes back to the offset path x = x_wall − ret_clear and runs along
 * it to the start: while it is more than 1 mm from the start's y it never comes closer to the
 * wall than ret_clear (− 0.1 mm), and its distance to the start only shrinks after the first
 * segment; the return ends in idle at the start pose. The quintic (ret_retrace = 0) on the
 * same run cuts the corner towards the wall: the check fails for it. Returns the number of
 * return ticks that came closer to the wall than ret_clear − 0.1 mm away from the start. */
static int retrace_run(int retrace)
{
    params_t p;
    params_defaults(&p);
    p.ret_retrace = retrace;
    rig_init(&R, &p);
    double xw, yw, jj[2][2];
    ctl_ref_fk(0.33, 0.33, R.q[0], R.q[1], &xw, &yw, jj); /* the start = the contact point */
    to_track();
    set_force_dir(20.0, 0.0);
    move_tip(0, -0.040, 2000);
    assert_int_equal(R.out.phase, CTL_PHASE_TRACK);
    step(CTL_CMD_STOP);
    set_force_dir(0, 0);
    retract_until_return();
    assert_int_equal(R.out.phase, CTL_PHASE_RETURN);
    const double clear = fixconv_from_q24(p.ret_clear);
    int close = 0;
    int first_seg = 1;
    double last_dy = 1e9;
    for (int n = 0; n < 100000 && R.out.phase == CTL_PHASE_RETURN; n++) {
        double x, y;
        ctl_ref_fk(0.33, 0.33, fixconv_rad_s32((int32_t)R.out.tm.q_ref[0]),
                   fixconv_rad_s32((int32_t)R.out.tm.q_ref[1]), &x, &y, jj);
        const double dy = fabs(y - yw);
        if (dy > 0.001 && x > xw - clear + 1e-4) {
            close++;
        }
        if (retrace) {
            if (first_seg && x > xw - clear - 1e-4) {
                first_seg = 0; /* at the offset path */
            }
            if (!first_seg) {
                assert_true(dy <= last_dy + 1e-6);
                last_dy = dy;
            }
        }
        for (int j = 0; j < 2; j++) {
            const double d = fixconv_rad_s32((int32_t)(R.out.tm.q_ref[j] - fixconv_bang(R.q[j])));
            R.q[j] += fmax(-1e-3, fmin(1e-3, d));
        }
        step(CTL_CMD_NONE);
    }
    assert_int_equal(R.out.phase, CTL_PHASE_IDLE);
    assert_false(R.out.status & CTL_ST_RETURN_TIMEOUT);
    if (retrace) {
        assert_true(R.st.ret.n > 30U); /* a waypoint per mm of the 40 mm */
    }
    return close;
}

static void retrace_wiring(void **state)
{
    (void)state;
    const int close_retrace = retrace_run(1);
    const int close_quintic = retrace_run(0);
    print_message("return ticks closer to the wall than ret_clear away from the start: retrace "
                  "%d, quintic %d\n", close_retrace, close_quintic);
    assert_int_equal(close_retrace, 0);
    assert_true(close_quintic > 0);
}

/* The quintic return (ret_retrace = 0) from the retract's end to the start pose: bumpless first
 * tick, a quintic whose
 * peak joint speed is home_qd_max, idle once at the pose; the next START keeps the pose. */
static void retract_return_idle(void **state)
{
    (void)state;
    rig_quintic();
    const double q0[2] = {R.q[0], R.q[1]}; /* the start pose (the pose at START) */
    to_return();
    /* bumpless: the first return tick commands the retract's last torque */
    for (int j = 0; j < 2; j++) {
        assert_true(fabs(fixconv_from_q16(R.out.tm.tau[j]) - fixconv_from_q16(R.prev.tm.tau[j])) <
                    1e-3);
    }
    assert_int_equal(R.out.drive_enable, CTL_DRIVE1 | CTL_DRIVE2);
    /* planned duration: 1.875 · max |Δq| / home_qd_max */
    const double dq[2] = {q0[0] - R.q[0], q0[1] - R.q[1]};
    const double vmax = fixconv_from_q16(R.p.home_qd_max);
    const double t_plan = 1.875 * fmax(fabs(dq[0]), fabs(dq[1])) / vmax;
    assert_true(fabs(dq[1]) > 0.01); /* the retract moved the arm */
    assert_true(fabs((double)R.st.ret_T - ceil(t_plan * 1000.0)) <= 1.0);
    /* the arm follows the reference exactly: speed bounded, ends at the pose */
    double peak = 0;
    int n = 0;
    while (R.out.phase == CTL_PHASE_RETURN && n < 100000) {
        for (int j = 0; j < 2; j++) {
            const double qr = fixconv_rad_s32((int32_t)R.out.tm.q_ref[j]);
            peak = fmax(peak, fabs(qr - R.q[j]) * 1000.0); /* reference speed [rad/s] */
            R.q[j] = qr;
        }
        step(CTL_CMD_NONE);
        n++;
    }
    assert_int_equal(R.out.phase, CTL_PHASE_IDLE);
    assert_false(R.out.status & CTL_ST_RETURN_TIMEOUT);
    assert_true(peak <= vmax * 1.001 && peak > vmax * 0.95);
    /* idle after the trajectory ended and the estimated speed fell below home_qd_tol */
    assert_true(n >= (int)R.st.ret_T);
    assert_true(n < (int)R.st.ret_T + 200);
    /* at the start pose within the encoder quantisation (7.9e-6 rad per count) */
    assert_true(fabs(R.q[0] - q0[0]) < 1e-5 && fabs(R.q[1] - q0[1]) < 1e-5);
    /* a START within home_tol keeps the start pose; one far from it captures a new one */
    const bang_t h0 = R.st.home_q[0];
    R.q[0] += 0.5 * fixconv_from_q16(R.p.home_tol);
    step(CTL_CMD_START);
    assert_int_equal(R.out.phase, CTL_PHASE_APPROACH);
    assert_int_equal(R.st.home_q[0], h0);
    step(CTL_CMD_STOP); /* during the tare: straight to idle, no retract, no return */
    assert_int_equal(R.out.phase, CTL_PHASE_IDLE);
    for (int k = 0; k < 100; k++) {
        R.q[0] += 0.0005; /* 0.5 rad/s for 0.1 s */
        step(CTL_CMD_NONE);
    }
    steps(100);
    step(CTL_CMD_START);
    assert_int_equal(R.out.phase, CTL_PHASE_APPROACH);
    assert_true(fabs(fixconv_angle_err(fixconv_rad(R.st.home_q[0]), R.q[0])) < 1e-5);
}

/* home_enable = 0: the old behaviour, retract → idle. */
static void return_disabled(void **state)
{
    (void)state;
    params_t p;
    params_defaults(&p);
    p.home_enable = 0;
    rig_init(&R, &p);
    to_track();
    step(CTL_CMD_STOP);
    set_force_dir(0, 0);
    move_tip(-0.011, 0, 550);
    assert_int_equal(R.out.phase, CTL_PHASE_IDLE);
    assert_int_equal(R.out.drive_enable, 0);
}

/* The arm does not move (quintic return): the return ends by its timeout (trajectory +
 * home_settle) in idle
 * with CTL_ST_RETURN_TIMEOUT latched until the next START. */
static void return_timeout(void **state)
{
    (void)state;
    rig_quintic();
    to_return();
    const int limit = (int)R.st.ret_T + (int)R.cfg.home_settle_ticks;
    assert_true(R.cfg.home_settle_ticks == 2000U); /* 2 s at 1 kHz */
    steps(limit - 1);
    assert_int_equal(R.out.phase, CTL_PHASE_RETURN);
    assert_true(R.out.tm.tau[1] != 0); /* pushing towards the pose */
    assert_false(R.out.status & CTL_ST_RETURN_TIMEOUT);
    step(CTL_CMD_NONE);
    assert_int_equal(R.out.phase, CTL_PHASE_IDLE);
    assert_true(R.out.status & CTL_ST_RETURN_TIMEOUT);
    assert_int_equal(R.out.fault, SUP_FAULT_NONE);
    assert_int_equal(R.out.drive_enable, 0);
    steps(10);
    assert_true(R.out.status & CTL_ST_RETURN_TIMEOUT);
    step(CTL_CMD_START);
    assert_false(R.out.status & CTL_ST_RETURN_TIMEOUT);
}

/* STOP during the return: idle at once (drives off in that tick); other commands refused. */
static void stop_during_return(void **state)
{
    (void)state;
    rig_defaults();
    to_return();
    steps(5);
    step(CTL_CMD_START);
    assert_int_equal(R.out.phase, CTL_PHASE_RETURN);
    assert_true(R.out.status & CTL_ST_REFUSED);
    step(CTL_CMD_RESET);
    assert_true(R.out.status & CTL_ST_REFUSED);
    step(CTL_CMD_STOP);
    assert_int_equal(R.out.phase, CTL_PHASE_IDLE);
    assert_int_equal(R.out.drive_enable, 0);
    assert_int_equal(R.out.duty[0], 0);
    assert_int_equal(R.out.duty[1], 0);
}

/* The supervisor acts during the return: a drive fault, a workspace limit. */
static void fault_during_return(void **state)
{
    (void)state;
    rig_defaults();
    to_return();
    steps(3);
    R.drive_ready = CTL_DRIVE1;
    step(CTL_CMD_NONE);
    assert_int_equal(R.out.phase, CTL_PHASE_FAULT);
    assert_int_equal(R.out.fault, SUP_FAULT_DRIVE);
    assert_int_equal(R.out.drive_enable, 0);
    /* q2 set beyond q2_max = 165 deg in one tick: an encoder jump, which trips first */
    rig_defaults();
    to_return();
    steps(3);
    R.q[1] = 3.0;
    step(CTL_CMD_NONE);
    assert_int_equal(R.out.phase, CTL_PHASE_FAULT);
    assert_int_equal(R.out.fault, SUP_FAULT_ENC_JUMP);
    assert_int_equal(R.out.drive_enable, 0);
    /* the same with ENC_JUMP out of the way (sup_enc_jump at its maximum, 0.3 rad a tick: q2
     * taken there in steps of 0.25 rad) */
    params_t p;
    params_defaults(&p);
    p.sup_enc_jump = 100;
    rig_init(&R, &p);
    to_return();
    steps(3);
    for (int k = 0; k < 20 && R.out.fault == SUP_FAULT_NONE; k++) {
        R.q[1] = fmin(R.q[1] + 0.25, 3.0);
        step(CTL_CMD_NONE);
    }
    step(CTL_CMD_NONE);
    assert_int_equal(R.out.phase, CTL_PHASE_FAULT);
    assert_int_equal(R.out.drive_enable, 0);
    assert_true(R.out.fault == SUP_FAULT_WORKSPACE || R.out.fault == SUP_FAULT_VELOCITY);
}

/* Contact loss during tracking: θ is held, after trk_lost_ticks the controller re-approaches
 * along the held normal without a new tare; contact again → track. After trk_reapproach_max
 * re-approaches the next loss gives up (retract, GIVEN_UP). */
static void contact_loss_reapproach(void **state)
{
    (void)state;
    rig_defaults();
    to_track();
    set_force_dir(20.0, 0.4);
    steps(300);
    const bang_t theta = R.out.tm.theta;
    assert_true(fabs(fixconv_angle_err(fixconv_rad(theta), 0.4)) < 1e-4);
    for (int k = 0; k < R.p.trk_reapproach_max; k++) {
        set_force_dir(0.5, 2.0); /* lost: below tf_f_off, direction meaningless */
        steps((int)R.p.trk_lost_ticks - 1);
        assert_int_equal(R.out.phase, CTL_PHASE_TRACK);
        assert_int_equal(R.out.tm.theta, theta); /* held */
        step(CTL_CMD_NONE);
        assert_int_equal(R.out.phase, CTL_PHASE_APPROACH);
        assert_int_equal(R.out.tm.sub, 1); /* no tare */
        assert_true(R.out.status & CTL_ST_REAPPROACH);
        assert_int_equal(R.out.tm.reapproaches, k + 1);
        /* bumpless track → approach */
        assert_true(fabs(fixconv_from_q16(R.out.tm.u_n) - fixconv_from_q16(R.prev.tm.u_n)) < 0.5);
        assert_true(R.out.tm.vn_ref > 0);
        steps(10);
        set_force_dir(20.0, 0.4);
        steps((int)R.p.app_contact_ticks);
        assert_int_equal(R.out.phase, CTL_PHASE_TRACK);
        steps(100);
    }
    set_force_dir(0.0, 0.0);
    steps((int)R.p.trk_lost_ticks);
    assert_int_equal(R.out.phase, CTL_PHASE_RETRACT);
    assert_true(R.out.status & CTL_ST_GIVEN_UP);
}

/* Guarded move without contact: after app_max_dist of travel → retract with NO_CONTACT; a
 * retract that cannot move ends by its timeout (RET_TIMEOUT) in idle. */
static void approach_without_contact(void **state)
{
    (void)state;
    rig_defaults();
    step(CTL_CMD_START);
    steps((int)R.p.fs_tare_ticks);
    assert_int_equal(R.out.tm.sub, 1);
    move_tip(0.099, 0, 1000);
    assert_int_equal(R.out.phase, CTL_PHASE_APPROACH);
    move_tip(0.002, 0, 20);
    assert_int_equal(R.out.phase, CTL_PHASE_RETRACT);
    assert_true(R.out.status & CTL_ST_NO_CONTACT);
    steps((int)R.cfg.ret_timeout_ticks - 21);
    assert_int_equal(R.out.phase, CTL_PHASE_RETRACT);
    steps(21);
    assert_int_equal(R.out.phase, CTL_PHASE_RETURN); /* then back to the start pose */
    assert_true(R.out.status & CTL_ST_RET_TIMEOUT);
    follow_return(100000);
    assert_int_equal(R.out.phase, CTL_PHASE_IDLE);
    assert_true(R.out.status & CTL_ST_RET_TIMEOUT);
}

/* STOP during the tare → idle (nothing moved); STOP during the guarded move → retract;
 * trk_len reached → retract with TRACK_DONE. */
static void stop_and_track_length(void **state)
{
    (void)state;
    rig_defaults();
    step(CTL_CMD_START);
    steps(10);
    step(CTL_CMD_STOP);
    assert_int_equal(R.out.phase, CTL_PHASE_IDLE);
    assert_int_equal(R.out.drive_enable, 0);
    step(CTL_CMD_START);
    steps(300);
    step(CTL_CMD_STOP);
    assert_int_equal(R.out.phase, CTL_PHASE_RETRACT);
    params_t p;
    params_defaults(&p);
    p.trk_len = fixconv_q24(0.005);
    rig_init(&R, &p);
    to_track();
    set_force_dir(20.0, 0.0);
    /* slide along y (tangent of a normal along +x is (0, −1)) at 20 mm/s */
    for (int k = 0; k < 300 && R.out.phase == CTL_PHASE_TRACK; k++) {
        move_tip(0, -0.00002, 1);
    }
    assert_int_equal(R.out.phase, CTL_PHASE_RETRACT);
    assert_true(R.out.status & CTL_ST_TRACK_DONE);
    assert_true(fixconv_from_q24(R.out.tm.path) >= 0.005 - 1e-5);
    assert_true(fixconv_from_q24(R.out.tm.path) < 0.0052);
}

/* Commands in the wrong phase are refused and say so; a wrong mode is refused. */
static void commands(void **state)
{
    (void)state;
    rig_defaults();
    ctl_inputs_t in;
    memset(&in, 0, sizeof in);
    step(CTL_CMD_STOP);
    assert_true(R.out.status & CTL_ST_REFUSED);
    assert_int_equal(R.out.phase, CTL_PHASE_IDLE);
    /* START with an unknown mode */
    in.tick = R.tick++;
    in.fresh = CTL_FRESH_ALL;
    in.drive_ready = 3;
    in.cmd = CTL_CMD_START;
    in.mode = 11; /* modes 0..10 exist */
    in.enc_raw[0] = (uint32_t)llround(R.q[0] * CPR / (2 * FIXCONV_PI));
    in.enc_raw[1] = (uint32_t)llround(R.q[1] * CPR / (2 * FIXCONV_PI));
    ctl_step(&R.cfg, &R.st, &in, &R.out);
    assert_true(R.out.status & CTL_ST_REFUSED);
    assert_int_equal(R.out.phase, CTL_PHASE_IDLE);
    step(CTL_CMD_START);
    step(CTL_CMD_START);
    assert_true(R.out.status & CTL_ST_REFUSED);
    assert_int_equal(R.out.phase, CTL_PHASE_APPROACH);
    /* START outside the workspace → fault, not a move */
    rig_defaults();
    R.q[1] = 0.05;
    step(CTL_CMD_START);
    assert_int_equal(R.out.phase, CTL_PHASE_FAULT);
    assert_int_equal(R.out.fault, SUP_FAULT_WORKSPACE);
    assert_int_equal(R.out.drive_enable, 0);
    step(CTL_CMD_START);
    assert_true(R.out.status & CTL_ST_REFUSED);
    R.q[1] = 1.6;
    step(CTL_CMD_RESET);
    assert_int_equal(R.out.phase, CTL_PHASE_IDLE);
    assert_int_equal(R.out.fault, SUP_FAULT_NONE);
}

/* Each supervisor limit: in the tick it is exceeded the fault is latched with its code, the
 * duty is zero and the drives are disabled; the tick before was still running. */
static void expect_trip(sup_fault_t code)
{
    assert_int_equal(R.prev.fault, SUP_FAULT_NONE);
    assert_int_not_equal(R.prev.drive_enable, 0);
    assert_int_equal(R.out.fault, code);
    assert_int_equal(R.out.phase, CTL_PHASE_FAULT);
    assert_int_equal(R.out.drive_enable, 0);
    assert_int_equal(R.out.duty[0], 0);
    assert_int_equal(R.out.duty[1], 0);
    /* latched: stays until RESET even when the cause is gone */
    step(CTL_CMD_STOP);
    assert_int_equal(R.out.phase, CTL_PHASE_FAULT);
    assert_int_equal(R.out.duty[0], 0);
}

/* The supervisor tests pin the controller gains (the first sweep's: kp_v 400, ki_v 4000, kp_f
 * 0.3, ki_f 15, kvfb 800, friction compensation of the measured velocity): they test the
 * limits, not the gains. Their
 * rig does not follow the torque, so what the law commands there depends on the gains: the
 * torque case's 10 N.m limit is crossed on joint 1 after about 200 ticks with these gains, while
 * with the tuned defaults the command settles at 9.0 N.m and nothing trips. */
static void sup_params(params_t *p)
{
    params_defaults(p);
    p->kp_v = fixconv_q16(400.0);
    p->ki_v = fixconv_q16(4000.0);
    p->kp_f = fixconv_q16(0.3);
    p->ki_f = fixconv_q16(15.0);
    p->kvfb = fixconv_q16(800.0);
    p->vel_lp_fc = fixconv_q16(100.0);
    p->fc1 = fixconv_q16(2.0);
    p->fc2 = fixconv_q16(1.0);
    p->fv1 = fixconv_q16(4.0);
    p->fv2 = fixconv_q16(2.0);
    p->fric_eps = fixconv_q16(0.02);
    p->fric_src = FRIC_SRC_MEASURED;
}

static void tracking_rig(void)
{
    params_t p;
    sup_params(&p);
    rig_init(&R, &p);
    to_track();
    set_force_dir(20.0, 0.0);
    steps(100);
    assert_int_equal(R.out.phase, CTL_PHASE_TRACK);
    assert_int_not_equal(R.out.duty[0], 0);
}

static void supervisor_limits(void **state)
{
    (void)state;
    /* force */
    tracking_rig();
    set_force_dir(60.2, 0.0);
    step(CTL_CMD_NONE);
    expect_trip(SUP_FAULT_FORCE);
    assert_true(fixconv_from_q16(R.out.tm.fault_value) > 60.0);
    /* velocity: the joint starts moving at 1 rad/s; trips in the first tick |q̇| > 0.5 rad/s */
    params_t pv;
    sup_params(&pv);
    pv.sup_qd_max = fixconv_q16(0.5);
    rig_init(&R, &pv);
    to_track();
    set_force_dir(20.0, 0.0);
    steps(100);
    for (int k = 0; k < 100 && R.out.fault == SUP_FAULT_NONE; k++) {
        R.q[0] += 0.001;
        step(CTL_CMD_NONE);
        if (R.out.fault == SUP_FAULT_NONE) {
            assert_true(fabs(fixconv_from_q24(R.out.tm.qd[0])) <= 0.5);
        }
    }
    expect_trip(SUP_FAULT_VELOCITY);
    assert_true(fixconv_from_q24(R.out.tm.qd[0]) > 0.5);
    /* workspace: q2 moves slowly (0.2 rad/s) below q2_min = 10° */
    sup_params(&pv);
    rig_init(&R, &pv);
    R.q[1] = 0.18;
    to_track();
    set_force_dir(20.0, 0.0);
    steps(100);
    const double q2min = 10.0 * FIXCONV_PI / 180.0;
    for (int k = 0; k < 1000 && R.out.fault == SUP_FAULT_NONE; k++) {
        R.q[1] -= 0.0002;
        step(CTL_CMD_NONE);
        if (R.out.fault == SUP_FAULT_NONE) {
            assert_true(fixconv_rad(R.out.tm.q[1]) >= q2min);
        }
    }
    assert_true(fixconv_rad(R.out.tm.q[1]) < q2min);
    expect_trip(SUP_FAULT_WORKSPACE);
    assert_int_equal(R.out.tm.fault_joint, 1);
    /* stale encoder: 3 missing samples are held, the 4th trips */
    tracking_rig();
    R.fresh = CTL_FRESH_ALL & ~CTL_FRESH_ENC2;
    steps(3);
    assert_int_equal(R.out.fault, SUP_FAULT_NONE);
    step(CTL_CMD_NONE);
    expect_trip(SUP_FAULT_STALE_ENC);
    /* stale force */
    tracking_rig();
    R.fresh = CTL_FRESH_ENC1 | CTL_FRESH_ENC2;
    steps(3);
    step(CTL_CMD_NONE);
    expect_trip(SUP_FAULT_STALE_FORCE);
    /* watchdog: a tick skipped by more than sup_wd_ticks */
    tracking_rig();
    R.tick += 2;
    step(CTL_CMD_NONE);
    expect_trip(SUP_FAULT_WATCHDOG);
    assert_int_equal(R.out.tm.fault_value, 3);
    /* drive not ready */
    tracking_rig();
    R.drive_ready = CTL_DRIVE1;
    step(CTL_CMD_NONE);
    expect_trip(SUP_FAULT_DRIVE);
    assert_int_equal(R.out.tm.fault_joint, 1);
    /* torque: a limit below what the law commands */
    params_t p;
    sup_params(&p);
    p.sup_tau1_max = fixconv_q16(10.0);
    rig_init(&R, &p);
    to_track();
    set_force_dir(20.0, 0.0);
    for (int k = 0; k < 2000 && R.out.fault == SUP_FAULT_NONE; k++) {
        step(CTL_CMD_NONE);
        if (R.out.fault == SUP_FAULT_NONE) {
            assert_true(fabs(fixconv_from_q16(R.out.tm.tau[0])) <= 10.0);
        }
    }
    expect_trip(SUP_FAULT_TORQUE);
    /* the latched record says why (expect_trip stepped once more: the torque is now 0) */
    assert_true(fabs(fixconv_from_q16(R.out.tm.fault_value)) > 10.0);
    assert_int_equal(R.out.tm.tau[0], 0);
    assert_int_equal(R.out.tm.fault_joint, 0);
    /* tare: a bias above fs_tare_max at the end of the tare */
    sup_params(&p);
    rig_init(&R, &p);
    R.bias[0] = 6.0;
    step(CTL_CMD_START);
    steps((int)R.p.fs_tare_ticks - 1);
    assert_int_equal(R.out.fault, SUP_FAULT_NONE);
    step(CTL_CMD_NONE);
    expect_trip(SUP_FAULT_TARE);
    /* reset → idle; it then starts normally */
    R.bias[0] = 0.8;
    step(CTL_CMD_RESET);
    assert_int_equal(R.out.phase, CTL_PHASE_IDLE);
    step(CTL_CMD_START);
    assert_int_equal(R.out.phase, CTL_PHASE_APPROACH);
}

/* ILC wired into tracking: run 1 tracks 2 N below the set-point at a fixed pose; run 2 at the
 * same (q2, θr) gets Δf̄n = g·e = 0.5 · 2 N = 1 N added to the set-point. With ilc_enable = 0
 * the correction stays 0. */
static double ilc_two_runs(int enable)
{
    params_t p;
    params_defaults(&p);
    p.ilc_enable = enable;
    p.ilc_index = 0; /* the paper's table at a fixed pose (the path index: ilc_fresh_run) */
    rig_init(&R, &p);
    const double q0[2] = {R.q[0], R.q[1]};
    double second = 0;
    for (int run = 0; run < 2; run++) {
        glide_to(q0[0], q0[1]);
        set_force_dir(0, 0);
        steps(100); /* the velocity estimate settles after the jump back */
        to_track();
        set_force_dir(18.0, 0.0);
        steps(1500);
        assert_int_equal(R.out.phase, CTL_PHASE_TRACK);
        if (run == 0) {
            assert_int_equal(R.out.tm.fn_ilc, 0); /* nothing learned yet in the first run */
        } else {
            second = fixconv_from_q16(R.out.tm.fn_ilc);
            assert_true(fabs(fixconv_from_q16(R.out.tm.fn_ref) - (20.0 + second)) < 1e-3);
        }
        step(CTL_CMD_STOP);
        set_force_dir(0, 0);
        retract_until_return();
        follow_return(100000);
        assert_int_equal(R.out.phase, CTL_PHASE_IDLE);
        steps(50); /* the end of the run is merged over a few ticks */
        assert_false(ilc_committing(&R.st.ilc));
    }
    return second;
}

/* A faulted repetition teaches nothing, its return included (issue 18): run 1 tracks 2 N below
 * the set-point and is learned (the table changes); run 2 does the same, and in its return a
 * contact (20 N > sup_ret_f_max) trips RETURN_FORCE. The commit waits for the end of the return,
 * so the fault discards run 2: the committed table (every cell's point, correction and
 * repeatability memory; the paper's slots) is bit-identical to the one before run 2, on both
 * indexes. With return_fault = 0 run 2 is learned and the table changes (the check can fail).
 * Returns whether the table after run 2 equals the one before it. */
static int ilc_return_fault_run(uint8_t index, int return_fault)
{
    params_t p;
    params_defaults(&p);
    p.ilc_enable = 1;
    p.ilc_index = index;
    rig_init(&R, &p);
    static ilc_path_cell_t cells[ILC_PATH_CELLS];
    static ilc_slot_t slots[ILC_SLOTS];
    uint32_t n_before = 0U;
    const double q0[2] = {R.q[0], R.q[1]};
    for (int run = 0; run < 2; run++) {
        glide_to(q0[0], q0[1]);
        set_force_dir(0, 0);
        steps(100);
        if (run == 1) {
            assert_false(ctl_ilc_committing(&R.cfg, &R.st));
            n_before = R.st.ilc_path.n_committed;
            memcpy(cells, R.st.ilc_path.cell, sizeof cells);
            memcpy(slots, R.st.ilc.slot, sizeof slots);
        }
        to_track();
        set_force_dir(18.0, 0.0);
        for (int k = 0; k < 1000; k++) {
            if (index == CTL_ILC_INDEX_PATH) {
                move_tip(0, -0.00002, 1);
            } else {
                step(CTL_CMD_NONE);
            }
        }
        assert_int_equal(R.out.phase, CTL_PHASE_TRACK);
        step(CTL_CMD_STOP);
        set_force_dir(0, 0);
        retract_until_return();
        assert_int_equal(R.out.phase, CTL_PHASE_RETURN);
        if (run == 1 && return_fault) {
            /* the contact rises at 50 N/s (below the collision rate) to 12 N */
            for (int k = 0; k < 240 && R.out.fault == SUP_FAULT_NONE; k++) {
                set_force_dir(0.05 * (k + 1), 0.0);
                step(CTL_CMD_NONE);
            }
            assert_int_equal(R.out.fault, SUP_FAULT_RETURN_FORCE);
            assert_int_equal(R.out.drive_enable, 0);
            set_force_dir(0, 0);
        } else {
            follow_return(100000);
            assert_int_equal(R.out.phase, CTL_PHASE_IDLE);
        }
        for (int k = 0; k < 5000 && ctl_ilc_committing(&R.cfg, &R.st); k++) {
            step(CTL_CMD_NONE);
        }
        assert_false(ctl_ilc_committing(&R.cfg, &R.st));
    }
    if (index == CTL_ILC_INDEX_PATH) {
        assert_true(n_before > 0U);
        assert_int_equal(R.st.ilc_path.reps_learned, return_fault ? 1 : 2);
        assert_int_equal(R.st.ilc_path.reps_faulted, return_fault ? 1 : 0);
        return R.st.ilc_path.n_committed == n_before &&
               memcmp(cells, R.st.ilc_path.cell, n_before * sizeof cells[0]) == 0;
    }
    assert_int_equal(R.st.ilc.reps_learned, return_fault ? 1 : 2);
    assert_int_equal(R.st.ilc.reps_faulted, return_fault ? 1 : 0);
    return memcmp(slots, R.st.ilc.slot, sizeof slots) == 0;
}

static void ilc_return_fault_teaches_nothing(void **state)
{
    (void)state;
    for (uint8_t index = 0; index < 2U; index++) {
        const int same_faulted = ilc_return_fault_run(index, 1);
        const int same_clean = ilc_return_fault_run(index, 0);
        print_message("ilc_index %u: table after a RETURN_FORCE in run 2's return %s; after a "
                      "clean run 2 %s\n", (unsigned)index, same_faulted ? "unchanged" : "CHANGED",
                      same_clean ? "unchanged" : "changed");
        assert_true(same_faulted);
        assert_false(same_clean);
    }
}

/* Lost drive commands (issue 18): a drive commanded on that reports Enabled = 0 is tolerated
 * for sup_drive_off_ticks fresh samples (2), the next one trips DRIVE_OFF with zero duty and the
 * drives off in that tick; a missing sample neither counts nor clears; not-enabled reports
 * while the controller does not command the drive (idle, the START tick's lag) trip nothing. */
static void drive_off(void **state)
{
    (void)state;
    tracking_rig();
    R.drive_on = CTL_DRIVE2; /* drive 1 says it is off */
    steps((int)R.p.sup_drive_off_ticks);
    assert_int_equal(R.out.fault, SUP_FAULT_NONE);
    step(CTL_CMD_NONE);
    expect_trip(SUP_FAULT_DRIVE_OFF);
    assert_int_equal(R.out.tm.fault_joint, 0);
    assert_int_equal(R.out.tm.fault_value, (int32_t)R.p.sup_drive_off_ticks + 1);
    /* a stale sample of drive 2 holds its count */
    tracking_rig();
    R.drive_on = CTL_DRIVE1;
    steps(2);
    R.fresh = CTL_FRESH_ALL & ~CTL_FRESH_ENC2;
    steps(2); /* 2 stale samples (below sup_stale_ticks): the count stays at 2 */
    assert_int_equal(R.out.fault, SUP_FAULT_NONE);
    R.fresh = CTL_FRESH_ALL;
    step(CTL_CMD_NONE);
    expect_trip(SUP_FAULT_DRIVE_OFF);
    assert_int_equal(R.out.tm.fault_joint, 1);
    /* one report of "on" clears the count: off, off, on, off, off never trips */
    tracking_rig();
    for (int k = 0; k < 20; k++) {
        R.drive_on = (k % 3 == 2) ? (CTL_DRIVE1 | CTL_DRIVE2) : 0U;
        step(CTL_CMD_NONE);
        assert_int_equal(R.out.fault, SUP_FAULT_NONE);
    }
    /* idle with the drives reporting off, and the START tick (the drives answer the command
     * of the tick before): nothing trips; the drives then report on */
    rig_defaults();
    R.drive_on = 0U;
    steps(50);
    assert_int_equal(R.out.fault, SUP_FAULT_NONE);
    step(CTL_CMD_START);
    assert_int_equal(R.out.phase, CTL_PHASE_APPROACH);
    R.drive_on = CTL_DRIVE1 | CTL_DRIVE2;
    steps(100);
    assert_int_equal(R.out.fault, SUP_FAULT_NONE);
}

/* A repetition that ends in DRIVE_OFF teaches the ILC nothing, on both indexes: run 1 tracks
 * 2 N below the set-point (moving along the contour for the path index) and its drive 1 stops
 * answering "on" half-way; after the reset run 2 gets no correction and the learner counts one
 * faulted repetition, none learned. */
static void ilc_two_runs_drive_off(uint8_t index, double *second, uint32_t *learned,
                                   uint32_t *faulted)
{
    params_t p;
    params_defaults(&p);
    p.ilc_enable = 1;
    p.ilc_index = index;
    rig_init(&R, &p);
    const double q0[2] = {R.q[0], R.q[1]};
    for (int run = 0; run < 2; run++) {
        glide_to(q0[0], q0[1]);
        set_force_dir(0, 0);
        steps(100);
        to_track();
        set_force_dir(18.0, 0.0);
        for (int k = 0; k < 1500 && R.out.fault == SUP_FAULT_NONE; k++) {
            if (run == 0 && k == 1000) {
                R.drive_on = CTL_DRIVE2; /* the drive's watchdog switched it off */
            }
            move_tip(0, -0.00002, 1); /* 20 mm/s along the contour */
        }
        if (run == 0) {
            assert_int_equal(R.out.fault, SUP_FAULT_DRIVE_OFF);
            R.drive_on = CTL_DRIVE1 | CTL_DRIVE2;
            set_force_dir(0, 0);
            step(CTL_CMD_RESET);
            assert_int_equal(R.out.phase, CTL_PHASE_IDLE);
            steps(50);
            continue;
        }
        assert_int_equal(R.out.phase, CTL_PHASE_TRACK);
        *second = fixconv_from_q16(R.out.tm.fn_ilc);
    }
    if (index == CTL_ILC_INDEX_PATH) {
        *learned = R.st.ilc_path.reps_learned;
        *faulted = R.st.ilc_path.reps_faulted;
    } else {
        *learned = R.st.ilc.reps_learned;
        *faulted = R.st.ilc.reps_faulted;
    }
}

static void ilc_drive_off_teaches_nothing(void **state)
{
    (void)state;
    for (uint8_t index = 0; index < 2U; index++) {
        double second = -1;
        uint32_t learned = 99, faulted = 0;
        ilc_two_runs_drive_off(index, &second, &learned, &faulted);
        print_message("ilc_index %u: run 2 correction %.4f N, learned %u, faulted %u\n",
                      (unsigned)index, second, (unsigned)learned, (unsigned)faulted);
        assert_true(second == 0.0);
        assert_int_equal(learned, 0);
        assert_int_equal(faulted, 1);
    }
}

/* The ILC learns only from fresh force samples (issue 18), on both indexes (the path index
 * moving along the contour at 20 mm/s, the paper's at a fixed pose): run 1 tracks with the force
 * in blocks of three ticks: 16 N fresh, a lost sample (the controller holds 16 N),
 * 24 N fresh. The fresh samples average 20 N = fn_set (no error: run 2 gets no correction);
 * learning the held one too would average 18.7 N and add 0.5 · 1.33 = 0.67 N. */
static double ilc_fresh_run(uint8_t index, int lose)
{
    params_t p;
    params_defaults(&p);
    p.ilc_enable = 1;
    p.ilc_index = index;
    rig_init(&R, &p);
    const double q0[2] = {R.q[0], R.q[1]};
    double second = -1;
    for (int run = 0; run < 2; run++) {
        glide_to(q0[0], q0[1]);
        set_force_dir(0, 0);
        steps(100);
        to_track();
        for (int k = 0; k < 1500; k++) {
            const int m = k % 3;
            R.fresh = (lose && run == 0 && m == 1) ? (CTL_FRESH_ENC1 | CTL_FRESH_ENC2)
                                                   : CTL_FRESH_ALL;
            set_force_dir((run == 1) ? 20.0 : (m == 2 ? 24.0 : 16.0), 0.0);
            if (index == CTL_ILC_INDEX_PATH) {
                move_tip(0, -0.00002, 1); /* the path learner needs a path: 20 mm/s */
            } else {
                step(CTL_CMD_NONE);
            }
            if (run == 1 && k == 1000) {
                second = fixconv_from_q16(R.out.tm.fn_ilc); /* 20 mm into the path */
            }
        }
        R.fresh = CTL_FRESH_ALL;
        assert_int_equal(R.out.phase, CTL_PHASE_TRACK);
        step(CTL_CMD_STOP);
        set_force_dir(0, 0);
        retract_until_return();
        follow_return(100000);
        assert_int_equal(R.out.phase, CTL_PHASE_IDLE);
        steps(50);
    }
    return second;
}

static void ilc_learns_fresh_samples_only(void **state)
{
    (void)state;
    for (uint8_t index = 0; index < 2U; index++) {
        const double lost = ilc_fresh_run(index, 1);
        const uint32_t learned = (index == CTL_ILC_INDEX_PATH) ? R.st.ilc_path.reps_learned
                                                              : R.st.ilc.reps_learned;
        /* the same pattern with the middle sample fresh (a real 16 N): the learner must see it */
        const double all = ilc_fresh_run(index, 0);
        print_message("ilc_index %u: ILC correction in run 2 after a run with lost force samples "
                      "%.4f N (the same samples all fresh: %.4f N)\n", (unsigned)index, lost, all);
        /* ±0.15 N: on the path index a cell (0.25 mm = 12.5 ticks) holds a non-integer number of
         * the 3-tick blocks, so a cell's mean may differ from 20 N by up to (8/3)/12.5 N */
        assert_true(fabs(lost) < 0.15);
        assert_true(fabs(all - 0.5 * 4.0 / 3.0) < 0.15);
        assert_int_equal(learned, 2);
    }
}

static void ilc_wiring(void **state)
{
    (void)state;
    const double on = ilc_two_runs(1);
    print_message("ILC correction in run 2: %.4f N\n", on);
    assert_true(fabs(on - 1.0) < 0.01);
    assert_int_equal(R.st.ilc.reps_learned, 2);
    assert_true(ilc_two_runs(0) == 0.0);
}

/* f̂ of the joint velocity the controller commands (fric_src = 1): on this rig the joints stand
 * still (measured q̇ = 0), so the measured-velocity compensation gives 0 while the commanded one
 * follows J⁻¹ (v̄t t) while tracking and the trajectory's q̇_ref while returning. */
static double fric_model(double fc, double eps, double qd)
{
    return fc * fmax(-1.0, fmin(1.0, qd / eps));
}

static void friction_source(void **state)
{
    (void)state;
    for (int src = 0; src <= 1; src++) {
        params_t p;
        params_defaults(&p);
        p.fc1 = fixconv_q16(2.0);
        p.fc2 = fixconv_q16(1.0);
        p.fv1 = 0;
        p.fv2 = 0;
        p.fh1 = 0; /* no Stribeck hump: the bounds below are the Coulomb level (the retrace's */
        p.fh2 = 0; /* slow joint speeds sit in the hump) */
        p.fric_src = src;
        rig_init(&R, &p);
        const double eps = fixconv_from_q16(p.fric_eps);
        to_track();
        set_force_dir(20.0, 0.0);
        double peak[2] = {0, 0};
        for (int k = 0; k < 300; k++) {
            step(CTL_CMD_NONE);
            assert_int_equal(R.out.phase, CTL_PHASE_TRACK);
            /* q̇_c = J⁻¹ (v̄t t), t = (sin θ, −cos θ) */
            double x, y, j[2][2];
            ctl_ref_fk(0.33, 0.33, R.q[0], R.q[1], &x, &y, j);
            const double th = fixconv_rad(R.out.tm.theta), vt = fixconv_from_q24(R.out.tm.vt_ref);
            const double v[2] = {vt * sin(th), -vt * cos(th)};
            const double det = j[0][0] * j[1][1] - j[0][1] * j[1][0];
            const double qc[2] = {(j[1][1] * v[0] - j[0][1] * v[1]) / det,
                                  (j[0][0] * v[1] - j[1][0] * v[0]) / det};
            const double fc[2] = {2.0, 1.0};
            for (int jj = 0; jj < 2; jj++) {
                const double got = fixconv_from_q16(R.out.tm.tau_fric[jj]);
                const double want = src ? fric_model(fc[jj], eps, qc[jj]) : 0.0;
                assert_true(fabs(got - want) < 1e-3);
                peak[jj] = fmax(peak[jj], fabs(got));
            }
        }
        if (src) {
            /* v̄t = 20 mm/s at this pose asks for |q̇_c| above eps on both joints: full Coulomb */
            assert_true(fabs(peak[0] - 2.0) < 1e-3 && fabs(peak[1] - 1.0) < 1e-3);
        } else {
            assert_true(peak[0] == 0.0 && peak[1] == 0.0);
        }
        /* the return: f̂(q̇_ref); q̇_ref estimated from the reference's steps */
        step(CTL_CMD_STOP);
        set_force_dir(0, 0);
        retract_until_return();
        assert_int_equal(R.out.phase, CTL_PHASE_RETURN);
        int checked = 0;
        for (int n = 0; n < 100000 && R.out.phase == CTL_PHASE_RETURN; n++) {
            const bang_t ref0[2] = {R.out.tm.q_ref[0], R.out.tm.q_ref[1]};
            for (int jj = 0; jj < 2; jj++) {
                R.q[jj] = fixconv_rad_s32((int32_t)ref0[jj]); /* the arm follows exactly */
            }
            step(CTL_CMD_NONE);
            if (R.out.phase != CTL_PHASE_RETURN || n < 2 || R.prev.phase != CTL_PHASE_RETURN) {
                continue;
            }
            for (int jj = 0; jj < 2; jj++) {
                /* q̇_ref between the reference of the last tick and this one (±1 tick of slope) */
                const double qdr =
                    fixconv_rad_s32((int32_t)(R.out.tm.q_ref[jj] - ref0[jj])) * 1000.0;
                const double got = fixconv_from_q16(R.out.tm.tau_fric[jj]);
                const double fcj = jj ? 1.0 : 2.0;
                if (src && fabs(qdr) > 2 * eps) {
                    assert_true(fabs(got - fric_model(fcj, eps, qdr)) < 1e-3);
                    checked++;
                }
                if (!src) {
                    /* measured: the rig's steps seen through the velocity filter */
                    assert_true(fabs(got) <= fcj + 1e-3);
                }
            }
        }
        assert_int_equal(R.out.phase, CTL_PHASE_IDLE);
        if (src) {
            assert_true(checked > 100);
        }
    }
}

/* The book modes' Coulomb compensation with fric_src = 1: of J⁻¹ ṗ_d, the law's reference
 * velocity (S8: zero while p_d is pressed in and held, the slide's speed along t0 after
 * bk_press_s), not of the measured q̇ (0 on this rig). */
static void friction_source_book_mode(void **state)
{
    (void)state;
    params_t p;
    params_defaults(&p);
    p.fc1 = fixconv_q16(2.0);
    p.fc2 = fixconv_q16(1.0);
    p.fric_src = FRIC_SRC_COMMANDED;
    p.trk_len = fixconv_q24(0.02);
    rig_init(&R, &p);
    const double eps = fixconv_from_q16(p.fric_eps);
    R.mode = CTL_MODE_COMPLIANCE;
    to_track();
    set_force_dir(20.0, 0.0);
    int moving = 0, still = 0;
    for (int k = 0; k < 2500 && R.out.phase == CTL_PHASE_TRACK; k++) {
        step(CTL_CMD_NONE);
        if (R.out.phase != CTL_PHASE_TRACK) {
            break;
        }
        double x, y, j[2][2];
        ctl_ref_fk(0.33, 0.33, R.q[0], R.q[1], &x, &y, j);
        const double v[2] = {fixconv_from_q24(R.out.tm.md.pd_d[0]), fixconv_from_q24(R.out.tm.md.pd_d[1])};
        const double det = j[0][0] * j[1][1] - j[0][1] * j[1][0];
        const double qc[2] = {(j[1][1] * v[0] - j[0][1] * v[1]) / det,
                              (j[0][0] * v[1] - j[1][0] * v[0]) / det};
        const double fc[2] = {2.0, 1.0};
        for (int jj = 0; jj < 2; jj++) {
            assert_true(fabs(fixconv_from_q16(R.out.tm.tau_fric[jj]) - fric_model(fc[jj], eps, qc[jj])) <
                        1e-3);
        }
        if (fabs(v[0]) + fabs(v[1]) > 1e-3) {
            moving++;
            assert_true(fabs(fixconv_from_q16(R.out.tm.tau_fric[0])) > 0.1);
        } else if (v[0] == 0.0 && v[1] == 0.0) {
            still++;
            assert_int_equal(R.out.tm.tau_fric[0], 0);
        }
    }
    assert_true(moving > 100 && still > 100);
}

/* The configuration: defaults are valid, every cross-check refuses with the parameter named. */
/* The book's modes through ctl_step: selected by START while idle only, approach as the hybrid
 * mode, the law in TRACK with p_d = p_e at the contact (bumpless), p_d pressed along n, τ of the
 * law plus Coulomb compensation, a mode change outside idle ignored and flagged, an unwired mode
 * refused, S14's hold time ending the tracking phase. */
static void book_modes(void **state)
{
    (void)state;
    rig_defaults();
    R.mode = 11; /* not a mode of this core */
    step(CTL_CMD_START);
    assert_int_equal(R.out.phase, CTL_PHASE_IDLE);
    assert_true(R.out.status & CTL_ST_REFUSED);
    R.mode = CTL_MODE_COMPLIANCE;
    to_track();
    assert_int_equal(R.out.tm.mode, CTL_MODE_COMPLIANCE);
    /* bumpless: p_d = p_e + (fn/K_P) n at the first tracking tick (6 N / 2000 N/m = 3 mm along
     * n = +x, app_dir 0): the law's force equals the contact force */
    const double x0 = fixconv_from_q24(R.out.tm.x);
    assert_true(fabs(fixconv_from_q24(R.out.tm.md.pd[0]) - x0 - 0.003) < 1e-5);
    assert_true(abs(R.out.tm.md.pd[1] - R.out.tm.y) <= 2);
    assert_true(fabs(fixconv_from_q16(R.out.tm.md.law.ucmd[0]) - 6.0) < 0.01);
    steps(100);
    assert_int_equal(R.out.phase, CTL_PHASE_TRACK);
    /* p_d moves along n at app_speed: 100 ticks × 0.01 m/s × 1 ms = 1 mm more */
    assert_true(fabs(fixconv_from_q24(R.out.tm.md.pd[0]) - x0 - 0.004) < 2e-5);
    /* the law's τ is what is applied (plus the Coulomb compensation), S8 pushes along +x */
    for (int j = 0; j < 2; j++) {
        assert_int_equal(R.out.tm.tau_task[j], R.out.tm.md.law.tau[j]);
        assert_int_equal(R.out.tm.tau[j], R.out.tm.tau_task[j] + R.out.tm.tau_fric[j]);
    }
    assert_true(R.out.tm.md.law.dp[0] > 0);
    /* a mode change outside idle is ignored and flagged */
    R.mode = CTL_MODE_PARALLEL;
    step(CTL_CMD_NONE);
    assert_true(R.out.status & CTL_ST_MODE_REFUSED);
    assert_int_equal(R.out.tm.mode, CTL_MODE_COMPLIANCE);
    step(CTL_CMD_STOP);
    assert_int_equal(R.out.phase, CTL_PHASE_RETRACT);
    set_force_dir(0, 0);
    retract_until_return();
    follow_return(100000);
    assert_int_equal(R.out.phase, CTL_PHASE_IDLE);
    /* S14 (mode 3): no trajectory, holds p_e(contact); the tracking phase ends after bk_press_s */
    R.mode = CTL_MODE_FORCEREG;
    to_track();
    assert_int_equal(R.out.tm.mode, CTL_MODE_FORCEREG);
    set_force_dir(20.0, 0.0);
    const int hold = (int)lround(fixconv_from_q16(R.p.bk_press_s) * 1000.0);
    steps(hold - 2);
    assert_int_equal(R.out.phase, CTL_PHASE_TRACK);
    /* f_d ramped to fn_set along n */
    assert_true(fabs(fixconv_from_q16(R.out.tm.md.fd[0]) - 20.0) < 0.01);
    steps(3);
    assert_int_equal(R.out.phase, CTL_PHASE_RETRACT);
    assert_true(R.out.status & CTL_ST_TRACK_DONE);
}

static void config_checks(void **state)
{
    (void)state;
    params_t p;
    ctl_config_t c;
    ctl_cfg_error_t e;
    params_defaults(&p);
    assert_int_equal(ctl_config_from_params(&p, &c, &e), 0);
    p.fric_src = 2; /* 0 measured, 1 commanded */
    assert_int_equal(ctl_config_from_params(&p, &c, &e), -1);
    assert_int_equal(e.param, PARAM_FRIC_SRC);
    assert_int_equal(e.value, 2);
    params_defaults(&p);
    p.fn_set = fixconv_q16(61);
    assert_int_equal(ctl_config_from_params(&p, &c, &e), -1);
    assert_int_equal(e.param, PARAM_FN_SET); /* out of the table's range */
    params_defaults(&p);
    p.tf_f_off = p.tf_f_on;
    assert_int_equal(ctl_config_from_params(&p, &c, &e), -1);
    assert_int_equal(e.param, PARAM_TF_F_OFF);
    assert_int_equal(e.param2, PARAM_TF_F_ON);
    assert_non_null(e.reason);
    params_defaults(&p);
    p.q2_min = (int32_t)fixconv_bang(-0.1);
    assert_int_equal(ctl_config_from_params(&p, &c, &e), -1);
    assert_int_equal(e.param, PARAM_Q2_MIN);
    params_defaults(&p);
    p.mode = 11; /* no such mode: refused with the reason */
    assert_int_equal(ctl_config_from_params(&p, &c, &e), -1);
    assert_int_equal(e.param, PARAM_MODE);
    assert_non_null(e.reason);
    for (int32_t m = 1; m <= 10; m++) { /* the book's modes 1..10 are wired */
        p.mode = m;
        assert_int_equal(ctl_config_from_params(&p, &c, &e), 0);
        assert_int_equal(c.mode, m);
    }
    params_defaults(&p);
    p.imp_variant = 5; /* in the table's range 1..11, but not a variant */
    assert_int_equal(ctl_config_from_params(&p, &c, &e), -1);
    assert_int_equal(e.param, PARAM_IMP_VARIANT);
    params_defaults(&p);
    p.s20_k0 = 300000; /* above s20_kmax */
    assert_int_equal(ctl_config_from_params(&p, &c, &e), -1);
    assert_int_equal(e.param, PARAM_S20_K0);
    params_defaults(&p);
    p.j2_dir = 0;
    assert_int_equal(ctl_config_from_params(&p, &c, &e), -1);
    assert_int_equal(e.param, PARAM_J2_DIR);
    params_defaults(&p);
    p.vel_lp_fc = fixconv_q16(350);
    assert_int_equal(ctl_config_from_params(&p, &c, &e), -1);
    assert_int_equal(e.param, PARAM_VEL_LP_FC);
    /* IK homing: the encoders read 0 at the start pose */
    params_defaults(&p);
    p.home_at_start = 1;
    assert_int_equal(ctl_config_from_params(&p, &c, &e), 0);
    double q1, q2;
    ctl_ref_ik(0.33, 0.33, 0.40, 0.20, 1, &q1, &q2);
    assert_true(fabs(fixconv_angle_err(fixconv_rad(c.enc[0].zero), q1)) < 1e-6);
    assert_true(fabs(fixconv_angle_err(fixconv_rad(c.enc[1].zero), q2)) < 1e-6);
    p.start_x = fixconv_q24(0.6);
    p.start_y = fixconv_q24(0.3); /* 0.67 m: out of reach */
    assert_int_equal(ctl_config_from_params(&p, &c, &e), -1);
    assert_int_equal(e.param, PARAM_START_X);
    /* duty scale: 108 N·m at full duty on joint 1 (100 · 0.09 N·m/A · 12 A) */
    params_defaults(&p);
    assert_int_equal(ctl_config_from_params(&p, &c, &e), 0);
    const double t1 = 100 * fixconv_from_q16(p.mot1_kt) * fixconv_from_q16(p.amp1_i_max);
    const double t2 = 100 * fixconv_from_q16(p.mot2_kt) * fixconv_from_q16(p.amp2_i_max);
    assert_true(fabs(t1 - 108.0) < 0.01 && fabs(t2 - 48.0) < 0.01);
    assert_true(fabs(fixconv_from_q30(c.duty_per_nm_q30[0]) - 1.0 / t1) < 1e-9);
    assert_true(fabs(fixconv_from_q30(c.duty_per_nm_q30[1]) - 1.0 / t2) < 1e-9);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(full_cycle),
        cmocka_unit_test(contact_loss_reapproach),
        cmocka_unit_test(approach_without_contact),
        cmocka_unit_test(stop_and_track_length),
        cmocka_unit_test(commands),
        cmocka_unit_test(supervisor_limits),
        cmocka_unit_test(ilc_wiring),
        cmocka_unit_test(retrace_wiring),
        cmocka_unit_test(drive_off),
        cmocka_unit_test(ilc_drive_off_teaches_nothing),
        cmocka_unit_test(ilc_learns_fresh_samples_only),
        cmocka_unit_test(ilc_return_fault_teaches_nothing),
        cmocka_unit_test(config_checks),
        cmocka_unit_test(book_modes),
        cmocka_unit_test(retract_return_idle),
        cmocka_unit_test(return_disabled),
        cmocka_unit_test(return_timeout),
        cmocka_unit_test(stop_during_return),
        cmocka_unit_test(fault_during_return),
        cmocka_unit_test(friction_source),
        cmocka_unit_test(friction_source_book_mode),
    };
    return cmocka_run_group_tests_name("ctl", tests, NULL, NULL);
}
