/* fuzz_ilc.c — libFuzzer harness: the ILC table image (firmware/core/ilc_persist.c), both the
 * paper's (q2, theta_r) table "ILCT" and the contour-position table "ILCP", in memory and through
 * the file layer (firmware/port/posix/ilc_file.c: load, move aside, atomic save).
 *
 * The configuration is the firmware's default one (params_defaults + ctl_config_from_params).
 * Input: byte 0 is a set of flags, the rest is the image:
 *   bit 0  the contour-position loader (else the paper's)
 *   bit 1  write the config's grid, geometry and learner fields into the header (so that the
 *          fuzzer reaches the cell checks from any seed)
 *   bit 2  recompute the CRC-32 in the last 4 bytes (so that it reaches everything after it)
 *   bit 3  also through the file layer (a file in a private temporary folder)
 *
 * Contract (abort = a finding):
 *  - load refuses exactly what check refuses, with the same code (plus duplicate / does-not-fit
 *    for the paper's store, which only load can see); a refused image leaves the state empty;
 *  - an accepted image holds exactly its cells: every cell is found with its values, the
 *    repetition counts are kept; it saves to an image of the same size that check accepts, and
 *    that image loads and saves again to the same bytes (for the path table: byte for byte the
 *    input, but for the two information-only header fields);
 *  - the file layer says OK exactly when the in-memory load accepts, moves a refused file aside
 *    (the refusal message names the file), and its save writes the in-memory save's bytes.
 */
#define _POSIX_C_SOURCE 200809L
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "ctl.h"
#include "ilc_file.h"
#include "ilc_persist.h"
#include "params_gen.h"

#include "fuzz_check.h"

static const char *fuzz_name = "fuzz_ilc";

#define IMG_MAX (ILC_PATH_PERSIST_MAX > ILC_PERSIST_MAX ? ILC_PATH_PERSIST_MAX : ILC_PERSIST_MAX)

static ctl_config_t g_cfg;
static ilc_state_t g_st, g_st2;
static ilc_path_state_t g_pst, g_pst2;
static uint8_t g_img[IMG_MAX + 64], g_s1[IMG_MAX], g_s2[IMG_MAX], g_rd[IMG_MAX + 64];
static char g_dir[64], g_path[128];
static int g_verbose; /* FUZZ_VERBOSE=1: the verdict of each input on stderr (seed triage) */

static void put16(uint8_t *p, uint32_t v)
{
    p[0] = (uint8_t)v;
    p[1] = (uint8_t)(v >> 8);
}
static void put32(uint8_t *p, uint32_t v)
{
    for (unsigned k = 0; k < 4u; k++) {
        p[k] = (uint8_t)(v >> (8u * k));
    }
}
static uint32_t get32(const uint8_t *p)
{
    return (uint32_t)p[0] | ((uint32_t)p[1] << 8) | ((uint32_t)p[2] << 16) | ((uint32_t)p[3] << 24);
}

/* the scratch folder goes at exit (a crash leaves it) */
static void remove_scratch(void)
{
    char rej[160];
    (void)snprintf(rej, sizeof rej, "%s.rejected.1", g_path);
    (void)unlink(rej);
    (void)unlink(g_path);
    (void)rmdir(g_dir);
}

int LLVMFuzzerInitialize(int *argc, char ***argv)
{
    (void)argc;
    (void)argv;
    params_t p;
    params_defaults(&p);
    ctl_cfg_error_t ce;
    if (ctl_config_from_params(&p, &g_cfg, &ce) != 0) {
        fprintf(stderr, "fuzz_ilc: the default parameters are refused: %s\n", ce.reason);
        abort();
    }
    g_verbose = getenv("FUZZ_VERBOSE") != NULL;
    const char *tmp = getenv("TMPDIR");
    (void)snprintf(g_dir, sizeof g_dir, "%s/fuzz_ilc.XXXXXX", tmp != NULL && strlen(tmp) < 40 ? tmp : "/tmp");
    if (mkdtemp(g_dir) == NULL) {
        perror("fuzz_ilc: mkdtemp");
        abort();
    }
    (void)snprintf(g_path, sizeof g_path, "%s/t.ilc", g_dir);
    (void)atexit(remove_scratch);
    return 0;
}

static size_t read_back(const char *path, uint8_t *buf, size_t cap)
{
    FILE *f = fopen(path, "rb");
    FUZZ_CHECK(f != NULL);
    const size_t n = fread(buf, 1, cap, f);
    (void)fclose(f);
    return n;
}

