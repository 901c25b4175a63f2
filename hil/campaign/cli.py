"""python -m hil.campaign: run a campaign of HIL sessions (docs/campaigns.md).

usage: python -m hil.campaign run CAMPAIGN.toml|DIR [--out DIR] [--engine local|dask] [--workers N]
                                  [--scheduler tcp://HOST:PORT] [--build B] [--no-build]
                                  [--max-rows K] [--only ROW_ID,...] [--allow-fail] [--quiet]
       python -m hil.campaign check CAMPAIGN.toml [--build B] [--list]
       python -m hil.campaign rerun DIR ROW_ID [--out FOLDER] [--build B] [--no-build]
       python -m hil.campaign summarize DIR

`run` writes DIR/campaign.json (the campaign file), DIR/sessions/<row_id>/ per row, and
DIR/results.csv, DIR/summary.md with plots; run it again on the same DIR to resume (complete rows
are not rerun).  `rerun` runs one row alone into FOLDER (default DIR/reruns/<row_id>) and
compares its figures with the table's row.

Exit status: 0 every session ran and passed (or --allow-fail); 1 a session failed, or a rerun gave
other figures; 2 bad campaign file or usage; 3 set-up failure (build, plant table, engine, a
session that could not start); 130 interrupted.
"""
from __future__ import annotations

import argparse
import datetime
import json
import math
import os
import shutil
import sys
import time

from hil.runner import cli as runner_cli
from hil.runner import procs
from hil.runner.params import ROOT

from . import engine, plant, results, spec
from . import worker as W

META = "campaign.json"
RUNS = "runs.jsonl"
# figures compared by `rerun` (everything the session computes; not the times or the worker)
FIGURES = ("passed", "reps", "rms_fn_first_n", "rms_fn_last_n", "rms_fn_lp_first_n", "rms_fn_lp_last_n",
           "rms_fn_hp_first_n", "rms_fn_hp_last_n", "rms_vt_first_mm_s", "rms_vt_last_mm_s", "peak_fn_n",
           "osc_rms1s_max_n", "osc_rms1s_ratio", "osc_rms1s_at_s", "osc_peak_fn_n", "osc_peak_ratio",
           "faults", "sim_time_s", "frames_lost")


class SetupFailure(RuntimeError):
    pass


def _now() -> str:
    return datetime.datetime.now(datetime.timezone.utc).strftime("%Y-%m-%dT%H:%M:%SZ")


def build_all(build: str, quiet: bool, log_dir: str) -> None:
    """The binaries every transport needs and the plant's table tool, built once."""
    targets = [os.path.join(build, "sim", "plant_info")]
    for role in ("sil", "plant", "firmware"):
        _, t = procs.command(role, build)
        if t:
            targets.append(t)
    os.makedirs(log_dir, exist_ok=True)
    try:
        runner_cli.build(targets, build, os.path.join(log_dir, "build.log"), quiet)
    except runner_cli.SetupError as e:
        raise SetupFailure(str(e)) from None


def _source(arg: str) -> tuple[str, str | None, str | None]:
    """(campaign path, its stored text or None, DIR when arg is a campaign folder)."""
    if os.path.isdir(arg):
        meta = W.read_json(os.path.join(arg, META))
        if meta is None:
            raise spec.CampaignError(f"{arg}: not a campaign folder (no readable {META}); give the campaign file")
        return meta["source"], meta["text"], arg
    return arg, None, None


def _load(path: str, text: str | None, build: str, out: str):
    try:
        return spec.load(path, build, out, text=text)
    except plant.PlantTableError as e:
        raise SetupFailure(str(e)) from None


def _write_inputs(d: str, row: spec.Row) -> str:
    """row.json, scenario.toml and plant.cfg of a row into its folder d."""
    os.makedirs(d, exist_ok=True)
    text, cfg = spec.row_files(row, d)
    with open(os.path.join(d, "scenario.toml"), "w", encoding="utf-8") as fh:
        fh.write(text)
    if cfg is not None:
        with open(os.path.join(d, "plant.cfg"), "w", encoding="utf-8") as fh:
            fh.write(cfg)
    elif os.path.exists(os.path.join(d, "plant.cfg")):
        os.remove(os.path.join(d, "plant.cfg"))
    W.write_json_atomic(os.path.join(d, "row.json"), {"row_id": row.row_id, "index": row.index, "seed": row.seed,
                                                      "values": row.values, "spec_hash": row.spec_hash})
    return d


