#!/usr/bin/env python3
"""Check a linked Cortex-M4F image of scara-fc and print its flash and RAM use (`make cross`).

Usage: check_image.py --elf IMAGE.elf [--map IMAGE.map] --core-objs OBJ... [options]

Checks (each violation names the symbol or function, and the build fails):
  1. no heap: malloc, free, calloc, realloc, their reentrant _r forms, or _sbrk in the image;
  2. no floating point helpers: soft-float / double routines of libgcc (__aeabi_f*, __aeabi_d*,
     __aeabi_[u][il]2[fd], __adddf3, __mulsf3, __fixdfsi, __floatsisf, ...) or libm functions
     (sin, sqrt, atan2, ... and their f forms) in the image;
  3. no floating-point instruction (VFP/FPv4: every mnemonic starting with 'v') in any function of
     the core objects (firmware/core built for the target);
  4. no dynamic or unbounded stack frame in the core: every line of the core objects' -fstack-usage
     files (OBJ with .su instead of .o) must say "static".
  5. worst-case stack: from the -fcallgraph-info=su call graphs (--callgraph FILE.ci ...), the
     deepest call chain from each --stack-root (main, SysTick_Handler), plus the exception
     frame, must fit the --stack-reserve; recursion reachable from a root makes the depth
     unbounded and fails the check. Targets of indirect calls cannot be followed: the report
     says where they are (they are not counted).
Memory regions for the report: --flash ORIGIN:LENGTH, --ram ORIGIN:LENGTH, optional --ccm.
"""
import argparse
import os
import re
import subprocess
import sys

HEAP_RE = re.compile(r"^_?(malloc|free|calloc|realloc|memalign|aligned_alloc|sbrk)(_r)?$|^_sbrk")
SOFTFLOAT_RE = re.compile(
    r"^__aeabi_([fd][a-z0-9]*|u?[il]2[fd])$"  # AEABI float/double helpers
    r"|^__[a-z]+(sf|df|tf)[0-9]$"  # __adddf3, __mulsf3, __negdf2, __extendsfdf2, __eqsf2, ...
    r"|^__(fix|fixuns)(sf|df|tf)(si|di|ti)$"  # float → int
    r"|^__float(un)?(si|di|ti)(sf|df|tf)$"  # int → float
    r"|^__(pow|powi)(sf|df)2$"
)
LIBM_FUNCS = {
    "sin", "cos", "tan", "asin", "acos", "atan", "atan2", "sinh", "cosh", "tanh", "exp", "exp2",
    "log", "log2", "log10", "pow", "sqrt", "cbrt", "hypot", "floor", "ceil", "round", "lround",
    "trunc", "fmod", "fabs", "ldexp", "frexp", "modf", "remainder", "fma", "fmin", "fmax",
    "strtod", "atof", "_dtoa_r", "__ieee754_sqrt",
}
LIBM_RE = re.compile(r"^(%s)f?$" % "|".join(sorted(LIBM_FUNCS)))


def run(cmd):
    try:
        res = subprocess.run(cmd, capture_output=True, text=True)
    except OSError as e:
        sys.exit(f"check_image: cannot run {cmd[0]}: {e.strerror}")
    if res.returncode != 0:
        sys.exit(f"check_image: {' '.join(cmd)} failed: {res.stderr.strip()}")
    return res.stdout


def parse_region(text, name):
    try:
        origin, length = text.split(":")
        return int(origin, 0), int(length, 0)
    except ValueError:
        sys.exit(f"check_image: --{name} expects ORIGIN:LENGTH (e.g. 0x08000000:0x100000), "
                 f"got {text!r}")


