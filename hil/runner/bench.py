"""Benchmark: the paper's suite (and user outlines) with the ILC off, the paper's literal ILC and the
contour-position ILC, repetitions 1, 10 and 50; the session speed; records the figures.

usage: python -m hil.runner.bench [--build B] [--out DIR] [--doc docs/hil-results.md]
                                  [--transport T] [--suites paper-noilc,paper,paper-path,...]
                                  [--reps N] [--long-reps M --long-suites S,...] [--jobs J]
                                  [--resume] [--no-speed]
                                  [--speed-scenario hil/scenarios/test/short-lcm.toml]

Suites: a folder hil/scenarios/<suite>/ (paper-noilc: ILC off; paper: the paper's literal law,
pinned to ilc_index = 0; paper-path: the contour-position index, pinned to ilc_index = 1;
paper-default: the firmware's defaults), or user-<variant> (user-noilc, user-paper, user-path):
the user outlines of hil/scenarios/user/ with that variant's keys set (the same keys the
paper-* folders pin).  Every scenario is copied into DIR/gen/ with its repetitions set by
--reps (default: the file's), or --long-reps for the suites in --long-suites (their rep 10 is
the same as in a 10-repetition session: lockstep sessions are deterministic); paths in the
copies are made absolute.  Sessions run --jobs at a time (each one is one firmware + one plant
process in lockstep).

The doc: per workpiece and variant the RMS normal-force error at repetitions 1, 10 and 50 (raw,
LP, HP) and the ratios, the best repetition, the tangential-velocity ratio, the peak force of
repetition 1 and the largest after it; the issue-15 targets for the path index (rep 10 / rep 1
≤ 0.30 raw and ≤ 0.15 LP, rep 50 ≤ 1.1 × the best, no peak after rep 1 above rep 1's, vt ratio
≤ 1.10) with what was measured; the learnable floor (hil.runner.ilcfloor) beside the ratios
reached; each suite's own table; lockstep speed.  A suite the firmware refuses is recorded with
the refusal, not skipped silently.  This is a benchmark (`make bench-hil`), never part of
`make test`.
"""
from __future__ import annotations

import argparse
import concurrent.futures
import datetime
import glob
import io
import json
import os
import subprocess
import sys
import tomllib
from contextlib import redirect_stderr, redirect_stdout

import tomli_w

from . import cli, ilcfloor, params, scenario, suite
from .params import ROOT

# what each variant sets on a scenario (the paper-* folders pin the same keys)
VARIANTS = {
    "noilc": {"ilc": {"enabled": False}},
    "paper": {"ilc": {"enabled": True, "gain": 0.5, "memory": 1.0},
              "params": {"ilc_index": 0, "ilc_lead": 0, "ilc_qf_len": 0}},
    "path": {"ilc": {"enabled": True, "gain": 0.5}, "params": {"ilc_index": 1}},
}
SUITES = {"paper-noilc": "ILC off — the baseline (the controller at its best without learning)",
          "paper": "the paper's literal ILC: ilc_index = 0 ((q2, θr) table), g = 0.5, λ = 1 (eqs. 12–15), "
                   "no phase lead, no Q-filter",
          "paper-path": "the contour-position ILC: ilc_index = 1, g = 0.5, the firmware's ilc_cell, "
                        "ilc_lead_ms, ilc_qcut, ilc_rep_floor (docs/ilc-path.md)",
          "paper-default": "the firmware's defaults (whatever ilc_index, λ, lead and Q-filter are by default)",
          "user-noilc": "user outlines (hil/scenarios/user/), ILC off",
          "user-paper": "user outlines, the paper's literal ILC (as the paper suite)",
          "user-path": "user outlines, the contour-position ILC (as paper-path)"}
LABEL = {"paper-noilc": "off", "paper": "paper (literal)", "paper-path": "path",
         "paper-default": "default", "user-noilc": "off", "user-paper": "paper (literal)",
         "user-path": "path"}
OFF = {"paper-noilc", "user-noilc"}
PATH = {"paper-path", "user-path"}
PAPER = {"paper", "user-paper"}
# issue 15's targets for the path index
T_RATIO, T_RATIO_LP, T_LONG, T_VT = 0.30, 0.15, 1.10, 1.10


