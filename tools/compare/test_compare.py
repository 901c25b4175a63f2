"""Tests of the comparison report's parts (tools/compare/, `make test-compare`):
the scenario files are the generator's and valid; the figures of a synthetic session are the
ones the definitions give; the replay's command column follows scara-fc's session logic; and
ctl_replay reproduces a real session bit for bit and names the first tick that differs.

  SCARA_BUILD=BUILD python -m pytest tools/compare/test_compare.py
"""
from __future__ import annotations

import os
import subprocess
import sys

import numpy as np
import numpy.lib.recfunctions as rfn
import pytest

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(os.path.dirname(HERE))
sys.path.insert(0, ROOT)
sys.path.insert(0, HERE)
import compare  # noqa: E402
import scenarios as scen  # noqa: E402
from hil.runner import scenario as hil_scenario  # noqa: E402

BUILD = os.environ.get("SCARA_BUILD", "build")


def test_scenario_files_are_the_generators():
    assert scen.check() == []


def test_every_scenario_is_valid():
    files = sorted(f for f in scen.all_files() if f.endswith(".toml"))
    assert len(files) == sum(len(scen.task_rows(t)) for t in scen.TASKS)
    assert scen.DEGRADED_PATH in scen.all_files()
    r = subprocess.run([sys.executable, "-m", "hil.runner", "--check", *files], cwd=ROOT,
                       capture_output=True, text=True)
    assert r.returncode == 0, r.stdout + r.stderr


def test_every_row_mode_is_a_runner_mode():
    for row, (_, _, mode, _, _) in scen.ROWS.items():
        assert mode in hil_scenario.CONTROLLER_MODES, row


def test_position_law_depth():
    d = scen.param_defaults()
    # S8 on the 10^4 N/m wall: k_eq = k K/(k+K) with K = s8_kp
    ps, depth = scen.press("s8", 1e4, d)
    keq = 1e4 * d["s8_kp"] / (1e4 + d["s8_kp"])
    assert depth == pytest.approx(20.0 / keq, abs=1e-5)
    assert ps >= depth / 0.01  # the press lasts at least the move of p_d at 10 mm/s
    assert scen.press("s16", 1e4, d) == (scen.PRESS_S["force"], None)


# ---- a synthetic session -----------------------------------------------------------------------

FIELDS = [("rep", "i4"), ("phase", "i1"), ("fault", "i1"), ("fault_value", "i4"),
          ("fault_joint", "i1"), ("fn", "f8"), ("vt", "f8"), ("vt_ref", "f8"), ("path", "f8"),
          ("reapproaches", "i1"), ("theta", "f8"), ("x", "f8"), ("y", "f8"), ("md_pd", "f8", (2,))]


def synthetic(kind: str, fault_at: int | None = None):
    """Approach 0..999, TRACK from 1000: press 2 s at 20.5 N, slide 20 mm at 10 mm/s with a
    ±1 N square wave on the force, hold 2 s at 20.2 N, then retract. Normal +x (theta = 0),
    tangent t0 = (0, -1); the probe lags p_d by 0.1 mm along t0 at the end."""
    n = 8000
    a = np.zeros(n, dtype=FIELDS)
    a["rep"] = 1
    a["phase"][:1000] = compare.PHASE_APPROACH
    a["phase"][1000:7000] = compare.PHASE_TRACK
    a["phase"][7000:] = compare.PHASE_RETRACT
    a["fn"][1000:3000] = 20.5
    a["fn"][1000:1010] = 25.0  # impact
    sl = np.arange(3000, 5000)
    a["vt_ref"][sl] = 0.01
    a["vt"][sl] = 0.01 + 0.002
    a["fn"][sl] = 20 + np.where(sl % 2 == 0, 1.0, -1.0)
    a["path"][3000:5000] = np.linspace(0, 0.02, 2000)
    a["path"][5000:] = 0.02
    a["fn"][5000:7000] = 20.2
    a["x"][:] = 0.446
    a["y"][1000:] = -np.clip(a["path"][1000:], 0, None)
    a["y"][5000:] = -0.02 + 0.0001
    a["md_pd"][:, 0] = 0.446
    a["md_pd"][:, 1] = a["y"] - np.where(np.arange(n) >= 5000, 0.0001, 0.0)
    if fault_at is not None:
        a["fault"][fault_at:] = 1
        a["fault_value"][fault_at:] = 61 * 65536
        a["phase"][fault_at:] = compare.PHASE_FAULT
    s = object.__new__(compare.Session)
    s.folder = "synthetic"
    s.a = a
    s.fn_true = a["fn"].copy()
    s.tip = np.stack([a["x"], a["y"]], axis=1)
    s.sc = {"task": {"force_n": 20.0, "length_mm": 20.0, "repetitions": 1}}
    s.params = {"bk_press_s": 2.0}
    return s


