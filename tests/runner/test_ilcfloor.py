"""hil.runner.ilcfloor: the learnable floor of an ILC-off session, on synthetic sessions with known
answers (a probe on a circle; the error = a function of the position + white noise per repetition)."""
import json
import math
import os

import numpy as np
import pytest

from hil.runner import ilcfloor, lcmlog, telemetry
from hil.runner.trace import PHASE_TRACK

CX, CY, R = 0.40, 0.10, 0.049
L1 = L2 = 0.33


def _ik(x, y):
    c2 = (x * x + y * y - L1 * L1 - L2 * L2) / (2 * L1 * L2)
    q2 = np.arccos(np.clip(c2, -1, 1))
    return np.arctan2(y, x) - np.arctan2(L2 * np.sin(q2), L1 + L2 * np.cos(q2)), q2


def write_session(folder, disturbance, reps=4, noise=0.05, ilc_enable=0, seed=3, n=20000, fparams=None,
                  ramp=0):
    """n tracking ticks per repetition around the circle; fn = 20 − d(s) − noise."""
    rng = np.random.default_rng(seed)
    t = telemetry._type("telemetry_t")
    rows = []
    for k in range(1, reps + 1):
        ang = np.linspace(0, 2 * math.pi, n, endpoint=False) + 1e-4 * k  # not the same samples
        x, y = CX + R * np.cos(ang), CY + R * np.sin(ang)
        q1, q2 = _ik(x, y)
        s = R * ang  # path length [m]
        r = np.zeros(n, dtype=t.dtype)
        r["rep"], r["phase"] = k, PHASE_TRACK
        r["x"], r["y"] = x, y
        r["q"][:, 0], r["q"][:, 1] = q1, q2
        r["theta"] = ang  # the contact normal's direction; θr = θ − q1
        r["fn_ref"] = 20.0
        r["fn_ref"][:ramp] = np.linspace(5.0, 19.9, ramp)  # the force ramp: set-point below fn_set
        r["fn"] = r["fn_ref"] - disturbance(s) - noise * rng.standard_normal(n)
        rows.append(r)
    os.makedirs(folder, exist_ok=True)
    w = lcmlog.Writer(os.path.join(folder, "telemetry.lcmlog"))
    for i, p in enumerate(t.encode(np.concatenate(rows))):
        w.write(telemetry.TELEMETRY_CHANNEL, p, i * 1000)
    w.close()
    with open(os.path.join(folder, "scenario.json"), "w", encoding="utf-8") as fh:
        json.dump({"firmware_params": {"ilc_enable": ilc_enable, **(fparams or {})}}, fh)
    return folder


def test_smooth_repeatable_error_is_learnable_and_noise_is_the_floor(tmp_path):
    # 1 N at 3 cycles per lap: many grid cells per period, so the table holds it
    d = lambda s: 1.0 * np.sin(3 * s / R)  # noqa: E731
    f = ilcfloor.floor(write_session(str(tmp_path / "s"), d, noise=0.05), path_mm=[1.0])
    assert f.reps == 4
    assert f.sigma_nr == pytest.approx(0.05, rel=0.1)
    assert f.repeatable == pytest.approx(1 / math.sqrt(2), rel=0.02)
    for label, cells, unrep in f.rows:
        assert unrep < 0.01, label
    assert f.ratio(f.rows[0][2]) == pytest.approx(0.05 / f.rms1, rel=0.2)


def test_fine_structure_is_not_representable_on_the_grid_but_on_a_fine_path_table(tmp_path):
    # 0.5 N at a 0.6 mm wavelength along the path: below the grid's cell (≈ 0.86 mm of path here)
    d = lambda s: 0.5 * np.sin(2 * math.pi * s / 0.6e-3)  # noqa: E731
    f = ilcfloor.floor(write_session(str(tmp_path / "s"), d, noise=0.01), path_mm=[0.05])
    grid, path = f.rows
    assert grid[2] > 0.8 * 0.5 / math.sqrt(2), grid
    assert path[2] < 0.1 * 0.5 / math.sqrt(2), path
    assert f.ratio(grid[2]) > 0.8


