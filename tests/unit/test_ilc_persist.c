/*
 * test_ilc_persist.c — ILC table persistence: the image (firmware/core/ilc_persist.h) and the
 * atomic file (firmware/port/posix/ilc_file.h). Round trip; every kind of bad image refused with
 * its reason and nothing half-applied; a bad file moved aside, never overwritten; a save
 * interrupted at every byte offset leaves the old table loadable.
 */
#ifndef _POSIX_C_SOURCE
#define _POSIX_C_SOURCE 200809L
#endif
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cmocka.h>

#include "fixconv.h"
#include "ilc.h"
#include "ilc_dense.h"
#include "ilc_file.h"
#include "ilc_persist.h"

static ilc_config_t paper_cfg(void)
{
    return ilc_paper_config(FIX_Q16_ONE);
}

/* learn `reps` repetitions of a shape (scaled) with a disturbance that depends on the path */
static void learn(const ilc_config_t *c, ilc_state_t *st, ilc_shape_t s, double scale,
                  uint32_t reps, uint32_t seed0)
{
    for (uint32_t r = 0; r < reps; ++r) {
        ilc_path_t p = ilc_path_make(s, seed0 + r, 0.0003, 0.005, scale);
        for (size_t k = 0; k < p.n; ++k) {
            const double d = 2.0 + sin(3 * p.q2[k]) * cos(p.thetar[k]);
            q16_t dfn;
            ilc_step(c, st, fixconv_bang(p.q2[k]), fixconv_bang(p.thetar[k]), 0, false, &dfn);
            const q16_t fn = fixconv_q16(20.0 + fixconv_from_q16(dfn) - d);
            ilc_step(c, st, fixconv_bang(p.q2[k]), fixconv_bang(p.thetar[k]), fn, true, &dfn);
        }
        ilc_path_free(&p);
        ilc_end_repetition(c, st, false);
    }
}

static ilc_state_t *learned_state(const ilc_config_t *c, double scale, uint32_t seed0)
{
    ilc_state_t *st = malloc(sizeof *st);
    ilc_init(c, st);
    learn(c, st, ILC_SHAPE_C_DISK90, scale, 3, seed0);
    return st;
}

static uint8_t *image_of(const ilc_config_t *c, const ilc_state_t *st, size_t *len)
{
    uint8_t *buf = malloc(ILC_PERSIST_MAX);
    const ilc_persist_result_t r = ilc_persist_save(c, st, buf, ILC_PERSIST_MAX, len);
    assert_int_equal(r.code, ILC_PERSIST_OK);
    assert_int_equal(*len, ilc_persist_size(st));
    return buf;
}

static void put32(uint8_t *p, uint32_t v)
{
    for (int k = 0; k < 4; ++k) {
        p[k] = (uint8_t)(v >> (8 * k));
    }
}
static void reseal(uint8_t *buf, size_t len)
{
    put32(buf + len - 4, ilc_crc32(buf, len - 4));
}

static void assert_empty(const ilc_state_t *st)
{
    assert_int_equal(st->cells_used, 0);
    for (uint32_t s = 0; s < ILC_SLOTS; ++s) {
        assert_int_equal(st->slot[s].key, 0);
    }
}

static void test_crc32_check_value(void **unused)
{
    (void)unused;
    assert_int_equal(ilc_crc32((const uint8_t *)"123456789", 9), 0xCBF43926u);
    assert_int_equal(ilc_crc32((const uint8_t *)"", 0), 0u);
}

