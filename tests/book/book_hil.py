"""HIL tests of the book's interaction controllers (Siciliano & Villani, Ch.3-4) on the MuJoCo
plant: each case runs one scenario of hil/scenarios/book/ through hil/run (loopback, lockstep)
and asserts the property the book claims, under the condition the scenario states.

  python3 tests/book/book_hil.py --build BUILD --out DIR --junit FILE [CASE ...]

Prints one line per case with the measured figures; exit 0 only if every case passed.
Wall geometry (all scenarios): face x = 450 mm, normal n_w = (1, 0), ball radius 4 mm, so the
undeformed surface for the ball centre is p_o,x = 0.446 m.
"""
from __future__ import annotations

import argparse
import math
import os
import subprocess
import sys
import time
import tomllib
import xml.etree.ElementTree as ET

import numpy as np

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
sys.path.insert(0, ROOT)
from hil.runner import lcmlog, telemetry  # noqa: E402

SCEN = os.path.join(ROOT, "hil", "scenarios", "book")
P_O_X = 0.446  # undeformed wall surface for the ball centre [m]
PHASE_TRACK = 2


class Session:
    def __init__(self, folder: str, scenario: str):
        self.folder = folder
        with open(scenario, "rb") as f:
            self.sc = tomllib.load(f)
        self.params = self.sc["controller"].get("params", {})
        with open(os.path.join(SCEN, self.sc["plant"]["config"])) as f:
            kv = dict(l.split("#")[0].split("=", 1) for l in f if "=" in l.split("#")[0])
        self.plant = {k.strip(): float(v) for k, v in kv.items()}
        ev = lcmlog.read(os.path.join(folder, "telemetry.lcmlog"))
        self.a = telemetry._type("telemetry_t").decode(
            [e.data for e in ev if e.channel == telemetry.TELEMETRY_CHANNEL], telemetry.TELEMETRY_CHANNEL)
        tr = lcmlog.read(os.path.join(folder, "truth.lcmlog"))
        b = telemetry._type("plant_truth_t").decode(
            [e.data for e in tr if e.channel == telemetry.TRUTH_CHANNEL], telemetry.TRUTH_CHANNEL)
        # truth row answering each telemetry tick
        idx = np.searchsorted(b["tick"], self.a["tick"])
        idx = np.clip(idx, 0, len(b["tick"]) - 1)
        self.b = {k: b[k][idx] for k in b.dtype.names}
        ph = self.a["phase"]
        track = np.nonzero(ph == PHASE_TRACK)[0]
        if len(track) == 0:
            raise AssertionError("the session never reached the tracking phase")
        self.i0 = int(track[0])
        self.i1 = int(track[-1]) + 1  # end of the (first, continuous) tracking phase
        gaps = np.nonzero(np.diff(track) != 1)[0]
        if len(gaps):
            self.i1 = int(track[gaps[0]]) + 1
        self.press_ticks = int(round(float(self.params.get("bk_press_s", 1.0)) * 1000))
        self.k = self.plant["contact.k_wood"]
        th0 = float(self.a["theta"][self.i0])
        self.n0 = np.array([math.cos(th0), math.sin(th0)])
        self.t0 = np.array([math.sin(th0), -math.cos(th0)])
        self.p0 = np.array([self.a["x"][self.i0], self.a["y"][self.i0]])

    def win(self, start: int, end: int) -> slice:
        """Ticks [start, end) counted from the first tracking tick."""
        return slice(self.i0 + start, self.i0 + end)

    def fn_tel(self, s: slice) -> np.ndarray:
        return self.a["fn"][s]

    def fn_true(self, s: slice) -> np.ndarray:
        # contact force ON the probe along the wall's outward normal (-x) = force on the wall, +x
        return -self.b["contact_force"][s, 0]

    def fault(self) -> int:
        return int(self.a["fault"].max())