def _files(name: str) -> list[str]:
    folder = "user" if name.startswith("user-") else name
    return sorted(glob.glob(os.path.join(ROOT, "hil", "scenarios", folder, "*.toml")))


def generate(name: str, src: str, gen_dir: str, reps: int | None) -> str:
    """A copy of scenario src with the suite's variant keys and the repetitions set; paths absolute."""
    with open(src, "rb") as fh:
        data = tomllib.load(fh)
    base = os.path.dirname(os.path.abspath(src))
    for sec, key in (("workpiece", "mjcf"), ("ilc", "table"), ("plant", "config")):
        v = data.get(sec, {}).get(key)
        if isinstance(v, str) and not os.path.isabs(v):
            data[sec][key] = os.path.normpath(os.path.join(base, v))
    if name.startswith("user-"):
        var = VARIANTS[name[len("user-"):]]
        data.setdefault("ilc", {}).update(var.get("ilc", {}))
        if "params" in var:
            data.setdefault("controller", {}).setdefault("params", {}).update(var["params"])
        stem = os.path.splitext(os.path.basename(src))[0]
        data["name"] = f"{name}-{stem}"
    if reps is not None:
        data.setdefault("task", {})["repetitions"] = reps
    os.makedirs(gen_dir, exist_ok=True)
    out = os.path.join(gen_dir, os.path.basename(src))
    with open(out, "wb") as fh:
        tomli_w.dump(data, fh)
    return out


def _session(args: list[str]) -> int:
    r = subprocess.run([sys.executable, "-m", "hil.runner"] + args, stdout=subprocess.DEVNULL,
                       stderr=subprocess.DEVNULL, cwd=ROOT, env=dict(os.environ, PYTHONPATH=ROOT))
    return r.returncode


def run_suites(plan: list[tuple[str, int | None]], out: str, build: str, transport: str | None,
               jobs: int, resume: bool = False) -> dict[str, tuple[list[dict], str | None]]:
    """plan: (suite, repetitions or None). Validates every copy first, builds once, then runs the
    sessions jobs at a time into out/<suite>/<piece>/ (resume: not those that have a report.json
    of a session of the same scenario copy and repetitions)."""
    results: dict[str, tuple[list[dict], str | None]] = {}
    todo = []
    for name, reps in plan:
        gen = os.path.join(out, "gen", name)
        try:
            files = [generate(name, f, gen, reps) for f in _files(name)]
            if not files:
                raise scenario.ScenarioError(f"no scenario files for suite {name}")
            for f in files:
                cli.load_scenario(f, transport)
        except (scenario.ScenarioError, OSError, tomllib.TOMLDecodeError) as e:
            results[name] = ([], f"refused: {e}")
            continue
        results[name] = ([], None)
        for f in files:
            stem = os.path.splitext(os.path.basename(f))[0]
            if resume and _done(os.path.join(out, name, stem), f):
                continue
            a = [f, "--out", os.path.join(out, name, stem), "--build", build, "--force", "--quiet", "--no-build"]
            todo.append(a + (["--transport", transport] if transport else []))
    if todo:
        cli.build(["all"], build, os.path.join(out, "build.log"), True)
        with concurrent.futures.ThreadPoolExecutor(max(1, jobs)) as ex:
            for a, rc in zip(todo, ex.map(_session, todo)):
                print(f"bench-hil: {os.path.relpath(a[2], out)}: exit {rc}", flush=True)
    for name, (_, why) in list(results.items()):
        if not why:
            rows, _ = suite.summarize(os.path.join(out, name))
            results[name] = (rows, None)
    return results


def _done(folder: str, gen: str) -> bool:
    """A finished session of this scenario copy (its repetitions) in folder."""
    try:
        with open(os.path.join(folder, "report.json"), encoding="utf-8") as fh:
            doc = json.load(fh)
        with open(gen, "rb") as fh:
            want = tomllib.load(fh).get("task", {}).get("repetitions")
    except (OSError, ValueError):
        return False
    return want is None or doc["scenario"]["task"].get("repetitions") == want


