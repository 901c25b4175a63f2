"""Campaign files: a bad file is refused before anything runs (exit 2, naming the file, the key,
the value and what was expected); the expansion into rows is deterministic."""
import os
import subprocess
import sys

import pytest

from conftest import ROOT
from hil.campaign import plant, spec

BUILD = os.environ.get("BUILD", "build")
BASE = os.path.join(ROOT, "hil", "scenarios", "test", "short-loopback.toml")


def check(tmp_path, body: str):
    f = tmp_path / "c.toml"
    f.write_text(f'name = "t"\nscenario = "{BASE}"\n' + body)
    r = subprocess.run([sys.executable, "-m", "hil.campaign", "check", str(f), "--no-build", "--build", BUILD],
                       capture_output=True, text=True, cwd=ROOT, env=dict(os.environ, PYTHONPATH=ROOT))
    return r, str(f)


@pytest.mark.parametrize("body, words", [
    ('[grid]\n"task.forse_n" = [10.0]\n', ["task.forse_n", "unknown key"]),
    ('[grid]\n"task.force_n" = ["x"]\n', ["task.force_n", "'x'", "expected a number"]),
    ('[grid]\n"task.force_n" = [75.0]\n', ["task.force_n", "75", "<= 60"]),
    ('[grid]\n"task.force_n" = 20.0\n', ["task.force_n", "non-empty list"]),
    ('[grid]\n"plant.j1.backlash" = [0.5]\n', ["plant.j1.backlash", "0.5", "0 <= value <= 0.02"]),
    ('[grid]\n"plant.j1.backlsh" = [0.001]\n', ["plant.j1.backlsh", "unknown plant parameter", "j1.backlash"]),
    ('[grid]\n"plant_scale.j2.hd_stiffness" = [-1]\n', ["plant_scale.j2.hd_stiffness", "-1", "positive"]),
    ('[sample]\nn = 3\n"plant.ft.noise_std" = {dist = "normal", low = 0.0, high = 0.1}\n',
     ["plant.ft.noise_std", "normal", "uniform"]),
    ('[sample]\nn = 3\n"plant.ft.noise_std" = {dist = "loguniform", low = 0.0, high = 0.1}\n',
     ["plant.ft.noise_std", "loguniform", "0 < low"]),
    ('[sample]\nn = 3\n"plant.ft.noise_std" = {dist = "uniform", low = 0.2, high = 0.1}\n',
     ["plant.ft.noise_std", "low < high"]),
    ('[sample]\n"task.force_n" = {dist = "uniform", low = 10.0, high = 20.0}\n', ["sample.n"]),
    ('[grid]\nseed = [1, 2]\n', ["seed", "derived"]),
    ('[grid]\n"controller.params.no_such_gain" = [1.0]\n', ["controller.params.no_such_gain", "params.csv"]),
    ('colour = "red"\n', ["colour", "unknown key"]),
    # accepted key by key, refused by the plant's own loader (static friction < Coulomb)
    ('[grid]\n"plant_scale.j1.static_friction" = [0.5]\n', ["row r0000", "j1.static_friction", "j1.coulomb"]),
    # inside params.csv's range, refused by the firmware's own cross-checks (issue 18)
    ('[grid]\n"controller.params.vel_lp_fc" = [100.0, 400.0]\n',
     ["row r0001", "vel_lp_fc", "400", "at most 0.3 x the sample rate"]),
    # accepted key by key, refused by the runner's scenario loader (a user outline needs a pose)
    ('[grid]\n"workpiece.outline" = [{kind = "circle", radius_mm = 40.0}]\n', ["row r0000", "workpiece.x_mm"]),
])
def test_bad_campaign_is_refused_naming_the_key(tmp_path, body, words):
    r, f = check(tmp_path, body)
    assert r.returncode == 2, r.stdout + r.stderr
    assert f in r.stderr
    for w in words:
        assert w in r.stderr, (w, r.stderr)


def test_good_campaign_is_accepted(tmp_path):
    r, f = check(tmp_path, '[grid]\n"workpiece.name" = ["A", "F"]\n[sample]\nn = 2\n'
                           '"plant_scale.j2.backlash" = {dist = "uniform", low = 0.5, high = 2.0}\n')
    assert r.returncode == 0, r.stderr
    assert "4 rows" in r.stdout


def _rows(text):
    table = plant.load_table(BUILD)
    c = spec.parse(text, os.path.join(ROOT, "c.toml"), table)
    return spec.expand(c, table)


def test_rows_are_deterministic_and_seeded_by_index():
    text = (f'name = "t"\nseed = 5\nscenario = "{BASE}"\n[grid]\n"task.force_n" = [10.0, 20.0]\n'
            '[sample]\nn = 3\nrequire = ["plant.j1.static_friction >= plant.j1.coulomb"]\n'
            '"plant_scale.j1.static_friction" = {dist = "uniform", low = 0.5, high = 2.0}\n'
            '"plant_scale.j1.coulomb" = {dist = "uniform", low = 0.5, high = 2.0}\n'
            '"workpiece.name" = {dist = "choice", values = ["A", "B", "C"]}\n')
    a, b = _rows(text), _rows(text)
    assert [r.row_id for r in a] == [f"r{i:04d}" for i in range(6)]
    assert [(r.seed, r.values, r.plant_cfg) for r in a] == [(r.seed, r.values, r.plant_cfg) for r in b]
    assert len({r.seed for r in a}) == 6
    # the draws are shared by the grid points (common random numbers); the seeds are not
    assert [r.values["plant_scale.j1.coulomb"] for r in a[:3]] == [r.values["plant_scale.j1.coulomb"] for r in a[3:]]
    for r in a:
        assert r.plant_cfg["j1.static_friction"] >= r.plant_cfg["j1.coulomb"]
        assert r.plant_cfg["j1.coulomb"] == pytest.approx(3.0 * r.values["plant_scale.j1.coulomb"])
        assert 0.5 <= r.values["plant_scale.j1.static_friction"] <= 2.0
    # another campaign seed, other draws
    c = _rows(text.replace("seed = 5", "seed = 6"))
    assert [r.values for r in c] != [r.values for r in a]
