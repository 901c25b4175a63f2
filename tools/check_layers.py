#!/usr/bin/env python3
"""check_layers.py — what may include what (docs/architecture.md, "Layers"): every quoted
#include of the C/C++ sources of the product folders resolves to a header of a folder that the
including folder may use. A header is found by its name in the source folders, or is one of the
generated headers (GENERATED: the folder whose rules make it). Prints each breach as
FILE:LINE: includes "NAME" (folder X), allowed: ...; exit 1 on a breach or an include that names
no known header, 0 when clean, 2 on a usage error.

Usage: check_layers.py [--root DIR] [--list]
"""
import argparse
import os
import re
import sys

# folder -> folders its sources may include from (itself always)
ALLOWED = {
    "firmware/core": [],
    "firmware/node": ["firmware/core", "hil/bus:portable"],
    "firmware/port/cortex-m": ["firmware/core"],
    "firmware/port/pil": ["firmware/core", "firmware/node", "firmware/port/cortex-m", "hil/bus:portable"],
    "firmware/port/stm32g4": ["firmware/core", "firmware/node", "firmware/port/cortex-m", "hil/bus:portable"],
    "firmware/port/posix": ["firmware/core", "firmware/node", "firmware/port/pil", "firmware/facts", "hil/bus",
                            "hil/rt", "hil/lcm"],
    "hil/bus": ["hil/lcm"],
    "hil/rt": ["hil/bus"],
    "hil/sil": ["hil/bus", "firmware/port/posix"],
    "sim": ["hil/bus", "hil/rt", "hil/lcm"],
    "sim/tools": ["sim"],
    "tools/compare": ["firmware/core", "firmware/port/posix"],
    "tools/rt": ["hil/rt"],
}
# the bus library's portable half (C11 under the core's rules): what the targets may include
PORTABLE_BUS = {"can_e2e.h", "canmsg.h"}
# generated headers -> the folder whose rules generate them
GENERATED = {
    "params_gen.h": "firmware/core", "dyn_model_gen.h": "firmware/core", "gsched_table.h": "firmware/core",
    "facts_gen.h": "firmware/core", "canmsg.h": "hil/bus", "canmsg_dispatch.h": "hil/bus",
    "telemetry_gen.h": "firmware/facts",  # the port's telemetry copy table (firmware/facts/telemetry.csv)
}
LCM_RE = re.compile(r"^scara_\w+_t\.h$")  # lcm-gen's C types of hil/lcm/*.lcm
INC_RE = re.compile(r'^\s*#\s*include\s+"([^"]+)"', re.M)


def sources(root, folder):
    d = os.path.join(root, folder)
    return sorted(os.path.join(d, f) for f in os.listdir(d)
                  if f.endswith((".c", ".h", ".cc", ".hh", ".cpp")) and os.path.isfile(os.path.join(d, f)))


def header_owner(root):
    """header name -> folder, for every header of the ALLOWED folders (a name in two folders is
    a usage error: the include would be ambiguous)."""
    own = {}
    for folder in ALLOWED:
        for p in sources(root, folder):
            if p.endswith((".h", ".hh")):
                name = os.path.basename(p)
                if name in own and own[name] != folder:
                    sys.exit(f"check_layers: header {name} is in {own[name]} and in {folder}: ambiguous")
                own[name] = folder
    return own


def check(root):
    own = header_owner(root)
    breaches, uses = [], []
    for folder, allowed in ALLOWED.items():
        may = {folder} | {a.split(":")[0] for a in allowed}
        portable_only = {a.split(":")[0] for a in allowed if a.endswith(":portable")}
        for p in sources(root, folder):
            text = open(p, encoding="utf-8", errors="replace").read()
            for m in INC_RE.finditer(text):
                inc = m.group(1)
                line = text.count("\n", 0, m.start()) + 1
                name = os.path.basename(inc)
                rel = os.path.relpath(p, root)
                if LCM_RE.match(name):
                    to = "hil/lcm"
                elif name in GENERATED:
                    to = GENERATED[name]
                elif name in own:
                    to = own[name]
                else:
                    breaches.append(f"{rel}:{line}: includes \"{inc}\", a header of no product folder "
                                    f"(expected one of {', '.join(sorted(may))})")
                    continue
                uses.append((folder, to))
                if to not in may:
                    breaches.append(f"{rel}:{line}: includes \"{inc}\" ({to}); {folder} may include from "
                                    f"{', '.join(sorted(may))} only (docs/architecture.md)")
                elif to in portable_only and name not in PORTABLE_BUS:
                    breaches.append(f"{rel}:{line}: includes \"{inc}\" ({to}, host half); {folder} may use "
                                    f"the bus library's portable half only ({', '.join(sorted(PORTABLE_BUS))})")
    return breaches, uses


def main(argv):
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--root", default=os.path.join(os.path.dirname(os.path.abspath(__file__)), ".."))
    ap.add_argument("--list", action="store_true", help="print the folder -> folder uses found")
    a = ap.parse_args(argv)
    missing = [f for f in ALLOWED if not os.path.isdir(os.path.join(a.root, f))]
    if missing:
        print(f"check_layers: no folder {', '.join(missing)} under {a.root}", file=sys.stderr)
        return 2
    breaches, uses = check(a.root)
    if a.list:
        for f, t in sorted(set(uses)):
            if f != t:
                print(f"{f} -> {t}")
    for b in breaches:
        print(b)
    print(f"check_layers: {len(ALLOWED)} folders, {len(uses)} includes, {len(breaches)} breaches")
    return 1 if breaches else 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