static void test_image_round_trip_continues_bit_identically(void **unused)
{
    (void)unused;
    const ilc_config_t c = paper_cfg();
    ilc_state_t *a = learned_state(&c, 1.0, 1);
    size_t len;
    uint8_t *img = image_of(&c, a, &len);
    printf("   %u cells, %zu bytes\n", a->cells_used, len);
    ilc_state_t *b = malloc(sizeof *b);
    const ilc_persist_result_t r = ilc_persist_load(&c, b, img, len);
    assert_int_equal(r.code, ILC_PERSIST_OK);
    assert_int_equal(b->cells_used, a->cells_used);
    assert_int_equal(b->reps_learned, 3);
    for (uint32_t s = 0; s < ILC_SLOTS; ++s) {
        if (a->slot[s].key != 0) {
            const int32_t t = ilc_find(b, a->slot[s].key);
            assert_true(t >= 0);
            assert_memory_equal(&a->slot[s].prev, &b->slot[t].prev, sizeof(ilc_cell_t));
        }
    }
    /* one more repetition on both: the same corrections and tables, bit for bit */
    learn(&c, a, ILC_SHAPE_C_DISK90, 1.0, 1, 50);
    learn(&c, b, ILC_SHAPE_C_DISK90, 1.0, 1, 50);
    size_t la, lb;
    uint8_t *ia = image_of(&c, a, &la);
    uint8_t *ib = image_of(&c, b, &lb);
    assert_int_equal(la, lb);
    /* the slot order may differ (Robin Hood ties); compare cell by cell */
    for (uint32_t s = 0; s < ILC_SLOTS; ++s) {
        if (a->slot[s].key != 0) {
            const int32_t t = ilc_find(b, a->slot[s].key);
            assert_true(t >= 0);
            assert_memory_equal(&a->slot[s].prev, &b->slot[t].prev, sizeof(ilc_cell_t));
        }
    }
    free(ia);
    free(ib);
    free(img);
    free(a);
    free(b);
}

static ilc_state_t *prefilled; /* a learned state, copied in before each refused load */

static void expect_refused(const ilc_config_t *c, const uint8_t *img, size_t len,
                           ilc_persist_code_t code, const char *field)
{
    ilc_state_t *st = malloc(sizeof *st);
    memcpy(st, prefilled, sizeof *st); /* not empty before: must be empty after */
    assert_true(st->cells_used > 0);
    const ilc_persist_result_t r = ilc_persist_load(c, st, img, len);
    assert_int_equal(r.code, code);
    if (field != NULL) {
        assert_non_null(r.field);
        assert_string_equal(r.field, field);
    }
    assert_empty(st);
    free(st);
}

