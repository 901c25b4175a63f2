"""Metric functions on synthetic signals with known answers."""
import math

import numpy as np
import pytest

import synth
from hil.runner import analyze, metrics
from hil.runner.trace import Trace

FS = 1000.0


def sine(f, a=1.0, secs=40.0, phase=0.0):
    t = np.arange(int(secs * FS)) / FS
    return a * np.sin(2 * math.pi * f * t + phase)


def test_rms_of_a_sine_and_of_a_constant():
    assert metrics.rms(sine(1.0, 3.0, secs=10.0)) == pytest.approx(3.0 / math.sqrt(2), rel=1e-9)
    assert metrics.rms(np.full(10, -2.5)) == pytest.approx(2.5)
    assert math.isnan(metrics.rms(np.array([])))


def test_coefficients_match_the_papers_table_and_scipy_convention():
    # paper-notes §6.3: RMS-evaluation LP 0.25 Hz at 1 kHz
    b, a = metrics.butter2(0.25, FS, "low")
    assert b[0] == pytest.approx(6.16e-7, rel=2e-3)
    assert a[1] == pytest.approx(-1.997778559, abs=1e-9)
    assert a[2] == pytest.approx(0.997781024, abs=1e-9)
    # velocity LP 100 Hz Butterworth at 1 kHz, same table
    b, a = metrics.butter2(100.0, FS, "low")
    assert (b[0], b[1], a[1], a[2]) == pytest.approx((0.067455, 0.134911, -1.142981, 0.412802), abs=2e-6)


@pytest.mark.parametrize("kind", ["low", "high"])
def test_gain_is_minus_3db_at_the_cutoff(kind):
    b, a = metrics.butter2(0.25, FS, kind)
    assert metrics.gain_at(b, a, 0.25, FS) == pytest.approx(1 / math.sqrt(2), rel=1e-6)
    # a decade away: LP passes / HP blocks below, and the other way above (2nd order: 40 dB/dec)
    lo, hi = metrics.gain_at(b, a, 0.025, FS), metrics.gain_at(b, a, 2.5, FS)
    if kind == "low":
        assert lo == pytest.approx(1.0, abs=1e-4) and hi == pytest.approx(0.01, rel=0.01)
    else:
        assert lo == pytest.approx(0.01, rel=0.01) and hi == pytest.approx(1.0, abs=1e-4)


def test_measured_amplitude_at_the_cutoff_from_the_filtered_signal():
    # steady state after the start transient: amplitude 1/sqrt(2) through either filter
    x = sine(0.25, secs=80.0)
    for kind in ("low", "high"):
        b, a = metrics.butter2(0.25, FS, kind)
        y = metrics.filt(b, a, x)[40000:]
        assert np.max(np.abs(y)) == pytest.approx(1 / math.sqrt(2), rel=2e-3)


def test_filter_starts_at_the_steady_state_of_the_first_sample():
    x = np.full(3000, 7.0)
    bl, al = metrics.butter2(0.25, FS, "low")
    bh, ah = metrics.butter2(0.25, FS, "high")
    assert np.allclose(metrics.filt(bl, al, x), 7.0, atol=1e-9)
    assert np.allclose(metrics.filt(bh, ah, x), 0.0, atol=1e-9)


def test_lp_hp_split_of_a_constant_plus_a_fast_sine():
    # 3 N offset (slow) + 2 N at 5 Hz (fast): LP keeps the offset, HP the sine
    e = 3.0 + sine(5.0, 2.0, secs=20.0)
    raw, lp, hp = metrics.force_error_split(e)
    assert raw == pytest.approx(math.sqrt(9 + 2), rel=1e-4)
    assert lp == pytest.approx(3.0, rel=2e-3)  # 0.1 %: the LP's start transient on the sine
    assert hp == pytest.approx(math.sqrt(2), rel=1e-3)


