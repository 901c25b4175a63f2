"""Integration: real HIL sessions with the real firmware and plant processes (short scenarios of
hil/scenarios/test/).  Skipped, with the reason, only while the Makefile has no rule for the
process binaries (docs/scenarios.md, "process contract"); once it has, a build failure fails."""
import json
import os
import subprocess

import pytest

from hil.runner import procs, report
from hil.runner.supervise import group_members

ROOT = os.path.abspath(os.path.join(os.path.dirname(__file__), "..", ".."))
BUILD = os.environ.get("BUILD", "build")
SCEN = os.path.join(ROOT, "hil", "scenarios", "test")


def have_rule(target):
    r = subprocess.run(["make", "-C", ROOT, "-n", f"BUILD={BUILD}", target], capture_output=True, text=True)
    return r.returncode == 0


def require(*roles):
    for role in roles:
        _, target = procs.command(role, BUILD)
        if target and not have_rule(target):
            pytest.skip(f"no make rule for the {role} binary {target} yet")


def session(tmp_path, name, *extra, roles=("plant", "firmware")):
    require(*roles)
    out = tmp_path / name
    r = subprocess.run([os.path.join(ROOT, "hil", "run"), os.path.join(SCEN, f"{name}.toml"), "--out", str(out),
                        "--build", BUILD, *extra], capture_output=True, text=True, timeout=900,
                       env=dict(os.environ, HIL_PYTHON=os.path.join(ROOT, ".venv", "bin", "python")))
    doc = None
    if (out / "report.json").is_file():
        doc = json.loads((out / "report.json").read_text())
        assert report.validate(doc) == []
    return r, doc


def no_leftovers(doc):
    for p in doc["processes"].values():
        if p.get("pid"):
            assert group_members(p["pid"]) == [], f"process group {p['pid']} still has members"


def test_short_session_over_the_lcm_tunnel(tmp_path):
    r, doc = session(tmp_path, "short-lcm")
    assert r.returncode == 0, r.stdout[-3000:] + r.stderr[-3000:]
    assert doc["transport"].startswith("lcm:udpm://") and doc["passed"]
    assert [x["index"] for x in doc["repetitions"]] == [1, 2] and all(x["complete"] for x in doc["repetitions"])
    assert doc["telemetry"]["gaps"] == 0 and doc["telemetry"]["frames_lost"] == 0
    assert doc["repetitions"][0]["rms_fn"] is not None
    no_leftovers(doc)


def test_short_session_in_process_loopback(tmp_path):
    r, doc = session(tmp_path, "short-loopback", roles=("sil",))
    assert r.returncode == 0, r.stdout[-3000:] + r.stderr[-3000:]
    assert doc["transport"] == "loopback" and doc["passed"]
    assert doc["telemetry"]["gaps"] == 0


@pytest.mark.parametrize("role", ["plant", "firmware"])
def test_killed_process_ends_the_session_with_the_reason(tmp_path, role):
    r, doc = session(tmp_path, f"kill-{role}")
    assert r.returncode == 0, r.stdout[-3000:] + r.stderr[-3000:]  # the expected failure happened
    assert doc["failure"]["process"] == role
    assert f"{role} was killed by SIGKILL (injected fault: kill_{role}" in doc["failure"]["reason"]
    no_leftovers(doc)


def test_corrupted_crc_frames_are_detected_and_counted(tmp_path):
    r, doc = session(tmp_path, "bad-crc")
    assert doc is not None, r.stderr
    assert doc["telemetry"]["crc_errors"] >= 20, doc["telemetry"]
    assert r.returncode == 0, r.stdout[-3000:]


def test_stale_counter_is_detected_and_counted(tmp_path):
    r, doc = session(tmp_path, "stale-counter")
    assert doc is not None, r.stderr
    assert doc["telemetry"]["alive_errors"] >= 20, doc["telemetry"]
    assert r.returncode == 0, r.stdout[-3000:]


def test_lockstep_is_bit_reproducible(tmp_path):
    r1, d1 = session(tmp_path / "a", "repro")
    r2, d2 = session(tmp_path / "b", "repro")
    assert r1.returncode == 0 and r2.returncode == 0, r1.stdout[-2000:] + r2.stdout[-2000:]
    assert d1["transport"] != d2["transport"]  # each session on its own port
    assert d1["telemetry"]["content_hash"] and d1["telemetry"]["content_hash"] == d2["telemetry"]["content_hash"]
    assert d1["repetitions"] == d2["repetitions"]
    # another seed changes the bits (the plant's sensor noise)
    r3, d3 = session(tmp_path / "c", "repro", "--seed", "12")
    assert r3.returncode == 0 and d3["seed"] == 12
    assert d3["telemetry"]["content_hash"] != d1["telemetry"]["content_hash"]


