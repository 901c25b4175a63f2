/*
 * can_raw_tool: a small host-built SocketCAN CAN_RAW program for the vcan tests and the
 * round-trip benchmark.  It runs unchanged natively and inside the vcan guest
 * (tools/vcan/run-on-vcan), which is part of what the tests show.
 *
 *   can_raw_tool send IFACE N [ID]            send N frames: ID (hex, default 123), DLC 8,
 *                                             data = sequence number (u32 LE) + a5 5a c3 3c
 *   can_raw_tool recv IFACE N TIMEOUT_MS [ID] receive until N frames with that ID arrived or
 *                                             TIMEOUT_MS passed without a frame; checks every
 *                                             frame's sequence number and pattern
 *   can_raw_tool pingpong IFACE N             two processes (fork): the initiator sends ID 0x200
 *                                             with a sequence number, the responder echoes it as
 *                                             0x201; prints the round-trip median, p99 and max
 *
 * Exit status 0 on success; 1 on a failed check (the message says what); 2 on bad usage.
 */
#define _GNU_SOURCE
#include <errno.h>
#include <linux/can.h>
#include <linux/can/raw.h>
#include <net/if.h>
#include <poll.h>
#include <signal.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/socket.h>
#include <sys/wait.h>
#include <time.h>
#include <unistd.h>

#define PP_MAX_ROUNDS 1000000UL
#define PP_TIMEOUT_MS 1000

static const uint8_t PATTERN[4] = {0xa5, 0x5a, 0xc3, 0x3c};

static int usage(void)
{
	fprintf(stderr, "usage: can_raw_tool send IFACE N [ID] | recv IFACE N TIMEOUT_MS [ID] | pingpong IFACE N\n");
	return 2;
}

static int parse_ul(const char *what, const char *s, unsigned long max, int base, unsigned long *out)
{
	char *end = NULL;
	errno = 0;
	unsigned long v = strtoul(s, &end, base);
	if (errno != 0 || end == s || *end != '\0' || v > max || s[0] == '-') {
		fprintf(stderr, "can_raw_tool: %s '%s': expected a %s number <= %lu\n", what, s,
			base == 16 ? "hexadecimal" : "whole", max);
		return -1;
	}
	*out = v;
	return 0;
}

static int open_can(const char *ifname, canid_t id, int with_filter)
{
	int s = socket(PF_CAN, SOCK_RAW, CAN_RAW);
	if (s < 0) {
		fprintf(stderr, "can_raw_tool: socket(PF_CAN, SOCK_RAW, CAN_RAW): %s\n", strerror(errno));
		return -1;
	}
	unsigned int idx = if_nametoindex(ifname);
	if (idx == 0) {
		fprintf(stderr, "can_raw_tool: interface '%s': %s\n", ifname, strerror(errno));
		close(s);
		return -1;
	}
	int rcvbuf = 1 << 20;
	(void)setsockopt(s, SOL_SOCKET, SO_RCVBUF, &rcvbuf, sizeof rcvbuf);
	if (with_filter) {
		struct can_filter f = {.can_id = id, .can_mask = CAN_SFF_MASK | CAN_EFF_FLAG | CAN_RTR_FLAG};
		if (setsockopt(s, SOL_CAN_RAW, CAN_RAW_FILTER, &f, sizeof f) < 0) {
			fprintf(stderr, "can_raw_tool: CAN_RAW_FILTER: %s\n", strerror(errno));
			close(s);
			return -1;
		}
	}
	struct sockaddr_can addr;
	memset(&addr, 0, sizeof addr);
	addr.can_family = AF_CAN;
	addr.can_ifindex = (int)idx;
	if (bind(s, (struct sockaddr *)&addr, sizeof addr) < 0) {
		fprintf(stderr, "can_raw_tool: bind to '%s': %s\n", ifname, strerror(errno));
		close(s);
		return -1;
	}
	return s;
}

