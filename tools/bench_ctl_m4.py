#!/usr/bin/env python3
"""bench_ctl_m4.py — Cortex-M4 instructions per ctl_step, counted under qemu-system-arm -icount.

Runs the images of tests/bench/bench_ctl_m4.c (`make bench-ctl-m4` builds them: BENCH_MODE 0 =
the ILC on the paper's (q2, θr) table, 1 = ILC off, 2 = the ILC on the path index) under
`qemu-system-arm -M mps2-an386 -icount shift=0` (one instruction = 1 ns of virtual time) and prints,
per phase, the steps and the worst, 99th-percentile and median instructions per ctl_step: SysTick
from the 25 MHz processor clock counts once per 40 instructions, so every figure is a multiple of
40 (± 40, and it includes the few instructions of the two SysTick reads). Thumb-2 instructions,
not cycles (a 64-bit division is a library call of ~100 instructions; loads and branches take
more than one cycle on a real part; docs/benchmarks-fix.md).
Usage: bench_ctl_m4.py IMAGE_MODE0 IMAGE_MODE1 IMAGE_MODE2
"""
import os
import re
import subprocess
import sys

sys.path.insert(0, os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
from hil.facts import PHASE_NAMES  # noqa: E402  (firmware/facts/phases.csv)

PHASES = {**PHASE_NAMES, len(PHASE_NAMES): "all"}  # bench_ctl_m4.c: one row per phase, then all
MODES = {0: "ILC on, paper index (ilc_index = 0)", 1: "ILC off", 2: "ILC on, path index (ilc_index = 1)"}
TICK = 40  # instructions per SysTick count
LIMIT = 10000  # issue 15: worst instructions per tick with the learner active


def run(image):
    cmd = ["qemu-system-arm", "-M", "mps2-an386", "-nographic", "-monitor", "none", "-serial", "none",
           "-semihosting-config", "enable=on,target=native", "-icount", "shift=0", "-kernel", image]
    try:
        r = subprocess.run(cmd, capture_output=True, text=True, timeout=600)
    except (OSError, subprocess.TimeoutExpired) as e:
        sys.exit(f"bench_ctl_m4: {' '.join(cmd)}: {e}")
    vals = re.findall(r"^\s*(\w+) 0x([0-9a-f]{8})$", r.stdout + r.stderr, re.M)
    if r.returncode != 0 or not vals or vals[-1][0] != "mode":
        sys.exit(f"bench_ctl_m4: {image} did not report (exit {r.returncode}):\n{r.stdout}{r.stderr}")
    rows, cur = [], None
    for k, v in vals:
        v = int(v, 16)
        if k == "phase":
            cur = {"phase": v}
            rows.append(cur)
        elif k != "mode":
            cur[k] = v
    return int(vals[-1][1], 16), rows


def main(argv):
    if len(argv) < 1:
        print(__doc__, file=sys.stderr)
        return 2
    worst_active = None
    for image in argv:
        mode, rows = run(image)
        print(f"\nCortex-M4 instructions per ctl_step, {MODES.get(mode, mode)} ({image}):")
        print("| phase | steps | worst | tick of the worst | p99 | median | mean |")
        print("|---|---|---|---|---|---|---|")
        for r in rows:
            n = r["steps"]
            print(f"| {PHASES.get(r['phase'], r['phase'])} | {n} | {r['worst'] * TICK} | {r['worst_tick']} | "
                  f"{r['p99'] * TICK} | {r['p50'] * TICK} | {r['sum'] * TICK / n:.0f} |")
            if mode == 2 and r["phase"] == 6:
                worst_active = r["worst"] * TICK
    if worst_active is not None:
        ok = worst_active <= LIMIT
        print(f"\npath index: worst {worst_active} instructions per tick, limit {LIMIT}: "
              f"{'met' if ok else 'NOT met'}")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