def _write_row_inputs(out: str, row: spec.Row) -> str:
    return _write_inputs(os.path.join(out, "sessions", row.row_id), row)


def collect(out: str, c: spec.Campaign, rows: list[spec.Row]) -> list[dict]:
    got = []
    for r in rows:
        res = W.is_complete(os.path.join(out, "sessions", r.row_id), r.spec_hash)
        if res is not None:
            got.append(res)
    return got


def write_outputs(out: str, c: spec.Campaign, rows: list[spec.Row], quiet: bool) -> tuple[list[dict], list[str]]:
    table = collect(out, c, rows)
    files = results.write_table(out, table, c.varied)
    pngs = []
    try:
        pngs = results.plots(out, table, c.varied)
    except Exception as e:  # plots are a convenience: the table is the result
        print(f"campaign: warning: plots failed: {e}", file=sys.stderr)
    runs = []
    if os.path.isfile(os.path.join(out, RUNS)):
        with open(os.path.join(out, RUNS), encoding="utf-8") as fh:
            runs = [json.loads(ln) for ln in fh if ln.strip()]
    meta = W.read_json(os.path.join(out, META)) or {}
    meta |= {"name": c.name, "seed": c.seed, "rows": len(rows), "description": c.description,
             "source": meta.get("source", c.path)}
    with open(os.path.join(out, "summary.md"), "w", encoding="utf-8") as fh:
        fh.write(results.summary_md(meta, table, c.varied, runs, pngs))
    return table, files + ["summary.md"] + pngs


def _line(res: dict, done: int, total: int, t0: float) -> str:
    f = lambda k, fmt="{:.3f}": "—" if res.get(k) is None else fmt.format(res[k])  # noqa: E731
    el = time.monotonic() - t0
    eta = el / done * (total - done) if done else 0.0
    head = f"[{done:>{len(str(total))}}/{total}] {res.get('row_id', '?')} {res.get('status', '?'):<7}"
    if res.get("status") in ("error", "interrupted"):
        return f"{head} {res.get('error', '')}"
    return (f"{head} rms fn {f('rms_fn_first_n')}/{f('rms_fn_last_n')} N  max 1-s RMS {f('osc_rms1s_max_n')} N "
            f"({f('osc_rms1s_ratio', '{:.1%}')})  peak/set {f('osc_peak_ratio', '{:.2f}')}  "
            f"{f('row_wall_s', '{:.1f}')} s on {res.get('worker', '?')}   [elapsed {el:.0f} s, eta {eta:.0f} s]")


