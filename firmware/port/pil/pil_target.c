/*
 * pil_target.c — the control core as a serial step server on the emulated Cortex-M4 of
 * processor-in-the-loop (qemu-system-arm -M mps2-an386; protocol: pil_proto.h; docs/pil.md).
 *
 * CMSDK APB UART0 (0x40004000, QEMU's first -serial), polled: configure once from the host's
 * params_t (ctl_config_from_params + ctl_init, node_init with the parameter `mode`), then one
 * tick of the portable bus node (firmware/node) and ctl_step per 'N' request, timed by
 * SysTick from the processor clock (free-running 24-bit down-counter; under `-icount shift=0`
 * one instruction is 1 ns, so one count at 25 MHz is 40 instructions, as tests/bench/bench_ctl_m4.c).
 * Port code, not core: static storage, no heap, bounded loops except the wait for the host's
 * next byte (the server's idle).
 */
#include <stddef.h>
#include <stdint.h>
#include <string.h>

#include "cm4.h"
#include "ctl.h"
#include "ilc_persist.h"
#include "node.h"
#include "params_gen.h"
#include "pil_codec.h"
#include "pil_proto.h"
#include "semihost.h"

#ifndef PORT_CPU_HZ
#define PORT_CPU_HZ 25000000U
#endif

/* CMSDK APB UART (ARM DDI 0479C §4.2) */
#define UART0_BASE 0x40004000U
#define UART_DATA CM4_REG(UART0_BASE + 0x00U)
#define UART_STATE CM4_REG(UART0_BASE + 0x04U) /* bit 0 TX full, bit 1 RX full */
#define UART_CTRL CM4_REG(UART0_BASE + 0x08U)  /* bit 0 TX enable, bit 1 RX enable */
#define UART_BAUDDIV CM4_REG(UART0_BASE + 0x10U)
#define UART_STATE_TXFULL 0x1U
#define UART_STATE_RXFULL 0x2U

static ctl_config_t cfg;
static ctl_state_t st;
static params_t prm;
static node_state_t node;
static uint8_t rx[PIL_HDR_LEN + PIL_MAX_PAYLOAD + PIL_CRC_LEN];
static uint8_t tx[PIL_HDR_LEN + PIL_MAX_PAYLOAD + PIL_CRC_LEN];
static int configured;

#define LEARNER_SIZE (sizeof st.ilc > sizeof st.ilc_path ? sizeof st.ilc : sizeof st.ilc_path)

/* Between two reads of the status register the wait spins PIL_POLL_GAP iterations without
 * touching a device: in QEMU every device access takes the global lock that its I/O thread also
 * needs to hand over the next received byte, and a tight poll starves it (docs/pil.md). */
#ifndef PIL_POLL_GAP
#define PIL_POLL_GAP 200U
#endif
static uint8_t uart_getc(void)
{
    while ((UART_STATE & UART_STATE_RXFULL) == 0U) {
        for (volatile uint32_t i = 0U; i < PIL_POLL_GAP; i = i + 1U) {
        }
    }
    return (uint8_t)UART_DATA;
}

static void uart_putc(uint8_t c)
{
    while ((UART_STATE & UART_STATE_TXFULL) != 0U) {
    }
    UART_DATA = c;
}

static void send(uint8_t type, const void *a, size_t na, const void *b, size_t nb)
{
    const size_t n = na + nb;
    tx[0] = PIL_SYNC0;
    tx[1] = PIL_SYNC1;
    tx[2] = type;
    tx[3] = (uint8_t)(n & 0xFFU);
    tx[4] = (uint8_t)(n >> 8);
    if (na > 0U) {
        memcpy(&tx[PIL_HDR_LEN], a, na);
    }
    if (nb > 0U) {
        memcpy(&tx[PIL_HDR_LEN + na], b, nb);
    }
    const uint32_t crc = ilc_crc32(&tx[2], 3U + n);
    for (unsigned k = 0U; k < 4U; ++k) {
        tx[PIL_HDR_LEN + n + k] = (uint8_t)(crc >> (8U * k));
    }
    for (size_t i = 0U; i < PIL_HDR_LEN + n + PIL_CRC_LEN; ++i) {
        uart_putc(tx[i]);
    }
}