def _rep_rows(folder: str) -> dict[str, dict]:
    """piece (the session folder's name) -> its complete repetitions, the session's times, passed."""
    out = {}
    for p in sorted(glob.glob(os.path.join(folder, "*", "report.json"))):
        with open(p, encoding="utf-8") as fh:
            doc = json.load(fh)
        reps = [r for r in doc["repetitions"] if r.get("complete", True) and r.get("rms_fn") is not None]
        out[os.path.basename(os.path.dirname(p))] = {
            "folder": os.path.dirname(p), "reps": reps, "first": reps[0] if reps else None,
            "last": reps[-1] if reps else None, "n": len(reps),
            "planned": doc["scenario"]["task"].get("repetitions"),
            "v": doc["scenario"]["task"]["velocity_mm_s"], "sim": doc["sim_time_s"],
            "wall": doc["wall_time_s"], "passed": doc["passed"],
            "faults": sorted({str(f) for r in doc["repetitions"] for f in (r.get("faults") or [])})}
    return out


def _f(x, fmt: str) -> str:
    return "—" if x is None else fmt.format(x)


def _div(a, b):
    return a / b if a is not None and b else None


def metrics_of(d: dict) -> dict:
    """rep 1, 10, 50 rows, ratios, best repetition, vt ratio, peaks, the targets' figures."""
    reps = d["reps"]
    r1 = reps[0]
    at = {k: (reps[k - 1] if len(reps) >= k else None) for k in (10, 50)}
    best = min(reps, key=lambda r: r["rms_fn"])
    peak_after = max((r["peak_fn"] for r in reps[1:] if r.get("peak_fn") is not None), default=None)
    m = {"r1": r1, "r10": at[10], "r50": at[50], "best": best, "best_k": reps.index(best) + 1,
         "peak1": r1.get("peak_fn"), "peak_after": peak_after, "n": len(reps)}
    for k in (10, 50):
        r = at[k]
        m[f"ratio{k}"] = _div(r and r["rms_fn"], r1["rms_fn"])
        m[f"ratio{k}_lp"] = _div(r and r["rms_fn_lp"], r1["rms_fn_lp"])
        m[f"ratio{k}_hp"] = _div(r and r["rms_fn_hp"], r1["rms_fn_hp"])
        m[f"vt{k}"] = _div(r and r["rms_vt"], r1["rms_vt"])
    m["long_vs_best"] = _div(at[50] and at[50]["rms_fn"], best["rms_fn"])
    m["vt_worst"] = max((_div(r["rms_vt"], r1["rms_vt"]) or 0.0) for r in reps[1:]) if len(reps) > 1 else None
    return m


def _tri(r) -> str:
    return "—" if r is None else f"{r['rms_fn']:.3f} / {r['rms_fn_lp']:.3f} / {r['rms_fn_hp']:.3f}"


def _pair(a, b) -> str:
    return f"{_f(a, '{:.3f}')} / {_f(b, '{:.3f}')}"


def per_workpiece(data: dict[str, dict[str, dict]], names: list[str], group: str) -> list[str]:
    """One row per piece and variant: rep 1, 10, 50 (raw / LP / HP) and the ratios."""
    names = [n for n in names if n.startswith("user-") == (group == "user")]
    pieces = sorted({wp for n in names for wp in data.get(n, {})})
    if not pieces:
        return []
    title = "the paper's suite A–F" if group == "paper" else "user outlines (hil/scenarios/user/)"
    lines = [f"## Per workpiece, {title}: ILC off, the paper's literal ILC and the path index", "",
             "RMS normal-force error [N] of repetitions 1, 10 and 50, raw / 0.25 Hz LP / HP; ratio = rep k / "
             "rep 1 (raw / LP); best = the lowest raw RMS of any repetition (its number); rep 50 / best; "
             "vt = tangential-velocity RMS error ratio rep 10 / rep 1 and the worst of any repetition after "
             "the first; peak = the peak normal force of rep 1 and the largest after it [N]; — = not run "
             "that long.", "",
             "| piece | v [mm/s] | ILC | reps | rep 1 | rep 10 | rep 50 | ratio 10 (raw / LP) "
             "| ratio 50 (raw / LP) | best (rep) | rep 50 / best | vt 10 / worst | peak 1 / after | faults |",
             "|---|---|---|---|---|---|---|---|---|---|---|---|---|---|"]
    for wp in pieces:
        for n in names:
            d = data.get(n, {}).get(wp)
            if d is None or d["first"] is None:
                lines.append(f"| {wp} | | {LABEL.get(n, n)} | 0 | not run or no complete repetition "
                             "| | | | | | | | | |")
                continue
            m = metrics_of(d)
            lines.append(
                f"| {wp} | {d['v']:g} | {LABEL.get(n, n)} | {d['n']}/{d['planned']} | {_tri(m['r1'])} | "
                f"{_tri(m['r10'])} | {_tri(m['r50'])} | {_pair(m['ratio10'], m['ratio10_lp'])} | "
                f"{_pair(m['ratio50'], m['ratio50_lp'])} | {m['best']['rms_fn']:.3f} ({m['best_k']}) | "
                f"{_f(m['long_vs_best'], '{:.3f}')} | {_pair(m['vt10'], m['vt_worst'])} | "
                f"{_f(m['peak1'], '{:.1f}')} / {_f(m['peak_after'], '{:.1f}')} | "
                f"{', '.join(map(str, d['faults'])) or '—'} |")
    return lines + [""]


