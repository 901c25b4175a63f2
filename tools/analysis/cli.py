"""The command line of tools.analysis (usage in __main__.py)."""
import argparse
import sys

from hil.runner import export
from tools.analysis import session as S


def cmd_reps(a, R, args):
    for r in S.rep_rows(a, R):
        print(f"rep {r['rep']}: n={r['n']} rms {r['rms']:.3f} lp {r['lp']:.3f} hp {r['hp']:.3f} "
              f"mean {r['mean']:.3f} vt {r['vt_mm_s']:.2f}mm/s ilc rms {r['ilc_rms']:.3f} peak f {r['peak_hz']:.2f}Hz")
        print('    ' + ' '.join(f'{lo:g}-{hi:g}:{p:.0f}%' for lo, hi, p in r['bands']))
        print(f"    q2 start {r['q2_deg']:.3f} thr start {r['theta_deg']:.2f} x0 {r['x_mm']:.2f} y0 {r['y_mm']:.2f}")
    return 0


def cmd_repeat(a, R, args):
    rows = S.repeatability(a, R)
    if not rows:
        raise S.AnalysisError(f"two repetitions of tracking needed, the session has {sorted(R)}")
    for row in rows:
        print(f'reps {row[0]}->{row[1]} (path offset {row[2]:.3f} mm)')
        for t in row[3:]:
            print('   LP %6g Hz: corr %.2f  rms %.3f  repeatable %.3f  non-repeatable %.3f' % t)
    return 0


def cmd_lag(a, R, args):
    rows, best, du = S.lag(a, R, args.rep)
    print(f'{args.session}: repetitions {args.rep - 1} -> {args.rep}, rms du {du:.3f} N')
    print('  lag [ticks]  corr(dfn, du delayed)  gain')
    for tau, c, g in rows:
        print(f'  {tau:5d}        {c:6.3f}               {g:6.3f}{"  <- max" if tau == best[0] else ""}')
    print(f'delay {best[0]} ticks (corr {best[1]:.3f}, gain {best[2]:.3f})')
    return 0


def cmd_learn(a, R, args):
    rows = S.learning(a, R, args.fc)
    if not rows:
        raise S.AnalysisError(f"two repetitions of tracking needed, the session has {sorted(R)}")
    for k0, k1, off, c, slope, u, start in rows:
        print(f"rep {k0}->{k1}: median path offset {off:.3f} mm; corr(du_{k1}, e_{k0} LP{args.fc:g}Hz) {c:.2f}, "
              f"slope {slope:.3f}; rms u {u:.3f}; start dist to prev start {start:.2f} mm")
    return 0


def cmd_plot(args):
    import matplotlib
    matplotlib.use('Agg')
    import matplotlib.pyplot as plt
    import numpy as np
    folders = [args.session] + args.more
    fig, ax = plt.subplots(len(folders) * 2, 1, figsize=(16, 4 * len(folders)), sharex=True, squeeze=False)
    ax = ax[:, 0]
    for k, d in enumerate(folders):
        a = S.load(d)
        R = S.reps(a)
        if args.rep not in R:
            raise S.AnalysisError(f"{d}: no repetition {args.rep} of tracking (has {sorted(R)})")
        i = R[args.rep]
        t = np.arange(len(i)) * 1e-3
        ax[2 * k].plot(t, -S.error(a)[i], lw=.5, label=f'{d}: fn - fn_nominal')
        ax[2 * k].plot(t, a['fn_ilc'][i], lw=.8, label='ILC correction')
        ax[2 * k].set_ylabel('N')
        ax[2 * k].legend()
        ax[2 * k + 1].plot(t, a['qd'][i, 0], label='qd1')
        ax[2 * k + 1].plot(t, a['qd'][i, 1], label='qd2')
        ax[2 * k + 1].set_ylabel('rad/s')
        ax[2 * k + 1].grid()
        ax[2 * k + 1].legend()
    ax[-1].set_xlabel(f'time since the start of tracking, repetition {args.rep} [s]')
    plt.tight_layout()
    plt.savefig(args.out, dpi=args.dpi)
    print(f'wrote {args.out}')
    return 0


def parser():
    ap = argparse.ArgumentParser(prog='python -m tools.analysis', description='Analysis of a HIL session\'s telemetry, repetition by repetition (docs/analysis.md).')
    sub = ap.add_subparsers(dest='cmd', required=True)
    for name, hlp in (('reps', 'per repetition: RMS raw/LP/HP, spectrum bands, start pose'),
                      ('repeat', 'repeatable and non-repeatable parts, repetitions k -> k+1'),
                      ('lag', "the loop's delay from the ILC correction to the measured force"),
                      ('learn', 'the change of the correction against the previous error'),
                      ('plot', 'error, correction and joint speeds of one repetition, PNG')):
        p = sub.add_parser(name, help=hlp, description=hlp)
        p.add_argument('session', help='session folder written by hil/run')
        if name == 'lag':
            p.add_argument('--rep', type=int, default=2, help='repetition against the one before (default 2)')
        if name == 'learn':
            p.add_argument('--fc', type=float, default=3.0, help='low-pass of the previous error [Hz] (default 3)')
        if name == 'plot':
            p.add_argument('more', nargs='*', help='further session folders, one pair of axes each')
            p.add_argument('--out', required=True, help='PNG file to write')
            p.add_argument('--rep', type=int, default=1, help='repetition (default 1)')
            p.add_argument('--dpi', type=int, default=55)
    return ap


def main(argv):
    args = parser().parse_args(argv)
    try:
        if args.cmd == 'plot':
            return cmd_plot(args)
        a = S.load(args.session)
        R = S.reps(a)
        if not R:
            raise S.AnalysisError(f"{args.session}: no tick of tracking in the telemetry")
        return {'reps': cmd_reps, 'repeat': cmd_repeat, 'lag': cmd_lag, 'learn': cmd_learn}[args.cmd](a, R, args)
    except export.ExportError as e:
        print(f'python -m tools.analysis {args.cmd}: {e}', file=sys.stderr)
        return 2
    except S.AnalysisError as e:
        print(f'python -m tools.analysis {args.cmd}: {args.session}: {e}', file=sys.stderr)
        return 1
