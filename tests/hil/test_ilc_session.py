"""ILC persistence and the mode option of the firmware process (scara-fc, here inside scara-sil
on the loopback bus; short lockstep sessions on the iron disk C, 30 mm of contour each).

- a session learns and saves its table; a restarted session loads it and continues from it:
  every ILC correction it applies equals the correction the saved table gives at that tick's
  (q2, theta_r) (computed apart by tests/hil/ilc_probe.c), and the no-restart session applies
  corrections from the same table in its 2nd repetition (same check); the restarted session
  saves a table with one more repetition learned;
- a corrupt table is refused with its reason, kept aside byte for byte, learning starts from
  zero (no correction at all in the first repetition), the session runs to its end and saves a
  fresh table, which equals the table of a session that started without a file;
- --mode: names and indices accepted, a bad name refused (exit 2), a mode the control core
  does not implement refused at the start command with the mode's name (exit 2).
"""
import math
import os
import re
import shutil
import subprocess
import sys
import tempfile

import busenv
import test_nodes

SIL = os.path.join(busenv.BUILD, 'bin', 'scara-sil')
PROBE = os.path.join(busenv.BUILD, 'host', 'hil', 'ilc_probe')
PARAMS = """app_dir = -48.576
fn_set = 20
ilc_enable = 1
ilc_gain = 0.5
ilc_index = 0
ilc_lambda = 1
start_x = 0.260964
start_y = -0.29576
trk_len = 0.03
vt_set = 0.03
"""
sys.path.insert(0, busenv.ROOT)
from hil.facts import PHASE_TRACK as TRACK  # noqa: E402  (ctl_phase_t, firmware/facts/phases.csv)


def session(tmp, tag, table, reps=1, *extra, expect=0):
    params = os.path.join(tmp, 'c.params')
    with open(params, 'w') as f:
        f.write(PARAMS)
    tlog = os.path.join(tmp, tag + '.tlog')
    r = subprocess.run([SIL, '--transport', 'loopback', '--workpiece', 'C',
                        '--start', '0.260964,-0.29576', '--params', params,
                        '--repetitions', str(reps), '--ilc-table', table,
                        '--telemetry-log', tlog, *extra],
                       capture_output=True, text=True, timeout=300)
    assert r.returncode == expect, r.stdout + r.stderr
    return r, (test_nodes.telemetry(tlog) if expect == 0 else None)


def bang(x):
    """telemetry angle [rad] (from a signed binary angle) back to the binary angle"""
    return round(x / (math.pi / 2 ** 31)) % 2 ** 32


def probe(tmp, table, ticks):
    params = os.path.join(tmp, 'c.params')
    inp = ''.join(f'{bang(t.q[1])} {bang(t.theta_r)}\n' for t in ticks)
    r = subprocess.run([PROBE, params, table], input=inp, capture_output=True, text=True,
                       timeout=60)
    assert r.returncode == 0, r.stderr
    lines = r.stdout.split('\n')
    head = lines[0].split()
    return (int(head[1]), int(head[3])), [int(v) for v in lines[1:1 + len(ticks)]]


def q16(x):
    return round(x * 65536)


def tracking(tm, rep):
    return [t for t in tm if t.rep == rep and t.phase == TRACK]


