"""hil/run end to end with stand-in processes (tests/runner/fake_node.py) that follow the
process contract: a good session, a crashed / killed / hung process, a bad scenario file."""
import json
import os
import re
import subprocess
import sys

import pytest

from hil.runner import params, report

ROOT = os.path.abspath(os.path.join(os.path.dirname(__file__), "..", ".."))
FAKE = os.path.join(ROOT, "tests", "runner", "fake_node.py")
RUN = os.path.join(ROOT, "hil", "run")


@pytest.fixture
def env(tmp_path):
    # a parameter table with the names the scenario keys map to (the real table may lack some)
    t = tmp_path / "params.csv"
    rows = ["name,unit,ctype,format,min,max,default,description"]
    for name, lo, hi in (("fn_set", 0, 60), ("vt_set", -0.2, 0.2), ("trk_len", 0, 100), ("start_x", -0.66, 0.66),
                         ("start_y", -0.66, 0.66), ("elbow", -1, 1), ("app_dir", -180, 180), ("app_speed", 0.001, 0.1),
                         ("ilc_enable", 0, 1), ("ilc_gain", 0, 2), ("ilc_lambda", 0, 1), ("kp_f", 0, 100)):
        rows.append(f"{name},-,int32,Q15.16,{lo},{hi},0,test")
    t.write_text("\n".join(rows) + "\n")
    e = dict(os.environ, HIL_PYTHON=sys.executable, HIL_PARAM_TABLE=str(t), FAKE_TRACK_S="0.6",
             SCARA_PLANT=f"{sys.executable} {FAKE} plant", SCARA_FIRMWARE=f"{sys.executable} {FAKE} firmware",
             SCARA_SIL=f"{sys.executable} {FAKE} firmware")
    return e


def scen(tmp_path, body, name="s"):
    p = tmp_path / f"{name}.toml"
    p.write_text(body)
    return str(p)


BASIC = 'transport = "lcm"\n[workpiece]\nname = "C"\n[task]\nrepetitions = 3\n[timing]\nhang_timeout_s = 3\n'


def hil_run(env, *args, timeout=120):
    return subprocess.run([RUN, *args, "--no-build"], env=env, capture_output=True, text=True, timeout=timeout)


def test_good_session_writes_the_folder(tmp_path, env):
    out = tmp_path / "out"
    r = hil_run(env, scen(tmp_path, BASIC + "[limits]\nmax_rms_fn_ratio = 0.3\n"), "--out", str(out))
    assert r.returncode == 0, r.stdout + r.stderr
    # progress: one line per repetition, then where the report is
    reps = [ln for ln in r.stdout.splitlines() if ln.strip().startswith("rep ")]
    assert [ln.split()[1] for ln in reps] == ["1/3:", "2/3:", "3/3:"]
    assert f"PASSED: report {out}/report.md" in r.stdout
    for f in ("report.json", "report.md", "junit.xml", "force_first_last.png", "rms_vs_repetition.png", "path.png",
              "ilc_table.png", "telemetry.lcmlog", "bus.candump", "firmware.params", "scenario.toml"):
        assert (out / f).is_file(), f
    doc = json.loads((out / "report.json").read_text())
    assert report.validate(doc) == []
    assert doc["passed"] and len(doc["repetitions"]) == 3 and doc["telemetry"]["gaps"] == 0
    # `lcm` = the default group on a port of this session's own (not the shared 7667)
    assert re.fullmatch(r"lcm:udpm://239\.255\.76\.67:(\d+)\?ttl=0", doc["transport"])
    assert not doc["transport"].endswith(":7667?ttl=0")
    # the processes got the contract's command line (the fakes refuse anything else)
    fw = doc["processes"]["firmware"]["argv"]
    assert fw[fw.index("--repetitions") + 1] == "3" and fw[fw.index("--transport") + 1] == doc["transport"]
    pr = (out / "firmware.params").read_text()
    assert "fn_set = 20\n" in pr and "ilc_gain = 0.5\n" in pr and "start_x = " in pr
    # the same folder again: refused without --force, replaced with it
    r2 = hil_run(env, scen(tmp_path, BASIC), "--out", str(out))
    assert r2.returncode == 3 and "--force" in r2.stderr
    r3 = hil_run(env, scen(tmp_path, BASIC), "--out", str(out), "--force", "--quiet")
    assert r3.returncode == 0 and "rep " not in r3.stdout


def test_analyze_recomputes_the_same_report(tmp_path, env):
    out = tmp_path / "out"
    assert hil_run(env, scen(tmp_path, BASIC), "--out", str(out)).returncode == 0
    before = json.loads((out / "report.json").read_text())
    r = subprocess.run([RUN, "--analyze", str(out)], env=env, capture_output=True, text=True, timeout=60)
    assert r.returncode == 0, r.stderr
    after = json.loads((out / "report.json").read_text())
    assert after["repetitions"] == before["repetitions"]


