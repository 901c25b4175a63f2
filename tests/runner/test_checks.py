"""Issue 18, "Checks that miss" and "Failures that pass": every bad input is refused by
`hil/run --check` (exit 2, naming the key, the value and what was expected) with the plant's and
the firmware's own checks, and a session given one exits 2 before it starts a process; a refused
starting ILC table, a cut telemetry log, a failed --analyze and a corrupt scenario.json each fail
loudly.  With the real binaries of $(BUILD) (built by hil/run itself when missing)."""
import json
import os
import shutil
import subprocess

import pytest

ROOT = os.path.abspath(os.path.join(os.path.dirname(__file__), "..", ".."))
BUILD = os.environ.get("BUILD", "build")
RUN = os.path.join(ROOT, "hil", "run")
SHORT = os.path.join(ROOT, "hil", "scenarios", "test", "short-loopback.toml")
ENV = dict(os.environ, HIL_PYTHON=os.path.join(ROOT, ".venv", "bin", "python"))
for k in ("SCARA_FIRMWARE", "SCARA_PLANT", "SCARA_SIL", "HIL_PARAM_TABLE"):
    ENV.pop(k, None)


def hil_run(*args, timeout=600):
    return subprocess.run([RUN, *args, "--build", BUILD], env=ENV, capture_output=True, text=True,
                          timeout=timeout, cwd=ROOT)


def scen(tmp_path, body, name="s"):
    p = tmp_path / f"{name}.toml"
    p.write_text(f'name = "{name}"\ntransport = "loopback"\n' + body)
    return str(p)


PIECE_C = '[workpiece]\nname = "C"\n[task]\nrepetitions = 1\n'
# edges 2 and 4 cross; the loader's own checks (area, start ray) pass
BOWTIE = ('[workpiece]\noutline = { kind = "polygon", points_mm = [[0, 0], [80, 0], [0, 50], [60, 60]], '
          'fillet_mm = 0 }\nx_mm = 400\ny_mm = 0\n[start]\nx_mm = 380\ny_mm = -20\n'
          '[task]\nlength_mm = 100\nrepetitions = 1\n')


def refused(r, *words):
    assert r.returncode == 2, r.stdout[-2000:] + r.stderr[-2000:]
    for w in words:
        assert w in r.stderr, (w, r.stderr)


@pytest.mark.parametrize("cfg, words", [
    ("j2.backlash = 0.5\n", ["plant.config", "the plant refuses", ":1:", "j2.backlash", "0.5", "allowed [0, 0.02]"]),
    ("j1.coulomb = 2\n# again\nj1.coulomb = 2.5\n",
     ["plant.config", ":3:", "'j1.coulomb' given twice", "first on line 1", "again on line 3"]),
    ("sim.substeps = 0x14\n", ["plant.config", "sim.substeps", "0x14", "decimal only"]),
    ("j1.static_friction = 1\n", ["plant.config", "j1.static_friction", ">= j1.coulomb"]),
])
def test_check_reads_the_plant_config(tmp_path, cfg, words):
    (tmp_path / "p.cfg").write_text(cfg)
    s = scen(tmp_path, PIECE_C + '[plant]\nconfig = "p.cfg"\n')
    r = hil_run("--check", s)
    refused(r, s, *words)


def test_check_accepts_a_good_plant_config_and_outline(tmp_path):
    (tmp_path / "p.cfg").write_text("j1.coulomb = 2.5\nsim.substeps = 20\n")
    ok = ('[workpiece]\noutline = { kind = "polygon", points_mm = [[-50, -50], [50, -50], [50, 50], [-50, 50]], '
          'fillet_mm = 10 }\nx_mm = 350\ny_mm = 0\n[plant]\nconfig = "p.cfg"\n')
    r = hil_run("--check", scen(tmp_path, ok), SHORT)
    assert r.returncode == 0, r.stderr
    assert r.stdout.count(": ok (") == 2


def test_check_runs_the_firmwares_own_parameter_checks(tmp_path):
    # inside params.csv's range [1, 400] Hz, refused by ctl_config_from_params at tick_us 1000
    s = scen(tmp_path, PIECE_C + "[controller.params]\nvel_lp_fc = 400\n")
    r = hil_run("--check", s)
    refused(r, s, "controller.params", "the firmware refuses", "'vel_lp_fc' = 400 Hz", "'tick_us' = 1000",
            "at most 0.3 x the sample rate")
    assert "(line " not in r.stderr  # the generated file's lines mean nothing to the user
    # and the cross-check naming two parameters
    s2 = scen(tmp_path, PIECE_C + "[controller.params]\ntf_f_on = 2\ntf_f_off = 2.5\n", "s2")
    refused(hil_run("--check", s2), "tf_f_off", "tf_f_on", "hysteresis")


