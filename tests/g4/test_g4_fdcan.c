/*
 * test_g4_fdcan.c — the FDCAN1 driver against the register model (g4_model_fdcan.h):
 * bit timing, RM0440's initialisation order, filters, TX FIFO, RX FIFO 0, bus health.
 */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <string.h>

#include <cmocka.h>

#include "canmsg.h"
#include "g4_fdcan.h"
#include "g4_model.h"
#include "g4_model_fdcan.h"
#include "g4_reg.h"

#define OFF(f) ((uint32_t)offsetof(fdcan_regs_t, f))

static mfd_t M;
static const uint16_t k_ids0[] = {0x182, 0x183, 0x184};
static const uint16_t k_ids1[] = {0x702, 0x703, 0x704};
static const fdcan_config_t k_cfg = {.kernel_hz = 170000000U,
                                     .nominal_bps = CANMSG_BITRATE,
                                     .data_bps = CANMSG_DATA_BITRATE,
                                     .nominal_sp_pm = 800,
                                     .data_sp_pm = 750,
                                     .fifo0_ids = k_ids0,
                                     .n_fifo0 = 3,
                                     .fifo1_ids = k_ids1,
                                     .n_fifo1 = 3};

static int setup(void **state)
{
    (void)state;
    g4_model_reset();
    mfd_init(&M);
    return 0;
}

static void test_timing_170mhz(void **state)
{
    (void)state;
    fdcan_timing_t n, d;
    const char *why = NULL;
    assert_int_equal(fdcan_timing_pair(&k_cfg, &n, &d, &why), 0);
    /* one prescaler (5: 34 MHz quanta) in both phases: 1 Mbit/s = 34 tq, 2 Mbit/s = 17 tq */
    assert_int_equal(n.brp, 5);
    assert_int_equal(d.brp, 5);
    assert_int_equal(1 + n.tseg1 + n.tseg2, 34);
    assert_int_equal(1 + d.tseg1 + d.tseg2, 17);
    assert_int_equal(n.tseg1, 26); /* sample point 27/34 = 79.4 % */
    assert_int_equal(n.tseg2, 7);
    assert_int_equal(d.tseg1, 12); /* 13/17 = 76.5 % */
    assert_int_equal(d.tseg2, 4);
    /* the bit rates come out exact */
    assert_int_equal(170000000U / (n.brp * (1 + n.tseg1 + n.tseg2)), 1000000U);
    assert_int_equal(170000000U / (d.brp * (1 + d.tseg1 + d.tseg2)), 2000000U);
}

static void test_timing_80mhz_and_refusals(void **state)
{
    (void)state;
    fdcan_config_t c = k_cfg;
    c.kernel_hz = 80000000U;
    fdcan_timing_t n, d;
    const char *why = NULL;
    assert_int_equal(fdcan_timing_pair(&c, &n, &d, &why), 0);
    assert_int_equal(n.brp, 1); /* 80 MHz quanta: 80 tq and 40 tq (CiA 601-3's clock) */
    assert_int_equal(1 + n.tseg1 + n.tseg2, 80);
    assert_int_equal(1 + d.tseg1 + d.tseg2, 40);
    /* 7 MHz cannot give 2 Mbit/s in whole quanta */
    c.kernel_hz = 7000000U;
    why = NULL;
    assert_int_equal(fdcan_timing_pair(&c, &n, &d, &why), -1);
    assert_non_null(why);
    fdcan_timing_t t;
    assert_int_equal(fdcan_timing(170000000U, 1000000U, 950U, 512, 256, 128, &t, &why), -1);
    assert_non_null(strstr(why, "sample point"));
    /* and fdcan_init refuses before touching a register */
    g4_model_reset();
    mfd_init(&M);
    assert_int_equal(fdcan_init(&M.regs, M.mram, &c, NULL, NULL), FDCAN_ERR_TIMING);
    assert_int_equal(g4_log_n, 0);
}

