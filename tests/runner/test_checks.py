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


@pytest.fixture(scope="module")
def good_session(tmp_path_factory):
    """A short real session (2 repetitions, loopback) that passed; each test copies it."""
    d = tmp_path_factory.mktemp("good") / "s"
    r = hil_run(SHORT, "--out", str(d), "--quiet")
    assert r.returncode == 0, r.stdout[-2000:] + r.stderr[-2000:]
    return d


def copy_of(good, tmp_path):
    d = tmp_path / "s"
    shutil.copytree(good, d)
    return d


def reports(d):
    return {f: (d / f).read_bytes() for f in ("report.json", "report.md", "junit.xml")}


def analyze(d):
    return subprocess.run([RUN, "--analyze", str(d), "--quiet"], env=ENV, capture_output=True, text=True,
                          timeout=300, cwd=ROOT)


def cut(path, size):
    with open(path, "r+b") as fh:
        fh.truncate(size)


def test_analyze_of_the_intact_folder_passes_and_records_the_log_sizes(good_session, tmp_path):
    d = copy_of(good_session, tmp_path)
    r = analyze(d)
    assert r.returncode == 0, r.stderr
    doc = json.loads((d / "report.json").read_text())
    assert doc["telemetry"]["log_bytes"] == {"telemetry.lcmlog": os.path.getsize(d / "telemetry.lcmlog"),
                                             "truth.lcmlog": os.path.getsize(d / "truth.lcmlog")}
    assert not [f for f in os.listdir(d) if f.endswith(".tmp")]


