"""Lost drive commands (issue 18): the fault injector drops 30 consecutive Drive_Command frames
in the middle of tracking (disk C, ILC on, scara-fc inside scara-sil on the loopback bus).

The plant's drives switch themselves off after 10 ticks without a command (docs/bus.md) and
report Enabled = 0; the firmware must latch DRIVE_OFF within sup_drive_off_ticks + 1 of those
reports (torque off in that tick) and the faulted repetition must leave the ILC table exactly
as it was (the table learned by a clean session, loaded and saved again: every byte the same
but the count of faulted repetitions and the CRC).
"""
import os
import re
import shutil
import subprocess
import tempfile

import busenv
import test_nodes

SIL = os.path.join(busenv.BUILD, 'bin', 'scara-sil')
PARAMS = """app_dir = -48.576
fn_set = 20
ilc_enable = 1
start_x = 0.260964
start_y = -0.29576
trk_len = 0.03
vt_set = 0.03
"""
TRACK, FAULT = 2, 4  # ctl_phase_t
DRIVE_OFF = 12  # sup_fault_t SUP_FAULT_DRIVE_OFF


def session(tmp, tag, table, *extra):
    params = os.path.join(tmp, 'c.params')
    with open(params, 'w') as f:
        f.write(PARAMS)
    tlog = os.path.join(tmp, tag + '.tlog')
    r = subprocess.run([SIL, '--transport', 'loopback', '--workpiece', 'C',
                        '--start', '0.260964,-0.29576', '--params', params, '--repetitions', '1',
                        '--ilc-table', table, '--telemetry-log', tlog, *extra],
                       capture_output=True, text=True, timeout=300)
    return r, test_nodes.telemetry(tlog)


def test_dropped_drive_commands_fault_and_leave_the_ilc_table_unchanged():
    with tempfile.TemporaryDirectory() as tmp:
        clean = os.path.join(tmp, 'clean.ilc')
        r, tm = session(tmp, 'clean', clean)
        assert r.returncode == 0, r.stdout + r.stderr
        track = [t.tick for t in tm if t.phase == TRACK]
        assert len(track) > 600, len(track)
        with open(clean, 'rb') as f:
            before = f.read()
        # the same session again from that table, 30 commands dropped 400 ms into tracking
        t_drop = track[0] + 400
        faulty = os.path.join(tmp, 'faulty.ilc')
        shutil.copyfile(clean, faulty)
        r, tm = session(tmp, 'drop', faulty, '--fault',
                        f'drop_frame:Drive_Command:every=1:count=30:from={t_drop / 1000:g}')
        out = r.stdout + r.stderr
        m = re.search(r'FAULT drive off \(joint (\d), value (\d+)\) at tick (\d+)', out)
        assert m, out[-3000:]
        trip = int(m.group(3))
        # the drive switches off after its 10th missing command, answers off one tick later:
        # the trip comes sup_drive_off_ticks (2) + 1 reports after that, still inside the drop
        assert t_drop + 11 <= trip <= t_drop + 11 + 3, (t_drop, trip)
        at = {t.tick: t for t in tm}
        assert at[trip].phase == FAULT and at[trip].fault == DRIVE_OFF
        assert at[trip - 1].phase == TRACK
        assert list(at[trip].duty) == [0, 0] and at[trip].drive_enable == 0
        assert re.search(r'1 repetitions learned, 1 faulted', out), out[-2000:]
        with open(faulty, 'rb') as f:
            after = f.read()
        # both table formats (ilc_persist.h): repetitions faulted at bytes 36..39, CRC last;
        # everything else (grid, learned repetitions, every cell) is what the clean run saved
        assert len(after) == len(before)
        assert int.from_bytes(after[36:40], 'little') == int.from_bytes(before[36:40], 'little') + 1
        assert after[:36] == before[:36] and after[40:-4] == before[40:-4], \
            'the faulted repetition changed the ILC table'
