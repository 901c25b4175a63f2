"""tools.analysis on a real lockstep session (the default scenario: disk C, ILC on, 3
repetitions) and on bad input: its per-repetition RMS is the report's, each command prints what
it promises, and a folder that is not a session, or a session without the repetitions a command
needs, exits 2 or 1 with the thing named."""
import json
import os
import re
import subprocess
import sys

import pytest

ROOT = os.path.abspath(os.path.join(os.path.dirname(__file__), "..", ".."))
BUILD = os.environ.get("BUILD", "build")


def tool(*args):
    return subprocess.run([sys.executable, "-m", "tools.analysis", *args], capture_output=True, text=True,
                          cwd=ROOT, env=dict(os.environ, PYTHONPATH=ROOT), timeout=300)


@pytest.fixture(scope="module")
def sess(tmp_path_factory):
    out = tmp_path_factory.mktemp("an") / "default"
    r = subprocess.run([os.path.join(ROOT, "hil", "run"), os.path.join(ROOT, "hil", "scenarios", "default.toml"),
                        "--out", str(out), "--build", BUILD, "--no-build", "--quiet", "--transport", "loopback"],
                       capture_output=True, text=True, timeout=900, env=dict(os.environ, HIL_PYTHON=sys.executable))
    assert r.returncode == 0, r.stdout[-2000:] + r.stderr[-2000:]
    return str(out), json.loads((out / "report.json").read_text())


def test_reps_rms_is_the_reports(sess):
    d, doc = sess
    r = tool("reps", d)
    assert r.returncode == 0, r.stderr
    got = [float(x) for x in re.findall(r"^rep \d+: n=\d+ rms ([\d.]+)", r.stdout, re.M)]
    want = [x["rms_fn"] for x in doc["repetitions"]]
    assert len(got) == len(want) == 3
    assert got == pytest.approx(want, abs=6e-4)  # printed to 3 decimals
    ilc = [float(x) for x in re.findall(r"ilc rms ([\d.]+)", r.stdout)]
    assert ilc[0] == 0.0 and ilc[1] > 0.05  # no correction in repetition 1, one in 2


def test_repeat_and_learn(sess):
    d, _ = sess
    r = tool("repeat", d)
    assert r.returncode == 0, r.stderr
    assert re.findall(r"^reps (\d)->(\d)", r.stdout, re.M) == [("1", "2"), ("2", "3")]
    assert len(re.findall(r"LP +[\d.]+ Hz: corr", r.stdout)) == 2 * 5
    r = tool("learn", d)
    assert r.returncode == 0, r.stderr
    slopes = [float(x) for x in re.findall(r"slope (-?[\d.]+)", r.stdout)]
    # the learner's update is g = 0.5 times the filtered error (docs/ilc-path.md): 1 -> 2 shows it
    assert 0.3 < slopes[0] < 0.7, r.stdout


def test_lag_and_plot(sess, tmp_path):
    d, _ = sess
    r = tool("lag", d, "--rep", "2")
    m = re.search(r"^delay (\d+) ticks \(corr ([\d.-]+)", r.stdout, re.M)
    assert r.returncode == 0 and m, r.stdout + r.stderr
    assert 0 < int(m.group(1)) <= 150 and float(m.group(2)) > 0.3
    png = tmp_path / "p.png"
    r = tool("plot", d, "--out", str(png), "--rep", "2")
    assert r.returncode == 0, r.stderr
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_bad_input(sess, tmp_path):
    d, _ = sess
    r = tool("reps", str(tmp_path / "nope"))
    assert r.returncode == 2 and "nope: no such folder" in r.stderr
    r = tool("lag", d, "--rep", "7")
    assert r.returncode == 1 and "repetitions 6 and 7 needed" in r.stderr, r.stderr
    r = tool("frobnicate", d)
    assert r.returncode == 2
