"""Standard CAN logs and CANopen frames (issue 19 point 3, issue 18's lockstep-log items).

- the candump log's time stamps are wall-clock (epoch), never go back and start where the
  session started; can-utils' log2asc converts it, python-can reads it, cantools decodes it;
- the NMT, SYNC and heartbeat frames are CANopen's (CiA 301): the `canopen` package's NMT slave
  and heartbeat consumer, fed the frames of a session's log, report the states the session went
  through; its SYNC producer and NMT master send the same bytes as the log's;
- a lockstep session's candump log is byte-identical for the same seed and time base, start-up
  frames included, in process and between two processes over the LCM tunnel;
- lockstep does not stall on a lost or stale sensor frame (the 20 ms grace of docs/bus.md), a
  tick whose three answers are all rejected is not "the plant has stopped answering", and a
  burst of repeated counters counts no lost frame.
"""
import os
import re
import subprocess
import tempfile
import time

import cantools

import busenv

BIN = os.path.join(busenv.BUILD, 'bin')
FW, PLANT, SIL = (os.path.join(BIN, n) for n in ('scara-fc', 'scara-plant', 'scara-sil'))
EPOCH_US = 1766400000000000  # 2025-12-22 10:40:00 UTC, a fixed time base
LINE = re.compile(r'^\((\d+)\.(\d{6})\) (\w+) ([0-9A-F]{3})(##[0-9A-F]|#)([0-9A-F]*)$')


def summary(out):
    m = re.search(r'scara-fc: (\d+) ticks; frames rx (\d+) tx (\d+); crc errors (\d+), alive '
                  r'errors (\d+), stale (\d+), lost (\d+), malformed (\d+)', out)
    assert m, out
    return dict(zip(('ticks', 'rx', 'tx', 'crc', 'alive', 'stale', 'lost', 'malformed'),
                    map(int, m.groups())))


def sil(tmp, name, *extra, ticks=600, timeout=120, check=True):
    """A scara-sil lockstep session on loopback; (CompletedProcess, candump path, wall s)."""
    log = os.path.join(tmp, name + '.candump')
    t0 = time.monotonic()
    r = subprocess.run([SIL, '--transport', 'loopback', '--workpiece', 'C', '--max-ticks',
                        str(ticks), '--candump', log, *extra],
                       capture_output=True, text=True, timeout=timeout)
    wall = time.monotonic() - t0
    if check:
        assert r.returncode == 0, r.stdout + r.stderr
    return r, log, wall


def two_processes(tmp, name, *fw_extra, ticks=600, plant_after_s=None):
    """scara-fc + scara-plant over the LCM tunnel (a private port): the plant first, or the
    firmware first and the plant plant_after_s later; the candump path."""
    url = 'lcm:' + busenv.private_lcm_url()
    log = os.path.join(tmp, name + '.candump')
    fw_cmd = [FW, '--transport', url, '--max-ticks', str(ticks), '--candump', log, *fw_extra]
    plant_cmd = [PLANT, '--transport', url, '--workpiece', 'C']
    procs = []
    try:
        for cmd in ((fw_cmd, plant_cmd) if plant_after_s is not None else (plant_cmd, fw_cmd)):
            procs.append(subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.STDOUT,
                                          text=True))
            time.sleep(plant_after_s or 0.0)
        outs = [p.communicate(timeout=120)[0] for p in procs]
    finally:
        for p in procs:
            if p.poll() is None:
                p.kill()
    assert all(p.returncode == 0 for p in procs), '\n'.join(outs)
    return log


def lines(path):
    with open(path) as f:
        out = []
        for n, line in enumerate(f, 1):
            m = LINE.match(line.rstrip('\n'))
            assert m, f'{path}:{n}: not a candump -L line: {line!r}'
            out.append(m)
        return out


def stamps_us(path):
    return [int(m.group(1)) * 1000000 + int(m.group(2)) for m in lines(path)]


