"""Benchmark: the paper's suite, with and without ILC, and the session speed; records the figures.

usage: python -m hil.runner.bench [--build B] [--out DIR] [--doc docs/hil-results.md]
                                  [--transport T] [--suites paper-noilc,paper,paper-default]
                                  [--speed-scenario hil/scenarios/test/repro.toml]

Runs every suite (hil/scenarios/<suite>/*.toml) with hil.runner.suite, then one scenario over
the LCM tunnel and in process (loopback) for the speed figures, and writes the doc: per suite
and workpiece the RMS normal-force error at the first and last repetition (raw, LP, HP), the
ratio, the tangential-velocity error, peak force, sensor floor, simulated / wall time; the
targets (default ILC: ratio <= 0.30 and vt ratio <= 1.10 on every workpiece; lockstep >= 20x
real time in process and >= 10x over the LCM tunnel) with what was measured.  A suite the
firmware refuses (e.g. no ILC parameters yet) is recorded with the refusal, not skipped silently.
This is a benchmark (`make bench-hil`), never part of `make test`.
"""
from __future__ import annotations

import argparse
import datetime
import glob
import io
import json
import os
import sys
from contextlib import redirect_stderr, redirect_stdout

from . import cli, ilcfloor, scenario, suite
from .params import ROOT

SUITES = {"paper-noilc": "ILC off — the baseline (the controller at its best without learning)",
          "paper": "the paper's literal ILC: g = 0.5, λ = 1 (eqs. 12–15), no phase lead, no Q-filter",
          "paper-default": "the project's default ILC (the firmware's ilc_* defaults: memory λ, phase "
                           "lead, Q-filter; docs/ilc.md)"}


def run_suite(name: str, out: str, build: str, transport: str | None, built: bool) -> tuple[list[dict], str | None]:
    files = sorted(glob.glob(os.path.join(ROOT, "hil", "scenarios", name, "*.toml")))
    try:
        for f in files:
            cli.load_scenario(f, transport)
    except scenario.ScenarioError as e:
        return [], f"refused: {e}"
    args = ["--build", build, "--out", os.path.join(out, name)] + (["--no-build"] if built else [])
    if transport:
        args += ["--transport", transport]
    suite.main(args + files)
    rows, _ = suite.summarize(os.path.join(out, name))
    return rows, None


def _rep_rows(folder: str) -> dict[str, dict]:
    """workpiece -> {first, last repetition rows of report.json, the session's times, passed}."""
    out = {}
    for p in sorted(glob.glob(os.path.join(folder, "*", "report.json"))):
        with open(p, encoding="utf-8") as fh:
            doc = json.load(fh)
        reps = [r for r in doc["repetitions"] if r.get("complete", True) and r.get("rms_fn") is not None]
        wp = doc["scenario"]["workpiece"].get("name") or doc["scenario"]["name"]
        out[wp] = {"folder": os.path.dirname(p), "first": reps[0] if reps else None, "last": reps[-1] if reps else None, "n": len(reps),
                   "planned": doc["scenario"]["task"].get("repetitions"),
                   "v": doc["scenario"]["task"]["velocity_mm_s"], "sim": doc["sim_time_s"],
                   "wall": doc["wall_time_s"], "passed": doc["passed"],
                   "peak": max((r.get("peak_fn") for r in doc["repetitions"] if r.get("peak_fn") is not None),
                               default=None),
                   "faults": sorted({str(f) for r in doc["repetitions"] for f in (r.get("faults") or [])})}
    return out


def _f(x, fmt: str) -> str:
    return "—" if x is None else fmt.format(x)


