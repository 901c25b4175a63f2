"""The oscillation metrics (hil/campaign/osc.py) on synthetic signals with known answers."""
import math

import numpy as np
import pytest

from hil.campaign import osc
from hil.runner.trace import PHASE_APPROACH, PHASE_RETRACT, PHASE_TRACK

FS = 1000.0


def _session(err, set_n=20.0, pre=300, post=200):
    """approach (pre ticks), tracking with fn = set - err, retract (post ticks)."""
    n = len(err)
    fn_ref = np.full(pre + n + post, set_n)
    fn = fn_ref.copy()
    fn[pre:pre + n] -= err
    fn[:pre] = 0.0
    fn[pre + n:] = 0.0
    phase = np.array([PHASE_APPROACH] * pre + [PHASE_TRACK] * n + [PHASE_RETRACT] * post)
    return fn, fn_ref, phase


def test_sliding_rms_of_a_burst_is_its_rms():
    t = np.arange(5000) / FS
    e = np.zeros_like(t)
    burst = (t >= 2.0) & (t < 3.5)
    e[burst] = 3.0 * np.sin(2 * math.pi * 13.0 * t[burst])  # 13 Hz, 3 N amplitude, 1.5 s
    r, i = osc.sliding_rms_max(e, 1000)
    assert r == pytest.approx(3.0 / math.sqrt(2), rel=2e-3)
    assert 2999 <= i <= 3499  # the worst window lies inside the burst


def test_first_half_second_of_contact_is_left_out():
    err = np.zeros(4000)
    err[:400] = 15.0  # the impact and the ramp: inside the first 0.5 s
    err[1000:] = 0.5 * np.sign(np.sin(2 * math.pi * 7.0 * np.arange(3000) / FS))  # 0.5 N square wave
    m = osc.oscillation_metrics(*_session(err), FS, setpoint=20.0)
    assert m["max_rms1s_n"] == pytest.approx(0.5, rel=1e-2)
    assert m["rms1s_ratio"] == pytest.approx(0.025, rel=1e-2)
    assert m["peak_fn_n"] == pytest.approx(20.5)
    assert m["peak_ratio"] == pytest.approx(20.5 / 20.0)
    # the same error 0.2 s later in the contact counts
    err2 = np.zeros(4000)
    err2[600:900] = -15.0  # force 35 N
    m2 = osc.oscillation_metrics(*_session(err2), FS, setpoint=20.0)
    assert m2["max_rms1s_n"] == pytest.approx(15.0 * math.sqrt(0.3), rel=1e-3)
    assert m2["peak_ratio"] == pytest.approx(35.0 / 20.0)


def test_each_contact_has_its_own_skip_and_short_contacts():
    fn1, ref1, ph1 = _session(np.full(2000, 0.2))
    fn2, ref2, ph2 = _session(np.concatenate([np.full(500, 9.0), np.full(300, 1.0)]))  # 0.8 s contact
    m = osc.oscillation_metrics(np.concatenate([fn1, fn2]), np.concatenate([ref1, ref2]),
                                np.concatenate([ph1, ph2]), FS)
    # second contact: its first 0.5 s (9 N) skipped, then 0.3 s of 1 N, shorter than a window
    assert m["max_rms1s_n"] == pytest.approx(1.0)
    assert m["setpoint_n"] == pytest.approx(20.0)  # from fn_ref when not given
    assert m["at_s"] == pytest.approx((2500 + 300 + 800) / FS)


def test_no_contact_gives_no_figures():
    fn, ref, ph = _session(np.zeros(300))  # 0.3 s contact only
    m = osc.oscillation_metrics(fn, ref, ph, FS, setpoint=20.0)
    assert m["max_rms1s_n"] is None and m["rms1s_ratio"] is None and m["peak_ratio"] is None
