/* transport_socketcan.c — SocketCAN CAN_RAW endpoint with CAN FD frames; see transport.h.
 *
 * One raw socket bound to one interface.  CAN_RAW_FD_FRAMES is enabled (the bus uses CAN FD);
 * an interface whose MTU is not CANFD_MTU (72) is refused with the command that fixes it.
 * The receive buffer is enlarged (SO_RCVBUFFORCE as root, else SO_RCVBUF) because an unpaced
 * burst can overflow the default one; overflows are counted through SO_RXQ_OVFL.  Own frames
 * are not received (CAN_RAW_RECV_OWN_MSGS stays off, its default).
 */
#define _GNU_SOURCE
#include <errno.h>
#include <net/if.h>
#include <poll.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/ioctl.h>
#include <sys/socket.h>
#include <unistd.h>

#include <linux/can.h>
#include <linux/can/raw.h>

#include "transport_backends.h"
#include "transport_impl.h"

#define RCVBUF_BYTES (4 * 1024 * 1024)

typedef struct {
    int fd;
    uint32_t last_ovfl; /* SO_RXQ_OVFL counter last seen */
    int have_ovfl;
} sc_t;

static int sc_send(hil_transport_t *t, const hil_can_frame_t *f)
{
    sc_t *s = t->impl;
    struct canfd_frame cf;
    memset(&cf, 0, sizeof cf);
    cf.can_id = f->id & CAN_SFF_MASK;
    cf.len = f->len;
    memcpy(cf.data, f->data, f->len);
    size_t mtu = CAN_MTU;
    if (f->flags & HIL_CAN_FD) {
        mtu = CANFD_MTU;
        cf.flags = (uint8_t)((f->flags & HIL_CAN_BRS) ? CANFD_BRS : 0);
    }
    /* a full transmit queue (ENOBUFS) is waited out, but never for more than 100 ms */
    for (int attempt = 0; attempt < 100; attempt++) {
        const ssize_t n = write(s->fd, &cf, mtu);
        if (n == (ssize_t)mtu) {
            return 0;
        }
        if (n < 0 && (errno == ENOBUFS || errno == EAGAIN)) {
            struct pollfd p = {.fd = s->fd, .events = POLLOUT};
            (void)poll(&p, 1, 1);
            continue;
        }
        hil_set_error(t, "%s: write: %s", t->name, n < 0 ? strerror(errno) : "short write");
        return -1;
    }
    hil_set_error(t, "%s: write: transmit queue full for 100 ms (ENOBUFS): is the bus up?",
                  t->name);
    return -1;
}

static int sc_recv(hil_transport_t *t, hil_can_frame_t *f, int64_t timeout_us)
{
    sc_t *s = t->impl;
    const int64_t deadline = hil_now_monotonic_us() + timeout_us;
    for (;;) {
        const int64_t left = deadline - hil_now_monotonic_us();
        struct pollfd p = {.fd = s->fd, .events = POLLIN};
        const struct timespec ts = {.tv_sec = (left > 0 ? left : 0) / 1000000,
                                    .tv_nsec = ((left > 0 ? left : 0) % 1000000) * 1000};
        const int pr = ppoll(&p, 1, &ts, NULL);
        if (pr < 0) {
            if (errno == EINTR) {
                return 0; /* a signal (SIGINT/SIGTERM): let the caller look at its flag */
            }
            hil_set_error(t, "%s: poll: %s", t->name, strerror(errno));
            return -1;
        }
        if (pr == 0) {
            return 0;
        }
        struct canfd_frame cf;
        char ctrl[CMSG_SPACE(sizeof(uint32_t))];
        struct iovec iov = {.iov_base = &cf, .iov_len = sizeof cf};
        struct msghdr msg = {.msg_iov = &iov, .msg_iovlen = 1, .msg_control = ctrl,
                             .msg_controllen = sizeof ctrl};
        const ssize_t n = recvmsg(s->fd, &msg, MSG_DONTWAIT);
        if (n < 0) {
            if (errno == EAGAIN || errno == EINTR) {
                continue;
            }
            hil_set_error(t, "%s: read: %s", t->name, strerror(errno));
            return -1;
        }
        for (struct cmsghdr *c = CMSG_FIRSTHDR(&msg); c != NULL; c = CMSG_NXTHDR(&msg, c)) {
            if (c->cmsg_level == SOL_SOCKET && c->cmsg_type == SO_RXQ_OVFL) {
                uint32_t ovfl;
                memcpy(&ovfl, CMSG_DATA(c), sizeof ovfl);
                if (s->have_ovfl) {
                    t->stats.rx_dropped += (uint32_t)(ovfl - s->last_ovfl);
                } else {
                    t->stats.rx_dropped += ovfl;
                }
                s->last_ovfl = ovfl;
                s->have_ovfl = 1;
            }
        }
        if (n != CAN_MTU && n != CANFD_MTU) {
            t->stats.rx_malformed++;
            continue;
        }
        if (cf.can_id & (CAN_ERR_FLAG | CAN_RTR_FLAG | CAN_EFF_FLAG)) {
            continue; /* error frames, remote frames and 29-bit ids are not on this bus */
        }
        memset(f, 0, sizeof *f);
        f->id = cf.can_id & CAN_SFF_MASK;
        f->len = cf.len > HIL_CAN_MAX_LEN ? HIL_CAN_MAX_LEN : cf.len;
        f->flags = (uint8_t)(n == CANFD_MTU ? (HIL_CAN_FD | ((cf.flags & CANFD_BRS) ? HIL_CAN_BRS : 0))
                                            : 0);
        memcpy(f->data, cf.data, f->len);
        f->t_us = hil_now_realtime_us();
        return 1;
    }
}