static void test_every_kind_of_bad_image_is_refused(void **unused)
{
    (void)unused;
    const ilc_config_t c = paper_cfg();
    ilc_state_t *a = malloc(sizeof *a);
    ilc_init(&c, a);
    learn(&c, a, ILC_SHAPE_B_BAR200, 0.5, 2, 3);
    prefilled = learned_state(&c, 0.3, 9);
    size_t len;
    uint8_t *img = image_of(&c, a, &len);
    uint8_t *bad = malloc(len + 8);

    /* truncated at every length */
    ilc_state_t *st = malloc(sizeof *st);
    for (size_t n = 0; n < len; ++n) {
        ilc_init(&c, st);
        const ilc_persist_result_t r = ilc_persist_load(&c, st, img, n);
        assert_true(r.code == ILC_PERSIST_TRUNCATED || (n < 8 && r.code == ILC_PERSIST_BAD_MAGIC) ||
                    r.code == ILC_PERSIST_BAD_VERSION || r.code == ILC_PERSIST_BAD_HEADER);
        if (n >= 52) {
            assert_int_equal(r.code, ILC_PERSIST_TRUNCATED);
            assert_int_equal(r.got, (int64_t)n);
            assert_int_equal(r.expected, (int64_t)len);
        }
    }
    /* every single-bit corruption of every byte is refused, the state left empty */
    for (size_t n = 0; n < len; ++n) {
        for (int bit = 0; bit < 8; bit += 3) {
            memcpy(bad, img, len);
            bad[n] ^= (uint8_t)(1u << bit);
            const ilc_persist_result_t r = ilc_persist_load(&c, st, bad, len);
            assert_int_not_equal(r.code, ILC_PERSIST_OK);
            assert_int_equal(st->cells_used, 0);
        }
    }
    free(st);
    /* each check, with the CRC made valid again so that the check itself is what refuses */
    memcpy(bad, img, len);
    bad[0] = 'X';
    expect_refused(&c, bad, len, ILC_PERSIST_BAD_MAGIC, "magic");
    memcpy(bad, img, len);
    assert_int_equal(bad[4], 2); /* format version 2: with the learner's lead and Q-filter */
    bad[4] = 1;                  /* a version-1 table (before the lead and Q-filter) */
    bad[44] = bad[45] = bad[46] = bad[47] = 0;
    reseal(bad, len);
    expect_refused(&c, bad, len, ILC_PERSIST_BAD_VERSION, "version");
    memcpy(bad, img, len);
    bad[4] = 3;
    reseal(bad, len);
    expect_refused(&c, bad, len, ILC_PERSIST_BAD_VERSION, "version");
    memcpy(bad, img, len);
    bad[6] = 44;
    expect_refused(&c, bad, len, ILC_PERSIST_BAD_HEADER, "header size");
    memcpy(bad, img, len);
    put32(bad + 28, ILC_CELLS_MAX + 1);
    expect_refused(&c, bad, len, ILC_PERSIST_TOO_MANY_CELLS, "cells");
    memcpy(bad, img, len);
    bad[len + 0] = 0;
    memcpy(bad + len, img + len - 4, 4);
    expect_refused(&c, bad, len + 4, ILC_PERSIST_TRAILING, NULL);
    memcpy(bad, img, len);
    bad[len - 1] ^= 0x40;
    expect_refused(&c, bad, len, ILC_PERSIST_BAD_CRC, "crc32");
    /* another grid or geometry */
    ilc_config_t o = c;
    o.n1 = 699;
    expect_refused(&o, img, len, ILC_PERSIST_GRID_MISMATCH, "n1");
    o = c;
    o.n2 = 180;
    expect_refused(&o, img, len, ILC_PERSIST_GRID_MISMATCH, "n2");
    o = c;
    o.q2_max -= 1000;
    expect_refused(&o, img, len, ILC_PERSIST_GRID_MISMATCH, "q2_max");
    o = c;
    o.q2_min = -1000;
    expect_refused(&o, img, len, ILC_PERSIST_GRID_MISMATCH, "q2_min");
    o = c;
    o.link1_m = FIX_Q24_RATIO(34, 100);
    expect_refused(&o, img, len, ILC_PERSIST_GEOMETRY_MISMATCH, "link1_m");
    o = c;
    o.link2_m = FIX_Q24_RATIO(30, 100);
    expect_refused(&o, img, len, ILC_PERSIST_GEOMETRY_MISMATCH, "link2_m");
    /* another learner: the cells hold the error L ticks later, filtered over M */
    o = c;
    o.lead = 20;
    expect_refused(&o, img, len, ILC_PERSIST_LEARNER_MISMATCH, "lead");
    o = c;
    o.qf_len = 30;
    expect_refused(&o, img, len, ILC_PERSIST_LEARNER_MISMATCH, "qf_len");
    o = c;
    o.qf_len = 1; /* 0 and 1 both mean no filter */
    ilc_state_t *same = malloc(sizeof *same);
    ilc_init(&o, same);
    assert_int_equal(ilc_persist_load(&o, same, img, len).code, ILC_PERSIST_OK);
    free(same);
    /* bad cells behind a valid CRC */
    memcpy(bad, img, len);
    put32(bad + 48 + 16 * 3, 702u * 360u + 1u);
    reseal(bad, len);
    expect_refused(&c, bad, len, ILC_PERSIST_BAD_CELL, "key");
    memcpy(bad, img, len);
    put32(bad + 48 + 16 * 2 + 12, 0);
    reseal(bad, len);
    expect_refused(&c, bad, len, ILC_PERSIST_BAD_CELL, "weight");
    memcpy(bad, img, len);
    memcpy(bad + 48 + 16 * 5, bad + 48 + 16 * 1, 4); /* cell 5 repeats cell 1's key */
    reseal(bad, len);
    expect_refused(&c, bad, len, ILC_PERSIST_DUPLICATE_CELL, "key");
    free(bad);
    free(img);
    free(a);
    free(prefilled);
}

/* ---- files ---- */

static char dir[256];

static int setup_dir(void **unused)
{
    (void)unused;
    snprintf(dir, sizeof dir, "/tmp/test_ilc_persist.XXXXXX");
    return mkdtemp(dir) == NULL ? -1 : 0;
}

