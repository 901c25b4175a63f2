/*
 * g4_model_fdcan.h — register model of FDCAN1 (RM0440 44): CCCR.INIT acknowledged after a few
 * reads (the clock-domain crossing), CCE only settable while INIT = 1 and cleared with it, the
 * protected registers (NBTP, DBTP, RXGFC, TXBC, TDCR, CCCR's FDOE/BRSE...) ignoring writes
 * unless INIT = CCE = 1, IR write-1-to-clear, RX FIFO 0/1 fill/get/put indices with RXFnA, the
 * TX FIFO with TXBAR/TXBRP/TXBCR/TXFQS, bus-off recovery when INIT is cleared.
 */
#ifndef SCARA_G4_MODEL_FDCAN_H
#define SCARA_G4_MODEL_FDCAN_H

#include "g4_fdcan.h"
#include "g4_model.h"

typedef struct {
    uint32_t e[4]; /* element words 0..3 as the driver wrote them */
} mfd_tx_t;

typedef struct {
    fdcan_regs_t regs;
    uint32_t mram[FDCAN_MRAM_WORDS];
    g4_periph_t periph, periph_mram;
    /* behaviour */
    int ack_delay;  /* reads of CCCR before INIT follows a write */
    int never_ack;  /* INIT never follows (no kernel clock) */
    int refuse_cce; /* CCE never sets */
    int stall_tx;   /* frames stay pending (no ACK on the bus) */
    /* state */
    uint32_t init_target;
    int init_countdown;
    int protected_ignored; /* writes to protected registers outside INIT & CCE */
    uint32_t rx_get[2], rx_put[2], rx_fill[2]; /* RX FIFO 0 and 1 */
    uint32_t tx_put, tx_pending;               /* pending bit mask */
    mfd_tx_t sent[64];
    int n_sent;
    int recoveries;
} mfd_t;

void mfd_init(mfd_t *m);
/* a frame arrives (FD + BRS) through a filter into RX FIFO `fifo`, or RFnL if it is full */
void mfd_push_rx(mfd_t *m, uint32_t fifo, uint32_t id, const uint8_t *data, uint32_t len);

#endif
