/*
 * qprof.c — a QEMU TCG plugin (plugin API version 1, QEMU 7.2 as Debian 12 ships it): the
 * Cortex-M4 instructions of each ctl_step of a PIL session, per function (docs/pil.md; make
 * prof-pil, tools/qemu_prof/prof_pil.py).
 *
 * Each translated block's instruction count is added, when the block runs, to the function that
 * holds its first address (the symbol table of `arm-none-eabi-nm -n -S`), between the entry of
 * ctl_step (start=) and the return to its caller (end=). Per tick: "TICK total" lines in
 * OUT.ticks; ticks of at least thr= instructions broken down by function in OUT, with the worst
 * tick and, per function, the most and the mean of all ticks. A block that an exception cuts
 * short is counted whole, so a tick can differ from the SysTick count by a few instructions.
 * Debian has no qemu-plugin.h: the few declarations used are written out below (the API's
 * version 1 signatures).
 *
 * args: syms=FILE start=HEX end=HEX out=FILE [thr=N]
 */
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

typedef uint64_t qemu_plugin_id_t;
struct qemu_plugin_tb;
enum qemu_plugin_cb_flags { QEMU_PLUGIN_CB_NO_REGS, QEMU_PLUGIN_CB_R_REGS, QEMU_PLUGIN_CB_RW_REGS };
typedef void (*qemu_plugin_vcpu_tb_trans_cb_t)(qemu_plugin_id_t id, struct qemu_plugin_tb *tb);
typedef void (*qemu_plugin_vcpu_udata_cb_t)(unsigned int vcpu_index, void *userdata);
typedef void (*qemu_plugin_udata_cb_t)(qemu_plugin_id_t id, void *userdata);
void qemu_plugin_register_vcpu_tb_trans_cb(qemu_plugin_id_t id, qemu_plugin_vcpu_tb_trans_cb_t cb);
void qemu_plugin_register_vcpu_tb_exec_cb(struct qemu_plugin_tb *tb, qemu_plugin_vcpu_udata_cb_t cb,
                                          enum qemu_plugin_cb_flags flags, void *userdata);
size_t qemu_plugin_tb_n_insns(const struct qemu_plugin_tb *tb);
uint64_t qemu_plugin_tb_vaddr(const struct qemu_plugin_tb *tb);
void qemu_plugin_register_atexit_cb(qemu_plugin_id_t id, qemu_plugin_udata_cb_t cb, void *userdata);
__attribute__((visibility("default"))) int qemu_plugin_version = 1;

#define NF 4096
static uint64_t faddr[NF];
static uint64_t fsize[NF];
static char *fname[NF];
static int nf;
static uint64_t a_start, a_end;
static uint64_t thr = 9000;
static FILE *out, *ticks;
static int in_tick;
static uint64_t tick_no;
static uint64_t cnt[NF + 1];
static uint64_t total;
static uint64_t fmax[NF + 1];
static uint64_t fsum[NF + 1];
static uint64_t best_total;
static uint64_t best_tick;
static uint64_t best_cnt[NF + 1];

typedef struct { int f; uint32_t n; int kind; } tbinfo;

static int lookup(uint64_t pc)
{
    int lo = 0, hi = nf - 1, r = NF;
    while (lo <= hi) {
        int m = (lo + hi) / 2;
        if (faddr[m] <= pc) { r = m; lo = m + 1; } else { hi = m - 1; }
    }
    if (r < NF && pc < faddr[r] + (fsize[r] ? fsize[r] : 1)) return r;
    return NF;
}

static void dump(FILE *f, uint64_t tk, uint64_t tot, const uint64_t *c)
{
    fprintf(f, "tick %llu total %llu:", (unsigned long long)tk, (unsigned long long)tot);
    /* descending */
    static int idx[NF + 1];
    int k = 0;
    for (int i = 0; i <= NF; ++i) if (c[i]) idx[k++] = i;
    for (int i = 0; i < k; ++i)
        for (int j = i + 1; j < k; ++j)
            if (c[idx[j]] > c[idx[i]]) { int t = idx[i]; idx[i] = idx[j]; idx[j] = t; }
    for (int i = 0; i < k; ++i)
        fprintf(f, " %s=%llu", idx[i] < NF ? fname[idx[i]] : "?", (unsigned long long)c[idx[i]]);
    fprintf(f, "\n");
}