def cref_table(map_path):
    """symbol -> list of referencing files, from the linker map's cross reference table."""
    refs = {}
    if not map_path or not os.path.exists(map_path):
        return refs
    with open(map_path, encoding="utf-8", errors="replace") as f:
        lines = f.read().splitlines()
    try:
        start = next(i for i, l in enumerate(lines) if l.startswith("Cross Reference Table"))
    except StopIteration:
        return refs
    current = None
    for line in lines[start + 1:]:
        if not line.strip() or line.startswith("Symbol"):
            continue
        if not line[0].isspace():
            parts = line.split()
            current = parts[0]
            refs[current] = []  # first file on this line defines it
        elif current is not None:
            refs[current].append(line.strip())
    return refs


def short(path):
    """a readable name for an archive member or object path"""
    m = re.search(r"([^/]+\.a)\(([^)]+)\)$", path)
    if m:
        return f"{m.group(1)}({m.group(2)})"
    return os.path.relpath(path) if os.path.isabs(path) and path.startswith(os.getcwd()) else path


def check_symbols(elf, nm, map_path):
    errors = []
    out = run([nm, "--defined-only", elf])
    refs = cref_table(map_path)
    for line in out.splitlines():
        parts = line.split()
        if len(parts) < 3:
            continue
        sym = parts[2]
        what = None
        if HEAP_RE.match(sym):
            what = "heap allocation"
        elif SOFTFLOAT_RE.match(sym):
            what = "soft-float/double helper"
        elif LIBM_RE.match(sym):
            what = "floating-point library function"
        if what:
            by = refs.get(sym, [])
            where = f", referenced from {', '.join(short(r) for r in by[:4])}" if by else ""
            errors.append(f"{elf}: {what} '{sym}' is in the image{where}")
    return errors


FUNC_RE = re.compile(r"^[0-9a-f]+ <([^>]+)>:$")
INSN_RE = re.compile(r"^\s+[0-9a-f]+:\s+([a-z][a-z0-9.]*)\s*([^@]*)")
# FPU instructions that only move bits between memory, core and FPU registers. GCC uses them
# for 64-bit copies and register spills of integer data; they compute nothing in floating point.
FP_DATA_MOVES = ("vldr", "vstr", "vldm", "vstm", "vpush", "vpop", "vmov")


def check_float_insns(objs, objdump):
    """(errors, notes): floating-point computation is an error; FPU-register data moves a note."""
    errors = []
    moves = {}
    for obj in objs:
        func = "?"
        seen = set()
        for line in run([objdump, "-d", "--no-show-raw-insn", obj]).splitlines():
            m = FUNC_RE.match(line)
            if m:
                func = m.group(1)
                continue
            m = INSN_RE.match(line)
            if not m or not m.group(1).startswith("v"):
                continue
            insn, operands = m.group(1), m.group(2)
            base = insn.split(".")[0]
            # vmov with an immediate (vmov.f32 s0, #1.0) loads a float constant: computation
            is_move = base.startswith(FP_DATA_MOVES) and not (base == "vmov" and "#" in operands)
            if is_move:
                moves.setdefault(f"{func} ({os.path.basename(obj)})", set()).add(insn)
            elif (func, insn) not in seen:
                seen.add((func, insn))
                errors.append(f"{obj}: floating-point instruction '{insn}' in core function "
                              f"'{func}' (firmware/core must use integer arithmetic only)")
    notes = [f"{f}: {', '.join(sorted(i))}" for f, i in sorted(moves.items())]
    return errors, notes


def check_stack_usage(objs):
    errors = []
    worst = (0, "?")
    for obj in objs:
        su = os.path.splitext(obj)[0] + ".su"
        if not os.path.exists(su):
            errors.append(f"{su}: missing (-fstack-usage output of {obj})")
            continue
        with open(su, encoding="utf-8") as f:
            for line in f:
                fields = line.rstrip("\n").split("\t")
                if len(fields) != 3:
                    continue
                loc, size, kind = fields
                func = loc.rsplit(":", 1)[-1]
                if int(size) > worst[0]:
                    worst = (int(size), func)
                if kind != "static":
                    errors.append(f"{su}: function '{func}' has a {kind} stack frame ({size} B, "
                                  f"at {loc.rsplit(':', 1)[0]}): firmware/core needs bounded "
                                  "static frames (no VLA, no alloca)")
    return errors, worst


