"""Synthetic sessions with known answers, for the runner's tests (and the fake processes).

A probe goes around a circle of radius 45 mm centred at (0.40, 0.10) m (like the paper's disk C)
at v_ref; each repetition is 0.3 s of approach, track_s of tracking, 0.2 s of retract.  The
normal-force error during tracking is a repeatable disturbance d(s) = a_lp sin(2π 0.1 s') +
a_hp sin(2π 5 s') (s' the time since the start of tracking) scaled by decay^(k-1), plus white
noise of std noise_n: so the raw / LP / HP RMS of every repetition are known in closed form.
"""
import math

import numpy as np

L1 = L2 = 0.33
F_LP, F_HP = 0.1, 5.0  # [Hz] the disturbance's slow and fast parts
CX, CY, R = 0.40, 0.10, 0.045 + 0.004


def ik(x, y):
    c2 = (x * x + y * y - L1 * L1 - L2 * L2) / (2 * L1 * L2)
    q2 = np.arccos(np.clip(c2, -1, 1))
    q1 = np.arctan2(y, x) - np.arctan2(L2 * np.sin(q2), L1 + L2 * np.cos(q2))
    return q1, q2


def session(reps=3, track_s=10.0, seed=1, decay=0.5, a_lp=2.0, a_hp=0.5, noise_n=0.05,
            fn_ref=20.0, vt_ref=0.03, vt_noise=0.001, tick_hz=1000.0, start_tick=0):
    rng = np.random.default_rng(seed)
    cols = {k: [] for k in ("tick", "rep", "phase", "fn", "fn_ref", "fn_cmd", "vt", "vt_ref", "x", "y",
                            "q1", "q2", "theta", "fault", "frames_lost", "crc_errors", "stale_frames", "alive_errors",
                            "deadline_misses", "fn_true", "x_true", "y_true")}
    tick = start_tick
    ang = 0.0
    for k in range(1, reps + 1):
        scale = decay ** (k - 1)
        for phase, dur in ((1, 0.3), (2, track_s), (3, 0.2)):
            n = int(round(dur * tick_hz))
            t = np.arange(n) / tick_hz
            if phase == 2:
                d = scale * (a_lp * np.sin(2 * math.pi * F_LP * t) + a_hp * np.sin(2 * math.pi * F_HP * t))
                ftrue = fn_ref - d
                fn = ftrue + rng.normal(0.0, noise_n, n)
                vt = vt_ref + rng.normal(0.0, vt_noise, n)
                a = ang + vt_ref * t / R
                ang = float(a[-1])
                fcmd = fn_ref + (1 - scale) * a_lp * np.sin(2 * math.pi * F_LP * t)
                vr = np.full(n, vt_ref)
            else:
                ramp = np.linspace(0, fn_ref, n) if phase == 1 else np.linspace(fn_ref, 0, n)
                ftrue = ramp
                fn = ramp + rng.normal(0.0, noise_n, n)
                vt = np.zeros(n)
                vr = np.zeros(n)
                a = np.full(n, ang)
                fcmd = np.full(n, fn_ref)
            x = CX + R * np.cos(a)
            y = CY + R * np.sin(a)
            q1, q2 = ik(x, y)
            for c, v in (("tick", tick + np.arange(n)), ("rep", np.full(n, k)), ("phase", np.full(n, phase)),
                         ("fn", fn), ("fn_ref", np.full(n, fn_ref)), ("fn_cmd", fcmd), ("vt", vt),
                         ("vt_ref", vr), ("x", x), ("y", y), ("q1", q1), ("q2", q2), ("theta", a),
                         ("fault", np.zeros(n)), ("frames_lost", np.zeros(n)), ("crc_errors", np.zeros(n)),
                         ("stale_frames", np.zeros(n)), ("alive_errors", np.zeros(n)), ("deadline_misses", np.zeros(n)),
                         ("fn_true", ftrue), ("x_true", x), ("y_true", y)):
                cols[c].append(np.asarray(v, dtype=float))
            tick += n
    return {c: np.concatenate(v) for c, v in cols.items()}


def bw_gain(f, fc=0.25, kind="low"):
    """|H| of the analog 2nd-order Butterworth (the bilinear warp is < 1e-6 here)."""
    r = (f / fc) ** 4
    return 1 / math.sqrt(1 + r) if kind == "low" else math.sqrt(r / (1 + r))


def expected_rms(k, decay=0.5, a_lp=2.0, a_hp=0.5, noise_n=0.05):
    """(raw, lp, hp) RMS of repetition k's tracking error (whole periods of both sines; the
    filter's start transient and the filtered noise are left out: a few % at most)."""
    s = decay ** (k - 1)
    raw = math.sqrt((s * a_lp) ** 2 / 2 + (s * a_hp) ** 2 / 2 + noise_n ** 2)
    lp = s * math.sqrt((a_lp * bw_gain(F_LP)) ** 2 + (a_hp * bw_gain(F_HP)) ** 2) / math.sqrt(2)
    hp = math.sqrt(s ** 2 * ((a_lp * bw_gain(F_LP, kind="high")) ** 2 + (a_hp * bw_gain(F_HP, kind="high")) ** 2) / 2
                   + noise_n ** 2)
    return raw, lp, hp
