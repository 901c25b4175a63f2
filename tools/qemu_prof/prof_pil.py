#!/usr/bin/env python3
"""prof_pil.py — where the PIL's Cortex-M4 instructions go, per function, on its worst ticks.

Runs a PIL session (default hil/scenarios/pil/short.toml, as make bench-pil) with the QEMU plugin
tools/qemu_prof/qprof.c loaded into the target's emulator (SCARA_PIL_CMD: the usual command of
hil/runner/procs.py plus -plugin), then prints the worst ticks broken down by function and, per
function, its most and its mean over all ticks. Counts are instructions of translated blocks
between the entry of ctl_step and the return to its caller (docs/pil.md, "Where the worst tick
goes"). Usage: prof_pil.py --build BUILD --plugin LIB.so [--scenario FILE] [--out DIR]
[--ticks N] [--functions N]
"""
import argparse
import os
import re
import subprocess
import sys

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
sys.path.insert(0, ROOT)
from hil.runner import procs  # noqa: E402


def ctl_step_addresses(image):
    """(entry of ctl_step, the return address after its call) in the image, as hex strings."""
    nm = subprocess.run(["arm-none-eabi-nm", image], capture_output=True, text=True, check=True).stdout
    entry = next((ln.split()[0] for ln in nm.splitlines() if ln.endswith(" ctl_step")), None)
    if entry is None:
        raise SystemExit(f"prof_pil: no symbol ctl_step in {image}")
    dis = subprocess.run(["arm-none-eabi-objdump", "-d", image], capture_output=True, text=True,
                         check=True).stdout.splitlines()
    for i, ln in enumerate(dis):
        if re.search(r"\tbl\t[0-9a-f]+ <ctl_step>", ln):
            nxt = dis[i + 1].split(":")[0].strip()
            return entry.lstrip("0") or "0", nxt
    raise SystemExit(f"prof_pil: no call of ctl_step in {image} (inlined?)")


def parse_tick(line):
    """'tick N total T: f=c f=c ...' -> (N, T, [(f, c), ...])"""
    head, _, rest = line.partition(":")
    w = head.split()
    funcs = [(kv.rsplit("=", 1)[0], int(kv.rsplit("=", 1)[1])) for kv in rest.split()]
    return int(w[1]), int(w[3]), funcs


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--build", default="build")
    ap.add_argument("--plugin", required=True, help="the built plugin (make prof-pil builds it)")
    ap.add_argument("--scenario", default=os.path.join(ROOT, "hil", "scenarios", "pil", "short.toml"))
    ap.add_argument("--out", default=None)
    ap.add_argument("--ticks", type=int, default=3, help="worst ticks to break down")
    ap.add_argument("--functions", type=int, default=12, help="functions per tick")
    a = ap.parse_args()
    out = os.path.abspath(a.out or os.path.join(ROOT, a.build, "pil-prof"))
    os.makedirs(out, exist_ok=True)
    image = os.path.join(ROOT, a.build, procs.PIL_IMAGE)
    syms = os.path.join(out, "syms.txt")
    with open(syms, "w") as f:
        subprocess.run(["arm-none-eabi-nm", "-n", "-S", image], stdout=f, check=True)
    start, end = ctl_step_addresses(image)
    prof = os.path.join(out, "prof.txt")
    cmd = procs.pil_command(a.build).replace(
        " -kernel ", f" -plugin {os.path.abspath(a.plugin)},syms={syms},start={start},end={end},"
                     f"out={prof},thr=0 -kernel ")
    r = subprocess.run([os.path.join(ROOT, "hil", "run"), a.scenario, "--build", a.build, "--no-build",
                        "--out", os.path.join(out, "session"), "--force", "--quiet"], cwd=ROOT,
                       env=dict(os.environ, SCARA_PIL_CMD=cmd))
    if r.returncode != 0:
        print(f"prof_pil: the session failed (hil/run exit {r.returncode}; {out})", file=sys.stderr)
        return 1
    ticks, maxes = [], []
    with open(prof) as f:
        for ln in f:
            if ln.startswith("tick "):
                ticks.append(parse_tick(ln))
            elif ln.startswith("MAXPERFUNC"):
                maxes = [(kv.rsplit("=", 1)[0], *map(int, kv.rsplit("=", 1)[1].split("/")))
                         for kv in ln.split()[1:]]
    ticks.sort(key=lambda t: -t[1])
    print(f"\nCortex-M4 instructions per ctl_step by function (plugin counts; {prof}):")
    for n, total, funcs in ticks[:a.ticks]:
        print(f"\ntick {n}: {total} instructions")
        print("| function | instructions |\n|---|---|")
        for name, c in funcs[:a.functions]:
            print(f"| {name} | {c} |")
        print(f"| (the other {max(0, len(funcs) - a.functions)}) | {sum(c for _, c in funcs[a.functions:])} |")
    print(f"\nper function over {len(ticks)} ticks (most, mean):")
    print("| function | most | mean |\n|---|---|---|")
    for name, most, mean in sorted(maxes, key=lambda m: -m[1])[:a.functions * 2]:
        print(f"| {name} | {most} | {mean} |")
    return 0


if __name__ == "__main__":
    sys.exit(main())