def targets(data: dict[str, dict[str, dict]], names: list[str]) -> list[str]:
    """Issue 15's targets for the path index, per piece: met or the figure."""
    rows = []
    for n in [n for n in names if n in PATH]:
        for wp, d in sorted(data.get(n, {}).items()):
            if d["first"] is None:
                continue
            m = metrics_of(d)
            chk = [(m["ratio10"], T_RATIO), (m["ratio10_lp"], T_RATIO_LP), (m["long_vs_best"], T_LONG),
                   (_div(m["peak_after"], m["peak1"]), 1.0), (m["vt_worst"], T_VT)]
            cells = ["not run" if v is None else (f"{v:.3f}" if v <= lim else f"**{v:.3f}**") for v, lim in chk]
            met = sum(1 for v, lim in chk if v is not None and v <= lim)
            run = sum(1 for v, _ in chk if v is not None)
            rows.append(f"| {wp} | {' | '.join(cells)} | {met} of {run} |")
    if not rows:
        return []
    return ["## Targets of issue 15 for the path index", "",
            f"Rep 10 / rep 1 ≤ {T_RATIO:g} (raw) and ≤ {T_RATIO_LP:g} (LP); rep 50 ≤ {T_LONG:g} × the best "
            "repetition; the peak force after rep 1 never above rep 1's (largest after / rep 1 ≤ 1); the "
            f"tangential-velocity error of any repetition ≤ {T_VT:g} × rep 1's. A figure in bold misses its "
            "limit.", "",
            "| piece | ratio 10 raw | ratio 10 LP | rep 50 / best | peak after / rep 1 | vt worst / rep 1 | met |",
            "|---|---|---|---|---|---|---|"] + rows + [""]