def test_learn_save_restart_continue_and_corrupt_table():
    with tempfile.TemporaryDirectory() as tmp:
        # 1. from zero: one repetition, saved
        t1 = os.path.join(tmp, 'first.ilc')
        r, tm1 = session(tmp, 's1', t1)
        assert f'ILC table {t1}: none yet; learning starts from zero' in r.stdout
        assert re.search(r'repetition 1: ILC table .*first\.ilc: saved \d+ cells .*1 repetitions '
                         r'learned, 0 faulted', r.stdout), r.stdout
        tr1 = tracking(tm1, 1)
        assert len(tr1) > 500 and all(t.fn_ilc == 0 for t in tr1)  # nothing learned before
        with open(t1, 'rb') as f:
            table1 = f.read()
        (cells1, reps1), _ = probe(tmp, t1, [])
        assert reps1 == 1 and cells1 > 20

        # 2. no restart: two repetitions; the 1st is the session above, the 2nd reads its table.
        # (The control core does not bring the probe back to the start pose between
        # repetitions: the 2nd approach lands beyond the 1st run's 30 mm, on cells the table
        # does not hold yet, so its corrections are 0 there. The restart below starts at the
        # start pose again and runs over the learned cells.)
        tn = os.path.join(tmp, 'norestart.ilc')
        r, tmn = session(tmp, 'n', tn, 2)
        # repetition 1 is the same tick for tick up to its end; the 1-repetition session then
        # runs on while the last commit, which waits for the return's end (issue 18: a fault
        # there discards the run), completes: those ticks are repetition 2's start here
        rep1_n = [(t.tick, t.fn_ilc, t.fn) for t in tmn if t.rep == 1]
        rep1_1 = [(t.tick, t.fn_ilc, t.fn) for t in tm1 if t.rep == 1]
        assert len(rep1_n) > 1000 and rep1_1[:len(rep1_n)] == rep1_n, (len(rep1_n), len(rep1_1))
        assert all(t.phase != TRACK for t in tm1[len(rep1_n):])  # only the commit's wait after it
        trn = tracking(tmn, 2)
        _, want = probe(tmp, t1, trn)
        assert [q16(t.fn_ilc) for t in trn] == want
        assert 'repetition 2: ILC table' in r.stdout and '2 repetitions learned' in r.stdout

        # 3. restart: a new session loads the saved table and continues from it
        tr_path = os.path.join(tmp, 'restart.ilc')
        shutil.copyfile(t1, tr_path)
        r, tmr = session(tmp, 'r', tr_path)
        assert f'ILC table {tr_path}: loaded {cells1} cells, 1 repetitions' in r.stdout
        trr = tracking(tmr, 1)
        _, want = probe(tmp, t1, trr)
        got = [q16(t.fn_ilc) for t in trr]
        assert got[0] == want[0]  # the first tracking tick after the restart
        assert got == want  # ... and every one after it
        assert sum(1 for v in got if v != 0) > 0.8 * len(got)  # the table is really used
        (_, reps_r), _ = probe(tmp, tr_path, [])
        assert reps_r == 2  # saved with one more repetition learned
        with open(tr_path, 'rb') as f:
            assert f.read() != table1

        # 4. a corrupt table: refused with the reason, kept aside, learning from zero
        bad = os.path.join(tmp, 'bad.ilc')
        corrupt = bytearray(table1)
        corrupt[len(corrupt) // 2] ^= 0x10
        with open(bad, 'wb') as f:
            f.write(corrupt)
        r, tmb = session(tmp, 'b', bad)
        assert f'ILC table {bad} refused: CRC-32 mismatch' in r.stderr, r.stderr
        assert f'kept as {bad}.rejected.1; learning starts from zero' in r.stderr
        with open(bad + '.rejected.1', 'rb') as f:
            assert f.read() == bytes(corrupt)
        assert all(t.fn_ilc == 0 for t in tracking(tmb, 1))
        assert 'repetition 1/1 ended' in r.stdout
        with open(bad, 'rb') as f:
            assert f.read() == table1  # the fresh table = the one learned from zero above


def _core_modes():
    with open(os.path.join(busenv.ROOT, 'firmware', 'core', 'ctl.h')) as f:
        return set(re.findall(r'\bCTL_MODE_([A-Z0-9_]+)\s*=', f.read()))


def test_mode_option():
    with tempfile.TemporaryDirectory() as tmp:
        r, _ = session(tmp, 'm', os.path.join(tmp, 'x.ilc'), 1, '--mode', 'bogus', expect=2)
        assert "--mode 'bogus': expected one of hybrid, compliance" in r.stderr
        r, _ = session(tmp, 'm', os.path.join(tmp, 'x.ilc'), 1, '--mode', '11', expect=2)
        r = subprocess.run([SIL, '--transport', 'loopback', '--workpiece', 'C', '--mode', '0',
                            '--max-ticks', '50'], capture_output=True, text=True, timeout=60)
        assert r.returncode == 0 and 'mode hybrid (--mode)' in r.stdout, r.stdout + r.stderr
        pf = os.path.join(tmp, 'h.params')
        with open(pf, 'w') as f:
            f.write('mode = 0\n')
        r = subprocess.run([SIL, '--transport', 'loopback', '--workpiece', 'C', '--params', pf,
                            '--max-ticks', '50'], capture_output=True, text=True, timeout=60)
        assert r.returncode == 0 and f'mode hybrid ({pf})' in r.stdout, r.stdout + r.stderr
        if 'OUTPUT_FEEDBACK' not in _core_modes() and len(_core_modes()) == 1:
            r = subprocess.run([SIL, '--transport', 'loopback', '--workpiece', 'C', '--mode',
                                'output_feedback', '--max-ticks', '200'],
                               capture_output=True, text=True, timeout=60)
            assert r.returncode == 2, r.stdout + r.stderr
            # refused by the controller's configuration check (or, failing that, at START)
            assert ("--mode: parameter 'mode' (stored value 8 = output_feedback)" in r.stderr or
                    "the controller refused mode 'output_feedback' (parameter mode = 8)"
                    in r.stderr), r.stderr
            # the same through the parameter file
            pf = os.path.join(tmp, 'm.params')
            with open(pf, 'w') as f:
                f.write('mode = 2\n')
            r = subprocess.run([SIL, '--transport', 'loopback', '--workpiece', 'C', '--params',
                                pf, '--max-ticks', '200'], capture_output=True, text=True,
                               timeout=60)
            assert r.returncode == 2 and "parameter 'mode'" in r.stderr, r.stdout + r.stderr
