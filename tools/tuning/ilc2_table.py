"""Table of ILC sessions for docs/tuning.md §8: per workpiece, repetition 1 and the last
complete repetition (raw / LP / HP RMS normal-force error), ratios, tangential-velocity error and
its ratio, sensor floor of the last repetition, peak force.

usage: ilc2_table.py OUT LABEL=TAG [LABEL=TAG ...]
  sessions are OUT/TAG-<piece>/report.json (tools/tuning/ilc2_sweep.py); pieces A-F.
"""
import json
import os
import sys


def main(argv):
    if len(argv) < 3 or argv[1] in ('-h', '--help'):
        print(__doc__)
        return 0 if len(argv) > 1 and argv[1] in ('-h', '--help') else 2
    out = argv[1]
    sets = [a.split('=', 1) for a in argv[2:]]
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
