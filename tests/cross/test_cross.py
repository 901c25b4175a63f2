#!/usr/bin/env python3
"""Tests of `make cross` (part of `make test`), with a JUnit XML report.

1. The real image passes every check of tools/cross/check_image.py and reports its sizes.
2. Each check fires: the image is rebuilt with one scratch "core" file (tests/cross/scratch_*.c)
   and must fail with a message naming the offending symbol or function:
     malloc → heap allocation 'malloc'; float → floating-point instruction in 'scratch_float';
     double → soft-float helper '__aeabi_d...'; VLA → dynamic stack frame of 'scratch_vla';
     a 9 KiB frame → worst-case stack exceeds the reserve; recursion → named cycle.
3. The emulator image runs under qemu-system-arm -M mps2-an386 (Cortex-M4F): SysTick fires the
   1 kHz tick the expected number of times, each tick runs the control core's ctl_step, the
   drives stay disabled (the board has no sensors), and a hash of every step's outputs and the
   digest of every fixed-point function (tests/cross/fix_digest.c) are bit-identical to the
   host's.

Usage: test_cross.py --build BUILD --junit FILE --host-digest PROGRAM --qemu-ticks N
(the make command is taken from $MAKE, default "make").
"""
import argparse
import os
import re
import subprocess
import sys
import time
from xml.sax.saxutils import escape, quoteattr

SCRATCH_CASES = [
    # name, file, regular expressions that must all appear in the output
    ("malloc", "tests/cross/scratch_malloc.c",
     [r"heap allocation 'malloc' is in the image, referenced from .*scratch_malloc\.o",
      r"heap allocation '_?free(_r)?'"]),
    ("float", "tests/cross/scratch_float.c",
     [r"floating-point instruction 'v[a-z0-9.]+' in core function 'scratch_float'"]),
    ("double", "tests/cross/scratch_double.c",
     [r"soft-float/double helper '__aeabi_d[a-z0-9]+' is in the image, referenced from "
      r".*scratch_double\.o"]),
    ("vla", "tests/cross/scratch_vla.c",
     [r"function 'scratch_vla' has a dynamic[a-z,]* stack frame"]),
    ("stack overflow", "tests/cross/scratch_stack.c",
     [r"stack: worst case \d+ B exceeds the 8192 B reserve",
      r"scratch_big_frame 92\d\d B"], "main SysTick_Handler scratch_big_frame"),
    ("recursion", "tests/cross/scratch_recursion.c",
     [r"recursion scratch_recursion -> scratch_recursion"],
     "main SysTick_Handler scratch_recursion"),
]


# the source/object rules of `make lint` (tools/cross/check_core_source.py) on the same files
SOURCE_CASES = [
    ("malloc source", ["--src", "tests/cross/scratch_malloc.c"],
     [r"heap allocation 'malloc'", r"heap allocation 'free'", r"#include <stdlib\.h> is not allowed"]),
    ("float source", ["--src", "tests/cross/scratch_float.c", "tests/cross/scratch_double.c"],
     [r"floating-point type 'float'", r"floating-point type 'double'",
      r"floating-point literal '0\.5f'"]),
]


class Case:
    def __init__(self, name):
        self.name = name
        self.failure = None
        self.output = ""
        self.seconds = 0.0


def make(build, *args):
    cmd = os.environ.get("MAKE", "make").split() + ["--no-print-directory", f"BUILD={build}"]
    res = subprocess.run(cmd + list(args), capture_output=True, text=True)
    return res.returncode, res.stdout + res.stderr


def test_clean_image(build):
    c = Case("image passes the checks")
    rc, out = make(build, "cross-image")
    c.output = out
    if rc != 0:
        c.failure = f"make cross-image failed (exit {rc}):\n{out[-3000:]}"
    elif "check_image:" not in out or not re.search(r"flash\s+\d+ B of", out):
        c.failure = "make cross-image did not print the size report and the check result"
    return c


def test_scratch(build, name, path, patterns, roots=None):
    c = Case(f"check fires: {name}")
    img = f"{build}/cross-scratch/{name.replace(' ', '-')}"
    extra = [f"CROSS_STACK_ROOTS={roots}"] if roots else []
    rc, out = make(build, "cross-image", f"CROSS_IMG={img}", f"CROSS_SCRATCH={path}", *extra)
    c.output = out
    if rc == 0:
        c.failure = f"make cross with {path} passed; it must fail\n{out[-2000:]}"
        return c
    missing = [p for p in patterns if not re.search(p, out)]
    if missing:
        c.failure = (f"make cross with {path} failed, but the output lacks "
                     f"{', '.join(repr(p) for p in missing)}:\n{out[-3000:]}")
    return c


