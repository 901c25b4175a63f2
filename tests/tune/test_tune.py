"""hil.tune end to end with real sessions (tiny.toml: one short in-process lockstep session per
trial): trial 0 is the defaults; the SQLite storage resumes (a second run adds trials, trial 0 is
not run again); the parameter file is written and loads against the firmware's table; bad
search-space keys are refused naming them, before anything runs."""
import json
import os
import subprocess
import sys

import pytest

from conftest import ROOT

BUILD = os.environ.get("BUILD", "build")
TINY = os.path.join(os.path.dirname(os.path.abspath(__file__)), "tiny.toml")
PY = sys.executable
ENV = dict(os.environ, PYTHONPATH=ROOT)
# kvfb alone, in a range where the model's margins stay within the slack of the defaults', so that
# every trial runs on the engine (tests/tune/test_tune.py::test_model_margins checks the model side)
ONLY = ["--only", "kvfb", "--space", "kvfb=850:900"]


def tune(out, *args, timeout=300):
    return subprocess.run([PY, "-m", "hil.tune", "--out", str(out), "--campaign", TINY, "--build", BUILD,
                           "--no-build", "--workers", "1", *args], capture_output=True, text=True, cwd=ROOT,
                          env=ENV, timeout=timeout)


def trials(out):
    import optuna
    from optuna.trial import TrialState
    st = optuna.load_study(study_name="force-loop-gains", storage=f"sqlite:///{out}/study.db")
    return [t for t in st.get_trials() if t.state == TrialState.COMPLETE]


def runs(out, t):
    """the campaign runs (runs.jsonl lines) of trial t's campaign folder"""
    from hil.tune import study
    d = os.path.join(out, "trials", study.gains_hash(t.user_attrs["gains"]), "tiny", "runs.jsonl")
    with open(d) as fh:
        return [json.loads(ln) for ln in fh if ln.strip()]


def test_study_defaults_resume_and_parameter_file(tmp_path):
    from hil.runner import params as rparams
    from hil.tune import study
    out = tmp_path / "st"
    r = tune(out, "--trials", "1", *ONLY)
    assert r.returncode == 0, r.stdout + r.stderr
    ts = trials(out)
    assert len(ts) == 1 and ts[0].number == 0
    table = rparams.load_table()
    # trial 0 = the table's defaults, run on the engine, feasible, with the session's figures
    assert ts[0].user_attrs["gains"] == {k: table[k].default for k in ["kvfb"]}
    assert ts[0].params == {k: table[k].default for k in ["kvfb"]}
    assert ts[0].user_attrs["sessions_run"] is True
    sess = ts[0].user_attrs["sessions"]
    assert len(sess) == 1
    (fig,) = sess.values()
    assert fig["status"] == "passed" and 0 < fig["rms_fn"] < 2.0 and fig["vt"] > 0
    assert ts[0].value == pytest.approx(fig["rms_fn"])
    assert study.feasible(ts[0])
    assert dict(ts[0].constraints)["c_vt"] == pytest.approx(-0.10)
    # resume: the same folder, two trials run on the engine in all; trial 0 is not run again
    r = tune(out, "--trials", "2", *ONLY)
    assert r.returncode == 0, r.stdout + r.stderr
    ts2 = trials(out)
    assert ts2[0].number == 0 and ts2[0].value == ts[0].value
    assert sum(1 for t in ts2 if t.user_attrs.get("sessions_run")) == 2
    assert len(runs(out, ts2[0])) == 1, "trial 0's campaign ran again"
    assert "trial 0" not in r.stdout.replace("trial 0's", "")
    # the outputs: the parameter file loads, its gains are those of the best feasible trial
    feas = [t for t in ts2 if study.feasible(t)]
    best = min(feas, key=lambda t: t.value)
    p = study.read_param_file(str(out / "best.params"), table)
    assert p == best.user_attrs["gains"]
    rep = (out / "report.md").read_text()
    assert "| 0 | 900 |" in rep and f"Best feasible: trial {best.number}." in rep
    # a study folder is not resumed with another search space
    r = tune(out, "--trials", "2", "--only", "kp_f,kvfb")
    assert r.returncode == 2 and "another space" in r.stderr


def test_model_margins():
    """the model constraint: the defaults meet the relative limits, not the absolute ones (the
    model's phase margin of the shipped gains at q2 40 deg is a few degrees); a doubled kvfb breaks
    the relative ones"""
    from hil.runner import params as rparams
    from hil.tune import study
    table = rparams.load_table()
    mg = study.Margins(table)
    d = {k: table[k].default for k in study.SPACE}
    m0 = mg.of(d)
    assert len(m0) == 27
    vp, vg, _, _ = study.margin_violation(m0, study.required(m0, "relative", (2.0, 0.5)))
    assert vp <= 0 and vg <= 0
    vp, vg, wp, _ = study.margin_violation(m0, study.required(m0, "absolute"))
    assert vp > 0 and wp
    vp, vg, _, _ = study.margin_violation(mg.of(dict(d, kvfb=1800.0)), study.required(m0, "relative", (2.0, 0.5)))
    assert vp > 0 or vg > 0


def test_bad_parameter_file_is_refused(tmp_path):
    from hil.runner import params as rparams
    from hil.tune import study
    f = tmp_path / "x.params"
    f.write_text("kp_f = 500\n")
    with pytest.raises(study.TuneError, match="kp_f"):
        study.read_param_file(str(f), rparams.load_table())


@pytest.mark.parametrize("args, words", [
    (["--space", "kp_ff=0.05:0.2"], ["'kp_ff'", "not a firmware parameter"]),
    (["--only", "kp_f,kvfbb"], ["'kvfbb'", "not in the search space"]),
    (["--space", "kp_f=0.2:0.5"], ["kp_f", "does not hold the default 0.1"]),
    (["--space", "ki_v=10000:50000"], ["ki_v", "leaves the parameter's range"]),
])
def test_bad_search_space_refused_naming_key(tmp_path, args, words):
    out = tmp_path / "bad"
    r = tune(out, "--trials", "1", *args, timeout=60)
    assert r.returncode == 2, r.stdout + r.stderr
    for w in words:
        assert w in r.stderr, r.stderr
    assert not (out / "study.db").exists()