def cmd_run(a) -> int:
    path, text, folder = _source(a.campaign)
    if not (a.out or folder):
        raise spec.CampaignError("run: --out DIR is required with a campaign file")
    out = os.path.abspath(a.out or folder)
    engine_name = "dask" if a.scheduler else a.engine
    if engine_name == "dask" and not a.scheduler:
        raise spec.CampaignError("run: --engine dask needs --scheduler tcp://HOST:PORT")
    if not a.no_build:
        build_all(a.build, a.quiet, out)
    c, rows = _load(path, text, a.build, out)
    meta = W.read_json(os.path.join(out, META))
    if meta is not None and meta.get("name") != c.name:
        raise spec.CampaignError(f"--out {out}: holds campaign {meta.get('name')!r}, not {c.name!r}; choose another folder")
    if meta is None and os.path.isdir(out) and [f for f in os.listdir(out) if f != "build.log"]:
        raise spec.CampaignError(f"--out {out}: folder is not empty and holds no campaign; choose an empty or new folder")
    os.makedirs(out, exist_ok=True)
    W.write_json_atomic(os.path.join(out, META), {"name": c.name, "source": c.path, "text": c.text, "seed": c.seed,
                                                  "rows": len(rows), "varied": c.varied,
                                                  "created_utc": (meta or {}).get("created_utc", _now())})
    only = None
    if a.only:
        only = [s.strip() for s in a.only.split(",") if s.strip()]
        ids = {r.row_id for r in rows}
        bad = [s for s in only if s not in ids]
        if bad:
            raise spec.CampaignError(f"--only: no row {', '.join(bad)} in campaign {c.name} "
                                     f"(rows {rows[0].row_id} .. {rows[-1].row_id})")
    pending, complete = [], 0
    for r in rows:
        d = os.path.join(out, "sessions", r.row_id)
        if only is not None:
            if r.row_id in only:
                pending.append(_write_row_inputs(out, r))
            continue
        if W.is_complete(d, r.spec_hash) is not None:
            complete += 1
            continue
        pending.append(_write_row_inputs(out, r))
    left_after = 0
    if a.max_rows is not None and len(pending) > a.max_rows:
        left_after = len(pending) - a.max_rows
        pending = pending[:a.max_rows]
    workers = a.workers or len(os.sched_getaffinity(0))
    say = (lambda m: None) if a.quiet else (lambda m: print(m, flush=True))
    say(f"campaign {c.name}: {len(rows)} rows, {complete} complete, {len(pending)} to run"
        + (f" ({left_after} more left for a later run: --max-rows)" if left_after else "")
        + f"; engine {engine_name}" + (f" ({a.scheduler})" if a.scheduler else f", {workers} worker(s)")
        + f"; folder {out}")
    got: list[dict] = []
    t_setup = time.monotonic()
    clock = {"t0": t_setup, "t0_wall": time.time()}

    def on_start():  # the engine is connected / created: its first row is submitted now
        clock["t0"], clock["t0_wall"] = time.monotonic(), time.time()

    def on_result(res):
        res["t_received"] = time.time()
        got.append(res)
        say(_line(res, len(got), len(pending), clock["t0"]))

    interrupted = False
    nworkers = workers
    try:
        if pending:
            if engine_name == "local":
                nworkers = engine.run_local(pending, a.build, c.keep_logs, workers, on_result, on_start)
            else:
                nworkers = engine.run_dask(pending, a.build, c.keep_logs, a.scheduler, on_result, c.name, on_start)
    except KeyboardInterrupt:
        interrupted = True
        print("campaign: interrupted; finished rows are kept, `run` again resumes", file=sys.stderr)
    except engine.EngineError as e:
        raise SetupFailure(str(e)) from None
    t_end = time.monotonic()
    wall, setup = t_end - clock["t0"], clock["t0"] - t_setup
    t0_wall = clock["t0_wall"]
    ran = [g for g in got if g.get("status") in ("passed", "failed")]
    if ran:
        s = sum(g.get("row_wall_s") or 0.0 for g in ran)
        ideal = s / max(1, min(nworkers, len(ran)))
        rec = {"started_utc": _now(), "engine": engine_name + (f" {a.scheduler}" if a.scheduler else ""),
               "workers": nworkers, "sessions": len(ran), "engine_setup_s": setup,
               "driver_wall_s": wall, "sum_row_wall_s": s,
               "sessions_per_min": len(ran) / wall * 60.0 if wall > 0 else None,
               "overhead_s": wall - ideal, "overhead_pct": (wall - ideal) / ideal * 100.0 if ideal > 0 else None,
               "interrupted": interrupted} | _overhead_split(ran, t0_wall, t0_wall + wall, nworkers)
        with open(os.path.join(out, RUNS), "a", encoding="utf-8") as fh:
            fh.write(json.dumps(rec) + "\n")
        say(f"engine: set-up (pool / cluster connection) {setup:.2f} s, then "
            f"{len(ran)} session(s) in {wall:.1f} s on {nworkers} worker(s): "
            f"{rec['sessions_per_min']:.1f} sessions/min; sum of the rows' times {s:.1f} s, "
            f"overhead {rec['overhead_s']:.1f} s = {rec['overhead_pct']:.1f} % of the sessions' time per worker"
            + (f" (per worker: start {rec['start_s']:.2f} s, hand-overs {rec['handover_s']:.2f} s, "
               f"idle tail {rec['tail_s']:.2f} s)" if "start_s" in rec else ""))
    table, files = write_outputs(out, c, rows, a.quiet)
    say(f"results: {len(table)} of {len(rows)} rows complete; " + ", ".join(os.path.join(out, f) for f in files[:2]))
    if interrupted:
        return 130
    errors = [g for g in got if g.get("status") in ("error", "interrupted")]
    failed = [g for g in got if g.get("status") == "failed"]
    for g in errors:
        print(f"campaign: row {g.get('row_id')}: {g.get('error')}", file=sys.stderr)
    if errors:
        return 3
    if failed and not a.allow_fail:
        print(f"campaign: {len(failed)} session(s) failed: {', '.join(g['row_id'] for g in failed)} "
              "(--allow-fail to exit 0)", file=sys.stderr)
        return 1
    return 0


