#!/usr/bin/env python3
"""flash_g4.py — program the STM32G474 image with openocd through an ST-Link (`make flash`).

The command is
    openocd -s SCRIPTS -f interface/stlink.cfg -f target/stm32g4x.cfg \
            -c "program ELF verify reset exit"
(Debian's openocd 0.12: package openocd, scripts in /usr/share/openocd/scripts). Before running
it checks that the image exists and is an ARM ELF, that openocd is on PATH and that both
configuration files exist under SCRIPTS; each failure names the thing and exits 2.

--dry-run prints the command and the checks and runs nothing (openocd has no dry-run mode of
its own). Exit status: 0 ok, 1 openocd failed, 2 a check failed.
"""
import argparse
import os
import shlex
import shutil
import subprocess
import sys

CFGS = ("interface/stlink.cfg", "target/stm32g4x.cfg")


def command(openocd, scripts, elf):
    cmd = [openocd, "-s", scripts]
    for c in CFGS:
        cmd += ["-f", c]
    return cmd + ["-c", f"program {elf} verify reset exit"]


def checks(args):
    """list of (ok, message)"""
    out = []
    ok = os.path.isfile(args.elf)
    if ok:
        with open(args.elf, "rb") as f:
            head = f.read(20)
        # ELF magic, 32-bit, little endian, e_machine 40 = ARM
        ok = head[:4] == b"\x7fELF" and head[4] == 1 and head[18] == 40
        out.append((ok, f"{args.elf}: " + ("ARM ELF" if ok else "not a 32-bit ARM ELF")))
    else:
        out.append((False, f"{args.elf}: no such file (make cross-g4 builds it)"))
    exe = shutil.which(args.openocd)
    out.append((exe is not None, f"{args.openocd}: " + (exe if exe else
                "not found on PATH (Debian: apt-get install openocd)")))
    for c in CFGS:
        p = os.path.join(args.scripts, c)
        there = os.path.isfile(p)
        out.append((there, f"{p}: " + ("found" if there else "missing")))
    return out


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--elf", required=True, help="the image (build/stm32g4/scara-fc-g4.elf)")
    ap.add_argument("--openocd", default="openocd")
    ap.add_argument("--scripts", default="/usr/share/openocd/scripts")
    ap.add_argument("--dry-run", action="store_true", help="print the command and the checks only")
    args = ap.parse_args(argv)
    cmd = command(args.openocd, args.scripts, args.elf)
    print("flash: " + shlex.join(cmd))
    results = checks(args)
    for ok, msg in results:
        print(f"  {'ok  ' if ok else 'FAIL'} {msg}")
    if args.dry_run:
        print("flash: dry run, nothing programmed")
        return 0 if all(ok for ok, _ in results) else 2
    if not all(ok for ok, _ in results):
        print("flash: not run (see FAIL above)", file=sys.stderr)
        return 2
    return 0 if subprocess.call(cmd) == 0 else 1


if __name__ == "__main__":
    sys.exit(main())
