"""Frequency-response identification and loop figures (numpy only).

The firmware's excitation (firmware/core/excite.h) is a periodic multisine: period P = 1024 ticks,
lines at harmonics k of 1/(P T). Over whole periods a rectangular window has no leakage, so the
Welch estimate with segments of one period (no overlap) is exact at the lines:

    S_ur(k) = mean_m U_m(k) conj(R_m(k)),   H1(k) = S_yr(k) / S_rr(k),
    coherence γ²(k) = |S_yr|² / (S_rr S_yy)

(m = segment). H1 is unbiased by output noise; γ² < 1 measures noise and nonlinear distortion
(friction, backlash) at that line. Ratios of two H1 estimates against the same exogenous r give
closed-loop-correct transfer functions between internal signals (e.g. plant = H_yr / H_ur).
"""
from __future__ import annotations

import math

import numpy as np

PERIOD = 1024  # ticks, = EXC_PERIOD of firmware/core/excite.h
MAX_LINES = 64


def lines(f0: float, f1: float, tick_s: float = 1e-3, period: int = PERIOD) -> np.ndarray:
    """The harmonic numbers excite.c puts in [f0, f1] (same integer arithmetic, in floats)."""
    k_lo = max(1, math.ceil(f0 * period * tick_s - 1e-12))
    k_hi = math.floor(f1 * period * tick_s + 1e-12)
    if k_hi < k_lo:
        raise ValueError(f"no harmonic of {1 / (period * tick_s):.4g} Hz in [{f0}, {f1}] Hz")
    count = k_hi - k_lo + 1
    stride = -(-count // MAX_LINES)
    return np.arange(k_lo, k_hi + 1, stride)


def spectra(x: np.ndarray, period: int = PERIOD) -> np.ndarray:
    """DFT of each whole period of x: array (segments, period // 2 + 1)."""
    n = len(x) // period
    if n < 1:
        raise ValueError(f"{len(x)} samples: less than one period of {period}")
    return np.fft.rfft(np.asarray(x[: n * period], dtype=float).reshape(n, period), axis=1)


class Frf:
    """H1 estimate of y/r at the lines k, with coherence."""

    def __init__(self, r: np.ndarray, y: np.ndarray, k: np.ndarray, period: int = PERIOD,
                 tick_s: float = 1e-3):
        R = spectra(r, period)[:, k]
        Y = spectra(y, period)[:, k]
        srr = np.mean(np.abs(R) ** 2, axis=0)
        syy = np.mean(np.abs(Y) ** 2, axis=0)
        syr = np.mean(Y * np.conj(R), axis=0)
        self.k = np.asarray(k)
        self.f = self.k / (period * tick_s)
        self.h = syr / srr
        with np.errstate(invalid="ignore", divide="ignore"):
            self.coh = np.where(syy > 0, np.abs(syr) ** 2 / (srr * syy), 0.0)
        self.segments = R.shape[0]


def h1(r, y, k, period=PERIOD, tick_s=1e-3) -> Frf:
    return Frf(r, y, k, period, tick_s)


def _interp_cross(f: np.ndarray, g: np.ndarray, level: float):
    """Frequencies where g (sampled at f, increasing) crosses level, by linear interpolation in
    log f; with the index of the left sample."""
    out = []
    for i in range(len(f) - 1):
        a, b = g[i] - level, g[i + 1] - level
        if a == 0:
            out.append((f[i], i, 0.0))
        elif a * b < 0:
            t = a / (a - b)
            out.append((math.exp(math.log(f[i]) + t * (math.log(f[i + 1]) - math.log(f[i]))), i, t))
    return out


def _wrap(deg):
    """degrees into (-360, 0]"""
    return deg - 360.0 * math.ceil(deg / 360.0)


def margins(f: np.ndarray, L: np.ndarray) -> dict:
    """Gain and phase margins, crossover and the sensitivity peak of a loop gain L sampled at the
    frequencies f [Hz] (increasing), for the negative-feedback loop 1 / (1 + L).

    Gain crossovers: where |L| passes 1 (linear interpolation in log f on dB); the phase margin
    is the smallest 180° − |∠L| over them, ∠L in (−180°, 180°] (the angle between L and −1 on
    the unit circle: the phase change, of either sign, that makes the loop oscillate there; for
    the usual ∠L = −180° + PM it is the textbook figure, and it stays meaningful when the open
    loop has unstable poles, as this one has with the Stribeck friction, and L passes 1 with a
    phase above 0); crossover_hz is that crossover's
    frequency (None and None: |L| does not pass 1 in the band). Phase crossovers: where L crosses
    the negative real axis (Im L changes sign with Re L < 0); the gain margin is the smallest
    −20 log10 |L| over those with |L| < 1 (None: none in the band). ms = max |1/(1+L)| over the
    lines, with its frequency; also the smallest distance of L from −1 (= 1/ms)."""
    f = np.asarray(f, dtype=float)
    L = np.asarray(L, dtype=complex)
    mag_db = 20 * np.log10(np.maximum(np.abs(L), 1e-300))
    ph = np.degrees(np.unwrap(np.angle(L)))
    out = {"crossover_hz": None, "phase_margin_deg": None, "gain_margin_db": None,
           "phase_crossover_hz": None, "crossovers_hz": []}
    best = None
    for fc, i, t in _interp_cross(f, mag_db, 0.0):
        a = float(_wrap(ph[i] + t * (ph[i + 1] - ph[i]) - 180.0) + 180.0)  # (-180, 180]
        pm = 180.0 - abs(a)
        out["crossovers_hz"].append(fc)
        if best is None or pm < best[0]:
            best = (pm, fc)
    if best is not None:
        out["phase_margin_deg"], out["crossover_hz"] = best
    gm = None
    for i in range(len(f) - 1):
        a, b = L[i].imag, L[i + 1].imag
        if a == 0 or a * b < 0:
            t = 0.0 if a == 0 else a / (a - b)
            re = L[i].real + t * (L[i + 1].real - L[i].real)
            if re >= 0 or -re >= 1:
                continue
            g = -20 * math.log10(-re)
            fp = math.exp(math.log(f[i]) + t * (math.log(f[i + 1]) - math.log(f[i])))
            if gm is None or g < gm[0]:
                gm = (g, fp)
    if gm is not None:
        out["gain_margin_db"], out["phase_crossover_hz"] = gm
    s = np.abs(1.0 / (1.0 + L))
    j = int(np.argmax(s))
    out["ms"] = float(s[j])
    out["ms_hz"] = float(f[j])
    return out