def test_lp_and_hp_are_power_complementary():
    # |H_lp|^2 + |H_hp|^2 = 1 at every frequency (Butterworth, causal), so on broadband noise
    # the two powers add up to the raw power
    for f in (0.01, 0.1, 0.25, 0.6, 3.0, 50.0):
        bl, al = metrics.butter2(0.25, FS, "low")
        bh, ah = metrics.butter2(0.25, FS, "high")
        assert metrics.gain_at(bl, al, f, FS) ** 2 + metrics.gain_at(bh, ah, f, FS) ** 2 == pytest.approx(1, abs=1e-9)
    rng = np.random.default_rng(3)
    e = np.cumsum(rng.normal(0, 0.02, 200000)) * 0.05 + rng.normal(0, 1.0, 200000)
    raw, lp, hp = metrics.force_error_split(e)
    assert lp ** 2 + hp ** 2 == pytest.approx(raw ** 2, rel=0.03)


def test_repetition_metrics_of_known_errors():
    n = 10000
    fn = 20.0 - sine(5.0, 1.0, secs=n / FS)
    vt = np.full(n, 0.029)
    m = metrics.repetition_metrics(fn, np.full(n, 20.0), vt, np.full(n, 0.030))
    assert m["rms_fn"] == pytest.approx(1 / math.sqrt(2), rel=1e-6)
    assert m["rms_vt"] == pytest.approx(0.001, rel=1e-9)
    assert m["peak_fn"] == pytest.approx(21.0, abs=1e-3)
    assert m["mean_fn_error"] == pytest.approx(0.0, abs=1e-9)
    assert m["track_time_s"] == pytest.approx(10.0)


def test_session_metrics_only_over_each_tracking_phase():
    reps = 4
    tr = Trace(synth.session(reps=reps))
    rows = analyze.repetition_rows(tr, reps)
    assert [r["index"] for r in rows] == [1, 2, 3, 4]
    for r in rows:
        raw, lp, hp = synth.expected_rms(r["index"])
        assert r["track_time_s"] == pytest.approx(10.0)
        assert r["rms_fn"] == pytest.approx(raw, rel=0.01)
        assert r["rms_fn_lp"] == pytest.approx(lp, rel=0.03)
        assert r["rms_fn_hp"] == pytest.approx(hp, rel=0.03)
        assert r["rms_vt"] == pytest.approx(0.001, rel=0.05)
        assert r["rms_fn_sensor"] == pytest.approx(0.05, rel=0.05)
    s = analyze.summary(rows)
    assert s["rms_fn_ratio"] == pytest.approx(0.5 ** 3, rel=0.05)
    # the approach ramps (0 -> 20 N) and retracts are outside the tracking phase: with the
    # error measured over the whole repetition the RMS would be far larger
    whole = metrics.rms((tr["fn_ref"] - tr["fn"])[tr["rep"] == 4])
    assert whole > 3 * rows[3]["rms_fn"]


def test_counters_and_faults_per_repetition():
    c = synth.session(reps=3, track_s=1.0)
    n = len(c["tick"])
    c["crc_errors"] = np.cumsum(np.arange(n) % 100 == 0).astype(float)  # one every 100 ticks
    c["fault"] = np.where(c["rep"] == 2, 5, 0).astype(float)
    tr = Trace(c)
    rows = analyze.repetition_rows(tr, 3)
    per = [int(np.sum((np.arange(n) % 100 == 0) & (c["rep"] == k))) for k in (1, 2, 3)]
    assert [r["crc_errors"] for r in rows] == per
    assert sum(r["crc_errors"] for r in rows) == analyze.totals(tr)["crc_errors"]
    assert [r["faults"] for r in rows] == [[], [5], []]


def test_missing_repetition_and_gaps_are_reported():
    c = synth.session(reps=2, track_s=1.0)
    keep = ~((c["tick"] >= 100) & (c["tick"] < 110))  # 10 ticks lost
    tr = Trace({k: v[keep] for k, v in c.items()})
    assert tr.tick_gaps() == 10
    rows = analyze.repetition_rows(tr, expected=3)
    assert [r["complete"] for r in rows] == [True, True, False]
    chk = {c["name"]: c for c in analyze.checks(rows, {"max_frames_lost": 0}, None, analyze.totals(tr), 3)}
    assert not chk["repetitions"]["passed"] and not chk["telemetry_gaps"]["passed"]
    assert chk["max_frames_lost"]["passed"]
