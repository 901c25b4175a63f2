"""Table of ILC sessions for docs/tuning.md §8: per workpiece, repetition 1 and the last
complete repetition (raw / LP / HP RMS normal-force error), ratios, tangential-velocity error and
its ratio, sensor floor of the last repetition, peak force.

usage: ilc2_table.py OUT LABEL=TAG [LABEL=TAG ...]
       ilc2_table.py --ratios OUT LABEL=TAG [LABEL=TAG ...]
  sessions are OUT/TAG-<piece>/report.json (tools/tuning/ilc2_sweep.py); pieces A-F.
  --ratios: one line per learner: raw ratio rep 10 / rep 1 (vt ratio) per piece, and the mean.
"""
import json
import os
import sys


def ratios(out, sets):
    print('| learner | A | B | C | D | E | F | mean raw |')
    print('|---|---|---|---|---|---|---|---|')
    for label, tag in sets:
        cells, raw = [], []
        for piece in 'ABCDEF':
            p = os.path.join(out, f'{tag}-{piece}', 'report.json')
            if not os.path.exists(p):
                cells.append('—')
                continue
            rr = [r for r in json.load(open(p))['repetitions']
                  if r.get('complete') and r.get('rms_fn') is not None]
            a, b = rr[0], rr[-1]
            raw.append(b['rms_fn'] / a['rms_fn'])
            cells.append(f"{raw[-1]:.3f} ({b['rms_vt'] / a['rms_vt']:.2f})")
        mean = f'{sum(raw) / len(raw):.3f}' if len(raw) == 6 else '—'
        print(f"| {label} | {' | '.join(cells)} | {mean} |")
    return 0


def main(argv):
    if len(argv) < 3 or argv[1] in ('-h', '--help'):
        print(__doc__)
        return 0 if len(argv) > 1 and argv[1] in ('-h', '--help') else 2
    if argv[1] == '--ratios':
        return ratios(argv[2], [a.rsplit('=', 1) for a in argv[3:]])
    out = argv[1]
    sets = [a.rsplit('=', 1) for a in argv[2:]]
    print('| piece | learner | reps | rep 1 raw / LP / HP [N] | rep 10 raw / LP / HP [N] | ratio raw '
          '| ratio LP | ratio HP | rms vt 1 → 10 [mm/s] | vt ratio | sensor floor rep 10 [N] '
          '| peak fn [N] |')
    print('|---|---|---|---|---|---|---|---|---|---|---|---|')
    for piece in 'ABCDEF':
        for label, tag in sets:
            p = os.path.join(out, f'{tag}-{piece}', 'report.json')
            if not os.path.exists(p):
                print(f'| {piece} | {label} | not run | | | | | | | | | |')
                continue
            rr = [r for r in json.load(open(p))['repetitions']
                  if r.get('complete') and r.get('rms_fn') is not None]
            a, b = rr[0], rr[-1]
            fl = b.get('rms_fn_sensor')
            off = tag.startswith('off')
            ratio = lambda k: '—' if off else f"{b[k] / a[k]:.3f}"  # noqa: E731
            print(f"| {piece} | {label} | {len(rr)} | {a['rms_fn']:.3f} / {a['rms_fn_lp']:.3f} / "
                  f"{a['rms_fn_hp']:.3f} | {b['rms_fn']:.3f} / {b['rms_fn_lp']:.3f} / "
                  f"{b['rms_fn_hp']:.3f} | {b['rms_fn'] / a['rms_fn']:.3f} | {ratio('rms_fn_lp')} | "
                  f"{ratio('rms_fn_hp')} | {a['rms_vt'] * 1e3:.2f} → {b['rms_vt'] * 1e3:.2f} | "
                  f"{b['rms_vt'] / a['rms_vt']:.3f} | {'—' if fl is None else f'{fl:.3f}'} | "
                  f"{max(r['peak_fn'] for r in rr):.1f} |")
    return 0


if __name__ == '__main__':
    sys.exit(main(sys.argv))
