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


def check_s8(s: Session, gain: str = "s8_kp") -> tuple[bool, str]:
    """S8 (3.12), and S10/S11's static relation with K_p in place of K_P."""
    kp = float(s.params[gain])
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


def check_s11(s: Session) -> tuple[bool, str]:
    return check_s8(s, "imp_kp")


def check_s20(s: Session) -> tuple[bool, str]:
    """S20 with a wrong design stiffness: the force error -> 0 while the ramp tracks and at rest;
    the RMS error during the f_d ramp is printed."""
    ok, msg = check_parallel(s, 0.1)
    ramp = s.win(0, 1500)
    e = s.fn_tel(ramp) - s.a["fn_ref"][ramp]
    return ok, msg + f"; RMS f_n - f_d(t) during the first 1.5 s (f_d ramp) {float(np.sqrt(np.mean(e ** 2))):.2f} N"


def _fd(s: Session) -> float:
    return float(s.sc["task"]["force_n"])


def _hold_end(s: Session) -> slice:
    """The last 0.5 s of the tracking phase (the hold at its end)."""
    return slice(s.i1 - 500, s.i1)


FORCE_TOL_N = 0.2  # |mean f_n - f_d| at the end of a hold, for "force error -> 0"


def check_s14(s: Session) -> tuple[bool, str]:
    """S14/S15 (4.7): f_inf = f_d with the integral action; no trajectory (the pose is held)."""
    if s.i1 - s.i0 < s.press_ticks - 1:
        raise AssertionError(f"the tracking phase lasted {s.i1 - s.i0} ticks, expected the "
                             f"{s.press_ticks}-tick hold (contact lost?)")
    w = _hold_end(s)
    fd = _fd(s)
    e_tel = float(np.mean(s.fn_tel(w))) - fd
    e_true = float(np.mean(s.fn_true(w))) - fd
    w1 = s.win(0, 500)
    e_first = float(np.mean(np.abs(s.fn_tel(w1) - fd)))
    ok = abs(e_tel) <= FORCE_TOL_N and abs(e_true) <= FORCE_TOL_N and s.fault() == 0
    return ok, (f"k={s.k:.0f}: f_d={fd:.0f} N; mean |f_n - f_d| first 0.5 s {e_first:.2f} N; last 0.5 s "
                f"of the {s.press_ticks / 1000:.1f} s hold: firmware {e_tel:+.3f} N, plant truth "
                f"{e_true:+.3f} N (peak {float(np.max(s.fn_tel(s.win(0, s.i1 - s.i0)))):.1f} N); "
                f"bound {FORCE_TOL_N} N")


def check_parallel(s: Session, tol_t_mm: float) -> tuple[bool, str]:
    """S16/S18 (4.18)-(4.19): n.f -> f_d and the tangential position error -> 0 at the end of
    the slide (p_d,t = trk_len, held), while the normal force is regulated."""
    L = float(s.sc["task"]["length_mm"]) / 1000.0
    w = _hold_end(s)
    fd = _fd(s)
    e_f = float(np.mean(s.fn_tel(w))) - fd
    e_f_true = float(np.mean(s.fn_true(w))) - fd
    pe = np.stack([s.a["x"][w], s.a["y"][w]], axis=1)
    e_t = float(np.mean(L - (pe - s.p0) @ s.t0))  # p_d,t - p_e,t (encoder FK)
    tip = np.stack([s.b["tip"][w, 0], s.b["tip"][w, 1]], axis=1)
    e_t_true = float(np.mean(L - (tip - s.p0) @ s.t0))  # from the plant's true ball centre
    slide = s.win(s.press_ticks, s.i1 - s.i0 - s.press_ticks)
    rms_slide = float(np.sqrt(np.mean((s.fn_tel(slide) - fd) ** 2)))
    ok = (abs(e_f) <= FORCE_TOL_N and abs(e_f_true) <= FORCE_TOL_N and abs(e_t) * 1000 <= tol_t_mm
          and s.fault() == 0)
    return ok, (f"k={s.k:.0f}: after the {L * 1000:.0f} mm slide, last 0.5 s of the hold: n.f - f_d "
                f"firmware {e_f:+.3f} N, truth {e_f_true:+.3f} N (bound {FORCE_TOL_N}); tangential error "
                f"p_d,t - p_e,t {1000 * e_t:+.3f} mm (truth tip {1000 * e_t_true:+.3f} mm; bound "
                f"{tol_t_mm} mm); RMS n.f - f_d while sliding {rms_slide:.2f} N")


def check_s16(s: Session) -> tuple[bool, str]:
    return check_parallel(s, 0.1)


def check_s18(s: Session) -> tuple[bool, str]:
    return check_parallel(s, 0.1)


# asserted cases (make test-book-hil runs these)
CASES = {
    "s8-k5000": check_s8,
    "s8-k10000": check_s8,
    "s8-k15000": check_s8,
    "s14-k5000": check_s14,
    "s14-k10000": check_s14,
    "s14-k15000": check_s14,
    "s16-k10000": check_s16,
    "s18-k10000": check_s18,
    "s11-k5000": check_s11,
    "s11-k10000": check_s11,
    "s11-k15000": check_s11,
    "s20-k5000": check_s20,
    "s20-k10000": check_s20,
    "s23-k10000": check_s18,
    "s26-k10000": check_s18,
    "s24-k10000": check_s18,
    "s21-k10000": check_s18,
    "s25-k10000": check_s18,
}
# figures only (run when named): the property's condition does not hold, the number is recorded
def figure(check):
    """A figure-only case: the property is evaluated and printed, passing needs only a clean run."""
    def f(s: Session) -> tuple[bool, str]:
        ok, msg = check(s)
        return s.fault() == 0, msg + (" [within the bound]" if ok else " [NOT within the bound: figure only]")
    return f


FIGURES = {
    "s8-k10000-jf": figure(check_s8),
    "s14-k5000-jf": figure(check_s14),
    "s14-k10000-jf": figure(check_s14),
    "s14-k15000-jf": figure(check_s14),
    "s16-k10000-jf": figure(check_s16),
    "s16-k10000-mu0.3": figure(check_s16),
    "s16-k10000-mu0.3-jf": figure(check_s16),
    "s18-k10000-jf": figure(check_s18),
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
