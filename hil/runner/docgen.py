"""Regenerate the key tables of docs/scenarios.md from scenario.SCHEMA.

usage: python -m hil.runner.docgen [--check]
The tables sit between the markers <!-- schema:begin --> and <!-- schema:end -->; --check exits 1
when the file is out of date (tests/runner/test_scenario.py runs the same comparison).
"""
from __future__ import annotations

import os
import sys

from . import scenario as S
from .params import ROOT

DOC = os.path.join(ROOT, "docs", "scenarios.md")
BEGIN, END = "<!-- schema:begin -->", "<!-- schema:end -->"


def tables() -> str:
    out = []
    for sec, fields in S.SCHEMA.items():
        title = "Top level" if not sec else (f"`[[{sec}]]` (array of tables)" if sec == "faults" else f"`[{sec}]`")
        out += [f"### {title}", "", "| key | type / allowed | default | meaning |", "|---|---|---|---|"]
        for k, f in fields.items():
            if f.default is S.REQUIRED:
                d = "required"
            elif f.default is None:
                d = "—"
            else:
                d = "`" + repr(f.default).replace("True", "true").replace("False", "false") + "`"
            out.append(f"| `{k}` | {S._allowed(f)} | {d} | {f.doc} |")
        out.append("")
    return "\n".join(out)


def render(text: str) -> str:
    a, b = text.index(BEGIN) + len(BEGIN), text.index(END)
    return text[:a] + "\n" + tables() + text[b:]


def main() -> int:
    with open(DOC, encoding="utf-8") as fh:
        text = fh.read()
    new = render(text)
    if "--check" in sys.argv:
        if new != text:
            print(f"{DOC} is out of date: run python -m hil.runner.docgen", file=sys.stderr)
            return 1
        return 0
    with open(DOC, "w", encoding="utf-8") as fh:
        fh.write(new)
    return 0


if __name__ == "__main__":
    sys.exit(main())
