/* bench_ctl.c — a recorded-style input sequence through ctl_step, for instruction counting
 * under valgrind callgrind (tools/bench_ctl.py runs it: `make bench-ctl`).
 *
 * Each step is bracketed by CALLGRIND_ZERO_STATS / CALLGRIND_DUMP_STATS, so with
 * --combine-dumps=yes the profile holds one part per ctl_step call; the phase of every step is
 * printed to stdout (one line per step) so the tool can split the figures by phase. Outside
 * valgrind the client requests are no-ops and the program just runs the sequence.
 *
 * The sequence: idle, start, tare, guarded move, contact, tracking with a rotating normal,
 * corners, noise, a contact loss with re-approach, stop, retract, idle — repeated — then a
 * force-limit fault and its reset. The default parameters (docs/parameters.md). */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <valgrind/callgrind.h>

#include "ctl.h"

#define CPR 800000.0
#define PI 3.14159265358979323846

static uint64_t s = 0x1234567887654321ULL;
static double urand(void)
{
    s ^= s << 13;
    s ^= s >> 7;
    s ^= s << 17;
    return (double)(s >> 11) / 9007199254740992.0;
}

static int16_t fcount(double f)
{
    const double c = round(f / 65.0 * 32768.0);
    return (int16_t)(c > 32767 ? 32767 : (c < -32768 ? -32768 : c));
}

int main(int argc, char **argv)
{
    const long n = (argc > 1) ? strtol(argv[1], NULL, 10) : 12000;
    if (n <= 0) {
        fprintf(stderr, "usage: bench_ctl [steps > 0] [noilc | ilcpath]\n");
        return 2;
    }
    params_t p;
    params_defaults(&p);
    if (argc > 2 && strcmp(argv[2], "noilc") == 0) {
        p.ilc_enable = 0; /* the cost without the ILC */
    } else if (argc > 2 && strcmp(argv[2], "ilcpath") == 0) {
        p.ilc_index = 1; /* the contour-position learner (ilc_path.h) */
    } else if (argc > 2) {
        fprintf(stderr, "bench_ctl: unknown mode '%s' (expected noilc or ilcpath)\n", argv[2]);
        return 2;
    } else {
        p.ilc_index = 0; /* "ILC on": the paper's table (whatever the default index is) */
    }
    static ctl_config_t cfg;
    ctl_cfg_error_t e;
    if (ctl_config_from_params(&p, &cfg, &e) != 0) {
        fprintf(stderr, "bench_ctl: bad default parameters (%s)\n", e.reason);
        return 1;
    }
    static ctl_state_t st;
    ctl_init(&cfg, &st);
    double q[2] = {0.3, 1.6}, fdir = 0.2, fmag = 0;
    int contact_at = -1, lost_until = -1, stop_at = -1, idle_wait = 30, fault_at = (int)(n * 0.9);
    uint8_t phase = CTL_PHASE_IDLE;
    for (long t = 0; t < n; t++) {
        ctl_inputs_t in;
        memset(&in, 0, sizeof in);
        in.tick = (uint32_t)t;
        uint8_t cmd = CTL_CMD_NONE;
        switch (phase) {
        case CTL_PHASE_IDLE:
            fmag = 0;
            contact_at = lost_until = stop_at = -1;
            if (--idle_wait <= 0) {
                cmd = CTL_CMD_START;
                idle_wait = 30;
            }
            break;
        case CTL_PHASE_APPROACH:
            if (st.sub == 1 && contact_at < 0) {
                contact_at = (int)t + 150;
            }
            if (contact_at >= 0 && t >= contact_at) {
                fmag = fmin(fmag + 0.5, 20.0);
            }
            q[0] += 2e-5;
            break;
        case CTL_PHASE_TRACK:
            if (stop_at < 0) {
                stop_at = (int)t + 3000;
                lost_until = (int)t + 1500;
            }
            if (t == stop_at) {
                cmd = CTL_CMD_STOP;
            }
            if (t > lost_until - 80 && t < lost_until) {
                fmag = 0.2; /* a contact loss long enough for a re-approach */
            } else {
                fmag = 20.0 + 1.5 * (urand() - 0.5);
                fdir += 0.0006 + ((urand() < 0.001) ? PI / 2 : 0.0);
            }
            q[0] += 4e-5 * sin(t * 1e-3);
            q[1] += 3e-5 * cos(t * 7e-4);
            break;
        case CTL_PHASE_RETRACT:
            fmag = fmax(fmag - 0.5, 0);
            q[0] -= 3e-5;
            break;
        case CTL_PHASE_RETURN:
            fmag = 0; /* the arm does not follow: the return runs its law until its timeout */
            break;
        default:
            fmag = 0;
            cmd = CTL_CMD_RESET;
            break;
        }
        if (t == fault_at) {
            fmag = 80.0;
        }
        in.enc_raw[0] = (uint32_t)(int64_t)llround(q[0] * CPR / (2 * PI));
        in.enc_raw[1] = (uint32_t)(int64_t)llround(q[1] * CPR / (2 * PI));
        in.force_raw[0] = fcount(-fmag * cos(fdir) + 0.8 + 0.03 * (urand() - 0.5));
        in.force_raw[1] = fcount(-fmag * sin(fdir) - 0.5 + 0.03 * (urand() - 0.5));
        in.fresh = CTL_FRESH_ALL;
        in.drive_ready = CTL_DRIVE1 | CTL_DRIVE2;
        in.drive_on = CTL_DRIVE1 | CTL_DRIVE2;
        in.cmd = cmd;
        in.mode = CTL_MODE_HYBRID;
        ctl_outputs_t out;
        CALLGRIND_ZERO_STATS;
        ctl_step(&cfg, &st, &in, &out);
        CALLGRIND_DUMP_STATS;
        printf("%ld %u %u\n", t, (unsigned)out.phase, (unsigned)st.sub);
        phase = out.phase;
    }
    return 0;
}
