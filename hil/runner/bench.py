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

from . import cli, scenario, suite
from .params import ROOT

SUITES = {"paper-noilc": "ILC off — the baseline (the controller at its best without learning)",
          "paper": "the paper's literal ILC: g = 0.5, λ = 1 (eqs. 12–15)",
          "paper-default": "the project's default ILC memory (the firmware's ilc_lambda default)"}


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