def test_analyze_refuses_a_log_cut_in_half_and_keeps_the_good_report(good_session, tmp_path):
    d = copy_of(good_session, tmp_path)
    before = reports(d)
    tel = d / "telemetry.lcmlog"
    n = os.path.getsize(tel)
    ticks = json.loads((d / "report.json").read_text())["telemetry"]["ticks"]
    # the events have a fixed size: half the file is a clean event boundary, half the ticks
    cut(tel, n // 2)
    r = analyze(d)
    assert r.returncode == 2, r.stdout + r.stderr
    assert f"{tel}: truncated: {n // 2} bytes, the session wrote {n}" in r.stderr
    assert f"{ticks} recorded" in r.stderr and "the previous report is kept" in r.stderr
    assert reports(d) == before  # the good report is not overwritten by the failed analyze
    # the same without log_bytes (a report of before it existed): the tick count tells
    doc = json.loads(before["report.json"])
    del doc["telemetry"]["log_bytes"]
    (d / "report.json").write_text(json.dumps(doc))
    r = analyze(d)
    assert r.returncode == 2 and f"recorded {ticks} ticks" in r.stderr, r.stderr
    # cut inside an event: named with the bytes left over
    shutil.copyfile(good_session / "telemetry.lcmlog", tel)
    cut(tel, n // 2 + 100)
    r = analyze(d)
    assert r.returncode == 2 and f"{tel}: truncated: its last event is cut short (100 bytes" in r.stderr, r.stderr
    # the truth log too
    shutil.copyfile(good_session / "telemetry.lcmlog", tel)
    tr = d / "truth.lcmlog"
    cut(tr, os.path.getsize(tr) - 7)
    r = analyze(d)
    assert r.returncode == 2 and f"{tr}: truncated" in r.stderr, r.stderr


def test_analyze_refuses_a_corrupt_scenario_json(good_session, tmp_path):
    d = copy_of(good_session, tmp_path)
    before = reports(d)
    for text, words in (('{"path": ', "not JSON"), ("[1, 2]", "expected an object whose 'path'"),
                        ('{"path": 3}', "got 3"), (b"\xff\xfe{}", "not UTF-8")):
        (d / "scenario.json").write_bytes(text if isinstance(text, bytes) else text.encode())
        r = analyze(d)
        assert r.returncode == 2, r.stdout + r.stderr
        assert f"{d / 'scenario.json'}: corrupt" in r.stderr and words in r.stderr, r.stderr
        assert reports(d) == before
    # none at all (a folder of before it existed): the session's copy, said so
    os.remove(d / "scenario.json")
    r = analyze(d)
    assert r.returncode == 0 and "analyzing with the session's copy" in r.stderr, r.stderr


def test_analyze_without_telemetry_keeps_the_report(good_session, tmp_path):
    d = copy_of(good_session, tmp_path)
    before = reports(d)
    os.remove(d / "telemetry.lcmlog")
    r = analyze(d)
    assert r.returncode == 2 and "telemetry.lcmlog: no such file" in r.stderr, r.stderr
    assert reports(d) == before


def fake_env(tmp_path, **modes):
    """The stand-in processes of test_cli (tests/runner/fake_node.py) with their own table."""
    import sys
    fake = os.path.join(ROOT, "tests", "runner", "fake_node.py")
    t = tmp_path / "params.csv"
    rows = ["name,unit,ctype,format,min,max,default,description"]
    for name, lo, hi in (("fn_set", 0, 60), ("vt_set", -0.2, 0.2), ("trk_len", 0, 100), ("start_x", -0.66, 0.66),
                         ("start_y", -0.66, 0.66), ("elbow", -1, 1), ("app_dir", -180, 180),
                         ("app_speed", 0.001, 0.1), ("ilc_enable", 0, 1), ("ilc_gain", 0, 2), ("ilc_lambda", 0, 1)):
        rows.append(f"{name},-,int32,Q15.16,{lo},{hi},0,test")
    t.write_text("\n".join(rows) + "\n")
    return dict(ENV, HIL_PYTHON=sys.executable, HIL_PARAM_TABLE=str(t), FAKE_TRACK_S="0.3",
                SCARA_PLANT=f"{sys.executable} {fake} plant", SCARA_FIRMWARE=f"{sys.executable} {fake} firmware",
                **modes)


def test_session_whose_log_ends_mid_event_fails(tmp_path):
    """Every process exited 0 but the telemetry log ends in a cut event: the session fails and
    says which log (was: dropped silently, passed)."""
    env = fake_env(tmp_path, FAKE_FIRMWARE_MODE="cutlog")
    s = tmp_path / "s.toml"
    s.write_text('transport = "lcm"\n[workpiece]\nname = "C"\n[task]\nrepetitions = 1\n[timing]\nhang_timeout_s = 3\n')
    out = tmp_path / "out"
    r = subprocess.run([RUN, str(s), "--out", str(out), "--no-build"], env=env, capture_output=True, text=True,
                       timeout=120)
    assert r.returncode == 1, r.stdout + r.stderr
    assert "telemetry.lcmlog: truncated: its last event is cut short (13 bytes)" in r.stdout, r.stdout
    doc = json.loads((out / "report.json").read_text())
    assert not doc["passed"] and doc["failure"]["process"] == "runner"
    assert doc["telemetry"]["truncated_logs"] == ["telemetry.lcmlog"]


@pytest.mark.parametrize("role", ["plant", "firmware"])
def test_a_process_refusing_its_input_at_start_up_is_exit_2(tmp_path, role):
    env = fake_env(tmp_path, **{f"FAKE_{role.upper()}_MODE": "refuse"})
    s = tmp_path / "s.toml"
    s.write_text('transport = "lcm"\n[workpiece]\nname = "C"\n[task]\nrepetitions = 1\n[timing]\nhang_timeout_s = 3\n')
    out = tmp_path / "out"
    r = subprocess.run([RUN, str(s), "--out", str(out), "--no-build"], env=env, capture_output=True, text=True,
                       timeout=120)
    assert r.returncode == 2, r.stdout + r.stderr
    assert f"the {role} process refused its input at start-up (exit 2" in r.stderr
    assert "refused: bad configuration" in r.stdout  # its last output, in the report's reason
    assert not json.loads((out / "report.json").read_text())["passed"]


def test_paper_piece_moved_out_of_reach_is_refused_by_check(tmp_path):
    s = scen(tmp_path, '[workpiece]\nname = "C"\nx_mm = 690\ny_mm = 0\nphi_deg = 0\n[start]\nx_mm = 600\n'
                       'y_mm = 50\n[task]\nrepetitions = 1\nlength_mm = 50\n')
    refused(hil_run("--check", s), s, "workpiece.x_mm/y_mm/phi_deg", "the plant refuses", "out of the arm's reach")
    # moved within reach: accepted
    ok = scen(tmp_path, '[workpiece]\nname = "C"\nx_mm = 400\ny_mm = 0\nphi_deg = 30\n', "ok")
    r = hil_run("--check", ok)
    assert r.returncode == 0, r.stderr
