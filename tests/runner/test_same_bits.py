"""Same bits across a redesign (issue 16): lockstep sessions with a fixed seed must give the
telemetry content hash (hil.runner.telemetry.content_hash: every decoded telemetry and ground-
truth field except the wall-clock ones) recorded in same_bits.json from the commit named there.

The set: the default session (`make hil`), the project-default paper experiment on A-F and the
paper's literal configuration on C (repetitions cut to 2 so that the ILC's update and the second
repetition's correction are in the hash), and one contour session of every book mode on C (the
comparison's scenarios).  A change that is meant to change behaviour re-records the table
(`python tests/runner/test_same_bits.py --record`, or `--record --only CASE ...` for the cases it
changes: the other hashes are kept, the re-recorded ones listed under "rerecorded" with their
commit) and says so in its commit; a redesign must not.  Each case can fail on its own: a hash differs, the session failed, or it logged nothing.
"""
import json
import os
import re
import subprocess
import sys

import pytest

ROOT = os.path.abspath(os.path.join(os.path.dirname(__file__), "..", ".."))
BUILD = os.environ.get("BUILD", "build")
TABLE = os.path.join(os.path.dirname(__file__), "same_bits.json")
SC = os.path.join(ROOT, "hil", "scenarios")

# case name -> (scenario file, repetitions override or None)
CASES = {
    "default": ("default.toml", None),
    **{f"paper-default-{w}": (f"paper-default/{w}.toml", 2) for w in "ABCDEF"},
    "paper-C": ("paper/C.toml", 2),
    **{f"ct-C-{m}": (f"modes/ct-C/{m}.toml", None)
       for m in ("hybrid", "s1", "s8", "s10", "s11", "s14", "s15", "s16", "s17", "s18", "s20", "s21",
                 "s23", "s24", "s25", "s26")},
}


def scenario_text(path, reps):
    with open(path) as f:
        text = f.read()
    # loopback (the content hash does not depend on the transport; loopback is the fastest)
    text = re.sub(r'(?m)^transport\s*=.*$', 'transport = "loopback"', text)
    if reps is not None:
        text, n = re.subn(r'(?m)^repetitions\s*=\s*\d+', f'repetitions = {reps}', text)
        assert n == 1, f"{path}: no repetitions key to override"
    # relative paths in the scenario stay relative to its own folder
    return text


def run_case(name, tmpdir):
    rel, reps = CASES[name]
    src = os.path.join(SC, rel)
    scen = os.path.join(os.path.dirname(src), f".same-bits-{name}.toml")
    with open(scen, "w") as f:
        f.write(scenario_text(src, reps))
    out = os.path.join(tmpdir, name)
    try:
        r = subprocess.run([os.path.join(ROOT, "hil", "run"), scen, "--out", out, "--build", BUILD,
                            "--no-build", "--force", "--quiet"], capture_output=True, text=True,
                           timeout=900, env=dict(os.environ, HIL_PYTHON=sys.executable))
    finally:
        os.unlink(scen)
    doc = None
    rp = os.path.join(out, "report.json")
    if os.path.isfile(rp):
        with open(rp) as f:
            doc = json.load(f)
    h = (doc or {}).get("telemetry", {}).get("content_hash")
    return r, doc, h


def recorded():
    with open(TABLE) as f:
        return json.load(f)


@pytest.mark.parametrize("name", sorted(CASES))
def test_same_telemetry_hash(name, tmp_path):
    want = recorded()["hashes"].get(name)
    assert want, f"{name}: no recorded hash in {TABLE} (re-record: {__file__} --record)"
    r, doc, h = run_case(name, str(tmp_path))
    assert doc is not None, f"{name}: no report (exit {r.returncode}): {r.stderr[-2000:]}"
    assert h, f"{name}: the session logged no telemetry"
    assert h == want, (f"{name}: telemetry content hash {h} differs from {want}, recorded at "
                       f"{recorded()['commit']}: behaviour changed")


def main():
    import argparse
    import tempfile
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--record", action="store_true", help="write same_bits.json from this tree")
    ap.add_argument("--only", nargs="*", help="case names (with --record: only these are re-recorded, "
                    "the other hashes are kept)")
    a = ap.parse_args()
    unknown = [n for n in a.only or () if n not in CASES]
    if unknown:
        ap.error(f"--only: unknown case(s) {' '.join(unknown)}; expected some of: {' '.join(sorted(CASES))}")
    commit = subprocess.run(["git", "-C", ROOT, "rev-parse", "--short", "HEAD"], capture_output=True,
                            text=True).stdout.strip()
    dirty = subprocess.run(["git", "-C", ROOT, "status", "--porcelain", "firmware", "sim", "hil"],
                           capture_output=True, text=True).stdout.strip()
    hashes = {}
    with tempfile.TemporaryDirectory() as tmp:
        for name in sorted(a.only or CASES):
            r, doc, h = run_case(name, tmp)
            print(f"{name:22s} exit {r.returncode} {h}", flush=True)
            if not h:
                sys.exit(f"{name}: no hash (exit {r.returncode}): {r.stderr[-2000:]}")
            hashes[name] = h
    if a.record:
        stamp = commit + (" (dirty)" if dirty else "")
        if a.only:
            # re-record only the named cases: the other cases keep their hashes (and the commit
            # they were recorded at); the re-recorded ones are listed with their own commit
            table = recorded()
            table["hashes"].update(hashes)
            table.setdefault("rerecorded", {}).update({n: stamp for n in hashes})
        else:
            table = {"commit": stamp, "build": BUILD, "hashes": hashes}
        with open(TABLE, "w") as f:
            json.dump(table, f, indent=1, sort_keys=True)
            f.write("\n")
        print(f"wrote {TABLE}")
    else:
        want = recorded()["hashes"]
        bad = [n for n in hashes if hashes[n] != want.get(n)]
        print("same bits" if not bad else f"DIFFERENT: {' '.join(bad)}")
        sys.exit(1 if bad else 0)


if __name__ == "__main__":
    sys.path.insert(0, ROOT)
    main()
