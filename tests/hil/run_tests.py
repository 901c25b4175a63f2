#!/usr/bin/env python3
"""run_tests.py — a small stdlib test runner for tests/hil/test_*.py (pytest-style plain
functions named test_*, using assert; raise unittest.SkipTest to skip).

    run_tests.py [--junit FILE] [-k SUBSTRING] FOLDER_OR_FILE...

Prints one line per test and, last, "N passed, M failed, K skipped"; writes JUnit XML; exit 1
if any test failed or none ran.  (The files also run under pytest unchanged.)
"""
import argparse
import importlib.util
import os
import sys
import time
import traceback
import unittest
from xml.sax.saxutils import escape, quoteattr


def discover(paths):
    files = []
    for p in paths:
        if os.path.isdir(p):
            files += sorted(os.path.join(p, f) for f in os.listdir(p)
                            if f.startswith('test_') and f.endswith('.py'))
        else:
            files.append(p)
    return files


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split('\n')[0])
    ap.add_argument('--junit')
    ap.add_argument('-k', default='')
    ap.add_argument('paths', nargs='+')
    args = ap.parse_args(argv)
    results = []  # (suite, name, status, seconds, message)
    for path in discover(args.paths):
        suite = os.path.splitext(os.path.basename(path))[0]
        sys.path.insert(0, os.path.dirname(os.path.abspath(path)))
        try:
            spec = importlib.util.spec_from_file_location(suite, path)
            mod = importlib.util.module_from_spec(spec)
            spec.loader.exec_module(mod)
        except Exception:
            results.append((suite, '<import>', 'failed', 0.0, traceback.format_exc()))
            print(f'FAIL {suite}: import error\n{traceback.format_exc()}')
            continue
        for name in [n for n in vars(mod) if n.startswith('test_') and callable(getattr(mod, n))]:
            if args.k not in f'{suite}.{name}':
                continue
            t0 = time.monotonic()
            try:
                getattr(mod, name)()
                status, msg = 'passed', ''
            except unittest.SkipTest as e:
                status, msg = 'skipped', str(e)
            except Exception:
                status, msg = 'failed', traceback.format_exc()
            dt = time.monotonic() - t0
            results.append((suite, name, status, dt, msg))
            print(f'{status.upper():7} {suite}.{name} ({dt:.2f} s){(": " + msg.strip()) if msg and status != "passed" else ""}',
                  flush=True)
    npass = sum(1 for r in results if r[2] == 'passed')
    nfail = sum(1 for r in results if r[2] == 'failed')
    nskip = sum(1 for r in results if r[2] == 'skipped')
    if args.junit:
        with open(args.junit, 'w', encoding='utf-8') as f:
            f.write('<?xml version="1.0" encoding="UTF-8"?>\n<testsuites>\n')
            for suite in sorted({r[0] for r in results}):
                rs = [r for r in results if r[0] == suite]
                f.write(f'  <testsuite name={quoteattr(suite)} tests="{len(rs)}" '
                        f'failures="{sum(1 for r in rs if r[2] == "failed")}" '
                        f'skipped="{sum(1 for r in rs if r[2] == "skipped")}">\n')
                for _, name, status, dt, msg in rs:
                    f.write(f'    <testcase classname={quoteattr(suite)} name={quoteattr(name)} '
                            f'time="{dt:.3f}">')
                    if status == 'failed':
                        f.write(f'<failure message={quoteattr(msg.strip().splitlines()[-1] if msg.strip() else "failed")}>'
                                f'{escape(msg)}</failure>')
                    elif status == 'skipped':
                        f.write(f'<skipped message={quoteattr(msg)}/>')
                    f.write('</testcase>\n')
                f.write('  </testsuite>\n')
            f.write('</testsuites>\n')
    print(f'{npass} passed, {nfail} failed, {nskip} skipped')
    return 1 if nfail or not results else 0


if __name__ == '__main__':
    sys.exit(main())
