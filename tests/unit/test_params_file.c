/* test_params_file.c — the posix parameter-file loader: good files, and bad files each refused
 * with a message naming the file, the line, the parameter, the value and the allowed range,
 * leaving the parameters untouched (nothing half-loaded). */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <cmocka.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "fixconv.h"
#include "../../firmware/port/posix/params_file.h"

static char path[256];

static void write_file(const char *text)
{
    snprintf(path, sizeof path, "/tmp/test_params_file_%d.params", (int)getpid());
    FILE *f = fopen(path, "w");
    assert_non_null(f);
    fputs(text, f);
    fclose(f);
}

static void good_file(void **state)
{
    (void)state;
    write_file("# a run\n"
               "fn_set = 25.5   # N\n"
               "\n"
               "  vt_set=-0.01\n"
               "app_dir = -90\n"
               "gs_enable = false\n"
               "enc_ppr = 1000\n"
               "tf_f_on = +2.5e0\n"
               "tf_f_off = .5\n");
    params_t p;
    params_defaults(&p);
    char err[512] = "";
    assert_int_equal(params_file_load(path, &p, err, sizeof err), 0);
    assert_int_equal(p.fn_set, fixconv_q16(25.5));
    assert_int_equal(p.vt_set, fixconv_q24(-0.01));
    assert_int_equal(p.app_dir, (int32_t)fixconv_bang(-FIXCONV_PI / 2));
    assert_int_equal(p.gs_enable, 0);
    assert_int_equal(p.enc_ppr, 1000);
    assert_int_equal(p.tf_f_on, fixconv_q16(2.5)); /* decimal forms: sign, exponent, no leading 0 */
    assert_int_equal(p.tf_f_off, fixconv_q16(0.5));
    params_t d;
    params_defaults(&d);
    assert_int_equal(p.kp_v, d.kp_v); /* untouched parameters keep their values */
    unlink(path);
}

/* Save → load round-trips every value exactly. */
static void round_trip(void **state)
{
    (void)state;
    params_t p, q;
    params_defaults(&p);
    p.fn_set = fixconv_q16(17.123456);
    p.q2_min = (int32_t)fixconv_bang(0.3);
    p.kin_sing_s2 = 123456789;
    snprintf(path, sizeof path, "/tmp/test_params_file_rt_%d.params", (int)getpid());
    char err[512] = "";
    assert_int_equal(params_file_save(path, &p, err, sizeof err), 0);
    memset(&q, 0, sizeof q);
    params_defaults(&q);
    assert_int_equal(params_file_load(path, &q, err, sizeof err), 0);
    assert_memory_equal(&p, &q, sizeof p);
    unlink(path);
}

static void expect_refused(const char *text, const char *const *parts)
{
    write_file(text);
    params_t p, before;
    params_defaults(&p);
    p.kp_v = fixconv_q16(123.0); /* a non-default value that must survive */
    before = p;
    char err[512] = "";
    assert_int_equal(params_file_load(path, &p, err, sizeof err), -1);
    print_message("%s\n", err);
    assert_memory_equal(&p, &before, sizeof p); /* nothing half-loaded */
    for (const char *const *s = parts; *s != NULL; s++) {
        if (strstr(err, *s) == NULL) {
            fail_msg("message '%s' lacks '%s'", err, *s);
        }
    }
    assert_non_null(strstr(err, path));
    unlink(path);
}

static void bad_files(void **state)
{
    (void)state;
    /* out of range: line, name, value and the range with its unit */
    expect_refused("fn_set = 20\nvt_set = 0.02\nfn_set2 = 1\n",
                   (const char *const[]){":3:", "unknown parameter 'fn_set2'", NULL});
    expect_refused("kp_v = 100\nfn_set = 75\n",
                   (const char *const[]){":2:", "'fn_set'", "'75'", "out of range", "0 .. 60 N", NULL});
    expect_refused("enc_ppr = 2.5\n",
                   (const char *const[]){":1:", "'enc_ppr'", "'2.5'", "not an integer", NULL});
    expect_refused("fn_set = twenty\n",
                   (const char *const[]){":1:", "'fn_set'", "'twenty'", "not a number", NULL});
    expect_refused("gs_enable = maybe\n",
                   (const char *const[]){":1:", "'gs_enable'", "not 0, 1, true or false", NULL});
    expect_refused("fn_set = nan\n", (const char *const[]){":1:", "'fn_set'", "decimal only", NULL});
    /* only decimal numbers: strtod alone reads 0x14 as 20 (issue 18), inf and nan */
    expect_refused("fn_set = 0x14\n",
                   (const char *const[]){":1:", "'fn_set'", "'0x14'", "not a number (decimal only",
                                         "no hexadecimal", NULL});
    expect_refused("enc_ppr = 0X3E8\n",
                   (const char *const[]){":1:", "'enc_ppr'", "decimal only", NULL});
    expect_refused("fn_set = -inf\n", (const char *const[]){":1:", "'fn_set'", "decimal only", NULL});
    expect_refused("fn_set = 0x1p4\n", (const char *const[]){":1:", "decimal only", NULL});
    expect_refused("fn_set = 1e\n", (const char *const[]){":1:", "decimal only", NULL});
    expect_refused("fn_set = .\n", (const char *const[]){":1:", "decimal only", NULL});
    expect_refused("fn_set = 1e999\n", (const char *const[]){":1:", "'fn_set'", NULL});
    expect_refused("# ok\nfn_set 20\n", (const char *const[]){":2:", "expected 'name = value'", NULL});
    expect_refused("fn_set =\n", (const char *const[]){":1:", "expected 'name = value'", NULL});
    expect_refused("fn_set = 20\nfn_set = 21\n",
                   (const char *const[]){":2:", "'fn_set' given twice", "line 1", NULL});
    /* the first lines are valid: still nothing is applied when a later one is bad */
    expect_refused("fn_set = 30\nkp_v = 1\nq2_max = 200\n",
                   (const char *const[]){":3:", "'q2_max'", "'200'", "-180 .. 180 deg", NULL});
    /* cross-checks name both parameters, their values and lines */
    expect_refused("tf_f_on = 2\ntf_f_off = 2.5\n",
                   (const char *const[]){"'tf_f_off' = 2.5 N (line 2)", "'tf_f_on' = 2 N (line 1)",
                                         "hysteresis", NULL});
    expect_refused("q2_min = -20\n",
                   (const char *const[]){"'q2_min' = -20", "must not contain 0", NULL});
    char longline[700];
    memset(longline, 'x', sizeof longline);
    longline[sizeof longline - 1] = '\0';
    expect_refused(longline, (const char *const[]){":1:", "longer than", NULL});
    /* a missing file names the file and the reason */
    params_t p;
    params_defaults(&p);
    char err[512];
    assert_int_equal(params_file_load("/nonexistent/x.params", &p, err, sizeof err), -1);
    assert_non_null(strstr(err, "/nonexistent/x.params"));
    assert_non_null(strstr(err, "No such file"));
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(good_file),
        cmocka_unit_test(round_trip),
        cmocka_unit_test(bad_files),
    };
    return cmocka_run_group_tests_name("params_file", tests, NULL, NULL);
}