def test_figures_of_a_synthetic_book_session():
    s = synthetic("force")
    r = compare.analyse_rep(s, 1, "force", 0.02, {1: "force"})
    assert r["outcome"] == "done"
    assert r["peak_true"] == pytest.approx(25.0)
    assert r["steady"] == pytest.approx(0.5)
    assert r["rms_slide"] == pytest.approx(1.0)  # the ±1 N square wave
    assert r["rms_vt_mm_s"] == pytest.approx(2.0)
    assert r["end"] == pytest.approx(0.2)
    assert r["et_end_mm"] == pytest.approx(0.1, abs=1e-6)  # p_d - p_e along t0 = (0, -1)
    assert r["contact_mm"] == pytest.approx(20.0, abs=0.2)


def test_a_fault_is_the_outcome():
    s = synthetic("force", fault_at=4000)
    r = compare.analyse_rep(s, 1, "force", 0.02, {1: "force"})
    assert r["outcome"].startswith("fault force (61.0 N, joint 1) in track at t = 3.00 s")
    assert "et_end_mm" not in r


def test_hybrid_steady_is_the_end_of_the_slide():
    s = synthetic("hybrid")
    r = compare.analyse_rep(s, 1, "hybrid", 0.02, {})
    assert r["steady"] == pytest.approx(0.2)  # the last 0.5 s of tracking
    assert "et_end_mm" not in r


def test_contour_lap_completed_or_why():
    s = synthetic("force")
    s.sc["task"]["velocity_mm_s"] = 10.0
    r = compare.analyse_contour(s, "s16", 0.02, {1: "force"})
    assert r["completed"] and r["why"] == ""
    assert r["peak_track_true"] == pytest.approx(25.0)
    # a fault during the slide: not completed, the fault and where along the contour
    r = compare.analyse_contour(synthetic("force", fault_at=4000), "s16", 0.02, {1: "force"})
    assert not r["completed"]
    assert r["why"].startswith("fault force (61.0 N, joint 1) at s = 10 mm of 20")
    # a stall: the tracking phase ends early with the probe at rest and p_d ahead
    s = synthetic("force")
    s.sc["task"]["velocity_mm_s"] = 10.0
    a = s.a
    a["path"][4000:] = 0.01
    a["vt"][3200:] = 0.0  # at rest for the last 1.8 s of the 2-s window
    a["phase"][4000:] = compare.PHASE_RETRACT
    a["md_pd"][2000:4000, 1] = a["y"][2000:4000] - 0.002  # 2 mm ahead along t0 = (0, -1)
    r = compare.analyse_contour(s, "s8", 0.02, {})
    assert not r["completed"]
    assert r["why"].startswith("stalled at s = 10 mm of 20: probe speed ")
    assert "p_d 2.0 mm ahead" in r["why"]
    # S14/S15 hold: never completed, and said why
    r = compare.analyse_contour(synthetic("hold"), "s14", 0.02, {})
    assert not r["completed"] and r["why"].startswith("no motion reference by the law")


def test_gain_check_failures_are_read(tmp_path):
    assert compare.gain_check_failures(str(tmp_path)) == []
    (tmp_path / "gaincheck.txt").write_text(
        "S23: x.toml\n  ok   gains     k_Pp = 40 1/s > 0\n"
        "  FAIL (5.70)    k_Pp² = 1600 > (4/3) k_Ip k_max = 20000 (holds up to k = 20000)\n")
    assert compare.gain_check_failures(str(tmp_path)) == [
        "(5.70) k_Pp² = 1600 > (4/3) k_Ip k_max = 20000 (holds up to k = 20000)"]