def test_realtime_session_runs_at_wall_clock_rate(tmp_path):
    r, doc = session(tmp_path, "realtime", roles=("sil",))
    assert doc is not None, r.stderr[-2000:]
    assert doc["timing"] == "realtime"
    # 1 kHz against the wall clock: never faster than real time (wall time includes start-up)
    assert doc["speed"] <= 1.02, doc["speed"]
    # on a loaded machine ticks miss their deadline and the firmware may latch a stale-sample
    # fault: whatever happened is counted and decides the verdict, never hidden
    tel = doc["telemetry"]
    faults = sorted({f for rep in doc["repetitions"] for f in rep["faults"]})
    assert doc["passed"] == (not faults and doc["failure"] is None and tel["gaps"] == 0
                             and all(x["complete"] for x in doc["repetitions"]))
    assert (r.returncode == 0) == doc["passed"]


def _return_truth(out):
    """Peak true contact force [N] during the RETURN phases and the trace of a session folder."""
    import numpy as np

    from hil.runner import telemetry, trace
    tr = telemetry.read_trace([str(out / "telemetry.lcmlog"), str(out / "truth.lcmlog")])
    assert tr.has_truth
    ret = tr["phase"] == trace.PHASE_RETURN
    return (float(np.nanmax(np.where(ret, tr["fn_true"], 0.0))) if ret.any() else None), tr


@pytest.mark.parametrize("name,reps", [("partial-return", 3), ("partial-return-concave", 2)])
def test_return_after_a_partial_contour_never_presses_into_the_part(tmp_path, name, reps):
    # the retracing return (firmware/core/ret.h): the plant's true contact force stays below the
    # supervisor's limit during every return (in fact the probe does not touch), every
    # repetition runs and the next one starts from the start pose
    r, doc = session(tmp_path, name)
    assert doc is not None, r.stderr[-3000:]
    assert r.returncode == 0 and doc["passed"], r.stdout[-3000:]
    assert [x["index"] for x in doc["repetitions"]] == list(range(1, reps + 1))
    assert all(x["complete"] for x in doc["repetitions"]) and not any(x["faults"] for x in doc["repetitions"])
    peak, tr = _return_truth(tmp_path / name)
    f_max = 60.0  # sup_f_max (firmware/params/params.csv)
    assert peak is not None and peak < f_max, peak
    assert peak < 1.0, peak  # the retrace keeps off the part altogether
    # every return ended at the start pose (idle), the last one too
    assert (tr["phase"] == 0).any() and tr["phase"][-1] == 0


def _quintic_return(tmp_path, tag, params):
    """The partial contour with the old return (ret_retrace = 0) and more parameters: (peak true
    force in the returns, trace)."""
    src = open(os.path.join(SCEN, "partial-return.toml")).read()
    scen = tmp_path / f"partial-return-{tag}.toml"
    scen.write_text(src.replace('name = "test-partial-return"', f'name = "test-partial-return-{tag}"')
                    .replace("[ilc]", f"[controller]\nparams = {{ ret_retrace = 0{params} }}\n[limits]\n"
                                      "faults_allowed = true\n[ilc]"))
    out = tmp_path / tag
    require("plant", "firmware")
    r = subprocess.run([os.path.join(ROOT, "hil", "run"), str(scen), "--out", str(out), "--build", BUILD],
                       capture_output=True, text=True, timeout=900,
                       env=dict(os.environ, HIL_PYTHON=os.path.join(ROOT, ".venv", "bin", "python")))
    assert (out / "report.json").is_file(), r.stderr[-3000:]
    return _return_truth(out)


def test_the_joint_space_return_after_a_partial_contour_presses_into_the_part(tmp_path):
    # the same partial contour with the old return (ret_retrace = 0): the check above can fail
    # (with the supervisor's collision, prediction and return-force checks off: with them the
    # return phase ends in a fault first, the test below)
    peak, _ = _quintic_return(tmp_path, "quintic",
                              ", sup_fn_rate_max = 30000, sup_f_horizon = 0, sup_ret_f_max = 200")
    assert peak is not None and peak > 60.0, peak


def test_the_supervisor_trips_in_the_joint_space_return(tmp_path):
    # issue 18 point 2: the old return pressing into the part trips RETURN_FORCE (or COLLISION,
    # FORCE_PRED) in the return phase, in its first ticks of contact. It does not keep the true
    # force below the limit: the probe meets the part at the return's speed, the measured force
    # lags (COLLISION with 44.6 N true at the trip) and the arm coasts on with its drives off
    # (72.7 N true); only the retracing return keeps off the part (docs/safety.md)
    import numpy as np
    from hil.runner import trace
    _, tr = _quintic_return(tmp_path, "quintic-sup", "")
    f = tr["fault"]
    first = int(np.argmax(f > 0))
    assert f[first] in (15, 16, 18), f[first]
    assert tr["phase"][first - 1] == trace.PHASE_RETURN
    print(f"joint-space return: fault {f[first]} at tick {tr['tick'][first]}, true fn "
          f"{tr['fn_true'][first]:.1f} N then, peak {np.nanmax(tr['fn_true']):.1f} N")