static void fill(struct can_frame *f, canid_t id, uint32_t seq)
{
	memset(f, 0, sizeof *f);
	f->can_id = id;
	f->can_dlc = 8;
	for (unsigned i = 0; i < 4; i++) {
		f->data[i] = (uint8_t)(seq >> (8U * i));
		f->data[4 + i] = PATTERN[i];
	}
}

static uint32_t seq_of(const struct can_frame *f)
{
	return (uint32_t)f->data[0] | ((uint32_t)f->data[1] << 8) | ((uint32_t)f->data[2] << 16) |
	       ((uint32_t)f->data[3] << 24);
}

/* write one frame; on a full transmit queue (ENOBUFS) wait and retry, at most ~1 s */
static int send_frame(int s, const struct can_frame *f)
{
	for (int tries = 0; tries < 1000; tries++) {
		ssize_t n = write(s, f, sizeof *f);
		if (n == (ssize_t)sizeof *f)
			return 0;
		if (n < 0 && errno != ENOBUFS && errno != EAGAIN && errno != EINTR) {
			fprintf(stderr, "can_raw_tool: write: %s\n", strerror(errno));
			return -1;
		}
		struct timespec ts = {0, 1000000};
		nanosleep(&ts, NULL);
	}
	fprintf(stderr, "can_raw_tool: write: transmit queue stayed full for 1 s\n");
	return -1;
}

/* read one frame within timeout_ms: 1 = got one, 0 = timeout, -1 = error */
static int recv_frame(int s, struct can_frame *f, int timeout_ms)
{
	struct pollfd p = {.fd = s, .events = POLLIN};
	int r = poll(&p, 1, timeout_ms);
	if (r < 0) {
		fprintf(stderr, "can_raw_tool: poll: %s\n", strerror(errno));
		return -1;
	}
	if (r == 0)
		return 0;
	ssize_t n = read(s, f, sizeof *f);
	if (n != (ssize_t)sizeof *f) {
		fprintf(stderr, "can_raw_tool: read: %s\n", n < 0 ? strerror(errno) : "short frame");
		return -1;
	}
	return 1;
}

static int cmd_send(const char *ifname, unsigned long n, canid_t id)
{
	int s = open_can(ifname, id, 0);
	if (s < 0)
		return 1;
	struct can_frame f;
	for (unsigned long i = 0; i < n; i++) {
		fill(&f, id, (uint32_t)i);
		if (send_frame(s, &f) != 0) {
			close(s);
			return 1;
		}
	}
	close(s);
	printf("sent %lu frames with ID %03X on %s\n", n, (unsigned)id, ifname);
	return 0;
}

static int cmd_recv(const char *ifname, unsigned long n, int timeout_ms, canid_t id)
{
	int s = open_can(ifname, id, 1);
	if (s < 0)
		return 1;
	/* tell a parent script we are bound: from here on no frame is missed */
	printf("listening on %s for %lu frames with ID %03X\n", ifname, n, (unsigned)id);
	fflush(stdout);
	unsigned long got = 0, bad = 0;
	struct can_frame f;
	while (got < n) {
		int r = recv_frame(s, &f, timeout_ms);
		if (r < 0) {
			close(s);
			return 1;
		}
		if (r == 0)
			break;
		if (f.can_dlc != 8 || seq_of(&f) != (uint32_t)got || memcmp(f.data + 4, PATTERN, 4) != 0) {
			if (bad < 5)
				fprintf(stderr, "can_raw_tool: frame %lu: dlc %u, sequence %u, not as sent\n", got,
					(unsigned)f.can_dlc, (unsigned)seq_of(&f));
			bad++;
		}
		got++;
	}
	close(s);
	printf("received %lu of %lu frames, %lu not as sent\n", got, n, bad);
	return (got == n && bad == 0) ? 0 : 1;
}

static double now_us(void)
{
	struct timespec ts;
	clock_gettime(CLOCK_MONOTONIC, &ts);
	return (double)ts.tv_sec * 1e6 + (double)ts.tv_nsec / 1e3;
}

static int cmp_double(const void *a, const void *b)
{
	double x = *(const double *)a, y = *(const double *)b;
	return (x > y) - (x < y);
}

