"""Plant-side physical faults (issue 18 points 1-3): the plant's fault keys (sim/plant.h
fault.*, docs/plant.md) injected 400 ms into tracking of disk C at 30 mm/s (the paper-default
scenarios' speed) with the ILC on, scara-fc inside scara-sil on the loopback bus.

For each fault: the supervisor latches the expected code within a bound of ticks of the
injection, the drives are off with zero duty in the tick of the trip, and the faulted repetition
leaves the ILC table as the clean run saved it (only its count of faulted repetitions and the CRC
change).  The hidden obstacle (a 5 mm disc on the contour) is also run with the collision and
prediction checks switched off, where the plant's TRUE normal force passes the 60 N limit; with
them on it stays below (issue 18 point 2).
"""
import os
import re
import shutil
import subprocess
import sys
import tempfile

import busenv
import test_drive_off
import test_nodes

# the disk C set-up of the lost-command test (30 mm of contour at 30 mm/s, ILC on)
SIL, PARAMS = test_drive_off.SIL, test_drive_off.PARAMS
sys.path.insert(0, busenv.ROOT)
from hil.facts import PHASE_TRACK as TRACK, PHASE_RETRACT as RETRACT  # noqa: E402
from hil.facts import PHASE_FAULT as FAULT, PHASE_RETURN as RETURN  # noqa: E402
from hil.facts import (FAULT_FORCE as FORCE, FAULT_DRIVE as DRIVE,  # noqa: E402
                       FAULT_FORCE_SAT as FORCE_SAT, FAULT_ENC_JUMP as ENC_JUMP,
                       FAULT_COLLISION as COLLISION, FAULT_FORCE_PRED as FORCE_PRED)
F_MAX = 60.0  # sup_f_max [N]


def session(tmp, tag, table, cfg_text=None, extra_params='', repetitions=1):
    params = os.path.join(tmp, tag + '.params')
    with open(params, 'w') as f:
        f.write(PARAMS + extra_params)
    tlog = os.path.join(tmp, tag + '.tlog')
    truth = os.path.join(tmp, tag + '.truth')
    argv = [SIL, '--transport', 'loopback', '--workpiece', 'C', '--start', '0.260964,-0.29576',
            '--params', params, '--repetitions', str(repetitions), '--ilc-table', table,
            '--telemetry-log', tlog, '--truth-log', truth]
    if cfg_text is not None:
        cfg = os.path.join(tmp, tag + '.cfg')
        with open(cfg, 'w') as f:
            f.write(cfg_text)
        argv += ['--plant-config', cfg]
    r = subprocess.run(argv, capture_output=True, text=True, timeout=300)
    return r, test_nodes.telemetry(tlog), truth


def true_fn_max(truth_path):
    """The largest true normal force of the plant's ground truth [N]."""
    if busenv.ROOT not in sys.path:
        sys.path.insert(0, busenv.ROOT)
    from hil.runner import lcmlog, telemetry  # the project's decoder
    ev = [e for e in lcmlog.read(truth_path) if e.channel == telemetry.TRUTH_CHANNEL]
    return float(telemetry._decode_truth(ev)['fn_true'].max())


def trip_of(out):
    m = re.search(r'FAULT ([a-z ]+) \(joint (\d), value (-?\d+)\) at tick (\d+)', out)
    assert m, out[-3000:]
    return m.group(1), int(m.group(4))


def table_unchanged_but_faulted(before, after):
    # ilc_persist.h: repetitions faulted at bytes 36..39, CRC last; all else as the clean run saved
    assert len(after) == len(before)
    assert int.from_bytes(after[36:40], 'little') == int.from_bytes(before[36:40], 'little') + 1
    assert after[:36] == before[:36] and after[40:-4] == before[40:-4], \
        'the faulted repetition changed the ILC table'


