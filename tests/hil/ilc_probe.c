/*
 * ilc_probe — the ILC correction a table file gives, for tests/hil/test_ilc_session.py.
 *
 *   ilc_probe PARAMS|- TABLE      (PARAMS: parameter file, "-" = defaults)
 *
 * Builds the controller's ILC configuration exactly as scara-fc does (params_file_load +
 * ctl_config_from_params), loads TABLE with ilc_persist_load (read-only: unlike ilc_file_load
 * it never moves a refused file aside), then answers one line per stdin line
 * "Q2 THETA_R" (binary angles, unsigned 32-bit integers) with the correction ilc_step returns
 * (Q15.16 N, an integer), without learning.  First output line: "cells N reps K".
 */
#include <inttypes.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "ctl.h"
#include "ilc_persist.h"
#include "params_file.h"

int main(int argc, char **argv)
{
    if (argc != 3) {
        fprintf(stderr, "usage: ilc_probe PARAMS|- TABLE\n");
        return 2;
    }
    static params_t p;
    params_defaults(&p);
    char err[1024];
    if (strcmp(argv[1], "-") != 0 && params_file_load(argv[1], &p, err, sizeof err) != 0) {
        fprintf(stderr, "ilc_probe: %s\n", err);
        return 2;
    }
    static ctl_config_t cfg;
    ctl_cfg_error_t ce;
    if (ctl_config_from_params(&p, &cfg, &ce) != 0) {
        fprintf(stderr, "ilc_probe: %s: configuration refused\n", argv[1]);
        return 2;
    }
    static uint8_t img[ILC_PERSIST_MAX + 1];
    FILE *f = fopen(argv[2], "rb");
    if (f == NULL) {
        perror(argv[2]);
        return 1;
    }
    const size_t len = fread(img, 1, sizeof img, f);
    fclose(f);
    static ilc_state_t st;
    (void)ilc_init(&cfg.ilc, &st);
    const ilc_persist_result_t r = ilc_persist_load(&cfg.ilc, &st, img, len);
    if (r.code != ILC_PERSIST_OK) {
        fprintf(stderr, "ilc_probe: %s: %s\n", argv[2], ilc_persist_code_str(r.code));
        return 1;
    }
    printf("cells %" PRIu32 " reps %" PRIu32 "\n", st.cells_used, st.reps_learned);
    uint32_t q2, thr;
    while (scanf("%" SCNu32 " %" SCNu32, &q2, &thr) == 2) {
        q16_t dfn = 0;
        (void)ilc_step(&cfg.ilc, &st, q2, thr, 0, false, &dfn);
        printf("%" PRId32 "\n", dfn);
    }
    return 0;
}
