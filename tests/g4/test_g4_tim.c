/*
 * test_g4_tim.c — the TIM2 tick against a register model: PSC/ARR are preloaded and only an
 * update event (UG) loads them; SR is rc_w0 (write 0 clears, 1 leaves).
 */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <string.h>

#include <cmocka.h>

#include "g4_model.h"
#include "g4_reg.h"
#include "g4_tim.h"

#define OFF(f) ((uint32_t)offsetof(tim_regs_t, f))

typedef struct {
    tim_regs_t regs;
    g4_periph_t p;
    uint32_t psc_active, arr_active; /* the shadow registers the counter uses */
    uint32_t psc_at_cen;             /* shadow prescaler when CEN was set */
    uint32_t raise_on_read;          /* flags the "hardware" sets right after an SR read */
} mtim_t;
static mtim_t T;

static void on_write(g4_periph_t *p, uint32_t off, uint32_t old, uint32_t *val)
{
    mtim_t *m = p->ctx;
    if (off == OFF(SR)) {
        *val = old & *val; /* rc_w0 */
    } else if (off == OFF(EGR)) {
        if (*val & TIM_EGR_UG) {
            m->psc_active = m->regs.PSC;
            m->arr_active = m->regs.ARR;
            m->regs.CNT = 0;
            if (!(m->regs.CR1 & TIM_CR1_URS)) {
                m->regs.SR |= TIM_SR_UIF; /* UG without URS raises an interrupt */
            }
        }
        *val = 0;
    } else if (off == OFF(CR1)) {
        if ((*val & TIM_CR1_CEN) && !(old & TIM_CR1_CEN)) {
            m->psc_at_cen = m->psc_active;
        }
    }
}

static void on_read(g4_periph_t *p, uint32_t off, volatile uint32_t *reg, uint32_t *val)
{
    mtim_t *m = p->ctx;
    (void)val;
    if (off == OFF(SR) && m->raise_on_read) {
        *reg |= m->raise_on_read; /* after the value was taken: the driver has not seen it */
        m->raise_on_read = 0;
    }
}

static int setup(void **state)
{
    (void)state;
    g4_model_reset();
    memset(&T, 0, sizeof T);
    T.psc_active = 0xFFFF; /* whatever ran before */
    T.p = (g4_periph_t){"TIM2", &T.regs, sizeof T.regs, on_write, on_read, &T};
    g4_model_add(&T.p);
    return 0;
}

static void test_start_order_and_values(void **state)
{
    (void)state;
    assert_int_equal(tim_tick_start(&T.regs, 170000000U, 1000U, 600U), TIM_OK);
    const int i_stop = g4_log_find("TIM2", OFF(CR1), TIM_CR1_CEN, 0, 0);
    const int i_psc = g4_log_find("TIM2", OFF(PSC), 0, 0, 0);
    const int i_arr = g4_log_find("TIM2", OFF(ARR), 0, 0, 0);
    const int i_ug = g4_log_find("TIM2", OFF(EGR), TIM_EGR_UG, TIM_EGR_UG, 0);
    const int i_clr = g4_log_find("TIM2", OFF(SR), 0, 0, i_ug);
    const int i_ie = g4_log_find("TIM2", OFF(DIER), TIM_DIER_UIE, TIM_DIER_UIE, 0);
    const int i_cen = g4_log_find("TIM2", OFF(CR1), TIM_CR1_CEN, TIM_CR1_CEN, 0);
    if (!(i_stop == 0 && i_stop < i_psc && i_psc < i_ug && i_arr < i_ug && i_ug < i_clr &&
          i_clr < i_ie && i_ie < i_cen)) {
        g4_log_dump(0, g4_log_n);
        fail_msg("TIM2 order: stop %d PSC %d ARR %d UG %d SR %d DIER %d CEN %d", i_stop, i_psc,
                 i_arr, i_ug, i_clr, i_ie, i_cen);
    }
    /* 1 MHz counter, 1 ms period, deadline 600 µs; the prescaler was loaded before CEN */
    assert_int_equal(T.regs.PSC, 169);
    assert_int_equal(T.psc_at_cen, 169);
    assert_int_equal(T.arr_active, 999);
    assert_int_equal(T.regs.CCR1, 600);
    assert_int_equal(T.regs.DIER, TIM_DIER_UIE | TIM_DIER_CC1IE);
    assert_int_equal(T.regs.SR, 0); /* no spurious first interrupt (URS before UG) */
}

static void test_refusals(void **state)
{
    (void)state;
    assert_int_equal(tim_tick_start(&T.regs, 170500000U, 1000U, 600U), TIM_ERR_CLOCK);
    assert_int_equal(tim_tick_start(&T.regs, 170000000U, 1U, 0U), TIM_ERR_TICK);
    assert_int_equal(tim_tick_start(&T.regs, 170000000U, 70000U, 600U), TIM_ERR_TICK);
    assert_int_equal(tim_tick_start(&T.regs, 170000000U, 1000U, 1000U), TIM_ERR_DEADLINE);
    assert_int_equal(g4_log_n, 0); /* nothing touched */
    assert_string_equal(tim_status_str(TIM_ERR_TICK), "tick_us outside 2..65536");
}

static void test_events_keep_a_late_flag(void **state)
{
    (void)state;
    assert_int_equal(tim_tick_start(&T.regs, 170000000U, 1000U, 600U), TIM_OK);
    T.regs.SR = TIM_SR_UIF;
    T.raise_on_read = TIM_SR_CC1IF; /* compare matches between the read and the clear */
    assert_int_equal(tim_tick_events(&T.regs), TIM_EV_TICK);
    assert_int_equal(T.regs.SR, TIM_SR_CC1IF); /* kept: the next interrupt sees it */
    assert_int_equal(tim_tick_events(&T.regs), TIM_EV_DEADLINE);
    assert_int_equal(T.regs.SR, 0);
    assert_int_equal(tim_tick_events(&T.regs), 0);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test_setup(test_start_order_and_values, setup),
        cmocka_unit_test_setup(test_refusals, setup),
        cmocka_unit_test_setup(test_events_keep_a_late_flag, setup),
    };
    return cmocka_run_group_tests_name("g4_tim", tests, NULL, NULL);
}