def test_path_index_floor_holds_what_its_q_filter_passes_and_not_the_ramp(tmp_path):
    # the path index (ilc_index = 1): 0.25 mm cells; a smooth error (3 cycles a lap, 0.1 cycles/mm)
    # passes its Q filter, a 2 mm wavelength (0.5 cycles/mm) does not pass the 0.05 cycles/mm filter
    smooth = lambda s: 1.0 * np.sin(3 * s / R)  # noqa: E731
    fine = lambda s: 0.5 * np.sin(2 * math.pi * s / 2e-3)  # noqa: E731
    fp = {"ilc_cell": 0.00025, "ilc_qcut": 0.05, "fn_set": 20.0}
    f = ilcfloor.floor(write_session(str(tmp_path / "a"), smooth, noise=0.01, fparams=fp), path_index=True)
    assert "path index, 0.25 mm cells, Q filter M = 32" in f.rows[-1][0]
    assert f.rows[-1][2] < 0.02, f.rows
    f = ilcfloor.floor(write_session(str(tmp_path / "b"), fine, noise=0.01, fparams=fp), path_index=True)
    assert f.rows[-1][2] > 0.8 * 0.5 / math.sqrt(2), f.rows  # filtered out: not representable
    fp["ilc_qcut"] = 2.0  # M = 1: no filter, the 2 mm wave is held by 8 cells a period
    f = ilcfloor.floor(write_session(str(tmp_path / "c"), fine, noise=0.01, fparams=fp), path_index=True)
    assert f.rows[-1][2] < 0.05, f.rows
    # nothing is learnt in the force ramp: its error (here the first 5 % of the lap) stays
    f = ilcfloor.floor(write_session(str(tmp_path / "d"), smooth, noise=0.01, fparams=fp, ramp=1000),
                       path_index=True)
    ramp_part = math.sqrt(np.mean(np.sin(3 * np.linspace(0, 2 * math.pi, 20000)[:1000]) ** 2) * 1000 / 20000)
    assert f.rows[-1][2] == pytest.approx(ramp_part, rel=0.25), (f.rows, ramp_part)
    assert f.rows[0][2] < 0.1 * ramp_part  # the grid floor is not ramp-gated


def test_refuses_an_ilc_session(tmp_path):
    d = lambda s: 0 * s  # noqa: E731
    with pytest.raises(ilcfloor.FloorError, match="ilc_enable = 1, expected 0"):
        ilcfloor.floor(write_session(str(tmp_path / "s"), d, ilc_enable=1))


def test_refuses_one_repetition_and_a_missing_log(tmp_path):
    d = lambda s: 0 * s  # noqa: E731
    with pytest.raises(ilcfloor.FloorError, match="1 repetition.*expected at least 2"):
        ilcfloor.floor(write_session(str(tmp_path / "one"), d, reps=1))
    with pytest.raises(ilcfloor.FloorError, match="no telemetry log"):
        ilcfloor.floor(str(tmp_path / "none"))


def test_refuses_an_unreadable_scenario_json(tmp_path):
    d = lambda s: 0 * s  # noqa: E731
    folder = write_session(str(tmp_path / "s"), d)
    with open(os.path.join(folder, "scenario.json"), "w", encoding="utf-8") as fh:
        fh.write("{not json")
    with pytest.raises(ilcfloor.FloorError, match="scenario.json: cannot read the session's parameters"):
        ilcfloor.floor(folder)


def test_cli_names_bad_options(capsys):
    with pytest.raises(SystemExit):
        ilcfloor.main(["x", "--grid", "700by360"])
    assert "expected N1xN2" in capsys.readouterr().err
    with pytest.raises(SystemExit):
        ilcfloor.main(["x", "--path-mm", "0"])
    assert "0.01..100 mm" in capsys.readouterr().err