def test_candump_wall_clock_monotonic_log2asc_python_can_cantools():
    with tempfile.TemporaryDirectory() as tmp:
        t_start = int(time.time() * 1e6)
        r, log, _ = sil(tmp, 'wall')
        t_end = int(time.time() * 1e6)
        m = re.search(r'time base (\d+) us since the epoch', r.stdout)
        assert m, r.stdout
        base = int(m.group(1))
        assert t_start <= base <= t_end  # the session's start, on the wall clock
        ts = stamps_us(log)
        assert all(b >= a for a, b in zip(ts, ts[1:])), 'time stamps go back'
        # the bring-up in the millisecond before the base, tick k at base + k ms
        assert base - 1000 <= ts[0] < base
        syncs = [(t, m.group(6)) for t, m in zip(ts, lines(log)) if m.group(4) == '080']
        assert len(syncs) == 600 and syncs[0] == (base, '01') and syncs[599][0] == base + 599000
        # can-utils' log2asc (CAN FD lines included) converts it, its times never go back
        asc = os.path.join(tmp, 'wall.asc')
        a = subprocess.run(['log2asc', '-I', log, '-O', asc, 'loop0'], capture_output=True,
                           text=True, timeout=60)
        assert a.returncode == 0, a.stderr
        with open(asc) as f:
            body = [ln.split() for ln in f if re.match(r'^\s*\d+\.\d+\s', ln)]
        assert len(body) == len(ts), (len(body), len(ts))
        t_asc = [float(x[0]) for x in body]
        assert t_asc[0] >= 0 and all(b >= a for a, b in zip(t_asc, t_asc[1:]))
        # python-can reads it, cantools decodes every frame
        import can
        db = cantools.database.load_file(busenv.DBC)
        n = 0
        for msg, t in zip(can.CanutilsLogReader(log), ts):
            assert abs(msg.timestamp - t / 1e6) < 1e-5 and msg.is_fd
            db.get_message_by_frame_id(msg.arbitration_id).decode(msg.data)
            n += 1
        assert n == len(ts)


def test_canopen_package_reads_nmt_sync_heartbeat():
    import can
    import canopen
    with tempfile.TemporaryDirectory() as tmp:
        _, log, _ = sil(tmp, 'co')
        msgs = list(can.CanutilsLogReader(log))
    net = canopen.Network()  # no bus: the log's frames are fed to it
    slave_net = canopen.Network()
    od = canopen.ObjectDictionary()
    heard = {}
    for node_id in (1, 2, 3, 4):  # the controller and the three nodes, as heartbeat producers
        node = canopen.RemoteNode(node_id, od)
        net.add_node(node)
        node.nmt.add_heartbeat_callback(lambda st, i=node_id: heard.setdefault(i, []).append(st))
    obey = canopen.LocalNode(2, od)  # an NMT slave: follows the controller's NMT commands
    slave_net.add_node(obey)
    nmt_states = []
    sync_counters = []
    net.subscribe(0x080, lambda cid, data, ts: sync_counters.append(bytes(data)))
    for m in msgs:
        net.notify(m.arbitration_id, m.data, m.timestamp)
        if m.arbitration_id == 0x000:
            slave_net.notify(m.arbitration_id, m.data, m.timestamp)
            nmt_states.append(obey.nmt.state)
    assert nmt_states == ['OPERATIONAL', 'STOPPED'], nmt_states
    states = {i: [canopen.nmt.NMT_STATES[s] for j, s in enumerate(v) if j == 0 or v[j - 1] != s]
              for i, v in heard.items()}
    want = ['PRE-OPERATIONAL', 'OPERATIONAL', 'STOPPED']
    assert states == {1: want, 2: want, 3: want, 4: want}, states
    assert all(net[i].nmt.state == 'STOPPED' for i in (1, 2, 3, 4))
    # SYNC: one byte, the CiA 301 counter 1..240, one per tick in order
    assert len(sync_counters) == 600
    assert [c[0] for c in sync_counters] == [k % 240 + 1 for k in range(600)]
    # the same bytes as canopen's own SYNC producer and NMT master send
    bus = can.Bus(interface='virtual', channel='co-test', receive_own_messages=False)
    tap = can.Bus(interface='virtual', channel='co-test')
    try:
        net2 = canopen.Network(bus)
        for k in (1, 2, 240):
            net2.sync.transmit(k)
            got = tap.recv(1.0)
            assert (got.arbitration_id, bytes(got.data)) == (0x080, bytes([k]))
            assert bytes(got.data) in sync_counters
        net2.nmt.state = 'OPERATIONAL'  # NMT start to all nodes
        got = tap.recv(1.0)
        nmt_frames = [bytes(m.data) for m in msgs if m.arbitration_id == 0x000]
        assert (got.arbitration_id, bytes(got.data)) == (0x000, nmt_frames[0])
        net2.nmt.state = 'STOPPED'
        got = tap.recv(1.0)
        assert bytes(got.data) == nmt_frames[-1]
    finally:
        bus.shutdown()
        tap.shutdown()


def frames_and_offsets(a, b):
    """(the lines of a and b after their time stamps, the set of stamp differences b - a)"""
    la, lb = lines(a), lines(b)
    ta, tb = stamps_us(a), stamps_us(b)
    return ([m.group(0)[19:] for m in la], [m.group(0)[19:] for m in lb],
            {y - x for x, y in zip(ta, tb)} | ({None} if len(ta) != len(tb) else set()))