def per_workpiece(out: str, names: list[str]) -> list[str]:
    """One table per workpiece: the ILC-off baseline and each ILC setting side by side (issue 6)."""
    data = {n: _rep_rows(os.path.join(out, n)) for n in names}
    label = {"paper-noilc": "off", "paper": "λ = 1 (paper)", "paper-default": "default"}
    pieces = sorted({wp for d in data.values() for wp in d})
    lines = ["## Per workpiece: ILC off, the paper's λ = 1 and the default, side by side", "",
             "Repetition 1 and the last complete repetition (10 when the session ran all 10); raw / "
             "0.25 Hz LP / HP RMS normal-force error [N]; ratio = last / first (raw, LP); tangential-"
             "velocity RMS error first → last [mm/s] and its ratio; peak normal force over all "
             "repetitions [N]; sensor floor = RMS(measured − true normal force) of the last repetition, "
             "beside the last repetition's absolute RMS; last vs off = the last repetition's raw RMS "
             "over the ILC-off session's; simulated / wall time of the session [s].", "",
             "| piece | v [mm/s] | ILC | reps | rms fn rep 1 (raw / LP / HP) | rms fn last (raw / LP / HP) "
             "| sensor floor | ratio raw | ratio LP | last vs off | rms vt 1 → last | vt ratio | peak fn "
             "| sim / wall [s] | faults |",
             "|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|"]
    for wp in pieces:
        off = data.get("paper-noilc", {}).get(wp)
        for n in names:
            d = data[n].get(wp)
            if d is None or d["first"] is None:
                lines.append(f"| {wp} | | {label.get(n, n)} | 0 | not run or no complete repetition "
                             "| | | | | | | | | | |")
                continue
            a, b = d["first"], d["last"]
            tri = lambda r: f"{r['rms_fn']:.3f} / {r['rms_fn_lp']:.3f} / {r['rms_fn_hp']:.3f}"  # noqa: E731
            ratio = b["rms_fn"] / a["rms_fn"] if a["rms_fn"] else None
            ratio_lp = b["rms_fn_lp"] / a["rms_fn_lp"] if a["rms_fn_lp"] else None
            vs_off = (b["rms_fn"] / off["last"]["rms_fn"]) if off and off["last"] and off["last"]["rms_fn"] else None
            vtr = b["rms_vt"] / a["rms_vt"] if a["rms_vt"] else None
            lines.append(
                f"| {wp} | {d['v']:g} | {label.get(n, n)} | {d['n']}/{d['planned']} | {tri(a)} | {tri(b)} | "
                f"{_f(b.get('rms_fn_sensor'), '{:.3f}')} | {_f(ratio, '{:.3f}')} | {_f(ratio_lp, '{:.3f}')} | "
                f"{_f(vs_off, '{:.3f}')} | {a['rms_vt'] * 1e3:.2f} → {b['rms_vt'] * 1e3:.2f} | {_f(vtr, '{:.3f}')} | "
                f"{_f(d['peak'], '{:.1f}')} | {d['sim']:.0f} / {d['wall']:.1f} | "
                f"{', '.join(map(str, d['faults'])) or '—'} |")
    return lines + [""]


FLOOR_PATH_MM = 0.25  # the finer index the floor table compares the paper's grid with


