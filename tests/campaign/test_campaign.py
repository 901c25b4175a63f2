"""Campaigns end to end with real sessions (tiny.toml: 4 short in-process lockstep sessions):
the table's rows against the sessions' own report.json, on the local pool and on a localhost
Dask cluster (a scheduler and two workers, each its own process); resuming after --max-rows and
after a SIGKILL of the driver without rerunning finished rows; a rerun of one row gives the same
figures."""
import csv
import json
import math
import os
import signal
import subprocess
import sys
import time

import pytest

from conftest import ROOT

BUILD = os.environ.get("BUILD", "build")
TINY = os.path.join(os.path.dirname(os.path.abspath(__file__)), "tiny.toml")
PY = sys.executable
ENV = dict(os.environ, PYTHONPATH=ROOT)


def campaign(*args, timeout=600):
    return subprocess.run([PY, "-m", "hil.campaign", *args], capture_output=True, text=True, cwd=ROOT,
                          env=ENV, timeout=timeout)


def run(out, *extra):
    return campaign("run", TINY, "--out", str(out), "--build", BUILD, "--no-build", *extra)


def table(out):
    with open(os.path.join(out, "results.csv"), newline="") as fh:
        return list(csv.DictReader(fh))


def num(s):
    return None if s == "" else float(s)


def check_rows_against_reports(out, n=4):
    rows = table(out)
    assert [r["row_id"] for r in rows] == [f"r{i:04d}" for i in range(n)]
    for r in rows:
        d = os.path.join(out, "sessions", r["row_id"])
        with open(os.path.join(d, "session", "report.json")) as fh:
            rep = json.load(fh)
        with open(os.path.join(d, "row.json")) as fh:
            spec = json.load(fh)
        s = rep["summary"]
        assert int(r["seed"]) == rep["seed"] == spec["seed"]
        assert float(r["task.force_n"]) == rep["scenario"]["task"]["force_n"]
        assert (r["passed"] == "true") == rep["passed"]
        assert r["status"] == ("passed" if rep["passed"] else "failed")
        assert int(r["reps"]) == s["repetitions_complete"] == 1
        for col, key, scale in (("rms_fn_first_n", "rms_fn_first", 1), ("rms_fn_last_n", "rms_fn_last", 1),
                                ("rms_fn_lp_first_n", "rms_fn_lp_first", 1), ("rms_fn_hp_last_n", "rms_fn_hp_last", 1),
                                ("rms_vt_first_mm_s", "rms_vt_first", 1000.0), ("peak_fn_n", "peak_fn_max", 1)):
            assert num(r[col]) == pytest.approx(s[key] * scale, rel=1e-12), col
        assert num(r["sim_time_s"]) == rep["sim_time_s"]
        assert num(r["session_wall_s"]) == rep["wall_time_s"]
        # the row's plant file is the one the session ran with, at the multiple of the default
        with open(os.path.join(d, "plant.cfg")) as fh:
            cfg = dict(ln.split(" = ") for ln in fh.read().splitlines() if not ln.startswith("#"))
        assert float(cfg["j1.static_friction"]) == pytest.approx(4.5 * float(r["plant_scale.j1.static_friction"]))
        assert rep["scenario"]["plant"]["config"] == os.path.join(d, "plant.cfg")
        # oscillation figures: present, consistent with the set-point and the report's peak
        assert num(r["osc_rms1s_ratio"]) == pytest.approx(num(r["osc_rms1s_max_n"]) / float(r["task.force_n"]))
        assert 0 < num(r["osc_rms1s_max_n"]) < 10
        assert num(r["osc_peak_fn_n"]) <= num(r["peak_fn_n"]) + 1e-9
        assert r["worker"] and r["spec_hash"] == spec["spec_hash"]
    # the varied friction shows in the figures (the table is not four copies of one session)
    assert len({r["rms_fn_first_n"] for r in rows}) == n
    return rows


def test_local_pool_table_matches_reports_and_rerun_is_identical(tmp_path):
    out = tmp_path / "c"
    r = run(out, "--workers", "2")
    assert r.returncode == 0, r.stdout + r.stderr
    assert "sessions/min" in r.stdout and "overhead" in r.stdout
    rows = check_rows_against_reports(str(out))
    assert {x["worker"] for x in rows} <= {"local-0", "local-1"}
    for f in ("summary.md", "hist_rms1s.png", "scatter_rms1s.png", "campaign.json", "runs.jsonl"):
        assert (out / f).is_file(), f
    # one row alone, in its own folder: the same figures, bit for bit
    r2 = campaign("rerun", str(out), "r0003", "--build", BUILD, "--no-build")
    assert r2.returncode == 0, r2.stdout + r2.stderr
    assert "the same figures" in r2.stdout
    with open(out / "reruns" / "r0003" / "result.json") as fh:
        again = json.load(fh)
    assert repr(again["osc_rms1s_max_n"]) == rows[3]["osc_rms1s_max_n"]
    assert repr(again["rms_fn_first_n"]) == rows[3]["rms_fn_first_n"]
    # a run over a complete campaign runs nothing
    r3 = run(out, "--workers", "2")
    assert r3.returncode == 0 and "4 complete, 0 to run" in r3.stdout, r3.stdout + r3.stderr