static int cmd_pingpong(const char *ifname, unsigned long n)
{
	/* both sockets exist before the fork, so the responder cannot miss the first ping */
	int ping = open_can(ifname, 0x201, 1);
	int pong = open_can(ifname, 0x200, 1);
	if (ping < 0 || pong < 0)
		return 1;
	pid_t child = fork();
	if (child < 0) {
		fprintf(stderr, "can_raw_tool: fork: %s\n", strerror(errno));
		return 1;
	}
	if (child == 0) {
		close(ping);
		struct can_frame f;
		for (unsigned long i = 0; i < n; i++) {
			int r = recv_frame(pong, &f, PP_TIMEOUT_MS);
			if (r <= 0)
				_exit(1);
			f.can_id = 0x201;
			if (send_frame(pong, &f) != 0)
				_exit(1);
		}
		_exit(0);
	}
	close(pong);
	double *rtt = calloc(n, sizeof *rtt); /* test tool, not firmware */
	if (rtt == NULL) {
		fprintf(stderr, "can_raw_tool: out of memory for %lu samples\n", n);
		kill(child, SIGKILL);
		return 1;
	}
	unsigned long done = 0;
	int ok = 1;
	struct can_frame f;
	for (; done < n; done++) {
		fill(&f, 0x200, (uint32_t)done);
		double t0 = now_us();
		if (send_frame(ping, &f) != 0) {
			ok = 0;
			break;
		}
		int r = recv_frame(ping, &f, PP_TIMEOUT_MS);
		double t1 = now_us();
		if (r <= 0 || seq_of(&f) != (uint32_t)done) {
			fprintf(stderr, "can_raw_tool: round %lu: %s\n", done,
				r == 0 ? "no echo within 1 s" : r < 0 ? "receive error" : "echo has the wrong sequence number");
			ok = 0;
			break;
		}
		rtt[done] = t1 - t0;
	}
	int status = 0;
	if (!ok)
		kill(child, SIGKILL);
	waitpid(child, &status, 0);
	if (ok && (!WIFEXITED(status) || WEXITSTATUS(status) != 0)) {
		fprintf(stderr, "can_raw_tool: responder failed\n");
		ok = 0;
	}
	if (ok) {
		qsort(rtt, n, sizeof *rtt, cmp_double);
		printf("pingpong %s: %lu rounds, round trip median %.1f us, p99 %.1f us, max %.1f us\n", ifname, n,
		       rtt[n / 2], rtt[(n * 99) / 100 < n ? (n * 99) / 100 : n - 1], rtt[n - 1]);
	}
	free(rtt);
	close(ping);
	return ok ? 0 : 1;
}

int main(int argc, char **argv)
{
	unsigned long n = 0, v = 0;
	if (argc < 4)
		return usage();
	if (parse_ul("frame count N", argv[3], PP_MAX_ROUNDS, 10, &n) != 0 || n == 0)
		return n == 0 ? (fprintf(stderr, "can_raw_tool: N must be at least 1\n"), 2) : 2;
	if (strcmp(argv[1], "send") == 0 && (argc == 4 || argc == 5)) {
		if (argc == 5 && parse_ul("CAN ID", argv[4], CAN_SFF_MASK, 16, &v) != 0)
			return 2;
		return cmd_send(argv[2], n, argc == 5 ? (canid_t)v : 0x123);
	}
	if (strcmp(argv[1], "recv") == 0 && (argc == 5 || argc == 6)) {
		unsigned long t = 0;
		if (parse_ul("timeout in ms", argv[4], 600000, 10, &t) != 0)
			return 2;
		if (argc == 6 && parse_ul("CAN ID", argv[5], CAN_SFF_MASK, 16, &v) != 0)
			return 2;
		return cmd_recv(argv[2], n, (int)t, argc == 6 ? (canid_t)v : 0x123);
	}
	if (strcmp(argv[1], "pingpong") == 0 && argc == 4)
		return cmd_pingpong(argv[2], n);
	return usage();
}
