/*
 * g4_fdcan.h — FDCAN1 of the STM32G474, register level (RM0440 rev 8, chapter 44 "FD controller
 * area network"; the core is Bosch M_CAN). No vendor HAL.
 *
 * What the driver does: CAN FD with bit-rate switching (ISO 11898-1:2015 frames, CCCR.NISO = 0),
 * nominal and data bit timing computed from the kernel clock (fdcan_timing), standard (11-bit)
 * acceptance filters for the bus's ids into RX FIFO 0 (the frames of every tick) or RX FIFO 1
 * (the rest: heartbeats), everything else rejected, transmission through the TX FIFO
 * (3 elements), reception by polling both RX FIFOs, and bus health (bus-off,
 * error passive, error warning, lost frames) reported by fdcan_poll_health, which also starts
 * the bus-off recovery (clearing CCCR.INIT, RM0440 44.3.2 "Bus-off recovery").
 *
 * Message RAM (RM0440 44.3.3, fixed layout on the G4, 212 words per instance at
 * SRAMCAN_BASE + 0x350 * instance; word access only):
 *   0x000  28 standard filter elements × 1 word
 *   0x070   8 extended filter elements × 2 words
 *   0x0B0   3 RX FIFO 0 elements × 18 words (2 header words + 64 data bytes)
 *   0x188   3 RX FIFO 1 elements × 18 words
 *   0x260   3 TX event FIFO elements × 2 words
 *   0x278   3 TX buffer elements × 18 words
 */
#ifndef SCARA_G4_FDCAN_H
#define SCARA_G4_FDCAN_H

#include <stddef.h>
#include <stdint.h>

/* FDCAN registers (RM0440 44.4.40 register map) */
typedef struct {
    volatile uint32_t CREL;   /* 0x000 core release */
    volatile uint32_t ENDN;   /* 0x004 endian */
    uint32_t reserved0;       /* 0x008 */
    volatile uint32_t DBTP;   /* 0x00C data bit timing and prescaler (protected) */
    volatile uint32_t TEST;   /* 0x010 */
    volatile uint32_t RWD;    /* 0x014 RAM watchdog */
    volatile uint32_t CCCR;   /* 0x018 CC control */
    volatile uint32_t NBTP;   /* 0x01C nominal bit timing and prescaler (protected) */
    volatile uint32_t TSCC;   /* 0x020 timestamp counter configuration */
    volatile uint32_t TSCV;   /* 0x024 */
    volatile uint32_t TOCC;   /* 0x028 timeout counter configuration */
    volatile uint32_t TOCV;   /* 0x02C */
    uint32_t reserved1[4];    /* 0x030 */
    volatile uint32_t ECR;    /* 0x040 error counter */
    volatile uint32_t PSR;    /* 0x044 protocol status (LEC/DLEC clear on read) */
    volatile uint32_t TDCR;   /* 0x048 transmitter delay compensation (protected) */
    uint32_t reserved2;       /* 0x04C */
    volatile uint32_t IR;     /* 0x050 interrupt flags (write 1 to clear) */
    volatile uint32_t IE;     /* 0x054 */
    volatile uint32_t ILS;    /* 0x058 */
    volatile uint32_t ILE;    /* 0x05C */
    uint32_t reserved3[8];    /* 0x060 */
    volatile uint32_t RXGFC;  /* 0x080 global filter configuration (protected) */
    volatile uint32_t XIDAM;  /* 0x084 */
    volatile uint32_t HPMS;   /* 0x088 */
    uint32_t reserved4;       /* 0x08C */
    volatile uint32_t RXF0S;  /* 0x090 RX FIFO 0 status */
    volatile uint32_t RXF0A;  /* 0x094 RX FIFO 0 acknowledge */
    volatile uint32_t RXF1S;  /* 0x098 */
    volatile uint32_t RXF1A;  /* 0x09C */
    uint32_t reserved5[8];    /* 0x0A0 */
    volatile uint32_t TXBC;   /* 0x0C0 TX buffer configuration (protected) */
    volatile uint32_t TXFQS;  /* 0x0C4 TX FIFO/queue status */
    volatile uint32_t TXBRP;  /* 0x0C8 TX buffer request pending */
    volatile uint32_t TXBAR;  /* 0x0CC TX buffer add request */
    volatile uint32_t TXBCR;  /* 0x0D0 TX buffer cancellation request */
    volatile uint32_t TXBTO;  /* 0x0D4 */
    volatile uint32_t TXBCF;  /* 0x0D8 */
    volatile uint32_t TXBTIE; /* 0x0DC */
    volatile uint32_t TXBCIE; /* 0x0E0 */
    volatile uint32_t TXEFS;  /* 0x0E4 */
    volatile uint32_t TXEFA;  /* 0x0E8 */
    uint32_t reserved6[5];    /* 0x0EC */
    volatile uint32_t CKDIV;  /* 0x100 clock divider (FDCAN1 only, protected) */
} fdcan_regs_t;

