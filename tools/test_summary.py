#!/usr/bin/env python3
"""Summarise every JUnit XML file under a folder (the end of `make test`).

Usage: test_summary.py FOLDER [--build-failed] [--targets-failed]

Prints one line per test suite (file, suite, passed/failed/skipped) and, as the very last line,
exactly ``summary: N passed, M failed``.  A test case counts as failed when it has a <failure>
or <error> child, as skipped when it has <skipped>, and as passed otherwise.  A file that is not
well-formed XML (e.g. a test binary that crashed while writing it) counts as one failure.

`make test` passes --build-failed when the build (make -k) failed, which counts as one more
failure, and --targets-failed when a test target exited non-zero: if no JUnit file shows a
failure, that counts as one failure too (a target that failed before writing its XML).

Exit status: 0 when at least one test ran and none failed; 1 when any failed, when no JUnit XML
was found ("ran no test"), or when no test case was found at all; 2 on a usage error.
"""
import sys
import xml.etree.ElementTree as ET
from pathlib import Path

USAGE = ("usage: test_summary.py FOLDER [--build-failed] [--targets-failed]   "
         "(prints per-suite counts of every JUnit XML under FOLDER)")


def suites_of(root):
    """The <testsuite> elements of a parsed document (root may be <testsuites> or <testsuite>)."""
    if root.tag == "testsuite":
        return [root]
    return list(root.iter("testsuite"))


def count_suite(suite):
    passed = failed = skipped = 0
    failed_names = []
    for case in suite.iter("testcase"):
        if case.find("failure") is not None or case.find("error") is not None:
            failed += 1
            failed_names.append(case.get("name", "?"))
        elif case.find("skipped") is not None:
            skipped += 1
        else:
            passed += 1
    return passed, failed, skipped, failed_names


def main(argv):
    if len(argv) == 2 and argv[1] in ("-h", "--help"):
        print(USAGE)
        print(__doc__)
        return 0
    flags = [a for a in argv[2:]]
    if len(argv) < 2 or argv[1].startswith("-") or any(
            f not in ("--build-failed", "--targets-failed") for f in flags):
        print(USAGE, file=sys.stderr)
        return 2
    folder = Path(argv[1])
    build_failed = "--build-failed" in flags
    targets_failed = "--targets-failed" in flags
    files = sorted(folder.rglob("*.xml")) if folder.is_dir() else []
    total_passed = total_failed = 0
    if not files:
        why = "does not exist" if not folder.exists() else "holds no *.xml file"
        print(f"test_summary: ran no test: {folder} {why}", file=sys.stderr)
        print(f"summary: 0 passed, {int(build_failed or targets_failed)} failed")
        return 1
    for path in files:
        rel = path.relative_to(folder)
        try:
            root = ET.parse(path).getroot()
        except ET.ParseError as e:
            print(f"  {rel}: not well-formed JUnit XML ({e}): counted as 1 failure")
            total_failed += 1
            continue
        suites = suites_of(root)
        if not suites:
            print(f"  {rel}: no <testsuite> element: counted as 1 failure")
            total_failed += 1
            continue
        for suite in suites:
            p, f, s, names = count_suite(suite)
            total_passed += p
            total_failed += f
            line = f"  {rel}: {suite.get('name', '?')}: {p} passed, {f} failed"
            if s:
                line += f", {s} skipped"
            if names:
                line += "  (failed: " + ", ".join(names) + ")"
            print(line)
    if build_failed:
        print("  build: the build failed (make -k build-all; see the errors above): 1 failure")
        total_failed += 1
    if targets_failed and total_failed == 0:
        print("  test targets: a test target exited non-zero without a JUnit failure "
              "(see its output above): 1 failure")
        total_failed += 1
    if total_passed + total_failed == 0:
        print(f"test_summary: ran no test: the XML files under {folder} hold no test case",
              file=sys.stderr)
        print("summary: 0 passed, 0 failed")
        return 1
    print(f"summary: {total_passed} passed, {total_failed} failed")
    return 1 if total_failed else 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