static void test_init_order(void **state)
{
    (void)state;
    M.regs.CCCR = 0; /* after a previous run: normal operation */
    M.init_target = 0;
    fdcan_timing_t n, d;
    assert_int_equal(fdcan_init(&M.regs, M.mram, &k_cfg, &n, &d), FDCAN_OK);
    const int i_init = g4_log_find("FDCAN", OFF(CCCR), FDCAN_CCCR_INIT, FDCAN_CCCR_INIT, 0);
    const int i_cce = g4_log_find("FDCAN", OFF(CCCR), FDCAN_CCCR_CCE, FDCAN_CCCR_CCE, 0);
    const int i_fd = g4_log_find("FDCAN", OFF(CCCR), FDCAN_CCCR_FDOE | FDCAN_CCCR_BRSE,
                                 FDCAN_CCCR_FDOE | FDCAN_CCCR_BRSE, 0);
    const int i_nbtp = g4_log_find("FDCAN", OFF(NBTP), 0, 0, 0);
    const int i_dbtp = g4_log_find("FDCAN", OFF(DBTP), 0, 0, 0);
    const int i_gfc = g4_log_find("FDCAN", OFF(RXGFC), 0, 0, 0);
    const int i_run = g4_log_find("FDCAN", OFF(CCCR), FDCAN_CCCR_INIT, 0, i_cce);
    if (!(i_init >= 0 && i_init < i_cce && i_cce <= i_fd && i_fd < i_nbtp && i_nbtp < i_dbtp &&
          i_dbtp < i_gfc && i_gfc < i_run)) {
        g4_log_dump(0, g4_log_n);
        fail_msg("FDCAN init order: INIT %d CCE %d FDOE %d NBTP %d DBTP %d RXGFC %d run %d", i_init,
                 i_cce, i_fd, i_nbtp, i_dbtp, i_gfc, i_run);
    }
    /* the protected registers took the values: nothing was written while locked */
    assert_int_equal(M.protected_ignored, 0);
    assert_int_equal(M.regs.NBTP, FDCAN_NBTP(7, 5, 26, 7));
    assert_int_equal(M.regs.DBTP, FDCAN_DBTP(4, 5, 12, 4));
    assert_int_equal(M.regs.CCCR & (FDCAN_CCCR_INIT | FDCAN_CCCR_CCE), 0);
    assert_int_equal(M.regs.CCCR & (FDCAN_CCCR_FDOE | FDCAN_CCCR_BRSE),
                     FDCAN_CCCR_FDOE | FDCAN_CCCR_BRSE);
    assert_int_equal(M.regs.TXBC & FDCAN_TXBC_TFQM, 0); /* FIFO, not queue */
}

/* the model is the hardware: a bit-timing write outside INIT & CCE does not stick */
static void test_model_protects_nbtp(void **state)
{
    (void)state;
    const uint32_t before = M.regs.NBTP;
    M.regs.CCCR = FDCAN_CCCR_INIT; /* INIT without CCE */
    G4_WR(M.regs.NBTP, 0x12345678U);
    assert_int_equal(M.regs.NBTP, before);
    assert_int_equal(M.protected_ignored, 1);
}

static void test_init_timeouts(void **state)
{
    (void)state;
    M.regs.CCCR = 0;
    M.init_target = 0;
    M.never_ack = 1;
    assert_int_equal(fdcan_init(&M.regs, M.mram, &k_cfg, NULL, NULL), FDCAN_ERR_INIT_TIMEOUT);
    g4_model_reset();
    mfd_init(&M);
    M.refuse_cce = 1;
    assert_int_equal(fdcan_init(&M.regs, M.mram, &k_cfg, NULL, NULL), FDCAN_ERR_CCE_REFUSED);
    /* never left INIT: the node is off the bus */
    assert_int_equal(M.regs.CCCR & FDCAN_CCCR_INIT, FDCAN_CCCR_INIT);
    assert_string_equal(fdcan_status_str(FDCAN_ERR_CCE_REFUSED), "CCCR.CCE did not set");
}

