#!/usr/bin/env python3
"""test_pil.py — processor-in-the-loop against the same session in process (docs/pil.md).

Runs a scenario with controller.target = "pil" (the control core on the emulated Cortex-M4) and
the same scenario with controller.target = "host" (in the firmware process), then checks:
  - both sessions pass and the PIL target ended cleanly (pil.json: target_exit 0, steps > 0);
  - the telemetry content hashes (hil/runner/telemetry.content_hash: every telemetry and truth
    field but the wall-clock ones) are equal: torques, duties, fn_ilc, ... bit for bit;
    if not, the first differing field and tick are named;
  - the repetition-by-repetition RMS figures are identical;
  - the ILC acted in the session (some tick with fn_ilc != 0), so the learner was exercised.
Prints the PIL's instruction counts per tick (pil.json). Exit 0 pass, 1 fail, 2 usage.
Usage: test_pil.py --build BUILD [--scenario FILE] [--out DIR]
"""
import argparse
import json
import os
import re
import shutil
import subprocess
import sys

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
sys.path.insert(0, ROOT)


def run(scenario, out, build):
    shutil.rmtree(out, ignore_errors=True)  # this test's own folder: no figures of an earlier run
    cmd = [os.path.join(ROOT, "hil", "run"), scenario, "--build", build, "--no-build", "--out", out,
           "--force", "--quiet"]
    r = subprocess.run(cmd, capture_output=True, text=True, cwd=ROOT)
    print(r.stdout.strip())
    if r.returncode != 0:
        print(r.stderr.strip())
    rep = os.path.join(out, "report.json")
    return r.returncode, json.load(open(rep)) if os.path.isfile(rep) else None


def first_difference(a_dir, b_dir):
    """(field, tick index) of the first telemetry difference, or None."""
    import numpy as np
    from hil.runner import lcmlog, telemetry
    arrs = []
    for d in (a_dir, b_dir):
        ev = lcmlog.read(os.path.join(d, "telemetry.lcmlog"), truncated_ok=True)
        data = [e.data for e in ev if e.channel == telemetry.TELEMETRY_CHANNEL]
        arrs.append(telemetry._type("telemetry_t").decode(data, telemetry.TELEMETRY_CHANNEL))
    a, b = arrs
    if len(a) != len(b):
        return ("(number of records)", f"{len(a)} vs {len(b)}")
    for name in a.dtype.names:
        if name in telemetry.UNREPRODUCIBLE:
            continue
        x, y = np.ascontiguousarray(a[name]), np.ascontiguousarray(b[name])
        ne = np.nonzero((x != y).reshape(len(x), -1).any(axis=1))[0]
        if len(ne):
            return (name, int(ne[0]))
    return None


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--build", default="build")
    ap.add_argument("--scenario", default=os.path.join(ROOT, "hil", "scenarios", "pil", "short.toml"))
    ap.add_argument("--out", default=None)
    a = ap.parse_args()
    out = os.path.abspath(a.out or os.path.join(ROOT, a.build, "pil-test"))
    os.makedirs(out, exist_ok=True)
    text = open(a.scenario, encoding="utf-8").read()
    if not re.search(r'^target\s*=\s*"pil"', text, re.M):
        print(f"test_pil: {a.scenario}: expected controller.target = \"pil\"", file=sys.stderr)
        return 2
    host = os.path.join(out, "host.toml")
    with open(host, "w", encoding="utf-8") as fh:
        fh.write(re.sub(r'^target\s*=\s*"pil"', 'target = "host"', text, flags=re.M))
    fails = []
    # a target that is not one is refused at start-up, naming the command and what went wrong
    fw = os.path.join(ROOT, a.build, "bin", "scara-fc")
    # (a target that exits at once: the write or the read fails first, whichever the race gives)
    for cmd, want in (("false", ("the target's output ended", "writing request 'C' to the target failed")),
                      ("cat /dev/zero", ("reply starts with 0x00 0x00",))):
        r = subprocess.run([fw, "--transport", "lcm", "--pil", cmd], capture_output=True, text=True, timeout=120)
        if r.returncode != 1 or f"--pil '{cmd}'" not in r.stderr or not any(w in r.stderr for w in want):
            fails.append(f"scara-fc --pil '{cmd}': exit {r.returncode}, stderr {r.stderr.strip()!r}: expected exit 1 "
                         f"naming the command and {want!r}")
        else:
            print(f"refused as expected: {r.stderr.strip()}")
    rc_p, pil = run(a.scenario, os.path.join(out, "pil"), a.build)
    rc_h, ref = run(host, os.path.join(out, "host"), a.build)
    if rc_p != 0 or pil is None:
        fails.append(f"the PIL session failed (hil/run exit {rc_p}; {out}/pil)")
    if rc_h != 0 or ref is None:
        fails.append(f"the in-process session failed (hil/run exit {rc_h}; {out}/host)")
    stats = None
    sp = os.path.join(out, "pil", "pil.json")
    if os.path.isfile(sp):
        stats = json.load(open(sp))
        if stats.get("target_exit") != 0 or stats.get("steps", 0) <= 0:
            fails.append(f"{sp}: target exit {stats.get('target_exit')}, steps {stats.get('steps')}: "
                         "expected exit 0 and steps > 0")
    else:
        fails.append(f"{sp}: missing (the firmware did not run under --pil)")
    if pil and ref:
        hp, hh = pil["telemetry"].get("content_hash"), ref["telemetry"].get("content_hash")
        print(f"content hash PIL       {hp}\ncontent hash in process {hh}")
        if hp is None or hp != hh:
            d = first_difference(os.path.join(out, "pil"), os.path.join(out, "host"))
            fails.append(f"telemetry content hashes differ ({hp} vs {hh}); first difference: "
                         f"{d[0]} at record {d[1]}" if d else "telemetry content hashes differ")
        for rp, rh in zip(pil["repetitions"], ref["repetitions"]):
            print(f"  rep {rp['index']}: rms fn PIL {rp['rms_fn']!r}  in process {rh['rms_fn']!r}  "
                  f"ILC correction rms {rp['ilc_correction_rms']!r}")
            for k in ("rms_fn", "rms_vt", "peak_fn", "ilc_correction_rms"):
                if rp.get(k) != rh.get(k):
                    fails.append(f"repetition {rp['index']}: {k} PIL {rp.get(k)!r} != in process {rh.get(k)!r}")
        if len(pil["repetitions"]) != len(ref["repetitions"]):
            fails.append(f"{len(pil['repetitions'])} repetitions under PIL, {len(ref['repetitions'])} in process")
        if not any(r.get("ilc_correction_rms") for r in pil["repetitions"]):
            fails.append("no repetition has a non-zero ILC correction: the learner was not exercised")
    if stats:
        print(f"PIL: {stats['steps']} steps, {stats['simulated_s']:.1f} s simulated in {stats['wall_s']:.1f} s "
              f"wall ({stats['real_time_factor']:.3f}x real time)")
        for k, r in stats["instructions"].items():
            print(f"  {k:10s} steps {r['steps']:6d}  worst {r['worst']:6d}  p99 {r['p99']:6d}  "
                  f"median {r['median']:6d}  mean {r['mean']:8.1f}")
    for f in fails:
        print(f"FAIL: {f}")
    print("test_pil: " + ("PASSED" if not fails else f"FAILED ({len(fails)})"))
    return 1 if fails else 0


if __name__ == "__main__":
    sys.exit(main())