def test_source_rules(name, args, patterns):
    c = Case(f"core source rule fires: {name}")
    cmd = [sys.executable, "tools/cross/check_core_source.py"] + args
    res = subprocess.run(cmd, capture_output=True, text=True)
    out = res.stdout + res.stderr
    if res.returncode == 0:
        c.failure = f"{' '.join(cmd)} passed; it must fail\n{out}"
    else:
        missing = [p for p in patterns if not re.search(p, out)]
        if missing:
            c.failure = f"output lacks {', '.join(map(repr, missing))}:\n{out}"
    return c


def test_global_rule(build):
    c = Case("core object rule fires: writable global")
    obj = f"{build}/cross-scratch/scratch_global.o"
    os.makedirs(os.path.dirname(obj), exist_ok=True)
    cc = os.environ.get("CC", "cc")
    res = subprocess.run([cc, "-std=c11", "-c", "tests/cross/scratch_global.c", "-o", obj],
                         capture_output=True, text=True)
    if res.returncode != 0:
        c.failure = f"cannot compile tests/cross/scratch_global.c: {res.stderr}"
        return c
    res = subprocess.run([sys.executable, "tools/cross/check_core_source.py", "--obj", obj],
                         capture_output=True, text=True)
    out = res.stdout + res.stderr
    if res.returncode == 0 or "writable global/static variable 'scratch_counter'" not in out:
        c.failure = f"check_core_source.py did not name scratch_counter (exit {res.returncode}):\n{out}"
    return c


REPORT_KEYS = ("ticks", "ready", "steps", "phase", "fault", "status", "drives", "outhash",
               "digest")


def parse_report(text):
    return dict(re.findall(r"^(%s) (0x[0-9a-f]{8})$" % "|".join(REPORT_KEYS), text, re.M))


ROOT = os.path.abspath(os.path.join(os.path.dirname(__file__), "..", ".."))
with open(os.path.join(ROOT, "mk", "cross.mk"), encoding="utf-8") as _f:  # QEMU_DEFS' clock
    QEMU_CPU_HZ = int(re.search(r"^QEMU_DEFS :=.*-DPORT_CPU_HZ=(\d+)U", _f.read(), re.M).group(1))


def params_default(name):
    """The default of a parameter in firmware/params/params.csv (name,unit,type,kind,min,max,default,...)."""
    with open(os.path.join(ROOT, "firmware", "params", "params.csv"), encoding="utf-8") as f:
        for line in f:
            cols = line.split(",")
            if cols[0] == name:
                return int(cols[6])
    raise KeyError(name)


def test_systick_reload(host_digest):
    """port_systick_reload on the host: the period of tick_us, refused when SysTick cannot make it."""
    c = Case("SysTick reload from tick_us: exact periods, refusals named")
    cases = [((16000000, 1000), 15999), ((25000000, 250), 6249), ((16000000, 10000), 159999),
             ((170000000, 100000), None),  # 17 M cycles: over the 24-bit counter
             ((16500001, 1), None),       # 16.500001 cycles: not a whole number
             ((25000000, 0), None), ((25000000, -1000), None)]
    problems = []
    for (hz, us), want in cases:
        r = subprocess.run([host_digest, "--reload", str(hz), str(us)], capture_output=True, text=True)
        got = int(r.stdout.split()[1]) if r.returncode == 0 and r.stdout.startswith("reload ") else None
        if got != want or (want is None and not r.stdout.startswith("refused 0xdeadbeef")):
            problems.append(f"{hz} Hz, {us} us: got {r.stdout.strip()!r} (exit {r.returncode}), expected "
                            f"{want if want is not None else 'refused, reload untouched'}")
    c.failure = "; ".join(problems) or None
    return c