def test_lockstep_candump_byte_identical_for_the_same_seed():
    with tempfile.TemporaryDirectory() as tmp:
        # two processes over the LCM tunnel, started in either order and 0.05, 0.35 or 1.3 s
        # apart: who was first, how many heartbeats and NMT starts
        # went out before the nodes were operational, must not show.  Without a given time
        # base, the sessions' stamps differ by a constant (their start times), the rest is equal
        c = two_processes(tmp, 'c')
        d = two_processes(tmp, 'd', plant_after_s=0.35)
        e = two_processes(tmp, 'e', plant_after_s=0.05)
        g = two_processes(tmp, 'g', plant_after_s=1.3)
        for x in (d, e, g):
            fc, fx, off = frames_and_offsets(c, x)
            assert fc == fx, f'over the tunnel: the frames of {c} and {x} differ'
            assert len(off) == 1, 'over the tunnel: the time stamps differ beyond a shift'
        # with the same time base (--log-epoch-us), byte for byte, in process and over the
        # tunnel (same frames, order and stamps; only the interface name differs)
        epoch = ['--log-epoch-us', str(EPOCH_US)]
        _, a, _ = sil(tmp, 'a', *epoch)
        _, b, _ = sil(tmp, 'b', *epoch)
        f = two_processes(tmp, 'f', *epoch, plant_after_s=0.2)
        with open(a, 'rb') as fa, open(b, 'rb') as fb, open(f, 'rb') as ff:
            da, db_, df = fa.read(), fb.read(), ff.read()
        assert len(da) > 50000 and da == db_, 'in process: the candump logs differ'
        assert df.replace(b' lcm0 ', b' loop0 ') == da, 'tunnel and loopback logs differ'
        fa_, fc_, _ = frames_and_offsets(a, c)
        assert [x.replace(' loop0 ', ' lcm0 ') for x in fa_] == fc_


def test_lockstep_grace_on_dropped_and_stale_frames():
    with tempfile.TemporaryDirectory() as tmp:
        # 10 FT_Data frames dropped, the drives' frames still arrive: 20 ms each, not the
        # --wait-ms (3000 here: the old code took 30 s).  Spread out (every 7th), so that the
        # supervisor's stale-force limit (3 in a row) does not end the run
        wait = ('--wait-ms', '3000')
        r, _, wall = sil(tmp, 'drop', '--fault', 'drop_frame:FT_Data:every=7:count=10:from=0.2',
                         *wait, timeout=20)
        s = summary(r.stdout)
        assert (s['stale'], s['lost'], s['ticks']) == (10, 10, 600), s
        assert wall < 8.0, f'{wall:.1f} s for 10 dropped frames'
        # a burst of 6 in a row: the supervisor trips on the 4th stale tick (the run ends, not
        # the session: no "plant has stopped answering"), in less than one --wait-ms (the old
        # code: 4 x 3 s)
        r, _, wall = sil(tmp, 'burst', '--fault', 'drop_frame:FT_Data:every=1:count=6:from=0.2',
                         *wait, timeout=20)
        assert 'stopped answering' not in r.stderr and 'FAULT stale force' in r.stderr, r.stderr
        assert wall < 3.0, f'{wall:.1f} s for a burst of dropped frames'
        # a burst of 3 repeated counters: the next frames come one behind (another tick's
        # sample, counted as alive errors), then the gap closes: 3 stale samples, 0 lost
        # (the old code counted 1 lost and waited 2 s for each of two of them)
        r, _, wall = sil(tmp, 'stale', '--fault',
                         'stale_counter:FT_Data:every=1:count=3:from=0.2', *wait, timeout=20)
        s = summary(r.stdout)
        assert (s['stale'], s['alive'], s['lost']) == (3, 3, 0), s
        assert wall < 3.0, f'{wall:.1f} s for 3 stale frames'
        # all three answers of one tick rejected: the plant is alive, the tick is stale, the
        # session goes on (the old code ended it: "the plant has stopped answering")
        r, _, wall = sil(tmp, 'allbad', *[a for fr in ('Drive1_Feedback', 'Drive2_Feedback',
                                                       'FT_Data')
                                          for a in ('--fault', f'corrupt_crc:{fr}:count=1:from=0.3')],
                         timeout=15, check=False)
        assert r.returncode == 0, r.stdout + r.stderr
        s = summary(r.stdout)
        assert (s['crc'], s['stale'], s['lost'], s['ticks']) == (3, 3, 0, 600), s
        assert 'stopped answering' not in r.stderr


