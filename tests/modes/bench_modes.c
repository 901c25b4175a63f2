/*
 * bench_modes.c — one book mode in a closed loop (armsim: 2R arm, 10⁴ N/m wall, f_d = 20 N,
 * a 5 cm slide) for instruction counting of its step function under valgrind callgrind
 * (`make bench-modes`: --toggle-collect=<step function>, Ir / steps). Outside valgrind it just
 * runs. Usage: bench_modes S8|S1|S10|S11|S14|S15|S16|S17|S18|S20 [steps]
 */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "mode_any.h"

int main(int argc, char **argv)
{
    if (argc < 2 || argc > 3) {
        fprintf(stderr, "usage: bench_modes S8|S1|S10|S11|S14|S15|S16|S17|S18|S20 [steps]\n");
        return 2;
    }
    const int scheme = atoi(argv[1] + (argv[1][0] == 'S' ? 1 : 0));
    const long n = (argc == 3) ? strtol(argv[2], NULL, 10) : 4000;
    if (!mode_any_known(scheme) || n <= 0) {
        fprintf(stderr, "bench_modes: unknown scheme '%s' or bad step count\n", argv[1]);
        return 2;
    }
    moderef_cfg_t c;
    mrr_default_cfg(&c, scheme);
    static mode_any_t m;
    armsim_t sim;
    armsim_init(&sim, &c.m, LOOP_Q0);
    const loop_geom_t g = loop_geom(&c.m);
    armsim_set_wall(&sim, g.n, g.po, 1e4, 0.0);
    const q24_t p0[2] = {fixconv_q24(g.p0[0]), fixconv_q24(g.p0[1])};
    const int rc = mode_any_init(&m, scheme, &c, p0);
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
        mode_any_tick(&m, &sim, &in);
    }
    double fm[2];
    armsim_force(&sim, fm);
    printf("S%d: %ld steps, final n·f = %.3f N\n", scheme, n, dot2d(fm, g.n));
    return 0;
}
