/*
 * g4_fdcan.c — FDCAN1 driver (see g4_fdcan.h; RM0440 chapter 44).
 */
#include "g4_fdcan.h"

#include "g4_reg.h"

const char *fdcan_status_str(fdcan_status_t s)
{
    switch (s) {
    case FDCAN_OK: return "ok";
    case FDCAN_ERR_NULL: return "NULL pointer";
    case FDCAN_ERR_TIMING: return "no bit timing for the kernel clock and bit rates";
    case FDCAN_ERR_FILTERS: return "acceptance ids: too many or above 0x7FF";
    case FDCAN_ERR_INIT_TIMEOUT: return "CCCR.INIT did not read back 1";
    case FDCAN_ERR_CCE_REFUSED: return "CCCR.CCE did not set";
    case FDCAN_ERR_CONFIG_VERIFY: return "a protected register did not read back";
    case FDCAN_ERR_START_TIMEOUT: return "CCCR.INIT did not clear (bus not idle)";
    case FDCAN_ERR_TX_FULL: return "TX FIFO full";
    case FDCAN_ERR_LENGTH: return "payload longer than 8 bytes";
    case FDCAN_ERR_BUS_OFF: return "bus-off";
    }
    return "unknown";
}

int fdcan_timing(uint32_t kernel_hz, uint32_t bps, uint32_t sp_pm, uint32_t brp_max,
                 uint32_t tseg1_max, uint32_t tseg2_max, fdcan_timing_t *t, const char **why)
{
    static const char *const k_why_args = "bit rate 0, or sample point outside 500..900 permille";
    static const char *const k_why_none =
        "no prescaler gives an integer number of time quanta that fits TSEG1/TSEG2";
    if (bps == 0U || sp_pm < 500U || sp_pm > 900U || t == 0) {
        if (why != 0) {
            *why = k_why_args;
        }
        return -1;
    }
    for (uint32_t brp = 1U; brp <= brp_max; ++brp) {
        const uint64_t div = (uint64_t)brp * bps;
        if (div > kernel_hz || kernel_hz % div != 0U) {
            continue;
        }
        const uint32_t tq = (uint32_t)(kernel_hz / div); /* quanta per bit = 1 + tseg1 + tseg2 */
        /* 1 + tseg1 = round(tq · sp) */
        const uint32_t before = (tq * sp_pm + 500U) / 1000U;
        if (before < 2U || before >= tq) {
            continue;
        }
        const uint32_t tseg1 = before - 1U;
        const uint32_t tseg2 = tq - before;
        if (tseg1 > tseg1_max || tseg2 > tseg2_max) {
            continue;
        }
        t->brp = brp;
        t->tseg1 = tseg1;
        t->tseg2 = tseg2;
        t->sjw = tseg2;
        return 0;
    }
    if (why != 0) {
        *why = k_why_none;
    }
    return -1;
}

int fdcan_timing_pair(const fdcan_config_t *cfg, fdcan_timing_t *nominal, fdcan_timing_t *data,
                      const char **why)
{
    /* the data phase has the tighter limits: find its prescaler, then use it for both */
    for (uint32_t brp = 1U; brp <= 32U; ++brp) {
        fdcan_timing_t d;
        fdcan_timing_t n;
        if (cfg->kernel_hz % brp != 0U ||
            fdcan_timing(cfg->kernel_hz / brp, cfg->data_bps, cfg->data_sp_pm, 1U, 32U, 16U, &d,
                         why) != 0) {
            continue;
        }
        if (fdcan_timing(cfg->kernel_hz / brp, cfg->nominal_bps, cfg->nominal_sp_pm, 1U, 256U, 128U,
                         &n, why) != 0) {
            continue;
        }
        d.brp = brp;
        n.brp = brp;
        *nominal = n;
        *data = d;
        return 0;
    }
    return -1;
}

