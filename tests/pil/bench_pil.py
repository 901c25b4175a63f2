#!/usr/bin/env python3
"""bench_pil.py — the PIL's Cortex-M4 instructions per tick and its speed (docs/pil.md).

Runs a PIL session (default hil/scenarios/pil/short.toml: disk C, the ILC on, 2 repetitions) and
prints, from the session's pil.json (firmware/port/posix/pil_link.c), the instructions per tick
(the bus node of firmware/node and ctl_step) on the target — counted by SysTick under `qemu-system-arm -icount shift=0`, one count
= 40 instructions, so every figure is a multiple of 40 (± 40) — per phase, on the tracking ticks
with a non-zero ILC correction, on the ticks merging a repetition's end into the tables, and
overall: steps, worst (and its tick), p99, median, mean; then the speed against real time.
The issue-17 target is a worst case ≤ 10 000 instructions with the ILC.
Usage: bench_pil.py --build BUILD [--scenario FILE] [--out DIR] [--stats pil.json (no run)]
"""
import argparse
import json
import os
import subprocess
import sys

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
LIMIT = 10000
sys.path.insert(0, ROOT)
from hil.facts import PHASE_NAMES  # noqa: E402  (firmware/facts/phases.csv; pil_link.c's rows)

NAMES = {**{n: n for n in PHASE_NAMES.values()}, "track_ilc": "track, ILC correcting",
         "ilc_merge": "ILC merge (end of a repetition)", "all": "all ticks"}


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--build", default="build")
    ap.add_argument("--scenario", default=os.path.join(ROOT, "hil", "scenarios", "pil", "short.toml"))
    ap.add_argument("--out", default=None)
    ap.add_argument("--stats", default=None, help="print this pil.json instead of running a session")
    a = ap.parse_args()
    path = a.stats
    if path is None:
        out = os.path.abspath(a.out or os.path.join(ROOT, a.build, "pil-bench"))
        r = subprocess.run([os.path.join(ROOT, "hil", "run"), a.scenario, "--build", a.build, "--no-build",
                            "--out", out, "--force", "--quiet"], cwd=ROOT)
        if r.returncode != 0:
            print(f"bench_pil: the session failed (hil/run exit {r.returncode}; {out})", file=sys.stderr)
            return 1
        path = os.path.join(out, "pil.json")
    s = json.load(open(path))
    print(f"\nCortex-M4 instructions per tick under PIL (the bus node of firmware/node + ctl_step) ({path}):")
    print("| ticks | steps | worst | tick of the worst | p99 | median | mean |")
    print("|---|---|---|---|---|---|---|")
    for k, r in s["instructions"].items():
        print(f"| {NAMES.get(k, k)} | {r['steps']} | {r['worst']} | {r['worst_tick']} | {r['p99']} | "
              f"{r['median']} | {r['mean']:.0f} |")
    w = s["instructions"].get("track_ilc", s["instructions"]["all"])["worst"]
    wa = s["instructions"]["all"]["worst"]
    print(f"\nworst with the ILC correcting {w}, worst of all ticks {wa} instructions; target {LIMIT}: "
          f"{'met' if wa <= LIMIT else 'NOT met'}")
    print(f"speed: {s['simulated_s']:.1f} s simulated in {s['wall_s']:.1f} s wall = {s['real_time_factor']:.3f}x "
          f"real time; mean round trip {s['round_trip_mean_us']:.0f} us per tick, "
          f"{s.get('bytes_to_target_per_step', 0):.1f} bytes to and {s.get('bytes_from_target_per_step', 0):.1f} "
          "from the target per tick")
    return 0


if __name__ == "__main__":
    sys.exit(main())
