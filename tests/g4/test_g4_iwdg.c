/*
 * test_g4_iwdg.c — the independent watchdog against a register model: PR/RLR writable only
 * after KR = 0x5555, SR.PVU/RVU busy for a while after each write, KR = 0xAAAA reloads.
 */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <string.h>

#include <cmocka.h>

#include "g4_iwdg.h"
#include "g4_model.h"

#define OFF(f) ((uint32_t)offsetof(iwdg_regs_t, f))

typedef struct {
    iwdg_regs_t regs;
    g4_periph_t p;
    int started, unlocked, reloads, busy_reads, stuck, ignored;
} miwdg_t;
static miwdg_t W;

static void on_write(g4_periph_t *p, uint32_t off, uint32_t old, uint32_t *val)
{
    miwdg_t *m = p->ctx;
    if (off == OFF(KR)) {
        if (*val == IWDG_KEY_START) {
            m->started = 1;
        } else if (*val == IWDG_KEY_UNLOCK) {
            m->unlocked = 1;
        } else {
            m->unlocked = 0;
            m->reloads += *val == IWDG_KEY_REFRESH;
        }
        *val = 0;
    } else if (off == OFF(PR) || off == OFF(RLR)) {
        if (!m->unlocked) {
            m->ignored++;
            *val = old;
            return;
        }
        m->regs.SR |= off == OFF(PR) ? 1U : 2U;
        m->busy_reads = 3;
    }
}

static void on_read(g4_periph_t *p, uint32_t off, volatile uint32_t *reg, uint32_t *val)
{
    miwdg_t *m = p->ctx;
    if (off == OFF(SR) && !m->stuck && m->busy_reads > 0 && --m->busy_reads == 0) {
        *reg = 0;
        *val = 0;
    }
}

static int setup(void **state)
{
    (void)state;
    g4_model_reset();
    memset(&W, 0, sizeof W);
    W.regs.RLR = 0xFFF;
    W.p = (g4_periph_t){"IWDG", &W.regs, sizeof W.regs, on_write, on_read, &W};
    g4_model_add(&W.p);
    return 0;
}

static void test_start_order(void **state)
{
    (void)state;
    assert_int_equal(iwdg_start(&W.regs, 32000U, 5000U), IWDG_OK);
    const int a = g4_log_find("IWDG", OFF(KR), 0xFFFF, IWDG_KEY_START, 0);
    const int b = g4_log_find("IWDG", OFF(KR), 0xFFFF, IWDG_KEY_UNLOCK, 0);
    const int c = g4_log_find("IWDG", OFF(PR), 0, 0, 0);
    const int d = g4_log_find("IWDG", OFF(RLR), 0, 0, 0);
    const int e = g4_log_find("IWDG", OFF(KR), 0xFFFF, IWDG_KEY_REFRESH, 0);
    if (!(a == 0 && a < b && b < c && c < d && d < e)) {
        g4_log_dump(0, g4_log_n);
        fail_msg("IWDG order: start %d unlock %d PR %d RLR %d refresh %d", a, b, c, d, e);
    }
    /* 5 ms at 32 kHz: /4 → 8 kHz, 40 counts → RLR 39; both taken (unlocked) */
    assert_int_equal(W.regs.PR, 0);
    assert_int_equal(W.regs.RLR, 39);
    assert_int_equal(W.ignored, 0);
    assert_int_equal(W.busy_reads, 0); /* the refresh came after SR cleared */
    assert_int_equal(W.reloads, 1);
    iwdg_refresh(&W.regs);
    assert_int_equal(W.reloads, 2);
}

static void test_divider_and_refusals(void **state)
{
    (void)state;
    uint32_t pr = 9, rlr = 9;
    assert_int_equal(iwdg_divider(32000U, 1000000U, &pr, &rlr), 0); /* 1 s: /8, 4000 counts */
    assert_int_equal(pr, 1);
    assert_int_equal(rlr, 3999);
    assert_int_equal(iwdg_divider(32000U, 100000000U, &pr, &rlr), -1); /* 100 s > 32.8 s max */
    assert_int_equal(iwdg_start(&W.regs, 32000U, 100000000U), IWDG_ERR_TIMEOUT_RANGE);
    assert_int_equal(g4_log_n, 0);
    W.stuck = 1; /* LSI not running: the update never completes */
    assert_int_equal(iwdg_start(&W.regs, 32000U, 5000U), IWDG_ERR_SR_TIMEOUT);
    assert_int_equal(W.reloads, 0);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test_setup(test_start_order, setup),
        cmocka_unit_test_setup(test_divider_and_refusals, setup),
    };
    return cmocka_run_group_tests_name("g4_iwdg", tests, NULL, NULL);
}
