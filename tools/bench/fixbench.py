#!/usr/bin/env python3
"""Micro-benchmark of the fixed-point library (`make bench-fix`): instructions per call of each
function, counted by valgrind's callgrind on the host build (-O2, x86-64).

Usage: fixbench.py PROGRAM   (PROGRAM = the fixbench binary built from tools/bench/fixbench.c)

For every loop function bench_<op> of the program, callgrind counts the instructions executed
inside it (--toggle-collect); the baseline loop (same loads and accumulation, no operation) is
subtracted and the difference divided by the number of calls. Counts are exact and repeatable
(they do not depend on the machine's load); they are x86-64 instructions, not Cortex-M cycles.
"""
import os
import re
import subprocess
import sys
import tempfile

OPS = ["fix_sat32", "fix_add_sat", "fix_sub_sat", "fix_abs_sat", "fix_mul_q16", "fix_mul_q30",
       "fix_shift_sat", "fix_div", "fix_isqrt64", "fix_hypot", "fix_sin", "fix_cos", "fix_sincos",
       "fix_atan2", "fix_bang_diff"]
NOTES = {
    "fix_mul_q16": "fix_mul(a, b, 16), inline",
    "fix_mul_q30": "fix_mul(a, b, 30), inline",
    "fix_sat32": "inline",
    "fix_add_sat": "inline",
    "fix_sub_sat": "inline",
    "fix_abs_sat": "inline",
    "fix_shift_sat": "inline, shifts -8..7",
    "fix_bang_diff": "inline",
    "fix_div": "shift 16; one 64-bit division",
    "fix_isqrt64": "random 64-bit magnitudes",
    "fix_sincos": "both outputs",
}


def instructions(program, func, outdir):
    out = os.path.join(outdir, f"cg.{func}")
    cmd = ["valgrind", "--tool=callgrind", f"--callgrind-out-file={out}",
           f"--toggle-collect={func}", program]
    res = subprocess.run(cmd, capture_output=True, text=True)
    if res.returncode != 0:
        sys.exit(f"fixbench: {' '.join(cmd)} failed:\n{res.stderr[-2000:]}")
    with open(out, encoding="utf-8") as f:
        text = f.read()
    m = re.search(r"^(?:totals|summary):\s+(\d+)", text, re.M)
    if not m:
        sys.exit(f"fixbench: no totals line in {out}")
    return int(m.group(1))


def main(argv):
    if len(argv) != 2:
        print(__doc__, file=sys.stderr)
        return 2
    program = argv[1]
    res = subprocess.run([program], capture_output=True, text=True)
    m = re.search(r"(\d+) calls per function", res.stdout)
    if res.returncode != 0 or not m:
        sys.exit(f"fixbench: {program} did not run: {res.stdout}{res.stderr}")
    n = int(m.group(1))
    with tempfile.TemporaryDirectory() as tmp:
        base = instructions(program, "bench_baseline", tmp)
        print(f"fixbench: callgrind, {n} calls per function, baseline loop {base / n:.1f} "
              "instructions per iteration (subtracted)")
        print()
        print("| function | x86-64 instructions per call | note |")
        print("|---|---:|---|")
        for op in OPS:
            ir = instructions(program, f"bench_{op}", tmp)
            print(f"| `{op}` | {(ir - base) / n:.1f} | {NOTES.get(op, '')} |")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
