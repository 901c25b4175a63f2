/*
 * bench_modes.c — one book mode in a closed loop (armsim: 2R arm, 10⁴ N/m wall, f_d = 20 N,
 * a 5 cm slide) for instruction counting of its step function under valgrind callgrind
 * (`make bench-modes`: --toggle-collect=<step function>, Ir / steps). Outside valgrind it just
 * runs. Usage: bench_modes S8|S1|S10|S11|S14|S15|S16|S17|S18|S20 [steps]
 */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "loop_common.h"

int main(int argc, char **argv)
{
    if (argc < 2 || argc > 3) {
        fprintf(stderr, "usage: bench_modes S8|S1|S10|S11|S14|S15|S16|S17|S18|S20 [steps]\n");
        return 2;
    }
    const int scheme = atoi(argv[1] + (argv[1][0] == 'S' ? 1 : 0));
    const long n = (argc == 3) ? strtol(argv[2], NULL, 10) : 4000;
    const int ok[] = {1, 8, 10, 11, 14, 15, 16, 17, 18, 20};
    int known = 0;
    for (size_t i = 0; i < sizeof ok / sizeof ok[0]; ++i) {
        known |= ok[i] == scheme;
    }
    if (!known || n <= 0) {
        fprintf(stderr, "bench_modes: unknown scheme '%s' or bad step count\n", argv[1]);
        return 2;
    }
    moderef_cfg_t c;
    mrr_default_cfg(&c, scheme);
    static mode_compliance_config_t c8;
    static mode_impedance_config_t ci;
    static mode_forcereg_config_t cf;
    static mode_parallel_config_t cp;
    static mode_stiffadapt_config_t cs;
    static mode_compliance_state_t s8;
    static mode_impedance_state_t si;
    static mode_forcereg_state_t sf;
    static mode_parallel_state_t sp;
    static mode_stiffadapt_state_t ss;
    armsim_t sim;
    armsim_init(&sim, &c.m, LOOP_Q0);
    const loop_geom_t g = loop_geom(&c.m);
    armsim_set_wall(&sim, g.n, g.po, 1e4, 0.0);
    const q24_t z[2] = {0, 0};
    const q24_t p0[2] = {fixconv_q24(g.p0[0]), fixconv_q24(g.p0[1])};
    int rc = 0;
    switch (scheme) {
    case 8:
        mrc_compliance(&c, &c8);
        rc = mode_compliance_config_check(&c8);
        mode_compliance_init(&c8, &s8);
        break;
    case 1:
    case 10:
    case 11:
        mrc_impedance(&c, &ci);
        rc = mode_impedance_config_check(&ci);
        mode_impedance_reset(&ci, &si, z, z);
        break;
    case 14:
    case 15:
        mrc_forcereg(&c, &cf);
        rc = mode_forcereg_config_check(&cf);
        mode_forcereg_reset(&cf, &sf, p0);
        break;
    case 20:
        mrc_stiffadapt(&c, &cs);
        rc = mode_stiffadapt_config_check(&cs);
        mode_stiffadapt_init(&cs, &ss);
        break;
    default:
        mrc_parallel(&c, &cp);
        rc = mode_parallel_config_check(&cp);
        mode_parallel_init(&cp, &sp);
        break;
    }
    if (rc != 0) {
        fprintf(stderr, "bench_modes: default config of S%d refused (%d)\n", scheme, rc);
        return 1;
    }
    mode_in_t in = {0};
    loop_set_n(&in, &g);
    for (long i = 0; i < n; ++i) {
        double s, sd, sdd, u, ud, udd;
        armsim_quintic(i * 1e-3, 0.5, &s, &sd, &sdd);
        armsim_quintic(i * 1e-3 - 1.0, 2.0, &u, &ud, &udd);
        const double f[2] = {20 * s * g.n[0], 20 * s * g.n[1]};
        const double fd[2] = {20 * sd * g.n[0], 20 * sd * g.n[1]};
        const double fdd[2] = {20 * sdd * g.n[0], 20 * sdd * g.n[1]};
        double pd[2], vd[2], ad[2];
        for (int j = 0; j < 2; ++j) {
            /* position-based laws press by commanding p_d 12 mm into the wall */
            const bool press = scheme == 8 || scheme == 10 || scheme == 11;
            pd[j] = g.p0[j] + (press ? 0.017 : 0.0) * g.n[j] + 0.05 * u * g.t[j];
            vd[j] = 0.05 * ud * g.t[j];
            ad[j] = 0.05 * udd * g.t[j];
        }
        armsim_set_pd(&in, pd, vd, ad);
        armsim_set_fd(&in, f, fd, fdd);
        armsim_inputs(&sim, &in);
        q16_t tau[2];
        switch (scheme) {
        case 8: mode_compliance_step(&c8, &s8, &in, tau); break;
        case 1:
        case 10:
        case 11: mode_impedance_step(&ci, &si, &in, tau); break;
        case 14:
        case 15: mode_forcereg_step(&cf, &sf, &in, tau); break;
        case 20: mode_stiffadapt_step(&cs, &ss, &in, tau); break;
        default: mode_parallel_step(&cp, &sp, &in, tau); break;
        }
        const double td[2] = {fixconv_from_q16(tau[0]), fixconv_from_q16(tau[1])};
        armsim_tick(&sim, td);
    }
    double fm[2];
    armsim_force(&sim, fm);
    printf("S%d: %ld steps, final n·f = %.3f N\n", scheme, n, dot2d(fm, g.n));
    return 0;
}