def check_s8(s: Session) -> tuple[bool, str]:
    kp = float(s.params["s8_kp"])
    press = float(s.params["bk_press"])
    pd = s.p0 + press * s.n0
    expect = s.k * kp / (s.k + kp) * (pd[0] - P_O_X)
    if s.i0 + s.press_ticks > s.i1:
        raise AssertionError(f"the tracking phase ended {s.press_ticks - (s.i1 - s.i0)} ticks before the "
                             f"end of the hold (contact lost?)")
    w = s.win(s.press_ticks - 300, s.press_ticks)
    f_tel = float(np.mean(s.fn_tel(w)))
    f_true = float(np.mean(s.fn_true(w)))
    e_tel = (f_tel - expect) / expect
    e_true = (f_true - expect) / expect
    ok = abs(e_tel) <= 0.05 and abs(e_true) <= 0.05 and s.fault() == 0
    return ok, (f"k={s.k:.0f} k_P={kp:.0f}: n.(p_d-p_o)={1000 * (pd[0] - P_O_X):.2f} mm, "
                f"k k_P/(k+k_P) n.(p_d-p_o) = {expect:.2f} N; measured (last 0.3 s of the hold) "
                f"firmware {f_tel:.2f} N ({100 * e_tel:+.1f} %), plant truth {f_true:.2f} N "
                f"({100 * e_true:+.1f} %); bound 5 %")


def check_s8_figure(s: Session) -> tuple[bool, str]:
    ok, msg = check_s8(s)
    return s.fault() == 0, msg + (" [within 5 %]" if ok else " [NOT within 5 %: figure only, joint stiction]")


# asserted cases (make test-book-hil runs these)
CASES = {
    "s8-k5000": check_s8,
    "s8-k10000": check_s8,
    "s8-k15000": check_s8,
}
# figures only (run when named): the property's condition does not hold, the number is recorded
FIGURES = {
    "s8-k10000-jf": check_s8_figure,
}


def run_case(name: str, build: str, out: str) -> tuple[bool, str, float]:
    scen = os.path.join(SCEN, name + ".toml")
    folder = os.path.join(out, name)
    t0 = time.monotonic()
    r = subprocess.run([sys.executable, "-m", "hil.runner", scen, "--out", folder, "--force",
                        "--build", build, "--no-build", "--quiet"], cwd=ROOT,
                       stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
    if r.returncode != 0:
        return False, f"hil/run exit {r.returncode}: {r.stdout.strip().splitlines()[-3:]}", time.monotonic() - t0
    try:
        ok, msg = {**CASES, **FIGURES}[name](Session(folder, scen))
    except AssertionError as e:
        ok, msg = False, str(e)
    return ok, msg, time.monotonic() - t0


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--build", default="build")
    ap.add_argument("--out", required=True)
    ap.add_argument("--junit")
    ap.add_argument("cases", nargs="*")
    o = ap.parse_args()
    names = o.cases or list(CASES)
    bad = [n for n in names if n not in CASES and n not in FIGURES]
    if bad:
        print(f"book_hil: unknown case(s) {', '.join(bad)}; known: {', '.join([*CASES, *FIGURES])}", file=sys.stderr)
        return 2
    suite = ET.Element("testsuite", name="book-hil", tests=str(len(names)))
    nfail = 0
    for n in names:
        ok, msg, dt = run_case(n, o.build, o.out)
        print(f"{'PASS' if ok else 'FAIL'} {n}: {msg}  [{dt:.1f} s]", flush=True)
        tc = ET.SubElement(suite, "testcase", classname="book-hil", name=n, time=f"{dt:.2f}")
        ET.SubElement(tc, "system-out").text = msg
        if not ok:
            nfail += 1
            ET.SubElement(tc, "failure", message=msg)
    suite.set("failures", str(nfail))
    if o.junit:
        os.makedirs(os.path.dirname(os.path.abspath(o.junit)), exist_ok=True)
        ET.ElementTree(suite).write(o.junit, encoding="utf-8", xml_declaration=True)
    print(f"book-hil: {len(names) - nfail}/{len(names)} passed")
    return 0 if nfail == 0 else 1


if __name__ == "__main__":
    sys.exit(main())
