/* fuzz_params.c — libFuzzer harness: the firmware's parameter file (firmware/port/posix/
 * params_file.c, `name = value` lines checked against firmware/params/params.csv and the
 * controller's cross-checks).
 *
 * Input: the file's text (cut at the first NUL, as params_file_load refuses a NUL byte).
 * Contract (abort = a finding):
 *  - refused: the parameters are untouched (all or nothing) and the message is one non-empty
 *    line that starts with the file name;
 *  - accepted: every parameter is inside its table range (params_check), the controller builds
 *    its configuration from them (ctl_config_from_params), and the set written back as text
 *    (params_format_value for every parameter, as params_file_save writes it) loads again to
 *    exactly the same stored values.
 */
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "ctl.h"
#include "params_file.h"
#include "params_gen.h"

#include "fuzz_check.h"

static const char *fuzz_name = "fuzz_params";

static char g_text[1 << 16];
static char g_back[PARAM_COUNT * 96 + 1];
static int round_trip(const params_t *p, int all);
static ctl_config_t g_cfg;

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    if (size >= sizeof g_text) {
        return 0;
    }
    memcpy(g_text, data, size);
    g_text[size] = '\0';
    params_t p, p0;
    params_defaults(&p);
    p0 = p;
    char err[512] = "";
    const int rc = params_text_load(g_text, "fuzz.params", &p, err, sizeof err);
    if (rc != 0) {
        FUZZ_CHECK(rc == -1);
        FUZZ_CHECK(memcmp(&p, &p0, sizeof p) == 0);
        FUZZ_CHECK(strncmp(err, "fuzz.params", 11) == 0);
        FUZZ_CHECK(strchr(err, '\n') == NULL);
        return 0;
    }
    unsigned bad = 0;
    FUZZ_CHECK(params_check(&p, &bad) == 0);
    for (unsigned i = 0; i < (unsigned)PARAM_COUNT; i++) {
        const param_meta_t *m = params_meta(i);
        const int32_t v = params_get(&p, i);
        FUZZ_CHECK(v >= m->min && v <= m->max);
    }
    ctl_cfg_error_t ce;
    FUZZ_CHECK(ctl_config_from_params(&p, &g_cfg, &ce) == 0);

    /* written back (as params_file_save writes each line) and loaded again onto the defaults:
     * the same.  Only the parameters that differ from the defaults are written (the rest would
     * reload as the defaults they are; LLVMFuzzerInitialize checks that once for all of them):
     * 177 lines per input would spend the run in libFuzzer's strcmp hooks of params_find */
    if (round_trip(&p, 0) != 0) {
        abort();
    }
    return 0;
}

/* p written back and reloaded onto the defaults must give p; all: every parameter, else only
 * those that differ from the defaults.  0, or -1 after naming the difference */
static int round_trip(const params_t *p, int all)
{
    params_t d;
    params_defaults(&d);
    char err[512] = "";
    size_t at = 0;
    g_back[0] = '\0';
    for (unsigned i = 0; i < (unsigned)PARAM_COUNT; i++) {
        if (!all && params_get(p, i) == params_get(&d, i)) {
            continue;
        }
        char v[48];
        FUZZ_CHECK(params_format_value(i, params_get(p, i), v, sizeof v) < (int)sizeof v);
        const int n = snprintf(g_back + at, sizeof g_back - at, "%s = %s\n", params_meta(i)->name, v);
        FUZZ_CHECK(n > 0 && (size_t)n < sizeof g_back - at);
        at += (size_t)n;
    }
    params_t q = d;
    if (params_text_load(g_back, "back.params", &q, err, sizeof err) != 0) {
        fprintf(stderr, "fuzz_params: the accepted set, written back, is refused: %s\n", err);
        return -1;
    }
    for (unsigned i = 0; i < (unsigned)PARAM_COUNT; i++) {
        if (params_get(&q, i) != params_get(p, i)) {
            fprintf(stderr, "fuzz_params: '%s' stored %ld reloads as %ld\n", params_meta(i)->name,
                    (long)params_get(p, i), (long)params_get(&q, i));
            return -1;
        }
    }
    return 0;
}

int LLVMFuzzerInitialize(int *argc, char ***argv)
{
    (void)argc;
    (void)argv;
    params_t d;
    params_defaults(&d);
    if (round_trip(&d, 1) != 0) {
        abort();
    }
    return 0;
}