def check_fault(tmp, clean, t0, tag, cfg_text, codes, max_ticks):
    """Run the fault from the clean table; returns (code, ticks to detection, true fn max)."""
    table = os.path.join(tmp, tag + '.ilc')
    shutil.copyfile(clean, table)
    r, tm, truth = session(tmp, tag, table, cfg_text)
    out = r.stdout + r.stderr
    _, trip = trip_of(out)
    at = {t.tick: t for t in tm}
    assert at[trip].phase == FAULT and at[trip].fault in codes, (tag, at[trip].fault, out[-2000:])
    assert at[trip - 1].phase == TRACK, tag
    assert list(at[trip].duty) == [0, 0] and at[trip].drive_enable == 0, tag
    assert t0 <= trip <= t0 + max_ticks, (tag, t0, trip)
    assert re.search(r'0 repetitions learned, 1 faulted|1 repetitions learned, 1 faulted', out) or \
        'faulted' in out, out[-2000:]
    with open(clean, 'rb') as f:
        before = f.read()
    with open(table, 'rb') as f:
        after = f.read()
    table_unchanged_but_faulted(before, after)
    fmax = true_fn_max(truth)
    print(f'{tag}: fault {at[trip].fault} {trip - t0} ticks after the injection, '
          f'true fn max {fmax:.1f} N')
    return at[trip].fault, trip - t0, fmax


def test_plant_faults_are_detected_and_teach_nothing():
    with tempfile.TemporaryDirectory() as tmp:
        clean = os.path.join(tmp, 'clean.ilc')
        r, tm, _ = session(tmp, 'clean', clean)
        assert r.returncode == 0, r.stdout + r.stderr
        track = [t.tick for t in tm if t.phase == TRACK]
        assert len(track) > 600, len(track)
        t0 = track[0] + 400
        at_s = f'{t0 / 1000:g}'
        # sensor stuck at full scale: the next sample
        check_fault(tmp, clean, t0, 'sat', f'fault.sat_at_s = {at_s}\n', {FORCE_SAT}, 2)
        # one encoder sample 5000 counts off (0.039 rad at the joint; the threshold is
        # sup_enc_jump 4 x 3 rad/s x 1 ms = 0.012 rad = 1528 counts)
        check_fault(tmp, clean, t0, 'enc',
                    f'fault.enc_at_s = {at_s}\nfault.enc_joint = 2\nfault.enc_counts = 5000\n',
                    {ENC_JUMP}, 2)
        # a bias step of -15 N on the sensor's x axis: |F| seen 10 N higher within a few ms
        check_fault(tmp, clean, t0, 'bias', f'fault.bias_at_s = {at_s}\nfault.bias_step_x = -15\n',
                    {COLLISION, FORCE_PRED}, 10)
        # drive 2 reports Fault (and applies no torque): DRIVE on joint 2 in the tick it is seen
        check_fault(tmp, clean, t0, 'drive', f'fault.drive_at_s = {at_s}\nfault.drive_joint = 2\n',
                    {DRIVE}, 0)
        r, _, _ = session(tmp, 'drive-joint', os.path.join(tmp, 'dj.ilc'),
                          f'fault.drive_at_s = {at_s}\nfault.drive_joint = 2\n')
        assert re.search(r'FAULT drive \(joint 1, value 0\) at tick ' + str(t0), r.stderr), r.stderr[-2000:]


def test_hidden_obstacle_true_force_stays_below_the_limit():
    # a disc of 5 mm radius centred on the contour 19 deg (16 mm) after the contact point
    obstacle = 'fault.obstacle_r = 0.005\nfault.obstacle_deg = 150\n'
    with tempfile.TemporaryDirectory() as tmp:
        # without the collision and prediction checks the true force reaches the limit (60.1 N
        # measured: the FORCE limit on the measured, filtered force latches too late)
        r, tm, truth = session(tmp, 'off', os.path.join(tmp, 'off.ilc'), obstacle,
                               'sup_fn_rate_max = 30000\nsup_f_horizon = 0\n')
        off = true_fn_max(truth)
        assert off > F_MAX - 5, off
        # with them: COLLISION or FORCE_PRED, torque off, the true force below the limit, and
        # the repetition teaches the table nothing
        clean = os.path.join(tmp, 'clean.ilc')
        r, _, _ = session(tmp, 'clean', clean)
        assert r.returncode == 0, r.stdout + r.stderr
        code, ticks, on = check_fault(tmp, clean, 0, 'obstacle', obstacle,
                                      {COLLISION, FORCE_PRED}, 10 ** 6)
        print(f'hidden obstacle: true fn max {off:.1f} N without the checks, {on:.1f} N with them '
              f'(fault {code})')
        assert on < F_MAX, on


