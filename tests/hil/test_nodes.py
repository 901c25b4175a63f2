"""The firmware process (scara-fc), the plant nodes (scara-plant) and the SIL program
(scara-sil) on the bus: short lockstep sessions (a few simulated seconds at most).

- over the LCM tunnel between two processes and over the in-process loopback the telemetry and
  ground-truth logs are bit-identical, frames flow both ways, the E2E checks pass, the tick
  counter of the telemetry has no gap, and cantools decodes every frame of the candump log;
- injected bad CRCs, stale counters and dropped frames are counted exactly;
- a killed plant ends the firmware with the reason; SIGTERM ends the firmware cleanly and its
  NMT stop ends the plant with exit 0;
- --help and bad command lines.
"""
import math
import os
import re
import signal
import subprocess
import sys
import tempfile
import time

import cantools

import busenv

BIN = os.path.join(busenv.BUILD, 'bin')
FW, PLANT, SIL = (os.path.join(BIN, n) for n in ('scara-fc', 'scara-plant', 'scara-sil'))
LCM = 'lcm:' + busenv.private_lcm_url()
TICKS = 1500


def summary(out):
    m = re.search(r'scara-fc: (\d+) ticks; frames rx (\d+) tx (\d+); crc errors (\d+), alive '
                  r'errors (\d+), stale (\d+), lost (\d+), malformed (\d+)', out)
    assert m, out
    keys = ('ticks', 'rx', 'tx', 'crc', 'alive', 'stale', 'lost', 'malformed')
    return dict(zip(keys, map(int, m.groups())))


def telemetry(path):
    sys.path.insert(0, os.path.join(busenv.BUILD, 'gen', 'py'))
    import lcm
    from scara import telemetry_t
    out = []
    for ev in lcm.EventLog(path, 'r'):
        if ev.channel == 'SCARA_TELEMETRY':
            out.append(telemetry_t.decode(ev.data))
    return out


def run_sil(tmp, *extra, ticks=TICKS):
    r = subprocess.run([SIL, '--transport', 'loopback', '--workpiece', 'A', '--max-ticks',
                        str(ticks), '--telemetry-log', os.path.join(tmp, 'sil.tlog'),
                        '--truth-log', os.path.join(tmp, 'sil.truth'), '--candump',
                        os.path.join(tmp, 'sil.candump'), *extra],
                       capture_output=True, text=True, timeout=120)
    assert r.returncode == 0, r.stdout + r.stderr
    return r


