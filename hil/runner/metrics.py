"""Session metrics, computed off line in double precision (paper-notes §6.3).

Per repetition, over its tracking phase only:
  rms_fn     RMS of the normal-force error e = f_ref - f_n  (f_ref = the *nominal* set-point) [N]
  rms_fn_lp  RMS of e after a 2nd-order Butterworth low-pass at 0.25 Hz  [N]
  rms_fn_hp  RMS of e after a 2nd-order Butterworth high-pass at 0.25 Hz [N]
  rms_vt     RMS of the tangential-velocity error v_ref - v_t [m/s]
  peak_fn    max |f_n| [N]

The evaluation filters are *causal* (single pass, like the paper's on-line view of the error),
not zero-phase: a causal Butterworth low-pass and high-pass of the same cut-off are power
complementary, |H_lp|^2 + |H_hp|^2 = 1 at every frequency (the bilinear transform keeps this),
so rms_lp^2 + rms_hp^2 ~= rms^2 and the split is a true split of the error power.  A zero-phase
(filtfilt) pair would apply |H|^2 and lose that property.  The filter state starts at the
steady state of the first sample (LP output = e[0], HP output = 0) so that a constant error does
not ring through the first seconds of a short tracking window.
"""
from __future__ import annotations

import math

import numpy as np

EVAL_CUTOFF_HZ = 0.25
TICK_HZ = 1000.0


def butter2(fc_hz: float, fs_hz: float, kind: str) -> tuple[np.ndarray, np.ndarray]:
    """2nd-order Butterworth (zeta = 1/sqrt(2)) by the bilinear transform with pre-warping.

    Returns (b, a) with a[0] = 1, MATLAB/scipy sign convention (y = b.x - a[1:].y).
    """
    if not 0.0 < fc_hz < fs_hz / 2.0:
        raise ValueError(f"cut-off {fc_hz} Hz must be in (0, {fs_hz / 2} Hz)")
    k = math.tan(math.pi * fc_hz / fs_hz)  # pre-warped analog cut-off, normalised
    q = math.sqrt(2.0)
    norm = 1.0 + q * k + k * k
    a = np.array([1.0, 2.0 * (k * k - 1.0) / norm, (1.0 - q * k + k * k) / norm])
    if kind == "low":
        b = np.array([k * k, 2.0 * k * k, k * k]) / norm
    elif kind == "high":
        b = np.array([1.0, -2.0, 1.0]) / norm
    else:
        raise ValueError(f"filter kind {kind!r}: expected 'low' or 'high'")
    return b, a


def filt(b: np.ndarray, a: np.ndarray, x: np.ndarray) -> np.ndarray:
    """Causal biquad (direct form II transposed, double), state at the steady state of x[0].

    For a constant input c the steady state of DF2T is s1 = c(b1 + b2 - (a1 + a2)H),
    s2 = c(b2 - a2 H) with H = sum(b)/sum(a) the DC gain: the low-pass then starts at y = c and
    the high-pass (H = 0) at y = 0 (see module doc).
    """
    x = np.asarray(x, dtype=np.float64)
    y = np.empty_like(x)
    if x.size == 0:
        return y
    b0, b1, b2 = (float(v) for v in b)
    _, a1, a2 = (float(v) for v in a)
    h = (b0 + b1 + b2) / (1.0 + a1 + a2)
    c = float(x[0])
    s1 = c * (b1 + b2 - (a1 + a2) * h)
    s2 = c * (b2 - a2 * h)
    xl = x.tolist()
    out = [0.0] * len(xl)
    for i, xi in enumerate(xl):
        yi = b0 * xi + s1
        s1 = b1 * xi - a1 * yi + s2
        s2 = b2 * xi - a2 * yi
        out[i] = yi
    y[:] = out
    return y


def gain_at(b: np.ndarray, a: np.ndarray, f_hz: float, fs_hz: float) -> float:
    """|H(e^jw)| of a biquad at f_hz."""
    z = np.exp(-1j * 2.0 * math.pi * f_hz / fs_hz)
    return float(abs((b[0] + b[1] * z + b[2] * z * z) / (a[0] + a[1] * z + a[2] * z * z)))


def rms(x: np.ndarray) -> float:
    x = np.asarray(x, dtype=np.float64)
    if x.size == 0:
        return float("nan")
    return float(math.sqrt(float(np.mean(x * x))))


def force_error_split(e: np.ndarray, fs_hz: float = TICK_HZ,
                      fc_hz: float = EVAL_CUTOFF_HZ) -> tuple[float, float, float]:
    """(raw, low-pass, high-pass) RMS of an error signal sampled at fs_hz."""
    bl, al = butter2(fc_hz, fs_hz, "low")
    bh, ah = butter2(fc_hz, fs_hz, "high")
    return rms(e), rms(filt(bl, al, e)), rms(filt(bh, ah, e))


def contiguous_runs(mask: np.ndarray) -> list[tuple[int, int]]:
    """[start, stop) index ranges where mask is true."""
    m = np.asarray(mask, dtype=np.int8)
    d = np.diff(np.concatenate(([0], m, [0])))
    starts = np.flatnonzero(d == 1)
    stops = np.flatnonzero(d == -1)
    return list(zip(starts.tolist(), stops.tolist()))


def repetition_metrics(fn: np.ndarray, fn_ref: np.ndarray, vt: np.ndarray, vt_ref: np.ndarray,
                       fs_hz: float = TICK_HZ) -> dict:
    """Metrics of one repetition's tracking phase (arrays already restricted to it)."""
    fn = np.asarray(fn, dtype=np.float64)
    e = np.asarray(fn_ref, dtype=np.float64) - fn
    raw, lp, hp = force_error_split(e, fs_hz)
    ev = np.asarray(vt_ref, dtype=np.float64) - np.asarray(vt, dtype=np.float64)
    return {
        "rms_fn": raw,
        "rms_fn_lp": lp,
        "rms_fn_hp": hp,
        "rms_vt": rms(ev),
        "peak_fn": float(np.max(np.abs(fn))) if fn.size else float("nan"),
        "mean_fn_error": float(np.mean(e)) if e.size else float("nan"),
        "track_time_s": fn.size / fs_hz,
    }
