"""One campaign row: run its session with the HIL runner and make its row of the results table.

A row folder (CAMPAIGN_DIR/sessions/<row_id>/) holds the inputs the driver wrote
  row.json       row id, index, seed, the varied keys' values, spec hash
  scenario.toml  the row's scenario (docs/scenarios.md)
  plant.cfg      the row's plant parameters (when any differ from the plant's defaults)
and, once the row has run,
  session/       the runner's session folder (report.json, report.md, plots, logs)
  result.json    the row's figures: written last, atomically; its presence (with the spec hash
                 of row.json) is what marks the row complete.
A session interrupted by a signal writes no result.json: the row is redone on the next `run`.
"""
from __future__ import annotations

import io
import json
import os
import shutil
import socket
import sys
import time
from contextlib import redirect_stdout

from hil.runner import cli as runner_cli
from hil.runner import procs, telemetry

from . import osc

LOGS = (procs.F_TELEMETRY, procs.F_TRUTH, procs.F_CANDUMP)


class Interrupted(RuntimeError):
    pass


def read_json(path: str) -> dict | None:
    try:
        with open(path, encoding="utf-8") as fh:
            return json.load(fh)
    except (OSError, ValueError):
        return None


def write_json_atomic(path: str, doc) -> None:
    tmp = f"{path}.tmp{os.getpid()}"
    with open(tmp, "w", encoding="utf-8") as fh:
        json.dump(doc, fh, indent=1, sort_keys=False)
    os.replace(tmp, path)  # atomic against a killed process (no fsync: not against a power cut)


def is_complete(row_dir: str, spec_hash: str) -> dict | None:
    """The row's result when it is complete for this spec hash, else None."""
    res = read_json(os.path.join(row_dir, "result.json"))
    if res is None or res.get("spec_hash") != spec_hash:
        return None
    if not os.path.isfile(os.path.join(row_dir, "session", "report.json")):
        return None
    return res


def figures(doc: dict, session: str, setpoint: float) -> dict:
    """The results-table figures of one session (report.json + telemetry for the oscillation)."""
    s = doc.get("summary", {})
    reps = doc.get("repetitions", [])
    vt = lambda k: None if s.get(k) is None else s[k] * 1000.0  # noqa: E731
    out = {"passed": bool(doc.get("passed")),
           "failure": (f"{doc['failure']['process']}: {doc['failure']['reason']}" if doc.get("failure") else
                       "; ".join(f"{c['name']} = {c['value']} (limit {c['limit']})"
                                 for c in doc.get("checks", []) if not c["passed"])),
           "reps": s.get("repetitions_complete", 0)}
    for k in ("rms_fn", "rms_fn_lp", "rms_fn_hp"):
        out[f"{k}_first_n"] = s.get(f"{k}_first")
        out[f"{k}_last_n"] = s.get(f"{k}_last")
    out["rms_vt_first_mm_s"] = vt("rms_vt_first")
    out["rms_vt_last_mm_s"] = vt("rms_vt_last")
    out["peak_fn_n"] = s.get("peak_fn_max")
    out["faults"] = " ".join(str(f) for f in sorted({f for r in reps for f in (r.get("faults") or [])}))
    o = {"max_rms1s_n": None, "at_s": None, "peak_fn_n": None, "rms1s_ratio": None, "peak_ratio": None}
    tel = os.path.join(session, procs.F_TELEMETRY)
    if not os.path.isfile(tel):
        out["failure"] = (out["failure"] + "; " if out["failure"] else "") + "no telemetry log for the oscillation metrics"
    else:
        try:
            o = osc.of_trace(telemetry.read_trace([tel], truncated=[]), setpoint)
        except Exception as e:  # a damaged log: the row says so, the figures stay empty
            out["failure"] = (out["failure"] + "; " if out["failure"] else "") + f"oscillation metrics: {e}"
    out["osc_rms1s_max_n"] = o["max_rms1s_n"]
    out["osc_rms1s_ratio"] = o["rms1s_ratio"]
    out["osc_rms1s_at_s"] = o["at_s"]
    out["osc_peak_fn_n"] = o["peak_fn_n"]
    out["osc_peak_ratio"] = o["peak_ratio"]
    out["sim_time_s"] = doc.get("sim_time_s")
    out["session_wall_s"] = doc.get("wall_time_s")
    out["frames_lost"] = sum(int(r.get("frames_lost") or 0) for r in reps)
    out["git_commit"] = doc.get("git_commit")
    return out


