"""python -m hil.loopan SESSION_DIR... — see hil/loopan/session.py."""
from __future__ import annotations

import argparse
import sys

from hil.runner import lcmlog

from . import session


def fmt(v, spec=".1f"):
    return "-" if v is None else format(v, spec)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog="python -m hil.loopan",
                                 description="Force-loop frequency response of excited HIL sessions "
                                             "(exc_mode 1 or 2): loop.json and bode.png in each folder.")
    ap.add_argument("folders", nargs="+", metavar="SESSION_DIR")
    ap.add_argument("--no-plots", action="store_true")
    a = ap.parse_args(argv)
    rc = 0
    print(f"{'session':40s} {'q2':>5s} {'θr':>5s} {'mat':9s} | {'PM°':>5s} {'GM dB':>6s} {'Ms':>5s} {'fc Hz':>6s} "
          f"| model {'PM°':>5s} {'GM dB':>6s} {'Ms':>5s} {'fc Hz':>6s} | coh")
    for d in a.folders:
        try:
            r = session.analyse(d, plots=not a.no_plots)
        except (session.SessionError, lcmlog.LogError, OSError, ValueError) as e:
            print(f"hil.loopan: {d}: {e}", file=sys.stderr)
            rc = 1
            continue
        c, m, mm = r["config"], r["measured"], r["model"]
        print(f"{d[-40:]:40s} {c['q2_deg']:5.0f} {c['theta_r_deg']:5.0f} {c['material']:9s} | "
              f"{fmt(m['phase_margin_deg'], '5.0f')} {fmt(m['gain_margin_db'], '6.1f')} {m['ms']:5.2f} "
              f"{fmt(m['crossover_hz'], '6.1f')} |       {fmt(mm['phase_margin_deg'], '5.0f')} "
              f"{fmt(mm['gain_margin_db'], '6.1f')} {mm['ms']:5.2f} {fmt(mm['crossover_hz'], '6.1f')} | "
              f"{m['coherence_median']:.2f}")
    return rc


if __name__ == "__main__":
    sys.exit(main())