def floor_table(data: dict[str, dict[str, dict]], names: list[str]) -> list[str]:
    """Per piece, from the ILC-off sessions: what any learner on each index could reach at best
    (hil.runner.ilcfloor), beside the ratios the learners reached."""
    lines = []
    cell_mm = params.load_table()["ilc_cell"].default * 1000.0
    for off in [n for n in names if n in OFF]:
        grp = "user-" if off.startswith("user-") else ""
        paper, path = grp + "paper" if grp else "paper", grp + "path" if grp else "paper-path"
        if not lines:
            lines = ["## What any learner could reach: the learnable floor (`python -m hil.runner.ilcfloor`)", "",
                     "From the ILC-off sessions: σ_nr = the error that differs between repetitions of the same "
                     "task (no learner can predict it); not representable = what remains of the repeatable error "
                     "after the best least-squares correction stored on the index, read back as the learner reads "
                     "it: the paper's (q2, θr) grid with the weights of eqs. 7–11, and the path index "
                     f"({cell_mm:g} mm cells along the contour, linear interpolation, nothing learnt in the force "
                     "ramp, the correction passed through the learner's zero-phase Q filter); floor = "
                     "√(σ_nr² + not representable²) / rep 1, an estimate (not a strict bound) of the smallest "
                     "ratio a learner on that index could reach (docs/ilc.md §9, docs/ilc-path.md).", "",
                     "| piece | reps (off) | rms rep 1 [N] | σ_nr [N] (/ rep 1) | not repr., grid [N] | floor, grid "
                     "| not repr., path index [N] | floor, path index | reached rep 10: paper / path "
                     "| reached rep 50: paper / path |",
                     "|---|---|---|---|---|---|---|---|---|---|"]
        for wp, d in sorted(data.get(off, {}).items()):
            try:
                f = ilcfloor.floor(d["folder"], None, [], path_index=True)
            except ilcfloor.FloorError as e:
                lines.append(f"| {wp} | {e} | | | | | | | | |")
                continue
            (_, _, ug), (_, _, up) = f.rows[0], f.rows[-1]
            got = {}
            for n in (paper, path):
                dd = data.get(n, {}).get(wp)
                m = metrics_of(dd) if dd and dd["first"] else {}
                got[n] = (m.get("ratio10"), m.get("ratio50"))
            lines.append(f"| {wp} | {f.reps} | {f.rms1:.3f} | {f.sigma_nr:.3f} ({f.sigma_nr / f.rms1:.3f}) | "
                         f"{ug:.3f} | {f.ratio(ug):.3f} | {up:.3f} | {f.ratio(up):.3f} | "
                         f"{_pair(got[paper][0], got[path][0])} | {_pair(got[paper][1], got[path][1])} |")
    return lines + ([""] if lines else [])