static void write_file(const char *path, const uint8_t *buf, size_t len)
{
    FILE *f = fopen(path, "wb");
    FUZZ_CHECK(f != NULL);
    FUZZ_CHECK(fwrite(buf, 1, len, f) == len);
    FUZZ_CHECK(fclose(f) == 0);
}

/* the file layer against the in-memory verdict; `saved`/`slen`: the in-memory save when OK */
static void through_file(int path_index, const uint8_t *img, size_t len, int ok,
                         const uint8_t *saved, size_t slen)
{
    char msg[1024], rej[160];
    (void)snprintf(rej, sizeof rej, "%s.rejected.1", g_path);
    (void)unlink(g_path);
    (void)unlink(rej);
    write_file(g_path, img, len);
    ilc_file_status_t fs;
    if (path_index) {
        fs = ilc_path_file_load(g_path, &g_cfg.ilc_path, &g_pst2, msg, sizeof msg);
    } else {
        fs = ilc_file_load(g_path, &g_cfg.ilc, &g_st2, msg, sizeof msg);
    }
    if (!ok) {
        FUZZ_CHECK(fs == ILC_FILE_REFUSED);
        FUZZ_CHECK(strstr(msg, "refused") != NULL && strstr(msg, g_path) != NULL);
        FUZZ_CHECK(access(g_path, F_OK) != 0 && access(rej, F_OK) == 0);
        FUZZ_CHECK(path_index ? g_pst2.n_committed == 0u : g_st2.cells_used == 0u);
        (void)unlink(rej);
        return;
    }
    FUZZ_CHECK(fs == ILC_FILE_OK);
    if (path_index) {
        fs = ilc_path_file_save(g_path, &g_cfg.ilc_path, &g_pst2, msg, sizeof msg);
    } else {
        fs = ilc_file_save(g_path, &g_cfg.ilc, &g_st2, msg, sizeof msg);
    }
    FUZZ_CHECK(fs == ILC_FILE_OK);
    const size_t n = read_back(g_path, g_rd, sizeof g_rd);
    FUZZ_CHECK(n == slen && memcmp(g_rd, saved, slen) == 0);
    (void)unlink(g_path);
}

static void paper(const uint8_t *img, size_t len, int file)
{
    const ilc_config_t *cfg = &g_cfg.ilc;
    const ilc_persist_result_t rc = ilc_persist_check(cfg, img, len);
    const ilc_persist_result_t rl = ilc_persist_load(cfg, &g_st, img, len);
    if (rc.code != ILC_PERSIST_OK) {
        FUZZ_CHECK(rl.code == rc.code);
    } else {
        FUZZ_CHECK(rl.code == ILC_PERSIST_OK || rl.code == ILC_PERSIST_DUPLICATE_CELL ||
                   rl.code == ILC_PERSIST_DOES_NOT_FIT);
    }
    FUZZ_CHECK(ilc_persist_code_str(rl.code) != NULL);
    if (g_verbose) {
        fprintf(stderr, "fuzz_ilc: paper table of %zu bytes: %s\n", len, ilc_persist_code_str(rl.code));
    }
    if (rl.code != ILC_PERSIST_OK) {
        FUZZ_CHECK(g_st.cells_used == 0u && g_st.reps_learned == 0u && g_st.reps_faulted == 0u);
        if (file) {
            through_file(0, img, len, 0, NULL, 0);
        }
        return;
    }
    const uint32_t n = get32(img + 28);
    FUZZ_CHECK(g_st.cells_used == n);
    FUZZ_CHECK(g_st.reps_learned == get32(img + 32) && g_st.reps_faulted == get32(img + 36));
    for (uint32_t k = 0; k < n; k++) {
        const uint8_t *c = img + ILC_PERSIST_HEADER + ILC_PERSIST_CELL * (size_t)k;
        const int32_t s = ilc_find(&g_st, get32(c));
        FUZZ_CHECK(s >= 0);
        FUZZ_CHECK((uint32_t)g_st.slot[s].prev.df == get32(c + 4));
        FUZZ_CHECK((uint32_t)g_st.slot[s].prev.e == get32(c + 8));
        FUZZ_CHECK(g_st.slot[s].prev.w == get32(c + 12));
    }
    size_t l1 = 0, l2 = 0;
    FUZZ_CHECK(ilc_persist_save(cfg, &g_st, g_s1, sizeof g_s1, &l1).code == ILC_PERSIST_OK);
    FUZZ_CHECK(l1 == len && l1 == ilc_persist_size(&g_st));
    FUZZ_CHECK(memcmp(g_s1, img, 40) == 0 && memcmp(g_s1 + 44, img + 44, 4) == 0);
    FUZZ_CHECK(ilc_persist_check(cfg, g_s1, l1).code == ILC_PERSIST_OK);
    FUZZ_CHECK(ilc_persist_load(cfg, &g_st2, g_s1, l1).code == ILC_PERSIST_OK);
    FUZZ_CHECK(ilc_persist_save(cfg, &g_st2, g_s2, sizeof g_s2, &l2).code == ILC_PERSIST_OK);
    FUZZ_CHECK(l2 == l1 && memcmp(g_s1, g_s2, l1) == 0);
    if (file) {
        through_file(0, img, len, 1, g_s1, l1);
    }
}