def run_row(row_dir: str, build: str, cpu: int | None = None, keep_logs: bool = False,
            worker: str = "") -> dict:
    """Run the row in row_dir in this process; returns its result (also written to result.json,
    except for a session that was interrupted or could not be set up: status 'interrupted' /
    'error', no result.json, so that the next run redoes it)."""
    t0 = time.monotonic()
    t_start = time.time()
    row = read_json(os.path.join(row_dir, "row.json"))
    if row is None:
        return {"status": "error", "error": f"{row_dir}/row.json is missing or unreadable", "worker": worker}
    base = {"row_id": row["row_id"], "index": row["index"], "seed": row["seed"]} | row["values"]
    worker = worker or f"{socket.gethostname()}:{os.getpid()}"
    session = os.path.join(row_dir, "session")
    for f in ("result.json",):
        if os.path.exists(os.path.join(row_dir, f)):
            os.remove(os.path.join(row_dir, f))
    if os.path.exists(session):
        shutil.rmtree(session)  # half-written or stale: redone whole
    try:
        sc = runner_cli.load_scenario(os.path.join(row_dir, "scenario.toml"))
        if cpu is not None and sc.timing.get("cpu") == "auto" and sc.timing["mode"] == "lockstep":
            sc.timing["cpu"] = str(cpu)  # not part of the result: lockstep is bit-reproducible
        with redirect_stdout(io.StringIO()):
            doc = runner_cli.run_session(sc, session, build, no_build=True, force=False, quiet=True)
    except runner_cli.scenario.ScenarioError as e:
        return base | {"status": "error", "error": f"bad scenario: {e}", "worker": worker}
    except runner_cli.SetupError as e:
        return base | {"status": "error", "error": f"session set-up failed: {e}", "worker": worker}
    fail = doc.get("failure") or {}
    if fail.get("process") == "runner" and "interrupted" in str(fail.get("reason", "")):
        return base | {"status": "interrupted", "error": fail["reason"], "worker": worker}
    res = base | figures(doc, session, float(sc.task["force_n"]))
    res["status"] = "passed" if res["passed"] else "failed"
    if not keep_logs:
        for f in LOGS:
            p = os.path.join(session, f)
            if os.path.exists(p):
                os.remove(p)
    res["row_wall_s"] = time.monotonic() - t0
    res["t_start"], res["t_end"] = t_start, t_start + res["row_wall_s"]  # wall clock, for the engine's figures
    res["worker"] = worker
    res["host"] = socket.gethostname()
    res["spec_hash"] = row["spec_hash"]
    write_json_atomic(os.path.join(row_dir, "result.json"), res)
    return res


def main(argv: list[str]) -> int:
    """`python -m hil.campaign _row ROW_DIR --build B [--cpu N] [--worker NAME] [--keep-logs]`:
    one row in a fresh process (the Dask engine's task runs this: the session supervisor needs
    the main thread of its process for its signal handlers).  Prints the result as JSON."""
    import argparse
    ap = argparse.ArgumentParser(prog="hil.campaign _row")
    ap.add_argument("row_dir")
    ap.add_argument("--build", required=True)
    ap.add_argument("--cpu", type=int)
    ap.add_argument("--worker", default="")
    ap.add_argument("--keep-logs", action="store_true")
    a = ap.parse_args(argv)
    res = run_row(a.row_dir, a.build, a.cpu, a.keep_logs, a.worker)
    sys.stdout.write("CAMPAIGN-RESULT " + json.dumps(res) + "\n")
    return 0


def serve(argv: list[str]) -> int:
    """`python -m hil.campaign _serve --build B`: rows one after the other, each a JSON line
    {row_dir, cpu, worker, keep_logs} on stdin, each answered by a `CAMPAIGN-RESULT {json}` line
    on stdout; ends at the end of stdin.  The Dask engine's worker threads each keep one."""
    import argparse
    ap = argparse.ArgumentParser(prog="hil.campaign _serve")
    ap.add_argument("--build", required=True)
    a = ap.parse_args(argv)
    out = sys.stdout
    for ln in sys.stdin:
        if not ln.strip():
            continue
        job = json.loads(ln)
        try:
            res = run_row(job["row_dir"], a.build, job.get("cpu"), bool(job.get("keep_logs")), job.get("worker", ""))
        except Exception as e:  # the row is an error; the server goes on
            res = {"row_id": os.path.basename(job["row_dir"]), "status": "error",
                   "error": f"{type(e).__name__}: {e}", "worker": job.get("worker", "")}
        out.write("CAMPAIGN-RESULT " + json.dumps(res) + "\n")
        out.flush()
    return 0