static void test_filters(void **state)
{
    (void)state;
    assert_int_equal(fdcan_init(&M.regs, M.mram, &k_cfg, NULL, NULL), FDCAN_OK);
    /* dual-id elements: two into FIFO 0 (SFEC 1), two into FIFO 1 (SFEC 2), LSS = 4,
     * non-matching and remote frames rejected */
    assert_int_equal(M.mram[0], FDCAN_SFE_DUAL(0, 0x182, 0x183));
    assert_int_equal(M.mram[1], FDCAN_SFE_DUAL(0, 0x184, 0x184));
    assert_int_equal(M.mram[2], FDCAN_SFE_DUAL(1, 0x702, 0x703));
    assert_int_equal(M.mram[3], FDCAN_SFE_DUAL(1, 0x704, 0x704));
    assert_int_equal(M.mram[0] >> 27, (1U << 3) | 1U); /* SFT 01, SFEC 001 */
    assert_int_equal(M.mram[2] >> 27, (1U << 3) | 2U); /* SFT 01, SFEC 010 */
    assert_int_equal(M.mram[4], 0);
    assert_int_equal((M.regs.RXGFC >> 16) & 0x1F, 4);
    assert_int_equal((M.regs.RXGFC >> 4) & 3, 2);
    assert_int_equal((M.regs.RXGFC >> 2) & 3, 2);
    assert_int_equal(M.regs.RXGFC & 3, 3);
    /* an id above 11 bits is refused */
    static const uint16_t bad[] = {0x182, 0x800};
    fdcan_config_t c = k_cfg;
    c.fifo1_ids = bad;
    c.n_fifo1 = 2;
    assert_int_equal(fdcan_init(&M.regs, M.mram, &c, NULL, NULL), FDCAN_ERR_FILTERS);
}

static void test_send_and_fifo_full(void **state)
{
    (void)state;
    assert_int_equal(fdcan_init(&M.regs, M.mram, &k_cfg, NULL, NULL), FDCAN_OK);
    const uint8_t d[6] = {1, 2, 3, 4, 5, 6};
    assert_int_equal(fdcan_send(&M.regs, M.mram, 0x200, d, 6), FDCAN_OK);
    assert_int_equal(M.n_sent, 1);
    assert_int_equal(M.sent[0].e[0], 0x200U << 18);
    assert_int_equal(M.sent[0].e[1], FDCAN_E1_FDF | FDCAN_E1_BRS | FDCAN_E1_DLC(6));
    assert_int_equal(M.sent[0].e[2], 0x04030201U);
    assert_int_equal(M.sent[0].e[3], 0x00000605U);
    /* element written before TXBAR, at the put index */
    const int i_bar = g4_log_find("FDCAN", OFF(TXBAR), 0, 0, 0);
    assert_true(i_bar >= 0);
    assert_int_equal(g4_log[i_bar].val, 1U << 0);
    /* no ACK on the bus: the FIFO fills at 3, the 4th is refused and nothing is written */
    M.stall_tx = 1;
    for (int i = 0; i < 3; ++i) {
        assert_int_equal(fdcan_send(&M.regs, M.mram, 0x080, d, 1), FDCAN_OK);
    }
    const int bars = g4_log_count("FDCAN", OFF(TXBAR));
    assert_int_equal(fdcan_send(&M.regs, M.mram, 0x080, d, 1), FDCAN_ERR_TX_FULL);
    assert_int_equal(g4_log_count("FDCAN", OFF(TXBAR)), bars);
    assert_int_equal(fdcan_send(&M.regs, M.mram, 0x080, d, 9), FDCAN_ERR_LENGTH);
}

static void test_recv(void **state)
{
    (void)state;
    assert_int_equal(fdcan_init(&M.regs, M.mram, &k_cfg, NULL, NULL), FDCAN_OK);
    fdcan_frame_t f;
    assert_int_equal(fdcan_recv(&M.regs, M.mram, 0, &f), 0);
    const uint8_t a[8] = {0xA0, 1, 2, 3, 4, 5, 6, 7};
    const uint8_t b[3] = {0xB0, 9, 8};
    mfd_push_rx(&M, 0, 0x182, a, 8);
    mfd_push_rx(&M, 0, 0x183, b, 3);
    assert_int_equal(FDCAN_RXF0S_F0FL(M.regs.RXF0S), 2);
    assert_int_equal(fdcan_recv(&M.regs, M.mram, 0, &f), 1);
    assert_int_equal(f.id, 0x182);
    assert_int_equal(f.len, 8);
    assert_memory_equal(f.data, a, 8);
    assert_true(f.fd && f.brs);
    assert_int_equal(fdcan_recv(&M.regs, M.mram, 0, &f), 1);
    assert_int_equal(f.id, 0x183);
    assert_int_equal(f.len, 3);
    assert_int_equal(f.data[2], 8);
    assert_int_equal(fdcan_recv(&M.regs, M.mram, 0, &f), 0);
    /* RX FIFO 1 is read and acknowledged through its own registers */
    mfd_push_rx(&M, 1, 0x704, b, 1);
    assert_int_equal(fdcan_recv(&M.regs, M.mram, 0, &f), 0);
    assert_int_equal(fdcan_recv(&M.regs, M.mram, 1, &f), 1);
    assert_int_equal(f.id, 0x704);
    assert_int_equal(FDCAN_RXF0S_F0FL(M.regs.RXF1S), 0);
    assert_true(g4_log_find("FDCAN", OFF(RXF1A), 3, 0, 0) >= 0);
    /* each frame acknowledged with its get index, in order */
    const int a0 = g4_log_find("FDCAN", OFF(RXF0A), 3, 0, 0);
    const int a1 = g4_log_find("FDCAN", OFF(RXF0A), 3, 1, 0);
    assert_true(a0 >= 0 && a1 > a0);
}