static void path(const uint8_t *img, size_t len, int file)
{
    const ilc_path_config_t *cfg = &g_cfg.ilc_path;
    const ilc_persist_result_t rc = ilc_path_persist_check(cfg, img, len);
    const ilc_persist_result_t rl = ilc_path_persist_load(cfg, &g_pst, img, len);
    FUZZ_CHECK(rl.code == rc.code);
    if (g_verbose) {
        fprintf(stderr, "fuzz_ilc: path table of %zu bytes: %s\n", len, ilc_persist_code_str(rl.code));
    }
    if (rl.code != ILC_PERSIST_OK) {
        FUZZ_CHECK(g_pst.n_committed == 0u && g_pst.n_cells == 0u && g_pst.reps_learned == 0u);
        if (file) {
            through_file(1, img, len, 0, NULL, 0);
        }
        return;
    }
    const uint32_t n = get32(img + 28);
    FUZZ_CHECK(g_pst.n_committed == n && g_pst.n_cells == n);
    for (uint32_t k = 0; k < n; k++) {
        const int32_t a = g_pst.cell[k].a;
        FUZZ_CHECK(a <= cfg->corr_limit && a >= -cfg->corr_limit);
    }
    size_t l1 = 0, l2 = 0;
    FUZZ_CHECK(ilc_path_persist_save(cfg, &g_pst, g_s1, sizeof g_s1, &l1).code == ILC_PERSIST_OK);
    FUZZ_CHECK(l1 == len && l1 == ilc_path_persist_size(&g_pst));
    /* byte for byte, but tol and the repeatability floor (information only: the config's) */
    FUZZ_CHECK(memcmp(g_s1, img, 40) == 0);
    FUZZ_CHECK(memcmp(g_s1 + 48, img + 48, len - 52u) == 0);
    FUZZ_CHECK(ilc_path_persist_check(cfg, g_s1, l1).code == ILC_PERSIST_OK);
    FUZZ_CHECK(ilc_path_persist_load(cfg, &g_pst2, g_s1, l1).code == ILC_PERSIST_OK);
    FUZZ_CHECK(ilc_path_persist_save(cfg, &g_pst2, g_s2, sizeof g_s2, &l2).code == ILC_PERSIST_OK);
    FUZZ_CHECK(l2 == l1 && memcmp(g_s1, g_s2, l1) == 0);
    if (file) {
        through_file(1, img, len, 1, g_s1, l1);
    }
}

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    if (size < 1u || size - 1u > sizeof g_img) {
        return 0;
    }
    const uint8_t flags = data[0];
    const size_t len = size - 1u;
    memcpy(g_img, data + 1, len);
    const int is_path = (flags & 1u) != 0u;
    if ((flags & 2u) != 0u && len >= 48u) {
        if (is_path) {
            const ilc_path_config_t *c = &g_cfg.ilc_path;
            put16(g_img + 8, ILC_PERSIST_INDEX_PATH);
            put16(g_img + 10, c->qf_m);
            put32(g_img + 12, (uint32_t)c->cell_m);
            put32(g_img + 16, c->lead_q8);
            put32(g_img + 20, (uint32_t)c->link1_m);
            put32(g_img + 24, (uint32_t)c->link2_m);
        } else {
            const ilc_config_t *c = &g_cfg.ilc;
            put16(g_img + 8, c->n1);
            put16(g_img + 10, c->n2);
            put32(g_img + 12, (uint32_t)c->q2_min);
            put32(g_img + 16, (uint32_t)c->q2_max);
            put32(g_img + 20, (uint32_t)c->link1_m);
            put32(g_img + 24, (uint32_t)c->link2_m);
            put16(g_img + 44, c->lead);
            put16(g_img + 46, c->qf_len > 1u ? c->qf_len : 1u);
        }
    }
    if ((flags & 4u) != 0u && len >= 4u) {
        put32(g_img + len - 4u, ilc_crc32(g_img, len - 4u));
    }
    const int file = (flags & 8u) != 0u;
    if (is_path) {
        path(g_img, len, file);
    } else {
        paper(g_img, len, file);
    }
    return 0;
}