def _overhead_split(ran: list[dict], t0: float, t1: float, nworkers: int) -> dict:
    """The overhead per worker, split: until its first row started, between its rows, after its
    last row until the driver's end (mean over the workers that ran rows; wall clock)."""
    by: dict[str, list[dict]] = {}
    for g in ran:
        if g.get("t_start") is not None:
            by.setdefault(g.get("worker", "?"), []).append(g)
    if not by:
        return {}
    st, ho, tl = [], [], []
    for rs in by.values():
        rs.sort(key=lambda g: g["t_start"])
        st.append(rs[0]["t_start"] - t0)
        ho.append(sum(b["t_start"] - a["t_end"] for a, b in zip(rs, rs[1:])))
        tl.append(t1 - rs[-1]["t_end"])
    n = len(by)
    return {"start_s": sum(st) / n, "handover_s": sum(ho) / n, "tail_s": sum(tl) / n, "workers_used": n}


def cmd_check(a) -> int:
    if not a.no_build:
        build_all(a.build, True, os.path.join(ROOT, a.build, "campaign"))
    c, rows = _load(a.campaign, None, a.build, None)
    print(f"{c.path}: ok: campaign {c.name}, {len(rows)} rows ({len(c.grid)} grid key(s), "
          f"{len(c.sample)} sampled key(s){f' x {c.n} draws' if c.sample else ''}), every scenario and "
          "plant file accepted")
    if a.list:
        for r in rows:
            print(f"  {r.row_id} seed {r.seed}: " + ", ".join(f"{k} = {results.label(v)}" for k, v in r.values.items()))
    return 0


def _same(a, b) -> bool:
    if isinstance(a, float) and isinstance(b, float):
        return a == b or (math.isnan(a) and math.isnan(b))
    return a == b


def cmd_rerun(a) -> int:
    path, text, folder = _source(a.dir)
    if folder is None:
        raise spec.CampaignError(f"rerun: {a.dir} is not a campaign folder")
    if not a.no_build:
        build_all(a.build, True, folder)
    c, rows = _load(path, text, a.build, folder)
    row = next((r for r in rows if r.row_id == a.row_id), None)
    if row is None:
        raise spec.CampaignError(f"rerun: no row {a.row_id} in campaign {c.name} (rows {rows[0].row_id} .. {rows[-1].row_id})")
    src = os.path.join(folder, "sessions", row.row_id)
    dst = os.path.abspath(a.out or os.path.join(folder, "reruns", row.row_id))
    if os.path.exists(dst):
        shutil.rmtree(dst)
    _write_inputs(dst, row)
    print(f"rerun of {row.row_id} ({', '.join(f'{k} = {results.label(v)}' for k, v in row.values.items())}) in {dst}")
    res = W.run_row(dst, a.build, None, True, "rerun")
    if res.get("status") in ("error", "interrupted"):
        print(f"campaign: rerun {row.row_id}: {res.get('error')}", file=sys.stderr)
        return 3
    print(_line(res, 1, 1, time.monotonic() - (res.get("row_wall_s") or 0)))
    old = W.is_complete(src, row.spec_hash)
    if old is None:
        print(f"rerun: the campaign has no complete result for {row.row_id} to compare with")
        return 0 if res["passed"] else 1
    diff = [k for k in FIGURES if not _same(old.get(k), res.get(k))]
    if diff:
        for k in diff:
            print(f"  differs: {k}: table {old.get(k)!r}, rerun {res.get(k)!r}")
        print(f"rerun {row.row_id}: DIFFERENT figures ({len(diff)} of {len(FIGURES)})")
        return 1
    print(f"rerun {row.row_id}: the same figures as the table ({len(FIGURES)} compared, bit for bit)")
    return 0