# Library routines (libgcc, newlib) have no call-graph information; this much stack is assumed
# for each, and the report names them. __aeabi_uldivmod → __udivmoddi4 uses < 40 B on
# Cortex-M (gcc 12, -O2 libgcc); memcpy/memset of newlib-nano are leaf functions.
LIB_STACK_ASSUMED = 64
NODE_RE = re.compile(r'^node: \{ title: "([^"]+)" label: "([^"]*)"')
EDGE_RE = re.compile(r'^edge: \{ sourcename: "([^"]+)" targetname: "([^"]+)"')
FRAME_RE = re.compile(r"\\n(\d+) bytes \((static|dynamic[a-z,]*)\)")


def parse_callgraphs(paths):
    frames, edges = {}, {}
    for path in paths:
        try:
            with open(path, encoding="utf-8") as f:
                for line in f:
                    m = NODE_RE.match(line)
                    if m:
                        fm = FRAME_RE.search(m.group(2))
                        if fm:
                            frames[m.group(1)] = int(fm.group(1))
                        else:
                            frames.setdefault(m.group(1), None)  # external: no information
                        continue
                    m = EDGE_RE.match(line)
                    if m:
                        edges.setdefault(m.group(1), set()).add(m.group(2))
        except OSError as e:
            sys.exit(f"check_image: cannot read {path}: {e.strerror}")
    return frames, edges


def worst_stack(root, frames, edges):
    """(bytes, chain, problems, assumed externals) of the deepest chain from root; iterative DFS
    with an explicit stack so that a deep graph cannot exhaust Python's recursion."""
    problems, assumed, indirect = [], set(), set()
    memo = {}
    state = {}  # 1 = on the current path, 2 = done

    def cost(n):
        f = frames.get(n)
        if f is None:
            if "indirect" in n:
                return 0
            assumed.add(n)
            return LIB_STACK_ASSUMED
        return f

    work = [(root, iter(sorted(edges.get(root, ()))))]
    state[root] = 1
    path = [root]
    while work:
        node, it = work[-1]
        child = next(it, None)
        if child is None:
            best, best_chain = 0, []
            for c in edges.get(node, ()):
                if c in memo and memo[c][0] > best:
                    best, best_chain = memo[c]
            memo[node] = (cost(node) + best, [node] + best_chain)
            state[node] = 2
            work.pop()
            path.pop()
            continue
        if "indirect" in child:
            indirect.add(node)
            continue
        if state.get(child) == 1:
            cyc = path[path.index(child):] + [child]
            problems.append(f"recursion {' -> '.join(cyc)} (reachable from {root}): stack "
                            "depth is unbounded")
            continue
        if state.get(child) == 2:
            continue
        state[child] = 1
        path.append(child)
        work.append((child, iter(sorted(edges.get(child, ())))))
    total, chain = memo.get(root, (0, [root]))
    return total, chain, problems, assumed, indirect


def sizes(elf, size_tool, regions):
    out = run([size_tool, "-A", "-d", elf])
    used = {name: 0 for name in regions}
    detail = {name: [] for name in regions}
    for line in out.splitlines()[2:]:
        parts = line.split()
        if len(parts) != 3 or not parts[1].isdigit():
            continue
        sec, sz, addr = parts[0], int(parts[1]), int(parts[2])
        if sz == 0:
            continue
        for name, (origin, length) in regions.items():
            if origin <= addr < origin + length:
                used[name] += sz
                detail[name].append(f"{sec} {sz}")
        if sec == ".data" and "flash" in regions:  # initial values are stored in flash too
            used["flash"] += sz
            detail["flash"].append(f".data(init) {sz}")
    return used, detail