def test_qemu(build, host_digest, ticks):
    c = Case("qemu mps2-an386: SysTick runs ctl_step, results bit-identical to the host")
    rc, out = make(build, f"{build}/cortex-m/scara-fc-qemu.elf", f"QEMU_TICKS={ticks}")
    if rc != 0:
        c.failure = f"building the emulator image failed:\n{out[-3000:]}"
        return c
    cmd = ["qemu-system-arm", "-M", "mps2-an386", "-nographic", "-monitor", "none",
           "-serial", "none", "-semihosting-config", "enable=on,target=native",
           "-icount", "shift=0", "-kernel", f"{build}/cortex-m/scara-fc-qemu.elf"]
    try:
        q = subprocess.run(cmd, capture_output=True, text=True, timeout=60)
    except subprocess.TimeoutExpired:
        c.failure = f"qemu did not exit within 60 s: {' '.join(cmd)}"
        return c
    except OSError as e:
        c.failure = f"cannot run qemu-system-arm: {e.strerror}"
        return c
    target_out = q.stdout + q.stderr
    c.output = target_out
    h = subprocess.run([host_digest, str(ticks)], capture_output=True, text=True)
    target, host = parse_report(target_out), parse_report(h.stdout)
    problems = []
    if q.returncode != 0:
        problems.append(f"qemu exit status {q.returncode} (expected 0)")
    if "done" not in target_out:
        problems.append("the emulator report is incomplete (no 'done')")
    if int(target.get("ticks", "0x0"), 16) != ticks:
        problems.append(f"ticks {target.get('ticks')} on the target, expected {ticks}")
    if int(target.get("steps", "0x0"), 16) != ticks:
        problems.append(f"ctl_step ran {target.get('steps')} times on the target, expected {ticks}")
    if target.get("drives") != "0x00000000":
        problems.append(f"drives enabled ({target.get('drives')}) on a board without sensors")
    if h.returncode != 0 or len(host) != len(REPORT_KEYS):
        problems.append(f"host program {host_digest} failed: {h.stderr.strip()}")
    for k in REPORT_KEYS:
        if target.get(k) != host.get(k):
            problems.append(f"{k}: target {target.get(k)} != host {host.get(k)}")
    # the SysTick period comes from the parameter table's tick_us (issue 16 point 5)
    m = dict(re.findall(r"^(tickus|reload) (0x[0-9a-f]{8})$", target_out, re.M))
    want_us = params_default("tick_us")
    if int(m.get("tickus", "0x0"), 16) != want_us:
        problems.append(f"tick_us {m.get('tickus')} on the target, expected the table's default {want_us}")
    want_rvr = QEMU_CPU_HZ * want_us // 1000000 - 1
    if int(m.get("reload", "0x0"), 16) != want_rvr:
        problems.append(f"SysTick reload {m.get('reload')} on the target, expected {want_rvr} "
                        f"({QEMU_CPU_HZ} Hz x {want_us} us)")
    if problems:
        c.failure = "; ".join(problems) + f"\n--- target output:\n{target_out[-2000:]}"
    else:
        c.output = "target = host: " + ", ".join(f"{k} {v}" for k, v in sorted(target.items()))
    return c


def write_junit(path, cases):
    os.makedirs(os.path.dirname(path) or ".", exist_ok=True)
    failures = sum(1 for c in cases if c.failure)
    with open(path, "w", encoding="utf-8") as f:
        f.write('<?xml version="1.0" encoding="UTF-8"?>\n<testsuites>\n')
        f.write(f'<testsuite name="cross" tests="{len(cases)}" failures="{failures}">\n')
        for c in cases:
            f.write(f'<testcase name={quoteattr(c.name)} time="{c.seconds:.3f}">')
            if c.failure:
                f.write(f"<failure message={quoteattr(c.failure.splitlines()[0])}>"
                        f"{escape(c.failure)}</failure>")
            f.write("</testcase>\n")
        f.write("</testsuite>\n</testsuites>\n")


def main(argv):
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--build", required=True)
    ap.add_argument("--junit", required=True)
    ap.add_argument("--host-digest", required=True)
    ap.add_argument("--qemu-ticks", type=int, default=10)
    args = ap.parse_args(argv[1:])
    cases = []
    steps = [lambda: test_clean_image(args.build)]
    steps += [lambda case=case: test_scratch(args.build, *case) for case in SCRATCH_CASES]
    steps += [lambda n=n, a=a, pat=pat: test_source_rules(n, a, pat) for n, a, pat in SOURCE_CASES]
    steps.append(lambda: test_global_rule(args.build))
    steps.append(lambda: test_systick_reload(args.host_digest))
    steps.append(lambda: test_qemu(args.build, args.host_digest, args.qemu_ticks))
    for step in steps:
        t0 = time.monotonic()
        c = step()
        c.seconds = time.monotonic() - t0
        cases.append(c)
        status = "FAILED" if c.failure else "OK"
        print(f"[ {status:^6} ] cross: {c.name} ({c.seconds:.1f} s)")
        if c.failure:
            print("    " + c.failure.replace("\n", "\n    "))
        elif c.name.startswith("qemu"):
            print("    " + c.output)
    write_junit(args.junit, cases)
    failed = sum(1 for c in cases if c.failure)
    print(f"cross tests: {len(cases) - failed} passed, {failed} failed")
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