def cmd_summarize(a) -> int:
    path, text, folder = _source(a.dir)
    if folder is None:
        raise spec.CampaignError(f"summarize: {a.dir} is not a campaign folder")
    c, rows = _load(path, text, a.build, folder)
    table, files = write_outputs(folder, c, rows, False)
    print(f"{len(table)} of {len(rows)} rows complete; " + ", ".join(os.path.join(folder, f) for f in files))
    return 0


def main(argv: list[str] | None = None) -> int:
    argv = sys.argv[1:] if argv is None else argv
    if argv[:1] == ["_row"]:
        return W.main(argv[1:])
    if argv[:1] == ["_serve"]:
        return W.serve(argv[1:])
    ap = argparse.ArgumentParser(prog="python -m hil.campaign", description="Campaigns of HIL sessions "
                                 "(docs/campaigns.md).")
    sub = ap.add_subparsers(dest="cmd", required=True)
    b = os.environ.get("BUILD", "build")
    r = sub.add_parser("run", help="run (or resume) a campaign")
    r.add_argument("campaign", help="campaign file (TOML), or a campaign folder to resume")
    r.add_argument("--out", help="campaign folder")
    r.add_argument("--engine", choices=("local", "dask"), default="local")
    r.add_argument("--workers", type=int, help="local pool size (default: the number of CPUs)")
    r.add_argument("--scheduler", help="tcp://HOST:PORT of an existing Dask scheduler (implies --engine dask)")
    r.add_argument("--build", default=b)
    r.add_argument("--no-build", action="store_true")
    r.add_argument("--max-rows", type=int, help="run at most K of the pending rows (the rest: a later run)")
    r.add_argument("--only", help="run (again) only these rows: ROW_ID[,ROW_ID...]")
    r.add_argument("--allow-fail", action="store_true", help="exit 0 even when sessions failed")
    r.add_argument("--quiet", action="store_true")
    k = sub.add_parser("check", help="validate a campaign file (every row) without running it")
    k.add_argument("campaign")
    k.add_argument("--build", default=b)
    k.add_argument("--no-build", action="store_true")
    k.add_argument("--list", action="store_true", help="list the rows")
    rr = sub.add_parser("rerun", help="run one row alone and compare with the table")
    rr.add_argument("dir")
    rr.add_argument("row_id")
    rr.add_argument("--out")
    rr.add_argument("--build", default=b)
    rr.add_argument("--no-build", action="store_true")
    s = sub.add_parser("summarize", help="rewrite results.csv, summary.md and the plots of a campaign folder")
    s.add_argument("dir")
    s.add_argument("--build", default=b)
    a = ap.parse_args(argv)
    try:
        if a.cmd == "run":
            if a.workers is not None and a.workers < 1:
                raise spec.CampaignError(f"--workers {a.workers}: expected 1 or more")
            if a.max_rows is not None and a.max_rows < 0:
                raise spec.CampaignError(f"--max-rows {a.max_rows}: expected 0 or more")
            return cmd_run(a)
        if a.cmd == "check":
            return cmd_check(a)
        if a.cmd == "rerun":
            return cmd_rerun(a)
        return cmd_summarize(a)
    except spec.CampaignError as e:
        print(f"campaign: bad campaign: {e}", file=sys.stderr)
        return 2
    except SetupFailure as e:
        print(f"campaign: set-up failed: {e}", file=sys.stderr)
        return 3
    except KeyboardInterrupt:
        print("campaign: interrupted", file=sys.stderr)
        return 130
