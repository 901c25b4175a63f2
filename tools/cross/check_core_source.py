#!/usr/bin/env python3
"""Check the firmware core's source rules (part of `make lint`).

Usage: check_core_source.py [--src FILE...] [--obj FILE...] [--include-dir DIR...]

Source files (.c/.h of firmware/core and generated core code), after comments and string
literals are removed, must not contain:
  - floating point: the keywords float/double/_Complex, or a floating literal (1.0, 1e3, .5f);
  - heap allocation: malloc, calloc, realloc, free, aligned_alloc, alloca;
  - an #include <...> other than <stdint.h> <stddef.h> <stdbool.h> <string.h>;
  - an #include "..." that is not found in one of the --include-dir folders (the core's own).
Object files (compiled core, host configuration) must define no writable global or static
variable (symbols in .data/.bss/COMMON): the core keeps no state outside the caller's structs;
`static const` tables (type r/R) are fine.

Every violation is printed as FILE:LINE: message naming the symbol; exit status 1 if any.
"""
import argparse
import os
import re
import subprocess
import sys

ALLOWED_SYSTEM_HEADERS = {"stdint.h", "stddef.h", "stdbool.h", "string.h"}
FLOAT_KEYWORDS = {"float", "double", "_Complex", "_Imaginary"}
HEAP_FUNCS = {"malloc", "calloc", "realloc", "free", "aligned_alloc", "alloca", "sbrk", "_sbrk"}

IDENT = re.compile(r"[A-Za-z_][A-Za-z0-9_]*")
# pp-number that is a floating constant: decimal with '.' or exponent, or hex with 'p' exponent
FLOAT_LIT = re.compile(
    r"(?<![A-Za-z0-9_.])("
    r"0[xX][0-9a-fA-F]*\.?[0-9a-fA-F]*[pP][+-]?[0-9]+"
    r"|[0-9]+\.[0-9]*(?:[eE][+-]?[0-9]+)?"
    r"|\.[0-9]+(?:[eE][+-]?[0-9]+)?"
    r"|[0-9]+[eE][+-]?[0-9]+"
    r")[fFlL]?(?![A-Za-z0-9_.])"
)
HEX_INT = re.compile(r"0[xX][0-9a-fA-F]+[uUlL]*")
INCLUDE = re.compile(r'^\s*#\s*include\s*([<"])([^>"]+)[>"]')


def strip_comments_and_strings(text):
    """Replace comments and string/char literals by spaces, keeping line numbers."""
    out = []
    i, n = 0, len(text)
    while i < n:
        c = text[i]
        if text.startswith("//", i):
            j = text.find("\n", i)
            j = n if j < 0 else j
            out.append(" " * (j - i))
            i = j
        elif text.startswith("/*", i):
            j = text.find("*/", i + 2)
            j = n if j < 0 else j + 2
            out.append(re.sub(r"[^\n]", " ", text[i:j]))
            i = j
        elif c in "\"'":
            j = i + 1
            while j < n and text[j] != c and text[j] != "\n":
                j += 2 if text[j] == "\\" else 1
            j = min(j + 1, n)
            out.append(c + " " * max(0, j - i - 2) + (c if j - i >= 2 else ""))
            i = j
        else:
            out.append(c)
            i += 1
    return "".join(out)


def check_source(path, include_dirs):
    errors = []
    try:
        with open(path, encoding="utf-8") as f:
            raw = f.read()
    except OSError as e:
        return [f"{path}: cannot read: {e.strerror}"]
    # includes are checked on the raw text (the file name is a "string")
    for lineno, line in enumerate(raw.splitlines(), 1):
        m = INCLUDE.match(line)
        if not m:
            continue
        kind, name = m.group(1), m.group(2)
        if kind == "<" and name not in ALLOWED_SYSTEM_HEADERS:
            errors.append(
                f"{path}:{lineno}: #include <{name}> is not allowed in firmware/core "
                f"(allowed: {', '.join(sorted(ALLOWED_SYSTEM_HEADERS))})"
            )
        elif kind == '"':
            here = os.path.dirname(path)
            if not any(os.path.isfile(os.path.join(d, name)) for d in [here] + include_dirs):
                errors.append(
                    f'{path}:{lineno}: #include "{name}" is not a firmware/core or generated '
                    f"core header (searched {', '.join([here] + include_dirs)})"
                )
    code = strip_comments_and_strings(raw)
    for lineno, line in enumerate(code.splitlines(), 1):
        if re.match(r"^\s*#\s*include", line):
            continue
        for m in IDENT.finditer(line):
            word = m.group(0)
            if word in FLOAT_KEYWORDS:
                errors.append(f"{path}:{lineno}: floating-point type '{word}' in firmware/core")
            elif word in HEAP_FUNCS:
                errors.append(f"{path}:{lineno}: heap allocation '{word}' in firmware/core")
        for m in FLOAT_LIT.finditer(HEX_INT.sub(" ", line)):
            errors.append(
                f"{path}:{lineno}: floating-point literal '{m.group(0)}' in firmware/core "
                "(use an integer Q-format constant, e.g. FIX_Q16_RATIO(num, den))"
            )
    return errors


def writable_section(sec):
    """.data/.bss and their variants are writable; .data.rel.ro (const data with pointers in a
    position-independent object, read-only after relocation) and .rodata are not."""
    if sec.startswith(".data.rel.ro") or sec.startswith(".rodata"):
        return False
    return sec == "*COM*" or sec.startswith((".data", ".bss", ".sdata", ".sbss", ".tbss",
                                              ".tdata"))


def check_object(path, objdump):
    try:
        res = subprocess.run([objdump, "-t", path], capture_output=True, text=True)
    except OSError as e:
        return [f"{path}: cannot run {objdump}: {e.strerror}"]
    if res.returncode != 0:
        return [f"{path}: {objdump} failed: {res.stderr.strip()}"]
    errors = []
    # "0000000000000000 l     O .bss\t0000000000000004 counter"
    sym_re = re.compile(r"^[0-9a-fA-F]+\s+([lgu! ]*)\s*[wC ]?[ I]?[ dD]?[ FfO]\s+(\S+)\s+[0-9a-fA-F]+\s+(\S+)$")
    for line in res.stdout.splitlines():
        if " O " not in line and "*COM*" not in line:
            continue
        m = sym_re.match(line)
        if m and writable_section(m.group(2)):
            errors.append(
                f"{path}: writable global/static variable '{m.group(3)}' (section {m.group(2)}): "
                "firmware/core keeps all state in caller-owned structs; "
                "use 'static const' for tables"
            )
    return errors


def main(argv):
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--src", nargs="*", default=[], help="core .c/.h files")
    ap.add_argument("--obj", nargs="*", default=[], help="compiled core objects (host)")
    ap.add_argument("--include-dir", nargs="*", default=[], help="folders of core headers")
    ap.add_argument("--objdump", default="objdump")
    args = ap.parse_args(argv[1:])
    errors = []
    for s in args.src:
        errors += check_source(s, args.include_dir)
    for o in args.obj:
        errors += check_object(o, args.objdump)
    for e in errors:
        print(e, file=sys.stderr)
    if errors:
        print(f"check_core_source: {len(errors)} violation(s) of the firmware/core rules",
              file=sys.stderr)
        return 1
    print(f"check_core_source: {len(args.src)} source(s), {len(args.obj)} object(s): ok")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