def test_delayed_and_reordered_frames():
    """delay_frame and reorder_frame (issue 18 point 3): a sensor frame one tick late is the sample
    of another tick (stale at its own tick, an alive error when it comes); reordered within its
    burst it changes nothing but the order on the bus; a burst of late frames trips the
    supervisor; bad delays are refused, named."""
    with tempfile.TemporaryDirectory() as tmp:
        r, _, _ = sil(tmp, 'delay1', '--fault', 'delay_frame:FT_Data:every=7:count=10:from=0.2:delay=1')
        s = summary(r.stdout)
        assert (s['stale'], s['alive'], s['lost'], s['ticks']) == (10, 10, 0, 600), s
        # two ticks late: the next sample has come first, the late one is older still: lost too
        r, _, _ = sil(tmp, 'delay2', '--fault', 'delay_frame:FT_Data:every=7:count=10:from=0.2:delay=2')
        s = summary(r.stdout)
        assert (s['stale'], s['alive'], s['lost']) == (10, 10, 10), s
        # FT_Data is the last answer of the burst: moved behind the next frame, it is a tick late
        r, _, _ = sil(tmp, 'reft', '--fault', 'reorder_frame:FT_Data:every=7:count=10:from=0.2')
        s = summary(r.stdout)
        assert (s['stale'], s['alive'], s['lost']) == (10, 10, 0), s
        # Drive1's answer behind Drive2's, within the burst: nothing stale, only the order differs
        epoch = ('--log-epoch-us', str(EPOCH_US))
        r0, clean, _ = sil(tmp, 'clean', *epoch, ticks=300)
        r1, moved, _ = sil(tmp, 'redrv', *epoch, '--fault', 'reorder_frame:Drive1_Feedback:every=1:count=0:from=0.2',
                           ticks=300)
        s = summary(r1.stdout)
        assert (s['stale'], s['alive'], s['lost'], s['crc']) == (0, 0, 0, 0), s
        a = open(clean).read().splitlines()
        b = open(moved).read().splitlines()
        assert len(a) == len(b) and a != b
        i = next(k for k, (x, y) in enumerate(zip(a, b)) if x != y)
        assert ' 182#' in a[i] and ' 183#' in a[i + 1], a[i:i + 2]  # Drive1 (0x182), then Drive2
        assert ' 183#' in b[i] and ' 182#' in b[i + 1], b[i:i + 2]
        # six late in a row: stale force on the 4th, drives off
        r, _, _ = sil(tmp, 'burst', '--fault', 'delay_frame:FT_Data:every=1:count=6:from=0.2:delay=1')
        assert 'FAULT stale force' in r.stderr, r.stderr
    for spec, what in (('delay_frame:FT_Data:delay=0', 'delay=0: expected an integer 1..8'),
                       ('delay_frame:FT_Data:delay=9', 'delay=9: expected an integer 1..8'),
                       ('drop_frame:FT_Data:delay=1', "key 'delay' unknown")):
        r = subprocess.run([FW, '--transport', 'loopback', '--fault', spec], capture_output=True,
                           text=True, timeout=10)
        assert r.returncode == 2 and what in r.stderr, (spec, r.stderr)


def test_fault_specs_on_canopen_frames():
    # no CRC to corrupt on SYNC / NMT / heartbeats, no counter on NMT / heartbeats
    for spec, what in (('corrupt_crc:SYNC', 'no E2E CRC'), ('corrupt_crc:NMT', 'no E2E CRC'),
                       ('stale_counter:Heartbeat_Controller', 'no counter')):
        r = subprocess.run([FW, '--transport', 'loopback', '--fault', spec], capture_output=True,
                           text=True, timeout=10)
        assert r.returncode == 2 and what in r.stderr, (spec, r.stderr)
    r = subprocess.run([FW, '--transport', 'loopback', '--timing', 'realtime', '--log-epoch-us',
                        str(EPOCH_US)], capture_output=True, text=True, timeout=10)
    assert r.returncode == 2 and '--log-epoch-us' in r.stderr


def test_report_records_the_time_base():
    import sys
    sys.path.insert(0, busenv.ROOT)
    from hil.runner import cli
    with tempfile.TemporaryDirectory() as tmp:
        assert cli.candump_time_base(tmp) is None
        with open(os.path.join(tmp, 'firmware.log'), 'w') as f:
            f.write('scara-fc: transport loopback\nscara-fc: candump /x/bus.candump: time base '
                    f'{EPOCH_US} us since the epoch (tick k at base + k ms; the bring-up in the '
                    'ms before)\n')
        assert cli.candump_time_base(tmp) == EPOCH_US
