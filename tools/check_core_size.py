#!/usr/bin/env python3
"""check_core_size.py — the firmware core's size rules (issue 16): no file over 500 lines, no
function over 120 lines.

Usage: check_core_size.py [--max-file N] [--max-func N] [--list] FILE_OR_DIR...
A directory stands for its *.c and *.h files. A function's length is counted from the first line
of its definition (the line with its name) to the line of its closing brace, both included;
comments, strings and character literals are skipped when the braces are counted, and a brace
block at file level is a function body when the text before it ends with `)` (a struct, enum or
initializer ends with a name or `=`). Prints every breach as FILE:LINE: what, how much, the limit;
exit 1 on a breach, 2 on a usage error. --list prints every function's length.
"""
import argparse
import os
import re
import sys

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "cross"))
from check_core_source import strip_comments_and_strings  # noqa: E402  (the core's lexer rules)

MAX_FILE = 500
MAX_FUNC = 120

# The allow-list: files ("file.c") or single functions ("file.c:function") that may stay over
# their limit for a while, each with a comment saying why and who removes it. Empty: ilc.c and
# ilc_path.c, over the file limit when this checker came, were split by their owner (issue 16).
# A stale entry (its file no longer over any limit) is itself reported as a breach, so that an
# entry cannot outlive its reason.
ALLOW = set()


def functions(text):
    """[(name, first line, last line)] of every function defined in C source text."""
    # the C++ guards (#ifdef __cplusplus / extern "C" { / #endif) hold an unmatched brace each
    text = re.sub(r"(?ms)^[ \t]*#ifdef __cplusplus\b.*?^[ \t]*#endif[^\n]*",
                  lambda m: re.sub(r"[^\n]", " ", m.group(0)), text)
    s = strip_comments_and_strings(text)
    # preprocessor lines (with their continuations) never open a body
    s = re.sub(r"(?m)^[ \t]*#(?:[^\n]*\\\n)*[^\n]*", lambda m: re.sub(r"[^\n]", " ", m.group(0)), s)
    found = []
    depth = 0
    start = 0  # where the text of the current file-level declaration starts
    open_at = None
    for i, c in enumerate(s):
        if c == "{":
            if depth == 0:
                head = s[start:i]
                open_at = start if head.rstrip().endswith(")") else None
            depth += 1
        elif c == "}":
            depth -= 1
            if depth < 0:
                raise ValueError(f"unbalanced '}}' at line {s.count(chr(10), 0, i) + 1}")
            if depth == 0:
                if open_at is not None:
                    # the name: the identifier before the first '(' of the declarator
                    m = re.search(r"([A-Za-z_]\w*)\s*\(", s[open_at:i])
                    pos = open_at + m.start(1) if m else open_at
                    name = m.group(1) if m else "?"
                    found.append((name, s.count("\n", 0, pos) + 1, s.count("\n", 0, i) + 1))
                open_at = None
                start = i + 1
        elif c == ";" and depth == 0:
            start = i + 1
    if depth != 0:
        raise ValueError("unbalanced '{' at the end of the file")
    return found


def check(paths, max_file, max_func, allow, listing=False, out=sys.stdout):
    """Prints the breaches; returns their number."""
    files = []
    for p in paths:
        if os.path.isdir(p):
            files += sorted(os.path.join(p, f) for f in os.listdir(p) if f.endswith((".c", ".h")))
        else:
            files.append(p)
    bad = 0
    used = set()
    for f in files:
        base = os.path.basename(f)
        try:
            with open(f, encoding="utf-8") as fh:
                text = fh.read()
        except OSError as e:
            print(f"check_core_size: {f}: {e.strerror}", file=sys.stderr)
            bad += 1
            continue
        lines = text.count("\n") + (0 if text.endswith("\n") or not text else 1)
        if lines > max_file:
            if base in allow:
                used.add(base)
            else:
                print(f"{f}:1: {lines} lines, expected at most {max_file} per file", file=out)
                bad += 1
        try:
            funcs = functions(text)
        except ValueError as e:
            print(f"{f}: {e}", file=out)
            bad += 1
            continue
        for name, first, last in funcs:
            n = last - first + 1
            if listing:
                print(f"{f}:{first}: {name} {n}", file=out)
            if n > max_func:
                if base in allow or f"{base}:{name}" in allow:
                    used.add(base if base in allow else f"{base}:{name}")
                else:
                    print(f"{f}:{first}: function {name} is {n} lines, expected at most {max_func}",
                          file=out)
                    bad += 1
    checked = {os.path.basename(f) for f in files}
    for a in sorted(allow - used):
        if a.split(":")[0] in checked:
            print(f"check_core_size: allow-list entry '{a}' is no longer over its limit: "
                  f"remove it from tools/check_core_size.py", file=out)
            bad += 1
    return bad


def main(argv):
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("paths", nargs="+", metavar="FILE_OR_DIR")
    ap.add_argument("--max-file", type=int, default=MAX_FILE)
    ap.add_argument("--max-func", type=int, default=MAX_FUNC)
    ap.add_argument("--no-allow", action="store_true", help="ignore the temporary allow-list")
    ap.add_argument("--list", action="store_true", help="print every function's length")
    a = ap.parse_args(argv)
    bad = check(a.paths, a.max_file, a.max_func, set() if a.no_allow else set(ALLOW), a.list)
    if bad:
        print(f"check_core_size: {bad} breach(es) of the core's size rules", file=sys.stderr)
        return 1
    print(f"check_core_size: ok (files ≤ {a.max_file} lines, functions ≤ {a.max_func} lines; "
          f"allowed for now: {', '.join(sorted(ALLOW)) or 'none'})")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