static void exec_cb(unsigned int vcpu, void *ud)
{
    (void)vcpu;
    tbinfo *t = ud;
    if (t->kind == 1) {
        in_tick = 1;
        total = 0;
        memset(cnt, 0, sizeof cnt);
    } else if (t->kind == 2 && in_tick) {
        in_tick = 0;
        fprintf(ticks, "%llu %llu\n", (unsigned long long)tick_no, (unsigned long long)total);
        for (int i = 0; i <= NF; ++i) {
            if (cnt[i] > fmax[i]) fmax[i] = cnt[i];
            fsum[i] += cnt[i];
        }
        if (total >= thr) dump(out, tick_no, total, cnt);
        if (total > best_total) {
            best_total = total; best_tick = tick_no;
            memcpy(best_cnt, cnt, sizeof cnt);
        }
        tick_no++;
        return;
    }
    if (in_tick) {
        cnt[t->f] += t->n;
        total += t->n;
    }
}

static void trans_cb(qemu_plugin_id_t id, struct qemu_plugin_tb *tb)
{
    (void)id;
    tbinfo *t = malloc(sizeof *t);
    uint64_t pc = qemu_plugin_tb_vaddr(tb);
    t->f = lookup(pc);
    t->n = (uint32_t)qemu_plugin_tb_n_insns(tb);
    t->kind = (pc == a_start) ? 1 : ((pc == a_end) ? 2 : 0);
    qemu_plugin_register_vcpu_tb_exec_cb(tb, exec_cb, QEMU_PLUGIN_CB_NO_REGS, t);
}

static void at_exit(qemu_plugin_id_t id, void *ud)
{
    (void)id; (void)ud;
    fprintf(out, "WORST ");
    dump(out, best_tick, best_total, best_cnt);
    fprintf(out, "MAXPERFUNC");
    for (int i = 0; i <= NF; ++i)
        if (fmax[i]) fprintf(out, " %s=%llu/%llu", i < NF ? fname[i] : "?", (unsigned long long)fmax[i],
                             (unsigned long long)(tick_no ? fsum[i] / tick_no : 0));
    fprintf(out, "\n");
    fclose(out);
    fclose(ticks);
}

__attribute__((visibility("default"))) int qemu_plugin_install(qemu_plugin_id_t id, const void *info, int argc,
                                                               char **argv)
{
    (void)info;
    const char *syms = NULL, *o = "/tmp/qprof/out.txt";
    for (int i = 0; i < argc; ++i) {
        if (!strncmp(argv[i], "syms=", 5)) syms = argv[i] + 5;
        else if (!strncmp(argv[i], "start=", 6)) a_start = strtoull(argv[i] + 6, NULL, 16);
        else if (!strncmp(argv[i], "end=", 4)) a_end = strtoull(argv[i] + 4, NULL, 16);
        else if (!strncmp(argv[i], "out=", 4)) o = argv[i] + 4;
        else if (!strncmp(argv[i], "thr=", 4)) thr = strtoull(argv[i] + 4, NULL, 10);
    }
    FILE *s = syms ? fopen(syms, "r") : NULL;
    if (!s) { fprintf(stderr, "qprof: syms=FILE needed\n"); return -1; }
    char line[512];
    while (nf < NF && fgets(line, sizeof line, s)) {
        unsigned long long a, z; char ty; char nm[400];
        if (sscanf(line, "%llx %llx %c %399s", &a, &z, &ty, nm) == 4 && (ty == 't' || ty == 'T')) {
            faddr[nf] = a & ~1ull; fsize[nf] = z; fname[nf] = strdup(nm); nf++;
        }
    }
    fclose(s);
    for (int i = 0; i + 1 < nf; ++i) if (fsize[i] == 0) fsize[i] = faddr[i + 1] - faddr[i];
    char tp[600];
    snprintf(tp, sizeof tp, "%s.ticks", o);
    out = fopen(o, "w");
    ticks = fopen(tp, "w");
    qemu_plugin_register_vcpu_tb_trans_cb(id, trans_cb);
    qemu_plugin_register_atexit_cb(id, at_exit, NULL);
    return 0;
}