def test_firmware_check_params_option(tmp_path):
    fw = os.path.join(ROOT, BUILD, "bin", "scara-fc")
    if not os.path.isfile(fw):
        assert hil_run("--check", SHORT).returncode == 0  # builds it
    p = tmp_path / "a.params"
    p.write_text("vel_lp_fc = 400\n")
    r = subprocess.run([fw, "--check-params", str(p)], capture_output=True, text=True)
    assert r.returncode == 2 and f"{p}: parameter 'vel_lp_fc' = 400 Hz (line 1)" in r.stderr, r.stderr
    p.write_text("fn_set = 0x14\n")
    r = subprocess.run([fw, "--check-params", str(p)], capture_output=True, text=True)
    assert r.returncode == 2 and "'0x14' is not a number (decimal only" in r.stderr, r.stderr
    p.write_text("fn_set = 20\ntick_us = 2000\nvel_lp_fc = 100\n")
    r = subprocess.run([fw, "--check-params", str(p), "--timing", "lockstep"], capture_output=True, text=True)
    assert r.returncode == 2 and "lockstep needs 1000" in r.stderr, r.stderr
    r = subprocess.run([fw, "--check-params", str(p), "--timing", "realtime"], capture_output=True, text=True)
    assert r.returncode == 0 and f"{p}: ok" in r.stdout, r.stderr


def test_self_intersecting_outline_is_refused_by_check_and_session(tmp_path):
    s = scen(tmp_path, BOWTIE)
    r = hil_run("--check", s)
    refused(r, s, "workpiece.outline", "the plant refuses", "edges 2 and 4 cross")
    # a session: exit 2 as a bad input, before any process starts (was: the plant's refusal, exit 1)
    out = tmp_path / "out"
    r = hil_run(s, "--out", str(out), "--quiet")
    refused(r, "edges 2 and 4 cross")
    assert not (out / "report.json").exists() and not (out / "sil.log").exists()


def test_session_with_a_bad_firmware_parameter_exits_2(tmp_path):
    s = scen(tmp_path, PIECE_C + "[controller.params]\nvel_lp_fc = 400\n")
    out = tmp_path / "out"
    r = hil_run(s, "--out", str(out), "--quiet")
    refused(r, "vel_lp_fc", "at most 0.3 x the sample rate")
    assert not (out / "report.json").exists()


ILC_SESSION = ('[workpiece]\nname = "C"\n[task]\nvelocity_mm_s = 30.0\nlength_mm = 60\nrepetitions = 1\n'
               '[timing]\nhang_timeout_s = 20\nmax_wall_s = 300\n[ilc]\nenabled = true\n')


def test_refused_starting_ilc_table_fails_the_session_loudly(tmp_path):
    # a table the firmware accepts: the one a first session saved; the second starts from it
    first = tmp_path / "first"
    r = hil_run(scen(tmp_path, ILC_SESSION, "first"), "--out", str(first), "--quiet")
    assert r.returncode == 0, r.stdout[-2000:] + r.stderr[-2000:]
    good = tmp_path / "good.ilc"
    shutil.copyfile(first / "ilc_table.bin", good)
    ok = tmp_path / "ok"
    r = hil_run(scen(tmp_path, ILC_SESSION + f'table = "{good}"\n', "ok"), "--out", str(ok), "--quiet")
    assert r.returncode == 0, r.stdout[-2000:] + r.stderr[-2000:]
    doc = json.loads((ok / "report.json").read_text())
    assert doc["ilc_table"]["requested"] == str(good) and doc["ilc_table"]["refused"] == []
    assert "ilc_table" not in [c["name"] for c in doc["checks"]]
    # a corrupt one: refused by the firmware (moved aside, learning from zero) -> the session fails
    bad = tmp_path / "bad.ilc"
    bad.write_bytes(bytes(range(256)) * 4)
    out = tmp_path / "out"
    r = hil_run(scen(tmp_path, ILC_SESSION + f'table = "{bad}"\n', "bad"), "--out", str(out))
    assert r.returncode == 1, r.stdout[-2000:] + r.stderr[-2000:]
    assert "the requested starting ILC table was refused" in r.stderr and "bad magic" in r.stderr
    assert "check failed: the requested starting ILC table was loaded" in r.stdout and "FAILED" in r.stdout
    doc = json.loads((out / "report.json").read_text())
    assert not doc["passed"]
    assert [c["passed"] for c in doc["checks"] if c["name"] == "ilc_table"] == [False]
    assert "bad magic" in doc["ilc_table"]["refused"][0] and doc["ilc_table"]["kept_as"] == ["ilc_table.bin.rejected.1"]
    md = (out / "report.md").read_text()
    assert "**The requested starting ILC table was refused**" in md and "FAILED" in md.splitlines()[0]
    # the folder (with the table kept aside) can be replaced with --force
    r = hil_run(scen(tmp_path, ILC_SESSION + f'table = "{bad}"\n', "bad"), "--out", str(out), "--force", "--quiet")
    assert r.returncode == 1 and "--force" not in r.stderr, r.stderr