#define FDCAN1_BASE 0x40006400U
#define SRAMCAN_BASE 0x4000A400U
#define FDCAN1_IT0_IRQN 21U

/* CCCR */
#define FDCAN_CCCR_INIT (1U << 0)
#define FDCAN_CCCR_CCE (1U << 1)
#define FDCAN_CCCR_ASM (1U << 2)
#define FDCAN_CCCR_CSA (1U << 3)
#define FDCAN_CCCR_CSR (1U << 4)
#define FDCAN_CCCR_MON (1U << 5)
#define FDCAN_CCCR_DAR (1U << 6)
#define FDCAN_CCCR_TEST (1U << 7)
#define FDCAN_CCCR_FDOE (1U << 8)
#define FDCAN_CCCR_BRSE (1U << 9)
#define FDCAN_CCCR_PXHD (1U << 12)
#define FDCAN_CCCR_EFBI (1U << 13)
#define FDCAN_CCCR_TXP (1U << 14)
#define FDCAN_CCCR_NISO (1U << 15)
/* NBTP: NSJW 31:25, NBRP 24:16, NTSEG1 15:8, NTSEG2 6:0 (each value − 1) */
#define FDCAN_NBTP(sjw, brp, tseg1, tseg2)                                                         \
    ((((uint32_t)(sjw)-1U) << 25) | (((uint32_t)(brp)-1U) << 16) | (((uint32_t)(tseg1)-1U) << 8) | \
     ((uint32_t)(tseg2)-1U))
/* DBTP: TDC 23, DBRP 20:16, DTSEG1 12:8, DTSEG2 7:4, DSJW 3:0 (each value − 1) */
#define FDCAN_DBTP(sjw, brp, tseg1, tseg2)                                                         \
    ((((uint32_t)(brp)-1U) << 16) | (((uint32_t)(tseg1)-1U) << 8) |                                \
     (((uint32_t)(tseg2)-1U) << 4) | ((uint32_t)(sjw)-1U))
/* PSR */
#define FDCAN_PSR_LEC_MASK 0x7U
#define FDCAN_PSR_EP (1U << 5)
#define FDCAN_PSR_EW (1U << 6)
#define FDCAN_PSR_BO (1U << 7)
/* ECR */
#define FDCAN_ECR_TEC(ecr) ((ecr)&0xFFU)
#define FDCAN_ECR_REC(ecr) (((ecr) >> 8) & 0x7FU)
/* IR */
#define FDCAN_IR_RF0L (1U << 2)
#define FDCAN_IR_RF1L (1U << 5)
#define FDCAN_IR_EP (1U << 17)
#define FDCAN_IR_EW (1U << 18)
#define FDCAN_IR_BO (1U << 19)
#define FDCAN_IR_ALL 0x00FFFFFFU
/* RXGFC: LSE 27:24, LSS 20:16, F0OM 9, F1OM 8, ANFS 5:4, ANFE 3:2, RRFS 1, RRFE 0 */
#define FDCAN_RXGFC_LSS(n) ((uint32_t)(n) << 16)
#define FDCAN_RXGFC_ANFS_REJECT (2U << 4)
#define FDCAN_RXGFC_ANFE_REJECT (2U << 2)
#define FDCAN_RXGFC_RRFS (1U << 1)
#define FDCAN_RXGFC_RRFE (1U << 0)
/* RXF0S (and RXF1S, same layout): RF0L 25, F0F 24, F0PI 17:16, F0GI 9:8, F0FL 3:0 */
#define FDCAN_RXF0S_F0FL(s) ((s)&0xFU)
#define FDCAN_RXF0S_F0GI(s) (((s) >> 8) & 0x3U)
#define FDCAN_RXF0S_F0PI(s) (((s) >> 16) & 0x3U)
#define FDCAN_RXF0S_F0F (1U << 24)
/* TXBC: TFQM 24 (0 = FIFO) */
#define FDCAN_TXBC_TFQM (1U << 24)
/* TXFQS: TFQF 21, TFQPI 17:16, TFGI 9:8, TFFL 2:0 */
#define FDCAN_TXFQS_TFFL(s) ((s)&0x7U)
#define FDCAN_TXFQS_TFQPI(s) (((s) >> 16) & 0x3U)
#define FDCAN_TXFQS_TFQF (1U << 21)