def _mtimes(out, ids):
    return {i: os.stat(os.path.join(out, "sessions", i, "result.json")).st_mtime_ns for i in ids}


def _procs_with(text: str) -> list[int]:
    """pids of live (not zombie) processes whose command line contains `text`"""
    found = []
    for d in os.listdir("/proc"):
        if not d.isdigit() or int(d) == os.getpid():
            continue
        try:
            with open(f"/proc/{d}/cmdline", "rb") as fh:
                cmd = fh.read().replace(b"\0", b" ").decode(errors="replace")
            with open(f"/proc/{d}/stat", encoding="ascii", errors="replace") as fh:
                state = fh.read().rsplit(")", 1)[1].split()[0]
        except OSError:
            continue
        if text in cmd and state != "Z":
            found.append(int(d))
    return found


def test_resume_after_max_rows_and_after_sigkill(tmp_path):
    out = tmp_path / "c"
    r = run(out, "--workers", "1", "--max-rows", "2")
    assert r.returncode == 0, r.stdout + r.stderr
    assert len(table(out)) == 2
    first = _mtimes(out, ["r0000", "r0001"])
    # the driver killed outright while the third row runs
    p = subprocess.Popen([PY, "-m", "hil.campaign", "run", TINY, "--out", str(out), "--build", BUILD,
                          "--no-build", "--workers", "1"], cwd=ROOT, env=ENV, stdout=subprocess.PIPE,
                         stderr=subprocess.STDOUT, text=True)
    t0 = time.monotonic()
    while not (out / "sessions" / "r0002" / "session").exists() and time.monotonic() - t0 < 120:
        time.sleep(0.05)
    time.sleep(0.3)
    os.kill(p.pid, signal.SIGKILL)
    p.wait()
    time.sleep(1.0)  # the pool worker follows its driver (PR_SET_PDEATHSIG) and ends its session
    assert not (out / "sessions" / "r0002" / "result.json").exists()
    # and nothing of the killed run is left behind (a worker once hung in its exit, orphaned)
    t0 = time.monotonic()
    while _procs_with(str(out)) and time.monotonic() - t0 < 60:  # it may end its analysis first
        time.sleep(0.1)
    assert _procs_with(str(out)) == []
    r = run(out, "--workers", "2")
    assert r.returncode == 0, r.stdout + r.stderr
    assert "2 complete, 2 to run" in r.stdout
    assert _mtimes(out, ["r0000", "r0001"]) == first  # not rerun
    check_rows_against_reports(str(out))


@pytest.fixture
def dask_cluster(tmp_path):
    """A scheduler and two workers, each its own process on 127.0.0.1, torn down afterwards."""
    from hil.campaign.localcluster import LocalCluster
    with LocalCluster(2, str(tmp_path / "cluster")) as c:
        procs = list(c.procs)
        assert len(procs) == 3 and all(p.poll() is None for p in procs)
        yield c.address
    assert all(p.poll() is not None for p in procs)  # scheduler and workers are gone


def test_dask_cluster_table_matches_reports_and_local(tmp_path, dask_cluster):
    out = tmp_path / "d"
    r = run(out, "--scheduler", dask_cluster)
    assert r.returncode == 0, r.stdout + r.stderr
    rows = check_rows_against_reports(str(out))
    assert {x["worker"].split("@")[0] for x in rows} == {"dask:w0", "dask:w1"}
    # the same sessions as on the local pool: the same figures
    loc = tmp_path / "l"
    r = run(loc, "--workers", "2", "--only", "r0000,r0002")
    assert r.returncode == 0, r.stdout + r.stderr
    lrows = {x["row_id"]: x for x in table(loc)}
    for x in rows:
        if x["row_id"] in lrows:
            for k in ("rms_fn_first_n", "rms_vt_first_mm_s", "osc_rms1s_max_n", "osc_peak_fn_n", "seed"):
                assert x[k] == lrows[x["row_id"]][k], k
    assert set(lrows) == {"r0000", "r0002"}


def test_bad_campaign_exits_2_before_running(tmp_path):
    bad = tmp_path / "bad.toml"
    bad.write_text(open(TINY).read().replace("../../hil", os.path.join(ROOT, "hil"))
                   .replace('"task.force_n"', '"task.forcen"'))
    out = tmp_path / "c"
    r = campaign("run", str(bad), "--out", str(out), "--build", BUILD, "--no-build")
    assert r.returncode == 2
    assert str(bad) in r.stderr and "task.forcen" in r.stderr and "unknown key" in r.stderr
    assert not (out / "sessions").exists()
