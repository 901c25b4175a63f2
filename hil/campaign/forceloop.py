"""Benchmark: the force loop of issue 14 (`make bench-force-loop`; figures, never part of `make test`).

usage: python -m hil.campaign.forceloop [--build B] [--out DIR] [--resume] [--workers N]

Runs hil/campaigns/force-loop.toml (nominal plant) and force-loop-degraded.toml (2x backlash and
1.5x breakaway friction on both joints) on the local pool: the 12 workpieces of the robustness
campaign x the shipped controller and the session-4 baseline (no joint damping, kp_v 1200, no Stribeck hump), one
repetition, ILC off.  Prints one table per plant and the issue-14 targets, each as met / not met
with the measured figure:
  - no self-excited oscillation: max 1-s sliding RMS of the normal-force error after the first
    0.5 s of contact <= 5 % of the set-point, peak force <= 1.5x the set-point;
  - repetition 1 RMS <= 2 % of the set-point on every suite workpiece (A-F);
  - degraded plant <= 1.5x the nominal plant (repetition-1 RMS, per workpiece);
  - tangential-velocity error not worse than the baseline's.
Exit status 0 when the campaigns ran (whether or not the targets are met: the figures are the
output), 1 when a session could not be run.
"""
from __future__ import annotations

import argparse
import csv
import os
import shutil
import subprocess
import sys

from hil.runner.params import ROOT

SUITE = ("A", "B", "C", "D", "E", "F")
PLANTS = (("nominal", "force-loop.toml"), ("degraded", "force-loop-degraded.toml"))


def _run(campaign: str, out: str, build: str, workers: int, resume: bool) -> dict:
    if not resume:
        shutil.rmtree(out, ignore_errors=True)
    r = subprocess.run([sys.executable, "-m", "hil.campaign", "run", campaign, "--out", out, "--build", build,
                        "--no-build", "--quiet", "--allow-fail", "--workers", str(workers)], cwd=ROOT,
                       env=dict(os.environ, PYTHONPATH=ROOT), capture_output=True, text=True)
    if r.returncode != 0:
        raise SystemExit(f"bench-force-loop: {campaign}: exit {r.returncode}\n{r.stderr}")
    rows: dict = {}
    with open(os.path.join(out, "results.csv"), newline="", encoding="utf-8") as fh:
        for x in csv.DictReader(fh):
            rows[(x["workpiece"], x["controller"])] = x
    return rows


def _f(x: dict | None, k: str) -> float | None:
    if x is None or x.get(k) in (None, ""):
        return None
    return float(x[k])


def _s(v: float | None, fmt: str = ".3f") -> str:
    return "-" if v is None else format(v, fmt)


def table(rows: dict, fset: float) -> list[str]:
    pieces = list(dict.fromkeys(w for w, _ in rows))
    out = ["| workpiece | controller | status | faults | rms rep 1 [N] | max 1-s RMS [N] (% set-point) | "
           "peak after 0.5 s [N] (x set-point) | rms vt [mm/s] |",
           "|---|---|---|---|---|---|---|---|"]
    for w in pieces:
        for c in ("shipped", "baseline"):
            x = rows.get((w, c))
            if x is None:
                continue
            o, p = _f(x, "osc_rms1s_max_n"), _f(x, "osc_peak_fn_n")
            out.append(f"| {w} | {c} | {x['status']} | {x.get('faults') or '-'} | {_s(_f(x, 'rms_fn_first_n'))} | "
                       f"{_s(o)} ({_s(None if o is None else o / fset * 100, '.1f')} %) | "
                       f"{_s(p, '.1f')} ({_s(None if p is None else p / fset, '.2f')}) | "
                       f"{_s(_f(x, 'rms_vt_first_mm_s'), '.2f')} |")
    return out