/* Message RAM (word offsets from the instance's start) */
#define FDCAN_MRAM_WORDS 212U
#define FDCAN_MRAM_FLS 0U     /* 28 standard filters */
#define FDCAN_MRAM_FLE 28U    /* 8 extended filters, 2 words each */
#define FDCAN_MRAM_RXF0 44U   /* 3 × 18 words */
#define FDCAN_MRAM_RXF1 98U   /* 3 × 18 words */
#define FDCAN_MRAM_TXEF 152U  /* 3 × 2 words */
#define FDCAN_MRAM_TXBUF 158U /* 3 × 18 words */
#define FDCAN_ELEM_WORDS 18U
#define FDCAN_STD_FILTERS 28U
#define FDCAN_FIFO_ELEMS 3U
/* standard filter element: SFT 31:30 (1 = dual id), SFEC 29:27 (1 = store in RX FIFO 0,
 * 2 = RX FIFO 1), SFID1 26:16, SFID2 10:0 */
#define FDCAN_SFE_DUAL(fifo, id1, id2)                                                             \
    ((1U << 30) | (((uint32_t)(fifo) + 1U) << 27) | (((uint32_t)(id1)&0x7FFU) << 16) |             \
     ((uint32_t)(id2)&0x7FFU))
/* RX/TX element header: word 0 bit 30 XTD, 29 RTR, standard id at 28:18; word 1 bit 21 FDF,
 * 20 BRS, DLC 19:16 */
#define FDCAN_E0_STDID(id) (((uint32_t)(id)&0x7FFU) << 18)
#define FDCAN_E0_XTD (1U << 30)
#define FDCAN_E0_RTR (1U << 29)
#define FDCAN_E1_FDF (1U << 21)
#define FDCAN_E1_BRS (1U << 20)
#define FDCAN_E1_DLC(n) (((uint32_t)(n)&0xFU) << 16)

/* Bit timing of one phase: the values themselves (not minus one). */
typedef struct {
    uint32_t brp;   /* prescaler: time quantum = brp / kernel clock */
    uint32_t tseg1; /* [tq] propagation + phase 1 */
    uint32_t tseg2; /* [tq] phase 2 */
    uint32_t sjw;   /* [tq] resynchronisation jump width (= tseg2) */
} fdcan_timing_t;

typedef struct {
    uint32_t kernel_hz;     /* FDCAN kernel clock (RCC CCIPR.FDCANSEL) [Hz] */
    uint32_t nominal_bps;   /* arbitration phase (CANMSG_BITRATE) [bit/s] */
    uint32_t data_bps;      /* data phase with BRS (CANMSG_DATA_BITRATE) [bit/s] */
    uint32_t nominal_sp_pm; /* nominal sample point [‰], e.g. 800 */
    uint32_t data_sp_pm;    /* data sample point [‰], e.g. 750 */
    /* standard ids stored in RX FIFO 0 and RX FIFO 1 (3 elements each); every other id is
     * rejected. Two ids per dual-id filter element, at most 28 elements in all. */
    const uint16_t *fifo0_ids;
    uint32_t n_fifo0;
    const uint16_t *fifo1_ids;
    uint32_t n_fifo1;
} fdcan_config_t;

typedef enum {
    FDCAN_OK = 0,
    FDCAN_ERR_NULL,          /* a NULL pointer */
    FDCAN_ERR_TIMING,        /* no bit timing: see fdcan_timing's `why` */
    FDCAN_ERR_FILTERS,       /* more ids than filter elements, or an id above 0x7FF */
    FDCAN_ERR_INIT_TIMEOUT,  /* CCCR.INIT never read back as 1 (no kernel clock?) */
    FDCAN_ERR_CCE_REFUSED,   /* CCCR.CCE did not set: configuration registers stay locked */
    FDCAN_ERR_CONFIG_VERIFY, /* a protected register did not read back what was written */
    FDCAN_ERR_START_TIMEOUT, /* CCCR.INIT never cleared (bus never idle: 11 recessive bits) */
    FDCAN_ERR_TX_FULL,       /* TX FIFO full (TXFQS.TFQF): the frame was not queued */
    FDCAN_ERR_LENGTH,        /* payload longer than 8 bytes (the bus's frames are ≤ 8) */
    FDCAN_ERR_BUS_OFF,       /* send refused: the node is bus-off (recovery running) */
} fdcan_status_t;

const char *fdcan_status_str(fdcan_status_t s);

/* Bit timing for bps from kernel_hz with the sample point nearest sp_pm ‰, the smallest
 * prescaler ≤ brp_max whose quantum count is an integer and fits tseg1_max / tseg2_max. On
 * failure returns -1 and *why names the reason (static string). */