def floor_table(out: str, names: list[str]) -> list[str]:
    """Per workpiece, from the ILC-off sessions: what any learner on the table could reach at best
    (hil.runner.ilcfloor), beside the ratios the learners reached."""
    if "paper-noilc" not in names:
        return []
    data = {n: _rep_rows(os.path.join(out, n)) for n in names}
    lines = ["## What any learner could reach: the learnable floor (`python -m hil.runner.ilcfloor`)", "",
             "From the ILC-off sessions: σ_nr = the error that differs between repetitions of the same task "
             "(no learner can predict it); not representable = what remains of the repeatable error after "
             "the best least-squares correction stored on the paper's (q2, θr) grid with its read-back "
             f"weights (eqs. 7–11), and on a {FLOOR_PATH_MM:g} mm path-length table for comparison; floor = "
             "√(σ_nr² + not representable²) / rep 1, an estimate (not a strict bound) of the smallest ratio "
             "any learner on that index could reach (docs/ilc.md §9).", "",
             "| piece | rms rep 1 [N] | σ_nr [N] (/ rep 1) | not representable, grid [N] | floor, grid | "
             f"not representable, {FLOOR_PATH_MM:g} mm path [N] | floor, path | ratio reached: λ = 1 / default |",
             "|---|---|---|---|---|---|---|---|"]
    for wp, off in sorted(data["paper-noilc"].items()):
        try:
            f = ilcfloor.floor(off["folder"], None, [FLOOR_PATH_MM])
        except ilcfloor.FloorError as e:
            lines.append(f"| {wp} | {e} | | | | | | |")
            continue
        (_, _, ug), (_, _, up) = f.rows
        got = []
        for n in ("paper", "paper-default"):
            d = data.get(n, {}).get(wp)
            got.append(_f(d["last"]["rms_fn"] / d["first"]["rms_fn"] if d and d["first"] and d["first"]["rms_fn"]
                          else None, "{:.3f}"))
        lines.append(f"| {wp} | {f.rms1:.3f} | {f.sigma_nr:.3f} ({f.sigma_nr / f.rms1:.3f}) | {ug:.3f} | "
                     f"{f.ratio(ug):.3f} | {up:.3f} | {f.ratio(up):.3f} | {' / '.join(got)} |")
    return lines + [""]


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
    ap.add_argument("--suites", default="paper-noilc,paper,paper-default")
    ap.add_argument("--speed-scenario", default=os.path.join(ROOT, "hil", "scenarios", "test", "short-lcm.toml"))
    a = ap.parse_args(argv)
    os.makedirs(a.out, exist_ok=True)
    t0 = datetime.datetime.now(datetime.timezone.utc)
    load0 = os.getloadavg()
    results = {}
    built = False
    for name in [s for s in a.suites.split(",") if s]:
        print(f"bench-hil: suite {name}", flush=True)
        results[name] = run_suite(name, a.out, a.build, a.transport, built)
        built = True
    print("bench-hil: speed", flush=True)
    sp = speed(a.speed_scenario, a.out, a.build)
    load1 = os.getloadavg()
    lines = ["# HIL benchmark: the paper's suite and the session speed", "",
             f"Measured {t0:%Y-%m-%d %H:%M} UTC, commit `{cli.git_commit()}`, by `make bench-hil` "
             f"(`python -m hil.runner.bench`); sessions in `{os.path.relpath(a.out, ROOT)}`. "
             f"Machine: {os.cpu_count()} cores, load average {load0[0]:.1f} at the start and {load1[0]:.1f} at "
             f"the end (other work was running: wall times are pessimistic). Transport of the suites: "
             f"{a.transport or 'their own (the LCM tunnel)'}; lockstep, seed 1. Lockstep sessions are "
             f"bit-identical across transports, so every figure but the wall time is the same on each.", "",
             "RMS normal-force error over the tracking phase (docs/report.md), first and last (10th) "
             "repetition, raw and 0.25 Hz low-/high-pass; ratio = last / first; the sensor floor is the "
             "RMS of measured − true normal force (noise, quantisation, DSP).", ""]
    done = [n for n, (rows, why) in results.items() if not why]
    if done:
        lines += per_workpiece(a.out, done)
        lines += floor_table(a.out, done)
    for name, (rows, why) in results.items():
        lines += [f"## `{name}`: {SUITES.get(name, name)}", ""]
        if why:
            lines += [f"Not run — {why}", ""]
            continue
        lines += [suite.table(rows), ""]
        if name == "paper-default" and rows:
            ok = [r for r in rows if r["ratio"] is not None and r["ratio"] <= 0.30 and
                  r["vt ratio"] is not None and r["vt ratio"] <= 1.10]
            lines += [f"Target (ratio ≤ 0.30 and vt ratio ≤ 1.10 on every workpiece): met on {len(ok)} of "
                      f"{len(rows)} ({', '.join(r['workpiece'] for r in ok) or 'none'}).", ""]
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
    print(f"bench-hil: {a.doc}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