def verdicts(res: dict, fset: float) -> list[str]:
    out = []

    def line(name, ok, worst):
        out.append(f"- {name}: {'met' if ok else 'NOT met'} ({worst})")

    for plant, rows in res.items():
        sh = {w: x for (w, c), x in rows.items() if c == "shipped"}
        o = {w: _f(x, "osc_rms1s_max_n") for w, x in sh.items()}
        p = {w: _f(x, "osc_peak_fn_n") for w, x in sh.items()}
        bad = [w for w, x in sh.items() if x["status"] != "passed" or x.get("faults")]
        wo = max(o, key=lambda w: o[w] if o[w] is not None else 1e9)
        wp = max(p, key=lambda w: p[w] if p[w] is not None else 1e9)
        line(f"{plant}: every session passed without a fault", not bad, "all passed" if not bad else ", ".join(bad))
        nbad = [w for w in o if o[w] is None or o[w] > 0.05 * fset]
        line(f"{plant}: max 1-s sliding RMS <= 5 % of the set-point on every workpiece", not nbad,
             f"{len(o) - len(nbad)} of {len(o)} within; worst {wo} {_s(o[wo])} N = {_s(o[wo] / fset * 100, '.1f')} %")
        pbad = [w for w in p if p[w] is None or p[w] > 1.5 * fset]
        line(f"{plant}: peak force <= 1.5x the set-point on every workpiece", not pbad,
             f"{len(p) - len(pbad)} of {len(p)} within; worst {wp} {_s(p[wp], '.1f')} N = {_s(p[wp] / fset, '.2f')}x")
        vt = [(w, _f(x, "rms_vt_first_mm_s"), _f(rows.get((w, "baseline")), "rms_vt_first_mm_s")) for w, x in sh.items()]
        vbad = [w for w, a, b in vt if a is None or b is None or a > b * 1.0001]
        line(f"{plant}: tangential-velocity error not worse than the baseline's", not vbad,
             "worse on " + ", ".join(vbad) if vbad else "better or equal on all " + str(len(vt)))
    nom = {w: _f(x, "rms_fn_first_n") for (w, c), x in res["nominal"].items() if c == "shipped"}
    r1 = {w: nom.get(w) for w in SUITE}
    rbad = [w for w, v in r1.items() if v is None or v > 0.02 * fset]
    line("nominal: repetition-1 RMS <= 2 % of the set-point on A-F", not rbad,
         ", ".join(f"{w} {_s(v)}" for w, v in r1.items()) + f" N; limit {0.02 * fset:.2f} N")
    deg = {w: _f(x, "rms_fn_first_n") for (w, c), x in res["degraded"].items() if c == "shipped"}
    ratios = {w: deg[w] / nom[w] for w in nom if nom.get(w) and deg.get(w) is not None}
    dbad = [w for w, q in ratios.items() if q > 1.5]
    line("degraded <= 1.5x nominal (repetition-1 RMS) on every workpiece", not dbad,
         ", ".join(f"{w} {q:.2f}" for w, q in ratios.items()))
    return out


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(prog="hil.campaign.forceloop")
    ap.add_argument("--build", default=os.environ.get("BUILD", "build"))
    ap.add_argument("--out", help="folder for the two campaign folders (default $(BUILD)/bench-force-loop)")
    ap.add_argument("--workers", type=int, default=min(2, os.cpu_count() or 1))
    ap.add_argument("--resume", action="store_true", help="keep finished rows of an earlier run")
    ap.add_argument("--force-n", type=float, default=20.0, help="the campaigns' set-point [N] (for the %% figures)")
    a = ap.parse_args(argv)
    out = os.path.abspath(a.out or os.path.join(ROOT, a.build, "bench-force-loop"))
    os.makedirs(out, exist_ok=True)
    res = {}
    for plant, f in PLANTS:
        print(f"bench-force-loop: {plant} plant: hil/campaigns/{f} -> {out}/{plant}", flush=True)
        res[plant] = _run(os.path.join(ROOT, "hil", "campaigns", f), os.path.join(out, plant), a.build,
                          a.workers, a.resume)
    text = []
    for plant, rows in res.items():
        text += [f"### {plant} plant (one repetition, ILC off, {a.force_n:g} N, 20 mm/s)", ""] + table(rows, a.force_n) + [""]
    text += ["### issue 14 targets (shipped controller)", ""] + verdicts(res, a.force_n)
    print("\n".join(text))
    with open(os.path.join(out, "force-loop.md"), "w", encoding="utf-8") as fh:
        fh.write("\n".join(text) + "\n")
    return 0


if __name__ == "__main__":
    sys.exit(main())