int fdcan_timing(uint32_t kernel_hz, uint32_t bps, uint32_t sp_pm, uint32_t brp_max,
                 uint32_t tseg1_max, uint32_t tseg2_max, fdcan_timing_t *t, const char **why);

/* Both phases with one prescaler (CiA 601-3: the same quantum in both phases): nominal limits
 * NBRP ≤ 512, NTSEG1 ≤ 256, NTSEG2 ≤ 128; data DBRP ≤ 32, DTSEG1 ≤ 32, DTSEG2 ≤ 16. */
int fdcan_timing_pair(const fdcan_config_t *cfg, fdcan_timing_t *nominal, fdcan_timing_t *data,
                      const char **why);

/*
 * Initialise and start the controller (RM0440 44.3.2 "Software initialization"):
 *   1. CCCR.INIT = 1, wait until it reads back 1;
 *   2. CCCR.CCE = 1 (configuration change enable; only possible while INIT = 1);
 *   3. clear the instance's message RAM; CCCR.FDOE | BRSE (FD frames with bit-rate switch);
 *   4. NBTP (nominal), DBTP (data), TDCR left at reset (TDC off: DBRP > 2, see docs);
 *   5. the standard filter list (FIFO 0's ids, then FIFO 1's), RXGFC (LSS = elements,
 *      non-matching and remote frames rejected),
 *      TXBC (TX FIFO mode), IR cleared, IE = 0 (the driver polls);
 *   6. read back the protected registers;
 *   7. CCCR.INIT = 0 (CCE clears with it), wait until INIT reads 0 (bus integration).
 * The timing actually programmed is returned in *nominal / *data (may be NULL).
 */
fdcan_status_t fdcan_init(fdcan_regs_t *r, uint32_t *mram, const fdcan_config_t *cfg,
                          fdcan_timing_t *nominal, fdcan_timing_t *data);

/* Queue one CAN FD frame with bit-rate switch (standard id, len ≤ 8) in the TX FIFO: write the
 * element at TXFQS.TFQPI, then TXBAR. FDCAN_ERR_TX_FULL if the FIFO is full (nothing written). */
fdcan_status_t fdcan_send(fdcan_regs_t *r, uint32_t *mram, uint32_t id, const uint8_t *data,
                          uint32_t len);

typedef struct {
    uint32_t id;     /* standard id */
    uint32_t len;    /* [bytes] (DLC ≤ 8; a longer FD frame is reported with len = its bytes,
                        data holds its first 8) */
    uint8_t fd, brs; /* FD format, bit-rate switched */
    uint8_t data[8];
} fdcan_frame_t;

/* Take the oldest frame from RX FIFO `fifo` (0 or 1): read the element at its get index
 * (RXFnS.FnGI), acknowledge with RXFnA = that index. Returns 1 with *f filled, 0 if empty. */
int fdcan_recv(fdcan_regs_t *r, const uint32_t *mram, uint32_t fifo, fdcan_frame_t *f);

/* Bus health, read each tick. */
#define FDCAN_HEALTH_BUS_OFF 0x01U    /* PSR.BO: node is bus-off (TEC > 255) */
#define FDCAN_HEALTH_PASSIVE 0x02U    /* PSR.EP: error passive (a counter > 127) */
#define FDCAN_HEALTH_WARNING 0x04U    /* PSR.EW: error warning (a counter ≥ 96) */
#define FDCAN_HEALTH_RX_LOST 0x08U    /* IR.RF0L/RF1L: a frame was lost, an RX FIFO full */
#define FDCAN_HEALTH_RECOVERING 0x10U /* bus-off recovery started this call (INIT cleared) */
typedef struct {
    uint32_t flags;      /* FDCAN_HEALTH_* of this call */
    uint32_t tec, rec;   /* error counters (ECR) */
    uint32_t bus_off;    /* bus-off events since init (counted on the transition) */
    uint32_t passive;    /* error-passive events since init (transitions) */
    uint32_t rx_lost;    /* RF0L/RF1L events (each ≥ 1 frame lost) */
    uint32_t last_flags; /* flags of the previous call (for the transitions) */
} fdcan_health_t;

/* Read PSR/ECR/IR, count transitions, clear the flags it consumed (IR write-1-to-clear). On
 * bus-off the controller has set CCCR.INIT itself: clearing INIT starts the recovery (the core
 * then waits for 129 × 11 recessive bits before it takes part again; RM0440 44.3.2). */
void fdcan_poll_health(fdcan_regs_t *r, fdcan_health_t *h);

#endif /* SCARA_G4_FDCAN_H */
