"""The LCM tunnel's wire format (hil/bus/transport_lcm.c, hil/lcm/can_burst_t.lcm), seen
from outside: a peer written with the PyPI `lcm` package and the Python code lcm-gen made from the
same .lcm files publishes bursts to a `canpeer recv` (the C transport).

- bursts of several frames arrive as their frames, in order;
- a burst that never arrives (a sequence gap) is counted frame by frame as dropped;
- messages that are not a valid burst (another type, truncated, a frame count of 0, a frame of
  another sender, a negative length) are refused whole, counted as malformed and named on stderr.
"""
import os
import subprocess
import sys
import time

import busenv

sys.path.insert(0, os.path.join(busenv.BUILD, 'gen', 'py'))

import lcm  # noqa: E402
from scara import can_burst_t, can_frame_t  # noqa: E402

SENDER = 0x0BADF00D
CHANNEL = 'SCARA_CAN_0badf00d'
FT_DATA = 0x184


def crc8_j1850(data):
    crc = 0xFF
    for b in data:
        crc ^= b
        for _ in range(8):
            crc = ((crc << 1) ^ 0x1D) & 0xFF if crc & 0x80 else (crc << 1) & 0xFF
    return crc ^ 0xFF


def ft_payload(k):
    """FT_Data with Alive = k mod 16, Valid, SampleIndex = k, E2E data id 0x1184"""
    body = bytes([k & 15 | 0x10, 0, 0, 0, 0, k & 0xFF, (k >> 8) & 0xFF])
    return bytes([crc8_j1850(bytes([0x84, 0x11]) + body)]) + body


def burst(first_seq, samples):
    m = can_burst_t()
    m.sender = SENDER
    m.frames = []
    for i, k in enumerate(samples):
        f = can_frame_t()
        f.utime = 0
        f.sender = SENDER
        f.seq = first_seq + i
        f.id = FT_DATA
        f.flags = 3
        f.data = ft_payload(k)
        f.len = len(f.data)
        m.frames.append(f)
    m.n = len(m.frames)
    return m


def receiver(url, count):
    rx = subprocess.Popen([busenv.CANPEER, 'recv', 'lcm:' + url, '--count', str(count),
                           '--timeout-ms', '5000'],
                          stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    ready = rx.stdout.readline()
    assert ready.startswith('ready lcm:'), ready
    time.sleep(0.1)  # its receive thread is up once "ready" is printed; margin for the join
    return rx


def finish(rx):
    try:
        out, err = rx.communicate(timeout=15)
    finally:
        if rx.poll() is None:
            rx.kill()
            rx.wait()
    return out, err


def test_bursts_arrive_as_frames_and_a_lost_burst_counts_each_frame():
    url = busenv.private_lcm_url()
    lc = lcm.LCM(url)
    rx = receiver(url, 9)
    try:
        lc.publish(CHANNEL, burst(0, [0, 1, 2]).encode())
        # seq 3..6 (a burst of four) never sent: lost on the way, as far as the receiver knows
        lc.publish(CHANNEL, burst(7, [7, 8, 9]).encode())
        lc.publish(CHANNEL, burst(10, [10, 11, 12]).encode())
    finally:
        out, err = finish(rx)
    print(out.strip())
    assert 'received 9 of 9 frames' in out, out + err
    assert 'transport dropped 4,' in out, out + err
    assert 'malformed 0,' in out, out + err


def test_bursts_in_order_without_loss():
    url = busenv.private_lcm_url()
    lc = lcm.LCM(url)
    rx = receiver(url, 300)
    try:
        seq = 0
        for n in (1, 2, 3, 64, 5, 64, 100 - 64, 64, 61):
            lc.publish(CHANNEL, burst(seq, list(range(seq, seq + n))).encode())
            seq += n
    finally:
        out, err = finish(rx)
    print(out.strip())
    assert seq == 300
    assert rx.returncode == 0, out + err
    assert 'received 300 of 300 frames' in out and 'out-of-order 0,' in out, out + err
    assert 'e2e/decode errors 0' in out and 'transport dropped 0,' in out, out + err


def test_malformed_messages_refused_whole_and_named():
    url = busenv.private_lcm_url()
    lc = lcm.LCM(url)
    rx = receiver(url, 2)
    good = burst(0, [0, 1]).encode()
    bad = {
        'not a scara.can_burst_t (fingerprint)': b'\x00' * 8 + good[8:],
        'truncated': good[:-1],
        'trailing bytes': good + b'\x00',
        'frame count outside 1..64': good[:12] + b'\x00\x00',
        'a frame\'s sender differs from the burst\'s': None,
        'negative frame length': None,
    }
    m = burst(0, [0, 1])
    m.frames[1].sender = SENDER + 1
    bad["a frame's sender differs from the burst's"] = m.encode()
    # the first frame's len byte: 8 hash + 4 sender + 2 n, then 8 utime 4 sender 4 seq 4 id 1 flags
    neg = bytearray(good)
    neg[14 + 8 + 4 + 4 + 4 + 1] = 0xFF
    bad['negative frame length'] = bytes(neg)
    try:
        for why, data in bad.items():
            lc.publish(CHANNEL, data)
        lc.publish(CHANNEL, good)
    finally:
        out, err = finish(rx)
    print(out.strip())
    print(err.strip())
    assert 'received 2 of 2 frames' in out, out + err
    assert f'malformed {len(bad)},' in out, out + err
    assert 'transport dropped 0,' in out, out + err
    for why in bad:
        assert f'tunnel message on {CHANNEL} refused' in err and why in err, (why, err)