static int wait_cccr(const fdcan_regs_t *r, uint32_t mask, uint32_t want)
{
    for (uint32_t i = 0U; i < G4_WAIT_READS; ++i) {
        if ((G4_RD(r->CCCR) & mask) == want) {
            return 0;
        }
    }
    return -1;
}

static int ids_ok(const uint16_t *ids, uint32_t n)
{
    for (uint32_t i = 0U; i < n; ++i) {
        if (ids[i] > 0x7FFU) {
            return 0;
        }
    }
    return 1;
}

/* two ids per dual-id element (an odd last id is paired with itself) */
static void write_filters(uint32_t *elem, uint32_t fifo, const uint16_t *ids, uint32_t n)
{
    for (uint32_t e = 0U; e < (n + 1U) / 2U; ++e) {
        const uint32_t a = ids[2U * e];
        const uint32_t b = (2U * e + 1U < n) ? ids[2U * e + 1U] : a;
        G4_MEM_WR(&elem[e], FDCAN_SFE_DUAL(fifo, a, b));
    }
}

fdcan_status_t fdcan_init(fdcan_regs_t *r, uint32_t *mram, const fdcan_config_t *cfg,
                          fdcan_timing_t *nominal, fdcan_timing_t *data)
{
    if (r == 0 || mram == 0 || cfg == 0 || (cfg->n_fifo0 > 0U && cfg->fifo0_ids == 0) ||
        (cfg->n_fifo1 > 0U && cfg->fifo1_ids == 0)) {
        return FDCAN_ERR_NULL;
    }
    fdcan_timing_t nt;
    fdcan_timing_t dt;
    const char *why = 0;
    if (fdcan_timing_pair(cfg, &nt, &dt, &why) != 0) {
        return FDCAN_ERR_TIMING;
    }
    const uint32_t n_elem0 = (cfg->n_fifo0 + 1U) / 2U;
    const uint32_t n_elem1 = (cfg->n_fifo1 + 1U) / 2U;
    if (cfg->n_fifo0 > 2U * FDCAN_STD_FILTERS || cfg->n_fifo1 > 2U * FDCAN_STD_FILTERS ||
        n_elem0 + n_elem1 > FDCAN_STD_FILTERS || !ids_ok(cfg->fifo0_ids, cfg->n_fifo0) ||
        !ids_ok(cfg->fifo1_ids, cfg->n_fifo1)) {
        return FDCAN_ERR_FILTERS;
    }
    /* 1. initialisation mode */
    G4_WR(r->CCCR, FDCAN_CCCR_INIT);
    if (wait_cccr(r, FDCAN_CCCR_INIT, FDCAN_CCCR_INIT) != 0) {
        return FDCAN_ERR_INIT_TIMEOUT;
    }
    /* 2. configuration change enable */
    G4_WR(r->CCCR, FDCAN_CCCR_INIT | FDCAN_CCCR_CCE);
    if ((G4_RD(r->CCCR) & FDCAN_CCCR_CCE) == 0U) {
        return FDCAN_ERR_CCE_REFUSED;
    }
    /* 3. message RAM cleared, FD with bit-rate switch, automatic retransmission on */
    for (uint32_t i = 0U; i < FDCAN_MRAM_WORDS; ++i) {
        G4_MEM_WR(&mram[i], 0U);
    }
    const uint32_t cccr = FDCAN_CCCR_INIT | FDCAN_CCCR_CCE | FDCAN_CCCR_FDOE | FDCAN_CCCR_BRSE;
    G4_WR(r->CCCR, cccr);
    /* 4. bit timing */
    const uint32_t nbtp = FDCAN_NBTP(nt.sjw, nt.brp, nt.tseg1, nt.tseg2);
    const uint32_t dbtp = FDCAN_DBTP(dt.sjw, dt.brp, dt.tseg1, dt.tseg2);
    G4_WR(r->NBTP, nbtp);
    G4_WR(r->DBTP, dbtp);
    /* 5. filters: FIFO 0's ids, then FIFO 1's */
    write_filters(&mram[FDCAN_MRAM_FLS], 0U, cfg->fifo0_ids, cfg->n_fifo0);
    write_filters(&mram[FDCAN_MRAM_FLS + n_elem0], 1U, cfg->fifo1_ids, cfg->n_fifo1);
    const uint32_t rxgfc = FDCAN_RXGFC_LSS(n_elem0 + n_elem1) | FDCAN_RXGFC_ANFS_REJECT |
                           FDCAN_RXGFC_ANFE_REJECT | FDCAN_RXGFC_RRFS | FDCAN_RXGFC_RRFE;
    G4_WR(r->RXGFC, rxgfc);
    G4_WR(r->TXBC, 0U); /* TX FIFO mode (TFQM = 0) */
    G4_WR(r->IE, 0U);
    G4_WR(r->IR, FDCAN_IR_ALL);
    /* 6. the protected registers hold what was written (they ignore writes without CCE) */
    const uint32_t cccr_mask = FDCAN_CCCR_FDOE | FDCAN_CCCR_BRSE;
    if (G4_RD(r->NBTP) != nbtp || G4_RD(r->DBTP) != dbtp || G4_RD(r->RXGFC) != rxgfc ||
        (G4_RD(r->CCCR) & cccr_mask) != cccr_mask) {
        return FDCAN_ERR_CONFIG_VERIFY;
    }
    /* 7. normal operation: INIT = 0 (CCE is cleared by hardware with it) */
    G4_WR(r->CCCR, FDCAN_CCCR_FDOE | FDCAN_CCCR_BRSE);
    if (wait_cccr(r, FDCAN_CCCR_INIT, 0U) != 0) {
        return FDCAN_ERR_START_TIMEOUT;
    }
    if (nominal != 0) {
        *nominal = nt;
    }
    if (data != 0) {
        *data = dt;
    }
    return FDCAN_OK;
}

