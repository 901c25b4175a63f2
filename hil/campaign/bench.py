"""Benchmark: campaign throughput (`make bench-campaign`; figures, never part of `make test`).

usage: python -m hil.campaign.bench [--build B] [--out DIR] [--campaign hil/campaigns/bench.toml]

Runs the same campaign (8 sessions) three times into fresh folders: on the local pool with 1 and
with 2 workers, and on a localhost Dask cluster of a scheduler and two workers (separate
processes).  Prints per engine: sessions per minute, the driver's wall time, the sum of the
rows' times, and the engine's overhead = driver wall time - (sum of the rows' times / workers),
in % of the latter (issue 14: <= 5 %).  Checks that every engine gave the same figures.
"""
from __future__ import annotations

import argparse
import csv
import json
import os
import shutil
import subprocess
import sys

from hil.runner.params import ROOT

from .localcluster import LocalCluster

SAME = ("seed", "rms_fn_first_n", "rms_vt_first_mm_s", "peak_fn_n", "osc_rms1s_max_n", "osc_peak_fn_n")


def run(campaign: str, out: str, build: str, extra: list[str]) -> dict:
    shutil.rmtree(out, ignore_errors=True)
    r = subprocess.run([sys.executable, "-m", "hil.campaign", "run", campaign, "--out", out, "--build", build,
                        "--no-build", "--quiet", "--allow-fail"] + extra, cwd=ROOT,
                       env=dict(os.environ, PYTHONPATH=ROOT), capture_output=True, text=True)
    if r.returncode != 0:
        raise SystemExit(f"bench-campaign: {' '.join(extra)}: exit {r.returncode}\n{r.stderr}")
    with open(os.path.join(out, "runs.jsonl"), encoding="utf-8") as fh:
        rec = json.loads(fh.read().splitlines()[-1])
    with open(os.path.join(out, "results.csv"), newline="", encoding="utf-8") as fh:
        rec["rows"] = {x["row_id"]: x for x in csv.DictReader(fh)}
    return rec


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(prog="hil.campaign.bench")
    ap.add_argument("--build", default=os.environ.get("BUILD", "build"))
    ap.add_argument("--out", help="folder for the three campaign folders (default $(BUILD)/campaign-bench)")
    ap.add_argument("--campaign", default=os.path.join(ROOT, "hil", "campaigns", "bench.toml"))
    a = ap.parse_args(argv)
    out = os.path.abspath(a.out or os.path.join(ROOT, a.build, "campaign-bench"))
    os.makedirs(out, exist_ok=True)
    # the plant table tool and binaries are there (make bench-campaign builds them); check once
    r = subprocess.run([sys.executable, "-m", "hil.campaign", "check", a.campaign, "--build", a.build],
                       cwd=ROOT, env=dict(os.environ, PYTHONPATH=ROOT), capture_output=True, text=True)
    if r.returncode != 0:
        print(r.stderr, file=sys.stderr)
        return r.returncode
    res = {}
    print(f"bench-campaign: {a.campaign} ({os.cpu_count()} CPUs, load average "
          f"{' '.join(f'{x:.2f}' for x in os.getloadavg())})", flush=True)
    res["local, 1 worker"] = run(a.campaign, os.path.join(out, "local1"), a.build, ["--workers", "1"])
    res["local, 2 workers"] = run(a.campaign, os.path.join(out, "local2"), a.build, ["--workers", "2"])
    with LocalCluster(2, os.path.join(out, "cluster")) as c:
        res["Dask, scheduler + 2 workers"] = run(a.campaign, os.path.join(out, "dask2"), a.build,
                                                 ["--scheduler", c.address])
    print("| engine | sessions | driver wall [s] | sum of row times [s] | sessions/min | overhead [s] | "
          "overhead [% of sessions' time per worker] |")
    print("|---|---|---|---|---|---|---|")
    for k, e in res.items():
        print(f"| {k} | {e['sessions']} | {e['driver_wall_s']:.1f} | {e['sum_row_wall_s']:.1f} | "
              f"{e['sessions_per_min']:.1f} | {e['overhead_s']:.2f} | {e['overhead_pct']:.1f} |")
    ref = res["local, 1 worker"]["rows"]
    same = all(e["rows"][rid][k] == ref[rid][k] for e in res.values() for rid in ref for k in SAME)
    print(f"same figures on every engine ({len(ref)} rows, {', '.join(SAME)}): {'yes' if same else 'NO'}")
    print(f"load average after: {' '.join(f'{x:.2f}' for x in os.getloadavg())}")
    return 0 if same else 1


if __name__ == "__main__":
    sys.exit(main())