def test_replay_commands_follow_the_session_logic(tmp_path):
    s = synthetic("force")
    a = s.a
    # three repetitions: the first ends in a fault, the second starts later
    a["rep"][:] = 1
    a["rep"][:5] = 0
    a["phase"][:5] = 0
    a["rep"][3000:] = 2
    a["phase"][2000:2990] = compare.PHASE_FAULT
    a["phase"][2990:3000] = 0
    a["rep"][6000:] = 3
    s.sc["task"]["repetitions"] = 3
    (tmp_path / "firmware.params").write_text("mode = 4\n")
    s.folder = str(tmp_path)
    s.a = _with_io(a)
    p = tmp_path / "in.txt"
    compare.replay_inputs(s, str(p))
    cmd = np.loadtxt(p, dtype=int)[:, 6]
    assert list(np.nonzero(cmd == compare.CMD_START)[0]) == [5, 3000, 6000]
    assert list(np.nonzero(cmd == compare.CMD_RESET)[0]) == [2001]
    assert set(np.loadtxt(p, dtype=int)[:, 7]) == {4}


def _with_io(a):
    """a with the input columns replay_inputs reads (tick, fresh, encoder, force, duty)."""
    n = len(a)
    extra = np.zeros(n, dtype=[("tick", "i8"), ("fresh", "i1"), ("enc_raw", "i8", (2,)),
                               ("force_raw", "i2", (2,)), ("duty", "f8", (2,))])
    extra["tick"] = np.arange(n)
    extra["fresh"] = 7
    return rfn.merge_arrays([a, extra], flatten=True, usemask=False)


# ---- ctl_replay against a real session ---------------------------------------------------------

REPLAY = os.path.join(ROOT, BUILD, "host", "tools", "compare", "ctl_replay")


@pytest.fixture(scope="module")
def wall_session(tmp_path_factory):
    if not os.path.exists(os.path.join(ROOT, BUILD, "bin", "scara-sil")) or not os.path.exists(REPLAY):
        pytest.fail(f"needs {BUILD}/bin/scara-sil and {REPLAY} (make BUILD={BUILD} test-compare)")
    out = str(tmp_path_factory.mktemp("cmp") / "s14")
    run = compare.run_session(BUILD, os.path.join(scen.OUT, "wall", "s14.toml"), out)
    assert run["rc"] == 0, run["log"]
    return compare.Session(out)


def test_replay_is_bit_exact(wall_session, tmp_path):
    inp = tmp_path / "in.txt"
    compare.replay_inputs(wall_session, str(inp))
    r = subprocess.run([REPLAY, os.path.join(wall_session.folder, "firmware.params"), str(inp)],
                       capture_output=True, text=True)
    assert r.returncode == 0, r.stderr
    phases = [int(x) for x in r.stdout.split()]
    assert len(phases) == len(wall_session.a)
    assert phases.count(compare.PHASE_TRACK) > 2000


def test_replay_names_the_first_tick_that_differs(wall_session, tmp_path):
    inp = tmp_path / "in.txt"
    compare.replay_inputs(wall_session, str(inp))
    lines = inp.read_text().splitlines()
    k = next(i for i, l in enumerate(lines) if l.split()[8] == str(compare.PHASE_TRACK)) + 100
    f = lines[k].split()
    f[9] = str(int(f[9]) + 1)  # one duty count off
    lines[k] = " ".join(f)
    inp.write_text("\n".join(lines) + "\n")
    r = subprocess.run([REPLAY, os.path.join(wall_session.folder, "firmware.params"), str(inp)],
                       capture_output=True, text=True)
    assert r.returncode == 1
    assert f"line {k + 1} (tick {f[0]})" in r.stderr


def test_fault_values_in_their_units():
    """Each supervisor code's value in sup.h's format: the COLLISION the S24 report printed raw
    (110012 = 1.68 kN/s), the predicted force, the distance without contact, the ticks."""
    t = compare.fault_value_text
    assert t(15, 110012) == "1.68 kN/s"
    assert t(16, 62 * 65536) == "62.0 N" and t(18, 655360) == "10.0 N"
    assert t(17, int(0.0125 * 2 ** 24)) == "12.5 mm"
    assert t(12, 13) == "13 ticks" and t(5, 4) == "4 ticks"
    assert t(14, 2 ** 29) == "0.785 rad"
    assert t(13, 32767) == "raw count 32767"
