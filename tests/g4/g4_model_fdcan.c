/*
 * g4_model_fdcan.c — FDCAN1 register model (g4_model_fdcan.h).
 */
#include "g4_model_fdcan.h"

#include <stddef.h>
#include <string.h>

#define OFF(f) ((uint32_t)offsetof(fdcan_regs_t, f))
#define CCCR_PROTECTED (0xFFFFFFFFU & ~(FDCAN_CCCR_INIT | FDCAN_CCCR_CCE))

static void update_txfqs(mfd_t *m)
{
    uint32_t pend = 0;
    for (int i = 0; i < 3; ++i) {
        pend += (m->tx_pending >> i) & 1U;
    }
    const uint32_t free_level = 3U - pend;
    m->regs.TXFQS = free_level | (m->tx_put << 16) | (free_level == 0U ? FDCAN_TXFQS_TFQF : 0U);
    m->regs.TXBRP = m->tx_pending;
}

static void update_rxfs(mfd_t *m, uint32_t fifo, uint32_t lost)
{
    const uint32_t v = m->rx_fill[fifo] | (m->rx_get[fifo] << 8) | (m->rx_put[fifo] << 16) |
                       (m->rx_fill[fifo] == 3U ? FDCAN_RXF0S_F0F : 0U) | (lost ? (1U << 25) : 0U);
    if (fifo == 0U) {
        m->regs.RXF0S = v;
    } else {
        m->regs.RXF1S = v;
    }
}

static void on_write(g4_periph_t *p, uint32_t off, uint32_t old, uint32_t *val)
{
    mfd_t *m = p->ctx;
    const int cfg_ok = (old & FDCAN_CCCR_INIT) && (old & FDCAN_CCCR_CCE);
    const uint32_t cccr = m->regs.CCCR;
    const int unlocked = (cccr & FDCAN_CCCR_INIT) && (cccr & FDCAN_CCCR_CCE);
    if (off == OFF(CCCR)) {
        /* INIT follows later (after ack_delay reads); CCE only while INIT is 1 */
        m->init_target = *val & FDCAN_CCCR_INIT;
        m->init_countdown = m->ack_delay;
        uint32_t v = old & FDCAN_CCCR_INIT;
        if ((*val & FDCAN_CCCR_CCE) && (old & FDCAN_CCCR_INIT) && (*val & FDCAN_CCCR_INIT) &&
            !m->refuse_cce) {
            v |= FDCAN_CCCR_CCE;
        }
        if (cfg_ok) {
            v |= *val & CCCR_PROTECTED;
        } else {
            v |= old & CCCR_PROTECTED;
            if ((*val & CCCR_PROTECTED) != (old & CCCR_PROTECTED)) {
                m->protected_ignored++;
            }
        }
        /* clearing INIT during bus-off starts (here: completes) the recovery */
        if (!(*val & FDCAN_CCCR_INIT) && (old & FDCAN_CCCR_INIT) && (m->regs.PSR & FDCAN_PSR_BO)) {
            m->regs.PSR &= ~FDCAN_PSR_BO;
            m->recoveries++;
        }
        *val = v;
    } else if (off == OFF(NBTP) || off == OFF(DBTP) || off == OFF(RXGFC) || off == OFF(TXBC) ||
               off == OFF(TDCR) || off == OFF(CKDIV) || off == OFF(XIDAM)) {
        if (!unlocked) {
            m->protected_ignored++;
            *val = old;
        }
    } else if (off == OFF(IR)) {
        *val = old & ~*val;
    } else if (off == OFF(RXF0A) || off == OFF(RXF1A)) {
        const uint32_t q = off == OFF(RXF0A) ? 0U : 1U;
        if (m->rx_fill[q] > 0 && (*val & 3U) == m->rx_get[q]) {
            m->rx_get[q] = (m->rx_get[q] + 1U) % 3U;
            m->rx_fill[q]--;
        }
        update_rxfs(m, q, 0);
    } else if (off == OFF(TXBAR)) {
        for (uint32_t i = 0; i < 3; ++i) {
            if (!(*val & (1U << i))) {
                continue;
            }
            const uint32_t *e = &m->mram[FDCAN_MRAM_TXBUF + i * FDCAN_ELEM_WORDS];
            if (m->n_sent < 64) {
                memcpy(m->sent[m->n_sent++].e, e, sizeof(uint32_t) * 4);
            }
            if (m->stall_tx) {
                m->tx_pending |= 1U << i;
            }
            m->tx_put = (i + 1U) % 3U;
        }
        update_txfqs(m);
        *val = 0;
    } else if (off == OFF(TXBCR)) {
        m->tx_pending &= ~*val;
        update_txfqs(m);
    } else if (off == OFF(RXF0S) || off == OFF(RXF1S) || off == OFF(TXFQS) || off == OFF(PSR) ||
               off == OFF(ECR) || off == OFF(TXBRP)) {
        *val = old; /* read-only */
    }
}

static void on_read(g4_periph_t *p, uint32_t off, volatile uint32_t *reg, uint32_t *val)
{
    mfd_t *m = p->ctx;
    if (off == OFF(CCCR) && !m->never_ack) {
        if (m->init_countdown > 0) {
            m->init_countdown--;
        } else if ((*reg & FDCAN_CCCR_INIT) != m->init_target) {
            *reg = (*reg & ~FDCAN_CCCR_INIT) | m->init_target;
            if (!m->init_target) {
                *reg &= ~FDCAN_CCCR_CCE; /* CCE clears with INIT */
            }
            *val = *reg;
        }
    }
}

void mfd_init(mfd_t *m)
{
    memset(m, 0, sizeof *m);
    m->regs.CCCR = FDCAN_CCCR_INIT; /* reset value: initialisation mode */
    m->init_target = FDCAN_CCCR_INIT;
    m->regs.NBTP = 0x06000A03U; /* reset values (RM0440) */
    m->regs.DBTP = 0x00000A33U;
    m->ack_delay = 3;
    m->periph = (g4_periph_t){"FDCAN", &m->regs, sizeof m->regs, on_write, on_read, m};
    m->periph_mram = (g4_periph_t){"MRAM", m->mram, sizeof m->mram, NULL, NULL, m};
    update_txfqs(m);
    update_rxfs(m, 0, 0);
    update_rxfs(m, 1, 0);
    g4_model_add(&m->periph);
    g4_model_add(&m->periph_mram);
}

void mfd_push_rx(mfd_t *m, uint32_t fifo, uint32_t id, const uint8_t *data, uint32_t len)
{
    if (m->rx_fill[fifo] == 3U) {
        m->regs.IR |= fifo == 0U ? FDCAN_IR_RF0L : FDCAN_IR_RF1L;
        update_rxfs(m, fifo, 1);
        return;
    }
    const uint32_t base = fifo == 0U ? FDCAN_MRAM_RXF0 : FDCAN_MRAM_RXF1;
    uint32_t *e = &m->mram[base + m->rx_put[fifo] * FDCAN_ELEM_WORDS];
    e[0] = FDCAN_E0_STDID(id);
    e[1] = FDCAN_E1_FDF | FDCAN_E1_BRS | FDCAN_E1_DLC(len);
    uint32_t w[2] = {0, 0};
    for (uint32_t i = 0; i < len && i < 8; ++i) {
        w[i / 4] |= (uint32_t)data[i] << (8 * (i % 4));
    }
    e[2] = w[0];
    e[3] = w[1];
    m->rx_put[fifo] = (m->rx_put[fifo] + 1U) % 3U;
    m->rx_fill[fifo]++;
    update_rxfs(m, fifo, 0);
}