static void test_health_bus_off_recovery(void **state)
{
    (void)state;
    assert_int_equal(fdcan_init(&M.regs, M.mram, &k_cfg, NULL, NULL), FDCAN_OK);
    fdcan_health_t h;
    memset(&h, 0, sizeof h);
    fdcan_poll_health(&M.regs, &h);
    assert_int_equal(h.flags, 0);
    /* error passive, then bus-off: the core sets INIT itself */
    M.regs.PSR = FDCAN_PSR_EP | FDCAN_PSR_EW;
    M.regs.ECR = 130U;
    fdcan_poll_health(&M.regs, &h);
    assert_int_equal(h.flags, FDCAN_HEALTH_PASSIVE | FDCAN_HEALTH_WARNING);
    assert_int_equal(h.passive, 1);
    assert_int_equal(h.tec, 130);
    M.regs.PSR = FDCAN_PSR_BO | FDCAN_PSR_EP | FDCAN_PSR_EW;
    M.regs.CCCR |= FDCAN_CCCR_INIT;
    M.init_target = FDCAN_CCCR_INIT;
    M.regs.IR = FDCAN_IR_BO;
    const uint8_t d[1] = {0};
    assert_int_equal(fdcan_send(&M.regs, M.mram, 0x080, d, 1), FDCAN_ERR_BUS_OFF);
    const int from = g4_log_n;
    fdcan_poll_health(&M.regs, &h);
    assert_true(h.flags & FDCAN_HEALTH_BUS_OFF);
    assert_true(h.flags & FDCAN_HEALTH_RECOVERING);
    assert_int_equal(h.bus_off, 1);
    /* recovery = INIT cleared (FDOE/BRSE kept), and IR.BO cleared by writing 1 */
    assert_true(g4_log_find("FDCAN", OFF(CCCR), FDCAN_CCCR_INIT, 0, from) >= 0);
    assert_int_equal(M.recoveries, 1);
    assert_int_equal(M.regs.IR & FDCAN_IR_BO, 0);
    /* still flagged while it lasts, counted once */
    M.regs.PSR = FDCAN_PSR_BO;
    fdcan_poll_health(&M.regs, &h);
    assert_int_equal(h.bus_off, 1);
    /* a lost frame (RX FIFO 0 full) */
    const uint8_t x[1] = {0};
    for (int i = 0; i < 4; ++i) {
        mfd_push_rx(&M, 0, 0x184, x, 1);
    }
    M.regs.PSR = 0;
    fdcan_poll_health(&M.regs, &h);
    assert_true(h.flags & FDCAN_HEALTH_RX_LOST);
    assert_int_equal(h.rx_lost, 1);
    assert_int_equal(M.regs.IR & FDCAN_IR_RF0L, 0);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test_setup(test_timing_170mhz, setup),
        cmocka_unit_test_setup(test_timing_80mhz_and_refusals, setup),
        cmocka_unit_test_setup(test_init_order, setup),
        cmocka_unit_test_setup(test_model_protects_nbtp, setup),
        cmocka_unit_test_setup(test_init_timeouts, setup),
        cmocka_unit_test_setup(test_filters, setup),
        cmocka_unit_test_setup(test_send_and_fifo_full, setup),
        cmocka_unit_test_setup(test_recv, setup),
        cmocka_unit_test_setup(test_health_bus_off_recovery, setup),
    };
    return cmocka_run_group_tests_name("g4_fdcan", tests, NULL, NULL);
}