def speed(scen: str, out: str, build: str) -> list[dict]:
    res = []
    for tr in ("loopback", "lcm"):
        d = os.path.join(out, f"speed-{tr}")
        buf = io.StringIO()
        with redirect_stdout(buf), redirect_stderr(buf):
            rc = cli.main([scen, "--out", d, "--build", build, "--force", "--transport", tr, "--quiet"])
        try:
            with open(os.path.join(d, "report.json"), encoding="utf-8") as fh:
                doc = json.load(fh)
            res.append({"transport": doc["transport"], "sim_s": doc["sim_time_s"], "wall_s": doc["wall_time_s"],
                        "speed": doc["speed"], "passed": doc["passed"], "rc": rc})
        except OSError:
            res.append({"transport": tr, "sim_s": None, "wall_s": None, "speed": None, "passed": False, "rc": rc,
                        "error": buf.getvalue()[-300:]})
    return res


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(prog="bench-hil")
    ap.add_argument("--build", default=os.environ.get("BUILD", "build"))
    ap.add_argument("--out", default=os.path.join(ROOT, "sessions", "bench-" + datetime.datetime.now(
        datetime.timezone.utc).strftime("%Y%m%d-%H%M%S")))
    ap.add_argument("--doc", default=os.path.join(ROOT, "docs", "hil-results.md"))
    ap.add_argument("--transport", default=None, help="run the suites on this transport (default: their own)")
    ap.add_argument("--suites", default="paper-noilc,paper,paper-path,user-noilc,user-paper,user-path")
    ap.add_argument("--reps", type=int, default=10, help="repetitions of every session (default 10; 0 = the file's)")
    ap.add_argument("--long-reps", type=int, default=50,
                    help="repetitions of the sessions of --long-suites (default 50; 0 = as --reps)")
    ap.add_argument("--long-suites", default="paper-path,user-path",
                    help="suites run with --long-reps (default: the path index's)")
    ap.add_argument("--jobs", type=int, default=2, help="sessions at a time (default 2)")
    ap.add_argument("--speed-scenario", default=os.path.join(ROOT, "hil", "scenarios", "test", "short-lcm.toml"))
    ap.add_argument("--no-speed", action="store_true", help="skip the speed sessions")
    ap.add_argument("--resume", action="store_true",
                    help="keep the sessions already in --out (a report.json with the same repetitions): "
                         "run only the missing ones, then write the doc from all")
    a = ap.parse_args(argv)
    for k in ("reps", "long_reps"):
        v = getattr(a, k)
        if not 0 <= v <= 100:
            ap.error(f"--{k.replace('_', '-')} {v}: expected 0 (the file's) or 1 .. 100 repetitions")
    names = [s for s in a.suites.split(",") if s]
    bad = [n for n in names if n not in SUITES]
    if bad:
        ap.error(f"--suites: unknown suite(s) {', '.join(bad)}; known: {', '.join(SUITES)}")
    longs = {s for s in a.long_suites.split(",") if s}
    os.makedirs(a.out, exist_ok=True)
    t0 = datetime.datetime.now(datetime.timezone.utc)
    load0 = os.getloadavg()
    plan = [(n, (a.long_reps or a.reps or None) if n in longs else (a.reps or None)) for n in names]
    print("bench-hil: " + ", ".join(f"{n} ({r or 'file'} reps)" for n, r in plan), flush=True)
    results = run_suites(plan, a.out, a.build, a.transport, a.jobs, a.resume)
    sp = []
    if not a.no_speed:
        print("bench-hil: speed", flush=True)
        sp = speed(a.speed_scenario, a.out, a.build)
    load1 = os.getloadavg()
    reps_txt = "; ".join(f"`{n}` {r or 'the file’s'}" for n, r in plan)
    lines = ["# HIL benchmark: ILC off, the paper's literal ILC and the contour-position ILC; session speed", "",
             f"Measured {t0:%Y-%m-%d %H:%M} UTC, commit `{cli.git_commit()}` (+ the working tree of that time), by "
             f"`make bench-hil` (`python -m hil.runner.bench`); sessions in `{os.path.relpath(a.out, ROOT)}`. "
             f"Machine: {os.cpu_count()} cores, load average {load0[0]:.1f} at the start and {load1[0]:.1f} at "
             f"the end (other work was running: wall times are pessimistic). Transport of the suites: "
             f"{a.transport or 'their own'}; lockstep, seed 1; {a.jobs} sessions at a time. Repetitions: "
             f"{reps_txt} (rep 10 of a longer session is the same as that of a 10-repetition one: lockstep "
             "sessions are deterministic). Lockstep sessions are bit-identical across transports, so every "
             "figure but the wall time is the same on each.", "",
             "RMS normal-force error over the tracking phase (docs/report.md), raw and 0.25 Hz low-/high-pass; "
             "the sensor floor is the RMS of measured − true normal force (noise, quantisation, DSP).", ""]
    done = [n for n, (rows, why) in results.items() if not why]
    data = {n: _rep_rows(os.path.join(a.out, n)) for n in done}
    lines += targets(data, done)
    lines += per_workpiece(data, done, "paper")
    lines += per_workpiece(data, done, "user")
    lines += floor_table(data, done)
    for name, (rows, why) in results.items():
        lines += [f"## `{name}`: {SUITES.get(name, name)}", ""]
        if why:
            lines += [f"Not run — {why}", ""]
            continue
        lines += [suite.table(rows), ""]
    if sp:
        lines += ["## Speed (lockstep)", "", f"Scenario `{os.path.relpath(a.speed_scenario, ROOT)}`.", "",
                  "| transport | simulated [s] | wall [s] | × real time | target | met |", "|---|---|---|---|---|---|"]
        for s in sp:
            tgt = 20.0 if s["transport"] == "loopback" else 10.0
            v = s["speed"]
            lines.append(f"| `{s['transport']}` | {s['sim_s'] if s['sim_s'] is None else round(s['sim_s'], 2)} | "
                         f"{s['wall_s'] if s['wall_s'] is None else round(s['wall_s'], 2)} | "
                         f"{'—' if v is None else f'{v:.1f}'} | ≥ {tgt:g}× | {'yes' if v and v >= tgt else '**no**'} |")
        lines += ["", "Wall time counts the whole session (process start, MuJoCo model load, the end) as the "
                  "runner sees it; the firmware's own step time is in its log.", ""]
    # a hand-written "## Findings" section of the previous doc is kept (the tables are regenerated)
    try:
        with open(a.doc, encoding="utf-8") as fh:
            old = fh.read()
        if "\n## Findings" in old:
            lines += [old[old.index("\n## Findings") + 1:].rstrip("\n"), ""]
    except OSError:
        pass
    with open(a.doc, "w", encoding="utf-8") as fh:
        fh.write("\n".join(lines))
    text = "\n".join(targets(data, done) + per_workpiece(data, done, "paper") + per_workpiece(data, done, "user"))
    print(text)
    print(f"bench-hil: {a.doc}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
