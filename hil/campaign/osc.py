"""Oscillation metrics of a session (issue 14): is the force loop free of self-excited oscillation?

Per contiguous stretch of the tracking phase (each repetition's contact), the first `skip_s`
(0.5 s: the force ramp and the settling after the impact) are left out; over the rest:
  max_rms1s_n    the maximum over every window position of the RMS of the normal-force error
                 e = fn_ref - fn in a sliding window of `window_s` (1 s), [N].  A stretch shorter
                 than one window counts with the RMS of what it has.
  at_s           simulated time [s from the session start] at the end of the worst window
  peak_fn_n      max |fn| over the same samples [N]
  rms1s_ratio    max_rms1s_n / set-point, peak_ratio = peak_fn_n / set-point
                 (issue 14's limits: rms1s_ratio <= 0.05, peak_ratio <= 1.5)
The set-point is the nominal one (fn_ref, without the ILC correction; its median over the
evaluated samples when not given), as in the session report.
"""
from __future__ import annotations

import math

import numpy as np

from hil.runner.metrics import contiguous_runs
from hil.runner.trace import PHASE_TRACK

SKIP_S = 0.5
WINDOW_S = 1.0


def sliding_rms_max(e: np.ndarray, n: int) -> tuple[float, int]:
    """(max RMS of e over windows of n samples, index of the worst window's last sample);
    a signal shorter than n gives its own RMS (and its last index)."""
    e = np.asarray(e, dtype=np.float64)
    if e.size == 0:
        return float("nan"), -1
    if e.size <= n:
        return float(math.sqrt(float(np.mean(e * e)))), e.size - 1
    c = np.concatenate(([0.0], np.cumsum(e * e)))
    ms = (c[n:] - c[:-n]) / n
    i = int(np.argmax(ms))
    return float(math.sqrt(max(float(ms[i]), 0.0))), i + n - 1


def oscillation_metrics(fn, fn_ref, phase, tick_hz: float = 1000.0, setpoint: float | None = None,
                        skip_s: float = SKIP_S, window_s: float = WINDOW_S) -> dict:
    fn = np.asarray(fn, dtype=np.float64)
    fn_ref = np.asarray(fn_ref, dtype=np.float64)
    track = np.asarray(phase) == PHASE_TRACK
    skip = int(round(skip_s * tick_hz))
    n = int(round(window_s * tick_hz))
    best, at, peak, used = float("nan"), None, float("nan"), []
    for a, b in contiguous_runs(track):
        a2 = a + skip
        if a2 >= b:
            continue
        e = fn_ref[a2:b] - fn[a2:b]
        r, i = sliding_rms_max(e, n)
        if not (r <= best):  # also the first (best = NaN)
            best, at = r, (a2 + i + 1) / tick_hz
        p = float(np.max(np.abs(fn[a2:b])))
        peak = p if not (p <= peak) else peak
        used.append(np.arange(a2, b))
    if setpoint is None and used:
        setpoint = float(np.median(fn_ref[np.concatenate(used)]))
    ok = setpoint is not None and setpoint > 0 and math.isfinite(best)
    return {"max_rms1s_n": None if not math.isfinite(best) else best,
            "at_s": at,
            "peak_fn_n": None if not math.isfinite(peak) else peak,
            "setpoint_n": setpoint,
            "rms1s_ratio": best / setpoint if ok else None,
            "peak_ratio": peak / setpoint if ok and math.isfinite(peak) else None}


def of_trace(tr, setpoint: float | None = None) -> dict:
    return oscillation_metrics(tr["fn"], tr["fn_ref"], tr["phase"], tr.tick_hz, setpoint)