static void send_err(const char *what)
{
    send('e', what, strlen(what) + 1U, NULL, 0U);
}

/* one frame into rx; returns the payload length, or -1 (an 'e' was sent) */
static int32_t receive(void)
{
    /* hunt for the sync pair */
    uint8_t prev = 0U;
    for (;;) {
        const uint8_t c = uart_getc();
        if (prev == PIL_SYNC0 && c == PIL_SYNC1) {
            break;
        }
        prev = c;
    }
    rx[0] = PIL_SYNC0;
    rx[1] = PIL_SYNC1;
    for (unsigned i = 2U; i < PIL_HDR_LEN; ++i) {
        rx[i] = uart_getc();
    }
    const uint32_t n = (uint32_t)rx[3] | ((uint32_t)rx[4] << 8);
    if (n > PIL_MAX_PAYLOAD) {
        send_err("payload longer than PIL_MAX_PAYLOAD");
        return -1;
    }
    for (uint32_t i = 0U; i < n + PIL_CRC_LEN; ++i) {
        rx[PIL_HDR_LEN + i] = uart_getc();
    }
    uint32_t got = 0U;
    for (unsigned k = 0U; k < 4U; ++k) {
        got |= (uint32_t)rx[PIL_HDR_LEN + n + k] << (8U * k);
    }
    if (got != ilc_crc32(&rx[2], 3U + n)) {
        send_err("CRC-32 mismatch");
        return -1;
    }
    return (int32_t)n;
}

static uint32_t rd_u32(const uint8_t *p)
{
    return (uint32_t)p[0] | ((uint32_t)p[1] << 8) | ((uint32_t)p[2] << 16) | ((uint32_t)p[3] << 24);
}

static void on_config(uint32_t n)
{
    pil_cfg_reply_t r;
    memset(&r, 0, sizeof r);
    r.size_params = (uint32_t)sizeof(params_t);
    r.size_inputs = (uint32_t)sizeof(ctl_inputs_t);
    r.size_outputs = (uint32_t)sizeof(ctl_outputs_t);
    r.size_learner = (uint32_t)LEARNER_SIZE;
    r.cpu_hz = PORT_CPU_HZ;
    r.param = -1;
    r.param2 = -1;
    const char *reason = "";
    if (n != sizeof(params_t)) {
        r.rc = -2;
        reason = "params_t size differs from the target's";
    } else {
        memcpy(&prm, &rx[PIL_HDR_LEN], sizeof prm);
        ctl_cfg_error_t e;
        if (ctl_config_from_params(&prm, &cfg, &e) != 0) {
            r.rc = -1;
            r.param = e.param;
            r.param2 = e.param2;
            r.value = e.value;
            reason = e.reason != NULL ? e.reason : "refused";
        } else {
            ctl_init(&cfg, &st);
            const int pm = params_find("mode");
            const node_config_t nc = {.mode = pm >= 0 ? (uint8_t)params_get(&prm, (unsigned)pm)
                                                      : (uint8_t)CTL_MODE_HYBRID};
            node_init(&nc, &node);
            configured = 1;
        }
    }
    send('c', &r, sizeof r, reason, strlen(reason) + 1U);
}

/* the previous structures of each direction (pil_codec.h) */
static uint8_t prev_req[sizeof(pil_node_req_t)];
static uint8_t prev_out[sizeof(ctl_outputs_t) + sizeof(ctl_inputs_t) + sizeof(pil_step_extra_t)];
static uint8_t step_reply[sizeof prev_out];
static uint8_t step_coded[2U * sizeof prev_out];

/* 'N': tick k of the bus node on the frames the host received in it, ctl_step, the frames to
 * send; the SysTick counts cover all of it */
