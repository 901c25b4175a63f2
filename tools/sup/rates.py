"""Force rates of HIL sessions, for the supervisor's collision and prediction thresholds
(docs/safety.md).  For each session folder: the firmware's rate filter (sup.c
sup_check_force_rate: first order, time constant 2^shift ticks, on the per-tick change of |F|)
replayed on the telemetry's |F| in the watched phases (tracking, retract, return) after the
settle window, and what it gives: the largest filtered rate, the largest |F| + rate·horizon, the
peak |F| and the peak true normal force.

    .venv/bin/python -m tools.sup.rates DIR... [--shift 3] [--settle 300] [--horizon 20]
"""
import argparse
import os
import sys

import numpy as np

from hil.runner import lcmlog, telemetry

TRACK, RETRACT, RETURN = 2, 3, 5


def rates(fmag, phase, shift, settle, horizon):
    """Largest filtered rate [N/s] and largest prediction [N] of the firmware's filter."""
    k = float(1 << shift)
    acc = 0.0
    watched = 0
    prev = None
    rmax = 0.0
    pmax = 0.0
    for f, ph in zip(fmag, phase):
        d = 0.0 if prev is None else f - prev
        prev = f
        if ph not in (TRACK, RETRACT, RETURN):
            acc = 0.0
            watched = 0
            continue
        acc += d - acc / k
        r = acc / k
        watched += 1
        if watched > settle:
            rmax = max(rmax, r)
            if r > 0:
                pmax = max(pmax, f + r * horizon)
    return rmax * 1000.0, pmax


def session(path, shift, settle, horizon):
    ev = [e for e in lcmlog.read(os.path.join(path, "telemetry.lcmlog"))
          if e.channel == telemetry.TELEMETRY_CHANNEL]
    a = telemetry._type("telemetry_t").decode([e.data for e in ev], telemetry.TELEMETRY_CHANNEL)
    rmax, pmax = rates(a["fmag"], a["phase"], shift, settle, horizon)
    tr = telemetry.read_trace([os.path.join(path, "truth.lcmlog"), os.path.join(path, "telemetry.lcmlog")])
    ft = tr["fn_true"]
    return {"rate_max_n_s": rmax, "pred_max_n": pmax, "fmag_max_n": float(np.max(a["fmag"])),
            "fn_true_max_n": float(np.nanmax(ft)) if np.isfinite(ft).any() else float("nan"),
            "faults": sorted({int(x) for x in a["fault"] if x})}


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("dirs", nargs="+")
    ap.add_argument("--shift", type=int, default=3)
    ap.add_argument("--settle", type=int, default=300)
    ap.add_argument("--horizon", type=int, default=20)
    a = ap.parse_args(argv)
    print("| session | max filtered d|F|/dt [N/s] | max |F| + rate·horizon [N] | peak |F| [N] | peak true fn [N] | faults |")
    print("|---|---|---|---|---|---|")
    for d in a.dirs:
        r = session(d, a.shift, a.settle, a.horizon)
        print(f"| {os.path.basename(d.rstrip('/'))} | {r['rate_max_n_s']:.0f} | {r['pred_max_n']:.1f} | "
              f"{r['fmag_max_n']:.1f} | {r['fn_true_max_n']:.1f} | {r['faults'] or '-'} |")
    return 0


if __name__ == "__main__":
    sys.exit(main())
