#!/usr/bin/env python3
"""`make help`: every target of the build, one line each, from the `##` annotations.

    python3 tools/make_help.py [--check] MAKEFILE...      (the Makefile passes $(MAKEFILE_LIST))

A target is annotated on its rule line, after `##`:

    hil: deps ## the default HIL session (hil/scenarios/default.toml); prints where the report is

or, when the rule line is crowded, on a line of its own anywhere in the same file:

    ## test-hil-vcan: issue 7's session on vcan0 and over the LCM tunnel, compared bit for bit

Every target named on a .PHONY line must have one (--check exits 1 naming those that have not,
and an annotation whose target has no rule), so the list cannot drift from the makefiles.
Standard library only: it runs before `make deps` has made the venv.
"""
from __future__ import annotations

import os
import re
import sys

RULE = re.compile(r"^([A-Za-z0-9_.%/$()-][^:=#]*?)\s*::?(?![=])(.*)$")
OWN = re.compile(r"^##\s*([A-Za-z0-9_.-]+)\s*:\s*(.+)$")


def scan(paths: list[str]) -> tuple[dict[str, tuple[str, str]], dict[str, str], set[str]]:
    """(annotated target -> (text, file), phony target -> file, targets that have a rule)."""
    notes: dict[str, tuple[str, str]] = {}
    phony: dict[str, str] = {}
    rules: set[str] = set()
    for path in paths:
        if not os.path.isfile(path):
            continue
        with open(path, encoding="utf-8") as fh:
            lines = fh.read().splitlines()
        rel = os.path.relpath(path)
        for ln in lines:
            m = OWN.match(ln)
            if m:
                notes[m.group(1)] = (m.group(2).strip(), rel)
                continue
            if ln.startswith(("\t", "#", " ")):
                continue
            if ln.startswith(".PHONY"):
                for t in ln.split(":", 1)[1].split():
                    phony.setdefault(t, rel)
                continue
            m = RULE.match(ln)
            if not m:
                continue
            targets = m.group(1).split()
            rules.update(targets)
            if "##" in m.group(2):
                text = m.group(2).split("##", 1)[1].strip()
                for t in targets:
                    notes[t] = (text, rel)
    return notes, phony, rules


def main(argv: list[str]) -> int:
    check = "--check" in argv
    paths = [a for a in argv if a != "--check"]
    notes, phony, rules = scan(paths)
    missing = sorted(t for t in phony if t not in notes)
    ghost = sorted(t for t in notes if t not in rules)
    if check:
        for t in missing:
            print(f"make help: target {t} ({phony[t]}) has no '## what it does' annotation", file=sys.stderr)
        for t in ghost:
            print(f"make help: annotation for {t} ({notes[t][1]}) but no rule makes {t}", file=sys.stderr)
        return 1 if missing or ghost else 0
    names = sorted(set(notes) | set(phony))
    w = max(len(t) for t in names) if names else 0
    print("Targets (make TARGET; BUILD=build-NAME puts everything under another folder):")
    for t in names:
        text = notes[t][0] if t in notes else "(no description: add a '## ...' annotation to its rule)"
        print(f"  {t:<{w}}  {text}")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
