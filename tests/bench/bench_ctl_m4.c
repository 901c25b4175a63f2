/* bench_ctl_m4.c — Cortex-M4 instructions per ctl_step, counted on the target build under
 * qemu-system-arm -M mps2-an386 -icount shift=0 (one instruction = 1 ns of virtual time), timed by
 * SysTick from the 25 MHz processor clock: one count = 40 instructions (the method of
 * `make bench-fix`, tools/bench/fixbench.c). tools/bench_ctl_m4.py runs it (`make bench-ctl-m4`).
 *
 * The input sequence is that of tests/bench/bench_ctl.c (the x86 valgrind bench, `make
 * bench-ctl`): idle, start, tare, guarded move, contact, tracking with a rotating normal,
 * corners, noise, a contact loss with re-approach, stop, retract, return, idle — repeated — then
 * a force-limit fault and its reset; the default parameters. BENCH_MODE selects the learner:
 * 0 = the ILC with ilc_index = 0 (the paper's table), 1 = ILC off, 2 = ilc_index = 1 (path).
 * The target prints, per phase (of the step's output) and overall: steps, worst count, the tick
 * of the worst, the sum, and the 50th and 99th percentiles (a histogram of counts).
 * Bench code (not core): it uses double to make its inputs. */
#include <math.h>
#include <stdint.h>
#include <string.h>

#include "cm4.h"
#include "ctl.h"
#include "semihost.h"

#ifndef BENCH_MODE
#define BENCH_MODE 0
#endif
#ifndef BENCH_STEPS
#define BENCH_STEPS 12000
#endif
#define CPR 800000.0
#define PI 3.14159265358979323846
#define NPH (CTL_PHASE_COUNT + 1U) /* the phases (facts_gen.h) and "all" */
#define HBINS 1024U /* histogram of SysTick counts (40 instructions each) */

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

static ctl_config_t cfg;
static ctl_state_t st;
static uint16_t hist[NPH][HBINS];
static uint32_t n_of[NPH], worst[NPH], worst_t[NPH], sum[NPH];

static uint32_t pct(unsigned ph, uint32_t q) /* the q-th percentile [counts] */
{
    const uint32_t want = (n_of[ph] * q + 99U) / 100U;
    uint32_t c = 0U;
    for (uint32_t b = 0U; b < HBINS; ++b) {
        c += hist[ph][b];
        if (c >= want) {
            return b;
        }
    }
    return HBINS - 1U;
}

int main(void)
{
    params_t p;
    params_defaults(&p);
#if BENCH_MODE == 1
    p.ilc_enable = 0;
#elif BENCH_MODE == 2
    p.ilc_enable = 1;
    p.ilc_index = 1;
#else
    p.ilc_enable = 1;
    p.ilc_index = 0;
#endif
    ctl_cfg_error_t e;
    if (ctl_config_from_params(&p, &cfg, &e) != 0) {
        semihost_write0("bench_ctl_m4: bad default parameters: ");
        semihost_write0(e.reason);
        semihost_write0("\n");
        semihost_exit(1U);
    }
    ctl_init(&cfg, &st);
    SYST_CSR = 0U;
    SYST_RVR = 0x00FFFFFFU;
    SYST_CVR = 0U;
    SYST_CSR = SYST_CSR_CLKSOURCE | SYST_CSR_ENABLE; /* free-running, no interrupt */
    double q[2] = {0.3, 1.6}, fdir = 0.2, fmag = 0;
    int contact_at = -1, lost_until = -1, stop_at = -1, idle_wait = 30;
    const int fault_at = (int)(BENCH_STEPS * 0.9);
    uint8_t phase = CTL_PHASE_IDLE;
    for (int t = 0; t < BENCH_STEPS; t++) {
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
                contact_at = t + 150;
            }
            if (contact_at >= 0 && t >= contact_at) {
                fmag = fmin(fmag + 0.5, 20.0);
            }
            q[0] += 2e-5;
            break;
        case CTL_PHASE_TRACK:
            if (stop_at < 0) {
                stop_at = t + 3000;
                lost_until = t + 1500;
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
        case CTL_PHASE_RETURN: fmag = 0; break;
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
        const uint32_t t0 = SYST_CVR;
        ctl_step(&cfg, &st, &in, &out);
        const uint32_t t1 = SYST_CVR;
        const uint32_t c = (t0 - t1) & 0x00FFFFFFU; /* counts down */
        phase = out.phase;
        const unsigned phs[2] = {(phase < CTL_PHASE_COUNT) ? phase : (unsigned)CTL_PHASE_FAULT,
                                 NPH - 1U};
        for (unsigned k = 0U; k < 2U; ++k) {
            const unsigned ph = phs[k];
            n_of[ph]++;
            sum[ph] += c;
            hist[ph][(c < HBINS) ? c : HBINS - 1U]++;
            if (c > worst[ph]) {
                worst[ph] = c;
                worst_t[ph] = (uint32_t)t;
            }
        }
    }
    for (unsigned ph = 0U; ph < NPH; ++ph) {
        if (n_of[ph] == 0U) {
            continue;
        }
        semihost_write_hex("phase ", ph);
        semihost_write_hex(" steps ", n_of[ph]);
        semihost_write_hex(" worst ", worst[ph]);
        semihost_write_hex(" worst_tick ", worst_t[ph]);
        semihost_write_hex(" sum ", sum[ph]);
        semihost_write_hex(" p50 ", pct(ph, 50U));
        semihost_write_hex(" p99 ", pct(ph, 99U));
    }
    semihost_write_hex("mode ", BENCH_MODE);
    semihost_exit(0U);
}