static void sc_close(hil_transport_t *t)
{
    sc_t *s = t->impl;
    if (s != NULL) {
        close(s->fd);
        free(s);
    }
}

static const hil_transport_ops_t sc_ops = {sc_send, sc_recv, sc_close, NULL};

int hil_socketcan_open(hil_transport_t *t, const char *ifname, char *err, size_t errlen)
{
    if (ifname[0] == '\0' || strlen(ifname) >= IFNAMSIZ) {
        snprintf(err, errlen, "transport socketcan:%s: bad interface name (expected e.g. "
                              "socketcan:vcan0, at most %d characters)", ifname, IFNAMSIZ - 1);
        return -1;
    }
    const int fd = socket(PF_CAN, SOCK_RAW, CAN_RAW);
    if (fd < 0) {
        const int e = errno;
        if (e == EAFNOSUPPORT || e == EPROTONOSUPPORT) {
            snprintf(err, errlen,
                     "transport socketcan:%s: socket(PF_CAN, SOCK_RAW, CAN_RAW): %s: this "
                     "kernel has no SocketCAN (CONFIG_CAN / can-raw module). Use the LCM "
                     "tunnel (lcm:udpm://239.255.76.67:7667?ttl=0), or run on a kernel with "
                     "CAN (make hil-vcan boots one in a VM)", ifname, strerror(e));
        } else {
            snprintf(err, errlen, "transport socketcan:%s: socket(PF_CAN, SOCK_RAW, CAN_RAW): %s",
                     ifname, strerror(e));
        }
        return -1;
    }
    struct ifreq ifr;
    memset(&ifr, 0, sizeof ifr);
    strncpy(ifr.ifr_name, ifname, IFNAMSIZ - 1);
    if (ioctl(fd, SIOCGIFINDEX, &ifr) < 0) {
        snprintf(err, errlen, "transport socketcan:%s: no such interface (%s); create it with "
                              "'ip link add dev %s type vcan && ip link set up %s' or name "
                              "an existing CAN interface", ifname, strerror(errno), ifname,
                 ifname);
        close(fd);
        return -1;
    }
    const int ifindex = ifr.ifr_ifindex;
    if (ioctl(fd, SIOCGIFMTU, &ifr) < 0 || ifr.ifr_mtu != (int)CANFD_MTU) {
        snprintf(err, errlen, "transport socketcan:%s: interface MTU is %d, expected %d (CAN "
                              "FD: the bus uses CAN FD frames); set it with 'ip link set %s "
                              "mtu 72' (vcan) or configure the controller for FD", ifname,
                 ifr.ifr_mtu, (int)CANFD_MTU, ifname);
        close(fd);
        return -1;
    }
    const int on = 1;
    if (setsockopt(fd, SOL_CAN_RAW, CAN_RAW_FD_FRAMES, &on, sizeof on) < 0) {
        snprintf(err, errlen, "transport socketcan:%s: setsockopt(CAN_RAW_FD_FRAMES): %s",
                 ifname, strerror(errno));
        close(fd);
        return -1;
    }
    const int rcvbuf = RCVBUF_BYTES;
    if (setsockopt(fd, SOL_SOCKET, SO_RCVBUFFORCE, &rcvbuf, sizeof rcvbuf) < 0) {
        (void)setsockopt(fd, SOL_SOCKET, SO_RCVBUF, &rcvbuf, sizeof rcvbuf); /* capped by rmem_max */
    }
    (void)setsockopt(fd, SOL_SOCKET, SO_RXQ_OVFL, &on, sizeof on);
    struct sockaddr_can addr;
    memset(&addr, 0, sizeof addr);
    addr.can_family = AF_CAN;
    addr.can_ifindex = ifindex;
    if (bind(fd, (struct sockaddr *)&addr, sizeof addr) < 0) {
        snprintf(err, errlen, "transport socketcan:%s: bind: %s", ifname, strerror(errno));
        close(fd);
        return -1;
    }
    sc_t *s = calloc(1, sizeof *s);
    if (s == NULL) {
        snprintf(err, errlen, "transport socketcan:%s: out of memory", ifname);
        close(fd);
        return -1;
    }
    s->fd = fd;
    t->impl = s;
    t->ops = &sc_ops;
    snprintf(t->iface, sizeof t->iface, "%s", ifname);
    return 0;
}
