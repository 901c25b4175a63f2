"""Delay of the closed force loop from set-point to measured force, from an ILC session.

usage: ilc2_lag.py SESSION [REP]

Repetition REP (default 2) applies the correction u(t) learned in the repetitions before; the
repetition before it is paired by position (nearest point of its path). The change of the
measured normal force at the same place, dfn(t) = fn_REP(t) - fn_prev(p(t)), is the loop's answer
to du(t) = u_REP(t) - u_prev(p(t)). Prints the lag tau [ticks] that maximises corr(dfn(t),
du(t - tau)) and the least-squares gain at that lag: the phase lead the ILC needs (docs/ilc.md
section 6) is this delay.
"""
import os
import sys

import numpy as np

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import ana  # noqa: E402


def main(argv):
    if len(argv) < 2 or argv[1] in ('-h', '--help'):
        print(__doc__)
        return 0 if len(argv) > 1 else 2
    d = argv[1]
    rep = int(argv[2]) if len(argv) > 2 else 2
    a = ana.load(d)
    R = ana.reps(a)
    if rep not in R or rep - 1 not in R:
        print(f'{d}: repetitions {rep - 1} and {rep} needed, have {sorted(R)}', file=sys.stderr)
        return 1
    i0, i1 = R[rep - 1], R[rep]
    _, nn = ana.nearest(a['x'][i0], a['y'][i0], a['x'][i1], a['y'][i1])
    du = a['fn_ilc'][i1] - a['fn_ilc'][i0][nn]
    dfn = a['fn'][i1] - a['fn'][i0][nn]
    best = None
    rows = []
    for tau in range(0, 151, 5):
        x = du[:len(du) - tau] if tau else du
        y = dfn[tau:]
        ok = np.isfinite(x) & np.isfinite(y)
        c = float(np.corrcoef(x[ok], y[ok])[0, 1])
        g = float(np.dot(x[ok], y[ok]) / np.dot(x[ok], x[ok]))
        rows.append((tau, c, g))
        if best is None or c > best[1]:
            best = (tau, c, g)
    print(f'{d}: repetitions {rep - 1} -> {rep}, rms du {np.sqrt(np.mean(du ** 2)):.3f} N')
    print('  lag [ticks]  corr(dfn, du delayed)  gain')
    for tau, c, g in rows:
        print(f'  {tau:5d}        {c:6.3f}               {g:6.3f}{"  <- max" if tau == best[0] else ""}')
    print(f'delay {best[0]} ticks (corr {best[1]:.3f}, gain {best[2]:.3f})')
    return 0


if __name__ == '__main__':
    sys.exit(main(sys.argv))