static void on_node(uint32_t n)
{
    static pil_node_req_t req;
    static ctl_inputs_t in;
    static ctl_outputs_t out;
    if (!configured) {
        send_err("step before a successful configuration");
        return;
    }
    if (pil_unpack(&rx[PIL_HDR_LEN], n, prev_req, sizeof prev_req, (uint8_t *)&req) != 0 ||
        req.n_rx > PIL_NODE_MAX_RX) {
        send_err("step payload does not decode to a pil_node_req_t");
        return;
    }
    pil_step_extra_t x;
    memset(&x, 0, sizeof x);
    node_frame_t f[PIL_NODE_MAX_TX];
    const uint32_t t0 = SYST_CVR;
    node_tick_begin(&node, req.tick);
    for (uint32_t i = 0U; i < req.n_rx; ++i) {
        (void)node_rx(&node, req.rx[i].id, req.rx[i].data, req.rx[i].len);
    }
    node_tick(&node, &in);
    in.cmd = req.cmd;
    ctl_step(&cfg, &st, &in, &out);
    const uint32_t k = node_tx(&node, &in, &out, f, PIL_NODE_MAX_TX);
    const uint32_t t1 = SYST_CVR;
    x.counts = (t0 - t1) & 0x00FFFFFFU; /* counts down */
    x.committing = ctl_ilc_committing(&cfg, &st) ? 1U : 0U;
    x.n_tx = (uint8_t)k;
    for (uint32_t i = 0U; i < k; ++i) {
        x.tx[i].id = f[i].id;
        x.tx[i].len = f[i].len;
        memcpy(x.tx[i].data, f[i].data, f[i].len);
    }
    memcpy(step_reply, &out, sizeof out);
    memcpy(&step_reply[sizeof out], &in, sizeof in);
    memcpy(&step_reply[sizeof out + sizeof in], &x, sizeof x);
    send('n', step_coded, pil_pack(step_reply, prev_out, sizeof prev_out, step_coded), NULL, 0U);
}

/* 'W' offset | bytes, 'R' offset | len: the learner's state (the ILC tables) */
static void on_learner(uint8_t type, uint32_t n)
{
    if (!configured || n < 4U) {
        send_err(!configured ? "learner access before a successful configuration"
                             : "learner request shorter than its offset");
        return;
    }
    uint8_t *base = (uint8_t *)&st.ilc;
    const uint32_t off = rd_u32(&rx[PIL_HDR_LEN]);
    const uint32_t len =
        (type == (uint8_t)'W') ? n - 4U
        : (n >= 6U) ? ((uint32_t)rx[PIL_HDR_LEN + 4U] | ((uint32_t)rx[PIL_HDR_LEN + 5U] << 8))
                    : PIL_MAX_PAYLOAD + 1U;
    if (len > PIL_CHUNK || off > LEARNER_SIZE || len > LEARNER_SIZE - off) {
        send_err("learner range outside the state or longer than PIL_CHUNK");
        return;
    }
    if (type == (uint8_t)'W') {
        memcpy(base + off, &rx[PIL_HDR_LEN + 4U], len);
        send('w', NULL, 0U, NULL, 0U);
    } else {
        send('r', base + off, len, NULL, 0U);
    }
}

int main(void)
{
    UART_BAUDDIV = 16U;
    UART_CTRL = 0x3U; /* TX and RX enabled, no interrupts */
    SYST_CSR = 0U;
    SYST_RVR = 0x00FFFFFFU;
    SYST_CVR = 0U;
    SYST_CSR = SYST_CSR_CLKSOURCE | SYST_CSR_ENABLE; /* free-running, no interrupt */
    for (;;) {
        const int32_t n = receive();
        if (n < 0) {
            continue;
        }
        const uint8_t type = rx[2];
        switch (type) {
        case 'C': on_config((uint32_t)n); break;
        case 'N': on_node((uint32_t)n); break;
        case 'W':
        case 'R': on_learner(type, (uint32_t)n); break;
        case 'Q': semihost_exit(0U);
        default: send_err("unknown request type"); break;
        }
    }
}
