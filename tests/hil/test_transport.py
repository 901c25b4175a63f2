"""The transports (hil/bus/) between real processes, through $(BUILD)/host/hil/canpeer.

- LCM tunnel: two processes, 10 000 E2E-protected frames, none lost, in order, within a bounded
  time; the receiver's candump log decodes with cantools and the DBC.
- loopback: sender and receiver endpoints in one process.
- SocketCAN: on a kernel without CAN (this machine) the transport refuses with a clear error;
  on a kernel with CAN it opens vcan0 or names the missing interface.
- bad transport names and non-local LCM URLs are refused.
"""
import os
import socket
import subprocess
import tempfile
import time
import unittest

import cantools

import busenv

TUNNEL_FRAMES = 10000
TUNNEL_PERIOD_US = 50
TUNNEL_BOUND_S = 15.0


def run(*args, timeout=30):
    return subprocess.run([busenv.CANPEER, *args], capture_output=True, text=True,
                          timeout=timeout)


def kernel_has_can():
    try:
        s = socket.socket(socket.AF_CAN, socket.SOCK_RAW, socket.CAN_RAW)
        s.close()
        return True
    except (OSError, AttributeError):
        return False


def test_lcm_tunnel_two_processes_without_loss():
    spec = 'lcm:' + busenv.private_lcm_url()
    with tempfile.TemporaryDirectory() as tmp:
        log = os.path.join(tmp, 'rx.candump')
        t0 = time.monotonic()
        rx = subprocess.Popen([busenv.CANPEER, 'recv', spec, '--count', str(TUNNEL_FRAMES),
                               '--timeout-ms', str(int(TUNNEL_BOUND_S * 1000)),
                               '--candump', log],
                              stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
        try:
            ready = rx.stdout.readline()
            assert ready.startswith('ready lcm:'), ready
            tx = run('send', spec, '--count', str(TUNNEL_FRAMES), '--period-us',
                     str(TUNNEL_PERIOD_US))
            assert tx.returncode == 0, tx.stderr
            out, err = rx.communicate(timeout=TUNNEL_BOUND_S + 5)
        finally:
            if rx.poll() is None:
                rx.kill()
                rx.wait()
        elapsed = time.monotonic() - t0
        print(out.strip())
        assert rx.returncode == 0, out + err
        assert f'received {TUNNEL_FRAMES} of {TUNNEL_FRAMES} frames' in out
        assert 'transport dropped 0' in out
        assert elapsed < TUNNEL_BOUND_S, elapsed
        db = cantools.database.load_file(busenv.DBC)
        n = 0
        with open(log) as f:
            for entry in cantools.logreader.Parser(f):
                msg = db.get_message_by_frame_id(entry.frame_id)
                dec = msg.decode(entry.data, scaling=False)
                assert dec['SampleIndex'] == n % 65536
                n += 1
        assert n == TUNNEL_FRAMES


def test_loopback_in_process():
    r = run('selftest', 'loopback', '--count', '3000', '--timeout-ms', '10000')
    assert r.returncode == 0, r.stdout + r.stderr
    assert 'received 3000 of 3000 frames on loopback' in r.stdout
    assert 'transport loopback' in r.stderr  # the chosen transport is printed


def test_socketcan_on_this_kernel():
    r = run('probe', 'socketcan:vcan0')
    if not kernel_has_can():
        assert r.returncode == 1
        assert 'socketcan:vcan0' in r.stderr
        assert 'this kernel has no SocketCAN' in r.stderr, r.stderr
        assert 'lcm:udpm://' in r.stderr  # says what to use instead, never uses it itself
        assert 'transport lcm' not in r.stderr
    elif os.path.exists('/sys/class/net/vcan0'):
        assert r.returncode == 0, r.stderr
        assert 'transport socketcan:vcan0 ok' in r.stdout
    else:
        assert r.returncode == 1 and 'no such interface' in r.stderr, r.stderr


def test_socketcan_missing_interface_named():
    if not kernel_has_can():
        raise unittest.SkipTest('kernel has no CAN: the interface lookup cannot be reached')
    r = run('probe', 'socketcan:nosuchcan7')
    assert r.returncode == 1 and 'nosuchcan7' in r.stderr and 'no such interface' in r.stderr


def test_bad_transport_names_refused():
    r = run('probe', 'tcp:localhost')
    assert r.returncode == 1 and "transport 'tcp:localhost': unknown" in r.stderr, r.stderr
    r = run('probe', 'lcm:udpm://239.255.76.67:7667')
    assert r.returncode == 1 and 'ttl=0' in r.stderr, r.stderr
    r = run('probe', 'socketcan:')
    assert r.returncode == 1 and 'bad interface name' in r.stderr, r.stderr
    r = run('frobnicate', 'loopback')
    assert r.returncode == 2


def test_candump_format_equals_printf_definition():
    """the hand-written candump formatter (no snprintf per frame) gives the printf text"""
    r = subprocess.run([os.path.join(busenv.BUILD, 'host', 'hil', 'candump_format_check')],
                       capture_output=True, text=True, timeout=60)
    assert r.returncode == 0, r.stdout + r.stderr
    assert '200000 random frames' in r.stdout