@pytest.mark.parametrize("role", ["plant", "firmware"])
def test_crashed_process_fails_the_session_with_its_reason(tmp_path, env, role):
    env[f"FAKE_{role.upper()}_MODE"] = "crash@0.2"
    out = tmp_path / "out"
    r = hil_run(env, scen(tmp_path, BASIC), "--out", str(out))
    assert r.returncode == 1
    assert f"FAILURE of {role}: {role} exited with status 3" in r.stdout
    doc = json.loads((out / "report.json").read_text())
    assert doc["passed"] is False and doc["failure"]["process"] == role
    assert report.validate(doc) == []


@pytest.mark.parametrize("role", ["plant", "firmware"])
def test_injected_kill_is_the_expected_failure(tmp_path, env, role):
    body = BASIC + f'[[faults]]\nkind = "kill_{role}"\nat_s = 0.8\n[limits]\nexpect_failure = "{role}"\n'
    out = tmp_path / "out"
    r = hil_run(env, scen(tmp_path, body), "--out", str(out))
    assert r.returncode == 0, r.stdout + r.stderr
    assert f"fault: kill_{role} at simulated t = 0.8 s" in r.stdout
    doc = json.loads((out / "report.json").read_text())
    assert doc["failure"]["process"] == role and "SIGKILL" in doc["failure"]["reason"]
    assert doc["processes"][role]["signal"] == "SIGKILL"
    assert [c["name"] for c in doc["checks"]] == ["expect_failure"] and doc["passed"]
    for p in doc["processes"].values():
        assert not os.path.exists(f"/proc/{p['pid']}") or open(f"/proc/{p['pid']}/stat").read().split(")")[1].split()[0] == "Z"


def test_hung_firmware_is_named(tmp_path, env):
    env["FAKE_FIRMWARE_MODE"] = "hang@0.5"
    out = tmp_path / "out"
    r = hil_run(env, scen(tmp_path, BASIC.replace("hang_timeout_s = 3", "hang_timeout_s = 1.5")), "--out", str(out))
    assert r.returncode == 1
    assert "FAILURE of firmware: firmware hung: no progress for 1." in r.stdout


def test_bad_scenario_is_refused_before_anything_starts(tmp_path, env):
    out = tmp_path / "out"
    r = hil_run(env, scen(tmp_path, BASIC + "[ilc]\ngain = 5\n"), "--out", str(out))
    assert r.returncode == 2
    assert "s.toml: `ilc.gain`: value 5 is not allowed; expected a number, 0 <= value <= 2" in r.stderr
    assert not out.exists()
    r = subprocess.run([RUN, "--check", scen(tmp_path, BASIC)], env=env, capture_output=True, text=True)
    assert r.returncode == 0 and ": ok (s: 3 repetition(s)" in r.stdout


def test_missing_binary_is_a_setup_error(tmp_path, env):
    env["SCARA_PLANT"] = str(tmp_path / "no-plant")
    r = hil_run(env, scen(tmp_path, BASIC), "--out", str(tmp_path / "out"))
    assert r.returncode == 3 and "plant binary" in r.stderr and "no-plant" in r.stderr


def test_chapter5_gain_conditions(tmp_path, env):
    """A Ch.5 mode's gains are checked against the book's sufficient conditions before the session
    (controller.gain_check): on workpiece C (iron, 250 000 N/m) the default S23 gains violate
    (5.70); 'refuse' refuses naming it, 'warn' runs and records it, 'off' does not check."""
    e = dict(env)
    del e["HIL_PARAM_TABLE"]  # the real table: the Ch.5 gains and the mode row
    body = ('transport = "lcm"\n[workpiece]\nname = "C"\n[controller]\nmode = "passivity"\n'
            'gain_check = "{how}"\n[task]\nrepetitions = 1\n[timing]\nhang_timeout_s = 3\n'
            '[limits]\nfaults_allowed = true\n')
    out = tmp_path / "refused"
    r = hil_run(e, scen(tmp_path, body.format(how="refuse"), "r"), "--out", str(out))
    assert r.returncode == 2, r.stdout + r.stderr
    assert "bad scenario" in r.stderr and "`controller.gain_check` = 'refuse'" in r.stderr and "S23 violates (5.70)" in r.stderr, r.stderr
    assert not (out / "telemetry.lcmlog").exists()  # nothing was started
    out = tmp_path / "warned"
    r = hil_run(e, scen(tmp_path, body.format(how="warn"), "w"), "--out", str(out))
    assert "warning: " in r.stderr and "S23 violates (5.70)" in r.stderr, r.stdout + r.stderr
    assert "(5.70)" in (out / "gaincheck.txt").read_text()
    assert (out / "report.json").is_file()  # the session ran
    out = tmp_path / "off"
    r = hil_run(e, scen(tmp_path, body.format(how="off"), "o"), "--out", str(out))
    assert "(5.70)" not in r.stderr and not (out / "gaincheck.txt").exists(), r.stdout + r.stderr
