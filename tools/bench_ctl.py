#!/usr/bin/env python3
"""bench_ctl.py — instructions per ctl_step, measured with valgrind callgrind.

Runs tests/bench/bench_ctl (one callgrind profile part per ctl_step call, --combine-dumps=yes)
and prints the worst, median, 99th percentile and mean instruction count over the sequence,
overall and per phase. Instructions (x86-64, -O2) are not Cortex-M4 cycles; they are
repeatable and compare versions. `make bench-ctl` runs it.
Usage: bench_ctl.py --bin BENCH [--steps N] [--out-dir DIR]
"""
import argparse
import os
import re
import shutil
import statistics
import subprocess
import sys

sys.path.insert(0, os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
from hil.facts import PHASE_NAMES as PHASES  # noqa: E402  (firmware/facts/phases.csv)


def main(argv):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--bin", required=True)
    ap.add_argument("--steps", type=int, default=12000)
    ap.add_argument("--out-dir", default=".")
    ap.add_argument("--no-ilc", action="store_true", help="run with ilc_enable = 0")
    ap.add_argument("--ilc-path", action="store_true",
                    help="run with ilc_index = 1 (the contour-position learner)")
    a = ap.parse_args(argv)
    if shutil.which("valgrind") is None:
        print("bench_ctl.py: valgrind not found (Debian package 'valgrind')", file=sys.stderr)
        return 1
    os.makedirs(a.out_dir, exist_ok=True)
    prof = os.path.join(a.out_dir, "callgrind.out")
    cmd = ["valgrind", "--tool=callgrind", "--combine-dumps=yes", "--dump-line=no",
           f"--callgrind-out-file={prof}", a.bin, str(a.steps)] + (["noilc"] if a.no_ilc else []) + \
        (["ilcpath"] if a.ilc_path else [])
    r = subprocess.run(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    if r.returncode != 0:
        print(f"bench_ctl.py: {' '.join(cmd)} failed:\n{r.stderr}", file=sys.stderr)
        return 1
    phases = []
    for line in r.stdout.splitlines():
        t, ph, sub = (int(x) for x in line.split())
        phases.append((ph, sub))
    counts = []
    with open(prof, encoding="utf-8", errors="replace") as f:
        for line in f:
            m = re.match(r"^(?:totals|summary):\s+(\d+)", line)
            if m and line.startswith("totals"):
                counts.append(int(m.group(1)))
    if not counts:
        # older formats: use summary lines
        with open(prof, encoding="utf-8", errors="replace") as f:
            counts = [int(m.group(1)) for m in (re.match(r"^summary:\s+(\d+)", l) for l in f) if m]
    # one part per step (ZERO before, DUMP after), then a last part at exit (printf, exit)
    if len(counts) == len(phases) + 1:
        counts = counts[:len(phases)]
    if len(counts) != len(phases):
        print(f"bench_ctl.py: {len(counts)} profile parts for {len(phases)} steps", file=sys.stderr)
        return 1

    def row(name, xs):
        xs = sorted(xs)
        p99 = xs[min(len(xs) - 1, int(0.99 * len(xs)))]
        return (f"| {name} | {len(xs)} | {xs[-1]} | {int(statistics.median(xs))} | {p99} | "
                f"{statistics.mean(xs):.0f} | {xs[0]} |")

    out = ["| phase | steps | worst | median | p99 | mean | best |", "|---|---|---|---|---|---|---|",
           row("all", counts)]
    for ph, name in PHASES.items():
        xs = [c for c, (p, s) in zip(counts, phases) if p == ph]
        if ph == 1:
            tare = [c for c, (p, s) in zip(counts, phases) if p == 1 and s == 0]
            move = [c for c, (p, s) in zip(counts, phases) if p == 1 and s == 1]
            if tare:
                out.append(row("approach (tare)", tare))
            if move:
                out.append(row("approach (guarded move)", move))
        elif xs:
            out.append(row(name, xs))
    text = "\n".join(out)
    print(f"instructions per ctl_step (valgrind callgrind, x86-64, {os.path.basename(a.bin)}, "
          f"{len(counts)} steps{', ILC off' if a.no_ilc else (', ILC on, path index' if a.ilc_path else ', ILC on, paper index')}):")
    print(text)
    with open(os.path.join(a.out_dir, "bench_ctl" + ("_noilc" if a.no_ilc else "") + ".md"), "w",
              encoding="utf-8") as f:
        f.write(text + "\n")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