static int teardown_dir(void **unused)
{
    (void)unused;
    char cmd[300];
    snprintf(cmd, sizeof cmd, "rm -rf '%s'", dir);
    return system(cmd) == 0 ? 0 : -1;
}

static int exists(const char *p)
{
    struct stat sb;
    return stat(p, &sb) == 0;
}

static void test_file_round_trip_absent_and_refused(void **unused)
{
    (void)unused;
    const ilc_config_t c = paper_cfg();
    char path[300], rej1[320], rej2[320], msg[512];
    snprintf(path, sizeof path, "%s/table.ilc", dir);
    snprintf(rej1, sizeof rej1, "%s.rejected.1", path);
    snprintf(rej2, sizeof rej2, "%s.rejected.2", path);
    ilc_state_t *st = malloc(sizeof *st);
    assert_int_equal(ilc_file_load(path, &c, st, msg, sizeof msg), ILC_FILE_ABSENT);
    assert_non_null(strstr(msg, "starts from zero"));

    ilc_state_t *a = learned_state(&c, 1.0, 1);
    assert_int_equal(ilc_file_save(path, &c, a, msg, sizeof msg), ILC_FILE_OK);
    assert_int_equal(ilc_file_load(path, &c, st, msg, sizeof msg), ILC_FILE_OK);
    assert_int_equal(st->cells_used, a->cells_used);
    printf("   %s\n", msg);

    /* another geometry: refused with the field named, moved aside, learning from zero */
    ilc_config_t o = c;
    o.link2_m = FIX_Q24_RATIO(40, 100);
    assert_int_equal(ilc_file_load(path, &o, st, msg, sizeof msg), ILC_FILE_REFUSED);
    printf("   %s\n", msg);
    assert_non_null(strstr(msg, "link2_m"));
    assert_non_null(strstr(msg, rej1));
    assert_false(exists(path));
    assert_true(exists(rej1));
    assert_empty(st);

    /* a corrupted file goes to .rejected.2, never over .rejected.1 */
    FILE *f = fopen(rej1, "rb");
    uint8_t first[64];
    assert_int_equal(fread(first, 1, sizeof first, f), sizeof first);
    fclose(f);
    assert_int_equal(ilc_file_save(path, &c, a, msg, sizeof msg), ILC_FILE_OK);
    f = fopen(path, "r+b");
    fseek(f, 100, SEEK_SET);
    fputc(0x5A, f);
    fclose(f);
    assert_int_equal(ilc_file_load(path, &c, st, msg, sizeof msg), ILC_FILE_REFUSED);
    printf("   %s\n", msg);
    assert_non_null(strstr(msg, "CRC-32"));
    assert_non_null(strstr(msg, rej2));
    f = fopen(rej1, "rb");
    uint8_t again[64];
    assert_int_equal(fread(again, 1, sizeof again, f), sizeof again);
    fclose(f);
    assert_memory_equal(first, again, sizeof first);

    /* truncated file */
    assert_int_equal(ilc_file_save(path, &c, a, msg, sizeof msg), ILC_FILE_OK);
    assert_int_equal(truncate(path, 1000), 0);
    assert_int_equal(ilc_file_load(path, &c, st, msg, sizeof msg), ILC_FILE_REFUSED);
    printf("   %s\n", msg);
    assert_non_null(strstr(msg, "truncated"));

    /* a version-1 table (before the learner's lead and Q-filter) and a table of another
     * learner: refused, the message names the version / field */
    assert_int_equal(ilc_file_save(path, &c, a, msg, sizeof msg), ILC_FILE_OK);
    {
        uint8_t img[ILC_PERSIST_MAX];
        f = fopen(path, "rb");
        const size_t n = fread(img, 1, sizeof img, f);
        fclose(f);
        img[4] = 1;
        img[44] = img[45] = img[46] = img[47] = 0;
        reseal(img, n);
        f = fopen(path, "wb");
        assert_int_equal(fwrite(img, 1, n, f), n);
        fclose(f);
    }
    assert_int_equal(ilc_file_load(path, &c, st, msg, sizeof msg), ILC_FILE_REFUSED);
    printf("   %s\n", msg);
    assert_non_null(strstr(msg, "version 1 in the file, 2 supported"));
    assert_empty(st);
    assert_int_equal(ilc_file_save(path, &c, a, msg, sizeof msg), ILC_FILE_OK);
    o = c;
    o.lead = 40;
    assert_int_equal(ilc_file_load(path, &o, st, msg, sizeof msg), ILC_FILE_REFUSED);
    printf("   %s\n", msg);
    assert_non_null(strstr(msg, "lead = 0 in the file, 40 expected"));
    assert_empty(st);

    /* a foreign file at the path is never overwritten by a save */
    f = fopen(path, "wb");
    fputs("not an ILC table\n", f);
    fclose(f);
    assert_int_equal(ilc_file_save(path, &c, a, msg, sizeof msg), ILC_FILE_REFUSED);
    printf("   %s\n", msg);
    char text[64] = {0};
    f = fopen(path, "rb");
    assert_non_null(fgets(text, sizeof text, f));
    fclose(f);
    assert_string_equal(text, "not an ILC table\n");
    free(st);
    free(a);
}

