/*
 * transport.h — one CAN (FD) frame interface, three implementations chosen at run time by name:
 *
 *   socketcan:<ifname>   Linux SocketCAN, CAN_RAW (CAN FD frames enabled), e.g. socketcan:vcan0
 *   lcm:<url>            LCM tunnel: the frames of one send / send_many call as one
 *                        scara_can_burst_t message (each frame a scara_can_frame_t in it) on
 *                        the sending endpoint's channel SCARA_CAN_<8 hex digits> (lcm-spy:
 *                        SCARA_CAN_.*), e.g. lcm:udpm://239.255.76.67:7667?ttl=0
 *   loopback             in-process bus: every endpoint opened in the same process sees the
 *                        frames of the others (plant and firmware linked together)
 *
 * Like a CAN controller, an endpoint never receives its own frames.  Nothing falls back: a
 * transport that cannot be opened returns NULL with the reason (e.g. a kernel without
 * SocketCAN), and the caller stops.  Every receive has a timeout.
 *
 * Not part of the firmware core (uses the heap, POSIX, threads for the loopback bus).
 */
#ifndef SCARA_HIL_TRANSPORT_H
#define SCARA_HIL_TRANSPORT_H

#include <stddef.h>
#include <stdint.h>

#ifdef __cplusplus
extern "C" {
#endif

#define HIL_CAN_FD 0x01u  /* CAN FD frame format */
#define HIL_CAN_BRS 0x02u /* CAN FD bit-rate switch */
#define HIL_CAN_MAX_LEN 64u

typedef struct {
    uint32_t id;     /* 11-bit identifier */
    uint8_t len;     /* payload length [bytes]: 0..8 classic, FD lengths up to 64 */
    uint8_t flags;   /* HIL_CAN_FD | HIL_CAN_BRS */
    uint8_t data[HIL_CAN_MAX_LEN];
    int64_t t_us;    /* receive time, CLOCK_REALTIME [us] (set by recv) */
} hil_can_frame_t;

typedef struct {
    uint64_t tx;           /* frames sent */
    uint64_t rx;           /* frames received */
    uint64_t rx_dropped;   /* frames the receive path lost and knows it: socket queue
                              overflow (SO_RXQ_OVFL), tunnel sequence gaps, loopback queue full */
    uint64_t rx_malformed; /* tunnel messages that do not decode / have a bad length */
} hil_transport_stats_t;

typedef struct hil_transport hil_transport_t;

/* hil_transport_open: opens the transport named by spec.  On failure returns NULL and writes
 * a message naming the spec and the reason into err (errlen bytes, always terminated). */
hil_transport_t *hil_transport_open(const char *spec, char *err, size_t errlen);

/* hil_transport_name: the canonical name, e.g. "socketcan:vcan0",
 * "lcm:udpm://239.255.76.67:7667?ttl=0", "loopback" (for reports). */
const char *hil_transport_name(const hil_transport_t *t);

/* hil_transport_iface: the interface name for candump logs: the SocketCAN interface,
 * "lcm0" for the tunnel, "loop0" for the loopback bus. */
const char *hil_transport_iface(const hil_transport_t *t);

/* hil_transport_send: sends one frame; 0 on success, -1 on error (see hil_transport_error). */
int hil_transport_send(hil_transport_t *t, const hil_can_frame_t *f);

/* hil_transport_send_many: n frames in this order, as n sends, but the receivers may be woken
 * once for all of them: one lock and wake-up on loopback, one LCM message (a burst of up to 64
 * frames) on the tunnel, n frames on SocketCAN.  0 on success, -1 on error (frames before the
 * failing one may have been sent). */
int hil_transport_send_many(hil_transport_t *t, const hil_can_frame_t *f, int n);

/* hil_transport_bursts_whole: 1 when the frames of one send_many reach a receiver together
 * (loopback: queued under one lock; the tunnel: one LCM message), 0 when they travel as
 * separate frames (SocketCAN: on a loaded machine the last may come long after the first). */
int hil_transport_bursts_whole(const hil_transport_t *t);

/* hil_transport_recv: waits at most timeout_us [us] (0: poll) for one frame.
 * Returns 1 with *f filled, 0 on timeout, -1 on error (see hil_transport_error). */
int hil_transport_recv(hil_transport_t *t, hil_can_frame_t *f, int64_t timeout_us);

/* hil_transport_error: the last error message of this endpoint ("" if none). */
const char *hil_transport_error(const hil_transport_t *t);

hil_transport_stats_t hil_transport_stats(const hil_transport_t *t);

void hil_transport_close(hil_transport_t *t);

/* hil_transport_usage: one line per accepted spec form (for --help texts). */
const char *hil_transport_usage(void);

/* hil_can_valid_len: true for a length the frame format allows (FD: 0..8,12,16,20,24,32,48,64). */
int hil_can_valid_len(uint8_t len, uint8_t flags);

/* hil_candump_format: one candump -L line, "(sec.usec) iface ID#DATA" or "ID##FDATA" for FD,
 * without newline, into out (at least 200 bytes). */
void hil_candump_format(char *out, size_t outlen, const char *iface, const hil_can_frame_t *f);

#ifdef __cplusplus
}
#endif

#endif /* SCARA_HIL_TRANSPORT_H */
