"""ILC learner sweep (docs/tuning.md §8): run the tuned paper scenarios with given ILC options.

usage: ilc2_sweep.py OUT TAG PIECES MEMORY LEAD QF [REPS] [name=value ...]

  OUT     folder for the sessions (OUT/TAG-<piece>/), and OUT/results.txt (one line appended
          per session)
  TAG     label of the learner setting
  PIECES  workpieces, e.g. ABCDEF or CD
  MEMORY  ILC memory factor λ (1 = the paper's literal tables), or off (ILC disabled)
  LEAD    ilc_lead [ticks]; QF: ilc_qf_len [ticks] (1 = no filter)
  REPS    repetitions (default 10)
  extra name=value pairs go to [controller.params]; gain=G sets the scenario's [ilc] gain

The session logs are deleted after the report (about 200 MB a session), unless KEEP_LOGS=1.
The scenarios are tools/tuning/scenarios/paper-default/<piece>.toml (tuned gains, loopback,
lockstep, seed 1) with [ilc] memory and the ILC rows set; TB = build folder (default
build-ilc2). Prints, per session, the raw RMS of every repetition, rep-10/rep-1 ratios (raw,
LP, HP) and the vt ratio.
"""
import json
import os
import re
import subprocess
import sys

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))


def scenario(piece, tag, memory, extra):
    src = open(os.path.join(ROOT, 'tools/tuning/scenarios/paper-default', piece + '.toml')).read()
    src = re.sub(r'(?m)^name = .*$', f'name = "{tag}-{piece}"', src, count=1)
    extra = dict(extra)
    gain = extra.pop('gain', '0.5')  # the scenario's [ilc] gain (ilc_gain)
    if memory == 'off':  # the baseline without learning
        src = src.replace('[ilc]\nenabled = true\n', '[ilc]\nenabled = false\n')
        assert 'enabled = false' in src, 'scenario layout changed'
    else:
        src = src.replace('[ilc]\nenabled = true\ngain = 0.5\n',
                          f'[ilc]\nenabled = true\ngain = {gain}\nmemory = {memory}\n')
        assert f'memory = {memory}' in src, 'scenario layout changed'
    # the rows are appended to [controller.params], which must be the last table (or is added)
    heads = re.findall(r'(?m)^\[[^\]]+\]', src)
    if '[controller.params]' not in heads:
        src = src.rstrip('\n') + '\n\n[controller.params]\n'
    elif heads[-1] != '[controller.params]':
        raise SystemExit('ilc2_sweep: [controller.params] is not the last table of the scenario')
    src = src.rstrip('\n') + '\n' + ''.join(f'{k} = {v}\n' for k, v in extra.items())
    return src


def main(argv):
    if len(argv) < 7 or argv[1] in ('-h', '--help'):
        print(__doc__)
        return 0 if len(argv) > 1 and argv[1] in ('-h', '--help') else 2
    out, tag, pieces, memory, lead, qf = argv[1:7]
    rest = argv[7:]
    reps = 10
    if rest and '=' not in rest[0]:
        reps = int(rest[0])
        rest = rest[1:]
    extra = {'ilc_lead': lead, 'ilc_qf_len': qf}
    extra.update(dict(a.split('=', 1) for a in rest))
    os.makedirs(os.path.join(out, 'scen'), exist_ok=True)
    tb = os.environ.get('TB', 'build-ilc2')
    for piece in pieces:
        src = scenario(piece, tag, memory, extra)
        src = re.sub(r'(?m)^repetitions = \d+$', f'repetitions = {reps}', src)
        sc = os.path.join(out, 'scen', f'{tag}-{piece}.toml')
        open(sc, 'w').write(src)
        d = os.path.join(out, f'{tag}-{piece}')
        r = subprocess.run(['nice', '-n', '5', os.path.join(ROOT, 'hil/run'), sc, '--out', d,
                            '--force', '--no-build', '--build', tb, '--quiet'],
                           cwd=ROOT, capture_output=True, text=True)
        # the logs are ~200 MB a session: keep them only with KEEP_LOGS=1 (for ilc2_lag.py)
        logs = ('bus.candump',) if os.environ.get('KEEP_LOGS') == '1' else (
            'bus.candump', 'truth.lcmlog', 'telemetry.lcmlog')
        for fn in logs:
            try:
                os.remove(os.path.join(d, fn))
            except OSError:
                pass
        try:
            rep = json.load(open(os.path.join(d, 'report.json')))
        except (OSError, ValueError):
            print(tag, piece, 'FAILED', r.stdout[-400:], r.stderr[-600:], flush=True)
            continue
        rows = [x for x in rep['repetitions'] if x.get('rms_fn') is not None]
        a, b = rows[0], rows[-1]
        seq = ' '.join(f"{x['rms_fn']:.3f}{'F' if x['faults'] else ''}" for x in rows)
        line = (f"{tag} {piece} lam={memory} lead={lead} qf={qf} {' '.join(rest)} :: {seq} :: "
                f"ratio raw {b['rms_fn'] / a['rms_fn']:.3f} LP {b['rms_fn_lp'] / a['rms_fn_lp']:.3f} "
                f"HP {b['rms_fn_hp'] / a['rms_fn_hp']:.3f} vt {b['rms_vt'] / a['rms_vt']:.3f} "
                f"(rep {b['index']}) wall {rep.get('wall_time_s', 0):.0f}s")
        print(line, flush=True)
        with open(os.path.join(out, 'results.txt'), 'a') as f:
            f.write(line + '\n')
    return 0


if __name__ == '__main__':
    sys.exit(main(sys.argv))