def main(argv):
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--elf", required=True)
    ap.add_argument("--map")
    ap.add_argument("--core-objs", nargs="*", default=[])
    ap.add_argument("--flash", default="0x08000000:0x100000")
    ap.add_argument("--ram", default="0x20000000:0x20000")
    ap.add_argument("--ccm")
    ap.add_argument("--prefix", default="arm-none-eabi-")
    ap.add_argument("--quiet", action="store_true", help="no size report")
    ap.add_argument("--callgraph", nargs="*", default=[], help="-fcallgraph-info=su .ci files")
    ap.add_argument("--stack-root", nargs="*", default=["main", "SysTick_Handler"])
    ap.add_argument("--stack-reserve", type=int, default=8192)
    ap.add_argument("--exception-frame", type=int, default=104,
                    help="bytes an interrupt pushes (104 with the FP context)")
    args = ap.parse_args(argv[1:])
    if not os.path.exists(args.elf):
        sys.exit(f"check_image: {args.elf}: no such file")

    regions = {"flash": parse_region(args.flash, "flash"), "RAM": parse_region(args.ram, "ram")}
    if args.ccm:
        regions["CCM RAM"] = parse_region(args.ccm, "ccm")

    errors = check_symbols(args.elf, args.prefix + "nm", args.map)
    insn_errors, fp_moves = check_float_insns(args.core_objs, args.prefix + "objdump")
    errors += insn_errors
    su_errors, worst = check_stack_usage(args.core_objs)
    errors += su_errors
    stack_lines = []
    if args.callgraph:
        frames, edges = parse_callgraphs(args.callgraph)
        total = 0
        for i, root in enumerate(args.stack_root):
            if root not in frames:
                errors.append(f"stack: root function '{root}' is not in the call graphs")
                continue
            depth, chain, problems, assumed, indirect = worst_stack(root, frames, edges)
            errors += problems
            extra = args.exception_frame if i > 0 else 0  # interrupts stack on top of main
            total += depth + extra
            note = (f"; assumed {LIB_STACK_ASSUMED} B for {', '.join(sorted(assumed))}"
                    if assumed else "")
            if indirect:
                note += ("; NOT counted: targets of indirect calls in "
                         + ", ".join(sorted(n.rsplit(":", 1)[-1] for n in indirect)))
            stack_lines.append(f"  stack: {root} {depth} B"
                               + (f" + {extra} B exception frame" if extra else "")
                               + f" via {' -> '.join(c.rsplit(':', 1)[-1] for c in chain)}{note}")
        stack_lines.append(f"  stack: worst case {total} B of the {args.stack_reserve} B reserve "
                           f"({100.0 * total / args.stack_reserve:.1f} %)")
        if total > args.stack_reserve:
            errors.append(f"stack: worst case {total} B exceeds the {args.stack_reserve} B "
                          "reserve (STACK_SIZE in the linker script)")

    if not args.quiet:
        print(run([args.prefix + "size", args.elf]).rstrip())
        used, detail = sizes(args.elf, args.prefix + "size", regions)
        for name, (origin, length) in regions.items():
            pct = 100.0 * used[name] / length
            print(f"  {name:8s} {used[name]:8d} B of {length:8d} B ({pct:5.1f} %)   "
                  f"[{', '.join(detail[name]) or 'empty'}]")
        print(f"  core: {len(args.core_objs)} object(s); largest stack frame {worst[0]} B "
              f"({worst[1]})")
        for line in stack_lines:
            print(line)
        if fp_moves:
            print(f"  note: {len(fp_moves)} core function(s) use FPU registers only to move integer "
                  "data (GCC register allocation, no floating-point computation): "
                  + "; ".join(fp_moves[:6]) + (" ..." if len(fp_moves) > 6 else ""))
    for e in errors:
        print(e, file=sys.stderr)
    if errors:
        print(f"check_image: {len(errors)} violation(s): {args.elf} FAILS the image checks",
              file=sys.stderr)
        return 1
    print(f"check_image: {args.elf}: no heap, no floating point, bounded static stack frames"
          + (", worst-case stack fits" if args.callgraph else "") + ": ok")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