fdcan_status_t fdcan_send(fdcan_regs_t *r, uint32_t *mram, uint32_t id, const uint8_t *data,
                          uint32_t len)
{
    if (r == 0 || mram == 0 || (len > 0U && data == 0)) {
        return FDCAN_ERR_NULL;
    }
    if (len > 8U) {
        return FDCAN_ERR_LENGTH;
    }
    if ((G4_RD(r->PSR) & FDCAN_PSR_BO) != 0U) {
        return FDCAN_ERR_BUS_OFF;
    }
    const uint32_t q = G4_RD(r->TXFQS);
    if ((q & FDCAN_TXFQS_TFQF) != 0U) {
        return FDCAN_ERR_TX_FULL;
    }
    const uint32_t idx = FDCAN_TXFQS_TFQPI(q);
    uint32_t *e = &mram[FDCAN_MRAM_TXBUF + idx * FDCAN_ELEM_WORDS];
    G4_MEM_WR(&e[0], FDCAN_E0_STDID(id));
    G4_MEM_WR(&e[1], FDCAN_E1_FDF | FDCAN_E1_BRS | FDCAN_E1_DLC(len));
    uint32_t w[2] = {0U, 0U};
    for (uint32_t i = 0U; i < len; ++i) {
        w[i / 4U] |= (uint32_t)data[i] << (8U * (i % 4U));
    }
    G4_MEM_WR(&e[2], w[0]);
    G4_MEM_WR(&e[3], w[1]);
    G4_WR(r->TXBAR, 1U << idx);
    return FDCAN_OK;
}

/* DLC → bytes (ISO 11898-1 FD: 9..15 → 12, 16, 20, 24, 32, 48, 64) */
static uint32_t dlc_bytes(uint32_t dlc)
{
    static const uint8_t k_len[16] = {0, 1, 2, 3, 4, 5, 6, 7, 8, 12, 16, 20, 24, 32, 48, 64};
    return k_len[dlc & 0xFU];
}