def test_sensor_drift_is_caught_in_the_return():
    # 5 N/s on the sensor's x from 2.0 s: during tracking no check sees it (far below any rate
    # limit; docs/safety.md section 5); in the return, where the probe keeps off the part, the
    # drift since the tare shows as a force and trips RETURN_FORCE (sup_ret_f_max 10 N); the next
    # repetition's tare then finds the bias above fs_tare_max (TARE)
    with tempfile.TemporaryDirectory() as tmp:
        table = os.path.join(tmp, 'drift.ilc')
        params = os.path.join(tmp, 'drift.params')
        with open(params, 'w') as f:
            f.write(PARAMS)
        cfg = os.path.join(tmp, 'drift.cfg')
        with open(cfg, 'w') as f:
            f.write('fault.bias_at_s = 2.0\nfault.bias_drift_x = -5\n')
        tlog = os.path.join(tmp, 'drift.tlog')
        r = subprocess.run([SIL, '--transport', 'loopback', '--workpiece', 'C',
                            '--start', '0.260964,-0.29576', '--params', params,
                            '--repetitions', '2', '--ilc-table', table,
                            '--telemetry-log', tlog, '--plant-config', cfg],
                           capture_output=True, text=True, timeout=300)
        out = r.stdout + r.stderr
        m = re.search(r'repetition 1: FAULT return force \(joint 0, value (\d+)\) at tick (\d+)', out)
        assert m, out[-2000:]
        tick = int(m.group(2))
        at = {t.tick: t for t in test_nodes.telemetry(tlog)}
        # in the return (or in its first tick, entered from the retract in the same step)
        assert at[tick - 1].phase in (RETRACT, RETURN), at[tick - 1].phase
        assert at[tick].drive_enable == 0 and list(at[tick].duty) == [0, 0]
        assert int(m.group(1)) / 65536 > 10.0
        t = re.search(r'repetition 2: FAULT tare \(joint 0, value (\d+)\)', out)
        assert t, out[-2000:]
        print(f'sensor drift: RETURN_FORCE at tick {tick} ({int(m.group(1)) / 65536:.1f} N), '
              f'then TARE ({int(t.group(1)) / 65536:.1f} N of bias; drift from tick 2000)')


def test_workpiece_moved_between_repetitions_is_followed():
    # disk C moved 3 mm towards the start pose (against the approach direction app_dir) and, in
    # a second session, 3 mm away, at the tick the first repetition ends (the probe is back at
    # the start, 10 mm off the part).  Not a machine fault: the guarded approach finds the
    # surface where it now is (300 ticks earlier or later at 10 mm/s), the force loop follows it,
    # no check trips and the true force stays far below the limit; the ILC learns the moved
    # repetition (docs/safety.md: tolerated by design)
    import math
    a = math.radians(-48.576)  # test_drive_off.PARAMS app_dir
    with tempfile.TemporaryDirectory() as tmp:
        r, tm, _ = session(tmp, 'clean2', os.path.join(tmp, 'clean2.ilc'), repetitions=2)
        assert r.returncode == 0, r.stdout + r.stderr
        end1 = int(re.search(r'repetition 1/2 ended at tick (\d+)', r.stdout).group(1))

        def contacts(tm):  # the first tracking tick of each repetition
            return [t.tick for p, t in zip([None] + tm[:-1], tm)
                    if t.phase == TRACK and (p is None or p.phase != TRACK)]
        c_clean = contacts(tm)
        assert len(c_clean) == 2, c_clean
        for sign, tag in ((-1, 'towards'), (1, 'away')):
            dx, dy = sign * 0.003 * math.cos(a), sign * 0.003 * math.sin(a)
            r, tm, truth = session(tmp, tag, os.path.join(tmp, tag + '.ilc'),
                                   f'fault.move_at_s = {end1 / 1000:g}\nfault.move_x = {dx:.6f}\n'
                                   f'fault.move_y = {dy:.6f}\n', repetitions=2)
            out = r.stdout + r.stderr
            assert r.returncode == 0 and 'FAULT' not in out, out[-2000:]
            assert not any(t.fault for t in tm) and max(t.tick for t in tm) > end1 + 2000, tag
            c = contacts(tm)
            assert c[0] == c_clean[0], (c, c_clean)  # the first repetition is the clean one
            shift_mm = (c[1] - c_clean[1]) * 0.010  # 10 mm/s approach: 0.01 mm per tick
            assert abs(shift_mm - sign * 3.0) < 0.3, (tag, shift_mm)
            assert '2 repetitions learned, 0 faulted' in out, out[-2000:]
            fmax = true_fn_max(truth)
            assert fmax < 0.75 * F_MAX, fmax
            print(f'workpiece moved 3 mm {tag}: contact {c[1] - c_clean[1]:+d} ticks '
                  f'({shift_mm:+.2f} mm), no fault, true fn max {fmax:.1f} N')