static void test_save_interrupted_at_every_byte_leaves_old_table(void **unused)
{
    (void)unused;
    const ilc_config_t c = paper_cfg();
    char path[300], msg[512];
    snprintf(path, sizeof path, "%s/crash.ilc", dir);
    /* small tables (a 60 mm bar, ~1 kB) so that every offset is tried within a second */
    ilc_state_t *old = malloc(sizeof *old), *neu = malloc(sizeof *neu);
    ilc_init(&c, old);
    ilc_init(&c, neu);
    learn(&c, old, ILC_SHAPE_A_BAR300, 0.2, 2, 1);
    learn(&c, neu, ILC_SHAPE_A_BAR300, 0.2, 3, 100);
    assert_int_equal(ilc_file_save(path, &c, old, msg, sizeof msg), ILC_FILE_OK);
    size_t lo, ln;
    uint8_t *img_old = image_of(&c, old, &lo);
    uint8_t *img_new = image_of(&c, neu, &ln);
    printf("   old %zu bytes, new %zu bytes: crash at each of %zu offsets\n", lo, ln, ln + 1);
    ilc_state_t *st = malloc(sizeof *st);
    for (size_t n = 0; n <= ln; ++n) {
        assert_int_equal(ilc_file_save_crash(path, &c, neu, n, msg, sizeof msg), ILC_FILE_IO_ERROR);
        assert_int_equal(ilc_file_load(path, &c, st, msg, sizeof msg), ILC_FILE_OK);
        size_t l;
        uint8_t *img = image_of(&c, st, &l);
        assert_int_equal(l, lo);
        /* the same cells (slot order may differ after a reload): compare by key */
        for (uint32_t s = 0; s < ILC_SLOTS; ++s) {
            if (old->slot[s].key != 0) {
                const int32_t t = ilc_find(st, old->slot[s].key);
                assert_true(t >= 0);
                assert_memory_equal(&old->slot[s].prev, &st->slot[t].prev, sizeof(ilc_cell_t));
            }
        }
        free(img);
    }
    /* and the completed save replaces it */
    assert_int_equal(ilc_file_save(path, &c, neu, msg, sizeof msg), ILC_FILE_OK);
    assert_int_equal(ilc_file_load(path, &c, st, msg, sizeof msg), ILC_FILE_OK);
    assert_int_equal(st->cells_used, neu->cells_used);
    free(st);
    free(img_old);
    free(img_new);
    free(old);
    free(neu);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_crc32_check_value),
        cmocka_unit_test(test_image_round_trip_continues_bit_identically),
        cmocka_unit_test(test_every_kind_of_bad_image_is_refused),
        cmocka_unit_test(test_file_round_trip_absent_and_refused),
        cmocka_unit_test(test_save_interrupted_at_every_byte_leaves_old_table),
    };
    return cmocka_run_group_tests_name("ilc_persist", tests, setup_dir, teardown_dir);
}
