#!/usr/bin/env python3
"""Micro-benchmark of the fixed-point library (`make bench-fix`): instructions per call of each
function, counted by valgrind's callgrind on the host build (-O2, x86-64), and on the
Cortex-M4 build (-O2, Thumb-2) under qemu-system-arm -icount shift=0.

Usage: fixbench.py PROGRAM [M4_IMAGE]   (both built from tools/bench/fixbench.c)

For every loop function bench_<op> of the program, callgrind counts the instructions executed
inside it (--toggle-collect); the baseline loop (same loads and accumulation, no operation) is
subtracted and the difference divided by the number of calls. Counts are exact and repeatable
(they do not depend on the machine's load); they are x86-64 instructions, not Cortex-M cycles.

On the target image, SysTick runs free from the 25 MHz processor clock; with -icount shift=0
one instruction is 1 ns of virtual time, so one SysTick count is 40 instructions and the
figure per call is (counts(op) - counts(baseline)) x 40 / N, resolution 40/N instructions.
These are executed Thumb-2 instructions (QEMU models no pipeline or wait states), not cycles:
on a real M4, multi-cycle instructions (UMULL/SMULL 1, UDIV 2-12, loads 2) and flash wait
states add to them.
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


M4_TICK_INSNS = 40  # 25 MHz SysTick, 1 ns per instruction


def m4_counts(image):
    cmd = ["qemu-system-arm", "-M", "mps2-an386", "-nographic", "-monitor", "none",
           "-serial", "none", "-semihosting-config", "enable=on,target=native",
           "-icount", "shift=0", "-kernel", image]
    try:
        res = subprocess.run(cmd, capture_output=True, text=True, timeout=120)
    except (OSError, subprocess.TimeoutExpired) as e:
        sys.exit(f"fixbench: {' '.join(cmd)}: {e}")
    counts = {m.group(1): int(m.group(2), 16)
              for m in re.finditer(r"^(\w+) (0x[0-9a-f]{8})$", res.stdout + res.stderr, re.M)}
    if res.returncode != 0 or "baseline" not in counts:
        sys.exit(f"fixbench: the Cortex-M4 image did not report (exit {res.returncode}):\n"
                 f"{res.stdout}{res.stderr}")
    return counts


def main(argv):
    if len(argv) not in (2, 3):
        print(__doc__, file=sys.stderr)
        return 2
    program = argv[1]
    m4 = m4_counts(argv[2]) if len(argv) == 3 else None
    res = subprocess.run([program], capture_output=True, text=True)
    m = re.search(r"(\d+) calls per function", res.stdout)
    if res.returncode != 0 or not m:
        sys.exit(f"fixbench: {program} did not run: {res.stdout}{res.stderr}")
    n = int(m.group(1))
    with tempfile.TemporaryDirectory() as tmp:
        base = instructions(program, "bench_baseline", tmp)
        print(f"fixbench: {n} calls per function; baseline loop (subtracted): {base / n:.1f} "
              "x86-64 instructions per iteration (callgrind)"
              + (f", {m4['baseline'] * M4_TICK_INSNS / n:.1f} Thumb-2 instructions (QEMU)"
                 if m4 else ""))
        print()
        print("| function | x86-64 instructions per call | Cortex-M4 instructions per call | note |")
        print("|---|---:|---:|---|")
        for op in OPS:
            ir = instructions(program, f"bench_{op}", tmp)
            arm = (f"{(m4[op] - m4['baseline']) * M4_TICK_INSNS / n:.1f}"
                   if m4 and op in m4 else "-")
            print(f"| `{op}` | {(ir - base) / n:.1f} | {arm} | {NOTES.get(op, '')} |")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