def test_lcm_two_processes_equal_loopback_bit_for_bit():
    with tempfile.TemporaryDirectory() as tmp:
        sil = run_sil(tmp)
        p = subprocess.Popen([PLANT, '--transport', LCM, '--workpiece', 'A', '--truth-log',
                              os.path.join(tmp, 'lcm.truth')],
                             stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
        try:
            fw = subprocess.run([FW, '--transport', LCM, '--max-ticks', str(TICKS),
                                 '--telemetry-log', os.path.join(tmp, 'lcm.tlog'), '--candump',
                                 os.path.join(tmp, 'lcm.candump')],
                                capture_output=True, text=True, timeout=120)
            pout, _ = p.communicate(timeout=30)
        finally:
            if p.poll() is None:
                p.kill()
        assert fw.returncode == 0, fw.stdout + fw.stderr
        assert p.returncode == 0, pout
        assert f'transport {LCM}' in fw.stdout  # the chosen transport is printed
        assert 'NMT stop' in pout
        s = summary(fw.stdout)
        assert s['ticks'] == TICKS
        # per tick: 3 sensor frames in, SYNC + command out (+ heartbeats)
        assert s['rx'] >= 3 * TICKS and s['tx'] >= 2 * TICKS
        assert s['crc'] == s['alive'] == s['stale'] == s['lost'] == s['malformed'] == 0
        assert summary(sil.stdout) == s
        for a, b in (('sil.tlog', 'lcm.tlog'), ('sil.truth', 'lcm.truth')):
            with open(os.path.join(tmp, a), 'rb') as fa, open(os.path.join(tmp, b), 'rb') as fb:
                da, db_ = fa.read(), fb.read()
            assert len(da) > 100000 and da == db_, f'{a} and {b} differ'
        tm = telemetry(os.path.join(tmp, 'lcm.tlog'))
        assert [t.tick for t in tm] == list(range(TICKS))  # no gap
        # the fixed-point formats are converted right: the differentiated joint velocity is the
        # 1 ms difference of the joint angle, and the tip position is the forward kinematics
        # of the joint angles (default links 0.33 m)
        moved = 0
        for j in (0, 1):
            rate = [(tm[i].q[j] - tm[i - 1].q[j]) / 0.001 for i in range(1, len(tm))]
            raw = [t.qd_raw[j] for t in tm[1:]]
            assert max(abs(a - b) for a, b in zip(rate, raw)) < 1e-4
            moved += max(abs(x) for x in raw) > 0.01
        assert moved >= 1  # the arm moved during the session
        for t in tm:
            assert abs(t.x - 0.33 * (math.cos(t.q[0]) + math.cos(t.q[0] + t.q[1]))) < 1e-6
            assert abs(t.y - 0.33 * (math.sin(t.q[0]) + math.sin(t.q[0] + t.q[1]))) < 1e-6
        db = cantools.database.load_file(busenv.DBC)
        n = 0
        with open(os.path.join(tmp, 'lcm.candump')) as f:
            for entry in cantools.logreader.Parser(f):
                db.get_message_by_frame_id(entry.frame_id).decode(entry.data)
                n += 1
        assert n >= s['rx'] + s['tx']  # + the bring-up frames (NMT, heartbeats) and the end


def test_injected_faults_are_counted():
    with tempfile.TemporaryDirectory() as tmp:
        r = run_sil(tmp, '--fault', 'corrupt_crc:FT_Data:every=100:count=5:from=0.2',
                    '--fault', 'stale_counter:Drive1_Feedback:every=50:count=4:from=0.1',
                    '--fault', 'drop_frame:Drive2_Feedback:every=10:count=3:from=0.5',
                    '--wait-ms', '300')  # a dropped frame is waited for this long
        s = summary(r.stdout)
        assert s['crc'] == 5, s
        assert s['alive'] == 4, s
        # each rejected or missing sensor frame leaves its tick without that sample
        assert s['stale'] == 5 + 4 + 3, s
        # a dropped frame makes the next counter jump by 2: counted lost
        assert s['lost'] == 3, s
        assert 'frame rejected (bad-crc)' in r.stderr and 'frame rejected (repeated)' in r.stderr
        tm = telemetry(os.path.join(tmp, 'sil.tlog'))
        last = tm[-1]
        assert (last.crc_errors, last.alive_errors, last.stale_frames, last.frames_lost) == (5, 4, 12, 3)
        first_crc = next(t.tick for t in tm if t.crc_errors > 0)
        assert first_crc == 299  # from=0.2 s, every 100th FT_Data frame from there


def test_killed_plant_ends_the_firmware_with_the_reason():
    p = subprocess.Popen([PLANT, '--transport', LCM, '--workpiece', 'A'],
                         stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    # enough repetitions that the session is still running after 1 s at any speed
    fw = subprocess.Popen([FW, '--transport', LCM, '--wait-ms', '500', '--repetitions', '100'],
                          stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    try:
        time.sleep(1.0)
        p.kill()
        p.wait()
        t0 = time.monotonic()
        out, err = fw.communicate(timeout=10)
        assert time.monotonic() - t0 < 3.0
    finally:
        for x in (p, fw):
            if x.poll() is None:
                x.kill()
    assert fw.returncode == 1, out + err
    assert 'the plant has stopped answering' in err, err


def test_sigterm_ends_the_firmware_cleanly_and_stops_the_plant():
    p = subprocess.Popen([PLANT, '--transport', LCM, '--workpiece', 'A'],
                         stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
    fw = subprocess.Popen([FW, '--transport', LCM, '--repetitions', '100'],
                          stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    try:
        time.sleep(1.0)
        fw.send_signal(signal.SIGTERM)
        out, err = fw.communicate(timeout=10)
        pout, _ = p.communicate(timeout=10)
    finally:
        for x in (p, fw):
            if x.poll() is None:
                x.kill()
    assert fw.returncode == 1 and 'stopped by signal' in err, out + err
    assert 'scara-fc: ' in out and ' ticks; frames rx' in out  # the summary is still printed
    assert p.returncode == 0 and 'NMT stop' in pout, pout


def test_command_lines():
    for b in (FW, PLANT, SIL):
        r = subprocess.run([b, '--help'], capture_output=True, text=True, timeout=10)
        assert r.returncode == 0 and 'usage:' in r.stdout and r.stderr == '', b
        r = subprocess.run([b, '--transport', 'loopback', '--frobnicate', '1'],
                           capture_output=True, text=True, timeout=10)
        assert r.returncode == 2 and "--frobnicate" in r.stderr, (b, r.stderr)
    with tempfile.TemporaryDirectory() as tmp:
        bad = os.path.join(tmp, 'bad.params')
        with open(bad, 'w') as f:
            f.write('fn_set = 75\n')
        r = subprocess.run([FW, '--transport', 'loopback', '--params', bad],
                           capture_output=True, text=True, timeout=10)
        assert r.returncode == 2 and 'fn_set' in r.stderr and '75' in r.stderr, r.stderr
    r = subprocess.run([FW, '--transport', 'loopback', '--fault', 'corrupt_crc:FT_Data'],
                       capture_output=True, text=True, timeout=10)
    assert r.returncode == 2 and 'not by the controller' in r.stderr
    r = subprocess.run([PLANT, '--transport', 'loopback', '--workpiece', 'Z'],
                       capture_output=True, text=True, timeout=10)
    assert r.returncode == 2 and 'Z' in r.stderr, r.stderr
    r = subprocess.run([FW, '--transport', 'socketcan:vcan0'], capture_output=True, text=True,
                       timeout=10)
    assert r.returncode in (1, 2) and 'socketcan:vcan0' in r.stderr