int fdcan_recv(fdcan_regs_t *r, const uint32_t *mram, uint32_t fifo, fdcan_frame_t *f)
{
    const uint32_t s = (fifo == 0U) ? G4_RD(r->RXF0S) : G4_RD(r->RXF1S);
    if (FDCAN_RXF0S_F0FL(s) == 0U) {
        return 0;
    }
    const uint32_t gi = FDCAN_RXF0S_F0GI(s);
    const uint32_t base = (fifo == 0U) ? FDCAN_MRAM_RXF0 : FDCAN_MRAM_RXF1;
    const uint32_t *e = &mram[base + gi * FDCAN_ELEM_WORDS];
    const uint32_t e0 = G4_MEM_RD(&e[0]);
    const uint32_t e1 = G4_MEM_RD(&e[1]);
    const uint32_t w[2] = {G4_MEM_RD(&e[2]), G4_MEM_RD(&e[3])};
    f->id = (e0 >> 18) & 0x7FFU;
    f->len = dlc_bytes((e1 >> 16) & 0xFU);
    f->fd = (uint8_t)((e1 & FDCAN_E1_FDF) != 0U);
    f->brs = (uint8_t)((e1 & FDCAN_E1_BRS) != 0U);
    for (uint32_t i = 0U; i < 8U; ++i) {
        f->data[i] = (uint8_t)(w[i / 4U] >> (8U * (i % 4U)));
    }
    if (fifo == 0U) {
        G4_WR(r->RXF0A, gi);
    } else {
        G4_WR(r->RXF1A, gi);
    }
    return 1;
}

void fdcan_poll_health(fdcan_regs_t *r, fdcan_health_t *h)
{
    const uint32_t psr = G4_RD(r->PSR);
    const uint32_t ecr = G4_RD(r->ECR);
    const uint32_t ir = G4_RD(r->IR);
    uint32_t fl = 0U;
    if ((psr & FDCAN_PSR_BO) != 0U) {
        fl |= FDCAN_HEALTH_BUS_OFF;
    }
    if ((psr & FDCAN_PSR_EP) != 0U) {
        fl |= FDCAN_HEALTH_PASSIVE;
    }
    if ((psr & FDCAN_PSR_EW) != 0U) {
        fl |= FDCAN_HEALTH_WARNING;
    }
    if ((ir & (FDCAN_IR_RF0L | FDCAN_IR_RF1L)) != 0U) {
        fl |= FDCAN_HEALTH_RX_LOST;
        h->rx_lost++;
    }
    if ((fl & FDCAN_HEALTH_BUS_OFF) != 0U && (h->last_flags & FDCAN_HEALTH_BUS_OFF) == 0U) {
        h->bus_off++;
    }
    if ((fl & FDCAN_HEALTH_PASSIVE) != 0U && (h->last_flags & FDCAN_HEALTH_PASSIVE) == 0U) {
        h->passive++;
    }
    /* bus-off: the core set INIT; clearing it starts the recovery sequence */
    if ((fl & FDCAN_HEALTH_BUS_OFF) != 0U && (G4_RD(r->CCCR) & FDCAN_CCCR_INIT) != 0U) {
        G4_WR(r->CCCR, FDCAN_CCCR_FDOE | FDCAN_CCCR_BRSE);
        fl |= FDCAN_HEALTH_RECOVERING;
    }
    const uint32_t consumed =
        ir & (FDCAN_IR_RF0L | FDCAN_IR_RF1L | FDCAN_IR_EP | FDCAN_IR_EW | FDCAN_IR_BO);
    if (consumed != 0U) {
        G4_WR(r->IR, consumed);
    }
    h->tec = FDCAN_ECR_TEC(ecr);
    h->rec = FDCAN_ECR_REC(ecr);
    h->flags = fl;
    h->last_flags = fl;
}
