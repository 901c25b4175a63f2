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
from hil import kvfile  # noqa: E402
from hil.runner import lcmlog, telemetry  # noqa: E402

SCEN = os.path.join(ROOT, "hil", "scenarios", "book")
P_O_X = 0.446  # undeformed wall surface for the ball centre [m]
from hil.facts import PHASE_TRACK  # noqa: E402


def _num_or_text(v: str):
    try:
        return float(v)
    except ValueError:
        return v  # e.g. model.scara = a model file


class Session:
    def __init__(self, folder: str, scenario: str):
        self.folder = folder
        with open(scenario, "rb") as f:
            self.sc = tomllib.load(f)
        self.params = self.sc["controller"].get("params", {})
        self.plant = {}
        if "plant" in self.sc:  # the contour cases run the plant's defaults
            kv = kvfile.as_dict(os.path.join(SCEN, self.sc["plant"]["config"]), OSError, lenient=True)
            self.plant = {k: _num_or_text(v) for k, v in kv.items()}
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
        self.k = self.plant.get("contact.k_wood", 0.0)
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
    pd = s.a["md_pd"][w]  # p_d as the firmware published it (telemetry md_pd)
    e_t = float(np.mean((pd - pe) @ s.t0))  # p_d,t - p_e,t (encoder FK)
    tip = np.stack([s.b["tip"][w, 0], s.b["tip"][w, 1]], axis=1)
    e_t_true = float(np.mean((pd - tip) @ s.t0))  # from the plant's true ball centre
    # the published p_d at the end is the trajectory's end point: p0 + L t0 (odd bk_legs) or p0
    legs = int(s.params.get("bk_legs", 1))
    s_end = float(np.mean((pd - s.p0) @ s.t0))
    if abs(s_end - (L if legs % 2 else 0.0)) > 1e-6:
        raise AssertionError(f"p_d at the end of the slide is {1000 * s_end:.4f} mm along t0, expected "
                             f"{1000 * (L if legs % 2 else 0.0):.1f} mm ({legs} legs of {1000 * L:.0f} mm)")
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


# ---- helpers over the mode telemetry (telemetry_t md_*: p_d, the law's p_e, the estimates) --------
def _track(s: Session) -> slice:
    return slice(s.i0, s.i1)


def _moving(s: Session) -> np.ndarray:
    """Ticks of the tracking phase while p_d moves (press of the position laws, the slide legs)."""
    return np.linalg.norm(s.a["md_pd_d"][_track(s)], axis=1) > 1e-9


def _slide(s: Session, margin: int = 200) -> slice:
    """The slide, from the first to the last moving tick after the press, minus margin ticks
    at each end (the start-up of the estimates)."""
    mv = np.nonzero(_moving(s))[0]
    mv = mv[mv >= s.press_ticks]
    if len(mv) < 2 * margin + 10:
        raise AssertionError(f"the slide lasted {len(mv)} ticks: too short to evaluate")
    return slice(s.i0 + int(mv[0]) + margin, s.i0 + int(mv[-1]) - margin)


def _rms(v: np.ndarray) -> float:
    v = np.asarray(v)
    return float(np.sqrt(np.mean(v ** 2 if v.ndim == 1 else np.sum(v ** 2, axis=1))))


def _arm():
    """The firmware's arm model (the plant's model files through tools/gen_model.py, as the build
    generates dyn_model_gen.h), with B_p(q) from tools/gaincheck.py."""
    sys.path.insert(0, os.path.join(ROOT, "tools"))
    import gaincheck
    import gen_model
    pi = gen_model.derive(os.path.join(ROOT, "sim", "models", "scara.xml"),
                          gen_model.read_plant_drive(os.path.join(ROOT, "sim", "models", "plant.cfg")))
    return gaincheck.Arm(pi)


def check_s1(s: Session) -> tuple[bool, str]:
    """S1 (2.22), (2.26), (2.33): inverse dynamics + resolved acceleration, no force feedback.
    Along the frictionless wall the tangent is free motion; the contact force is the loop's only
    disturbance, so the error is e = p_d - p_e = B_p(q)^-1 f / K_Pp (from p_e'' = a_p - B_p^-1 f
    at rest) — asserted at the end hold and while sliding, with the firmware's model."""
    arm = _arm()
    kpp = float(s.params.get("id_kpp", 2500.0))
    a, w = s.a, _track(s)
    e = a["md_pd"][w] - a["md_pe"][w]
    f = np.stack([a["fx"][w], a["fy"][w]], axis=1)
    pred = np.array([np.linalg.solve(arm.bp(q1, q2), fi) / kpp for (q1, q2), fi in zip(a["q"][w], f)])
    end = slice(len(e) - 500, len(e))
    e_end, p_end = e[end].mean(axis=0), pred[end].mean(axis=0)
    d_end = float(np.linalg.norm(e_end - p_end))
    mv = _moving(s)
    r_slide = _rms((e - pred)[mv])
    r_t = _rms(e[mv] @ s.t0)
    ok = (d_end <= 0.1 * float(np.linalg.norm(p_end)) + 5e-6 and r_slide <= 2e-5 and s.fault() == 0)
    return ok, (f"k={s.k:.0f}, K_Pp={kpp:.0f}: end hold p_d - p_e = ({1000 * e_end[0]:+.4f}, "
                f"{1000 * e_end[1]:+.4f}) mm, B_p^-1 f/K_Pp = ({1000 * p_end[0]:+.4f}, {1000 * p_end[1]:+.4f}) mm "
                f"(|diff| {1000 * d_end:.4f} mm, bound 10 % + 0.005 mm); while sliding RMS |e - B_p^-1 f/K_Pp| "
                f"{1000 * r_slide:.4f} mm (bound 0.02 mm), tangential RMS e {1000 * r_t:.3f} mm")


def check_s15_book(s: Session) -> tuple[bool, str]:
    """S15 with the book's k_Ip = 37.5 beyond its Routh limit (book-spec [D]) — a figure: the
    force error at the end of the hold and the peak-to-peak force in its last 0.5 s."""
    ok, msg = check_s14(s)
    w = _hold_end(s)
    return ok, msg + f"; peak-to-peak f_n in the last 0.5 s {float(np.ptp(s.fn_tel(w))):.2f} N"


def _tangential_rms_moving(s: Session) -> float:
    w = _track(s)
    e = (s.a["md_pd"][w] - s.a["md_pe"][w]) @ s.t0
    mv = _moving(s)
    mv[: s.press_ticks] = False
    return _rms(e[mv])


def check_s11_mismatch(s: Session) -> tuple[bool, str]:
    """S11 (3.24)-(3.27) under a model mismatch (plant payload +2 kg, model unchanged): the
    tangential direction of the frictionless wall is free motion; its tracking error over two
    40 mm legs at 50 mm/s, 1 m/s^2 stays small with the inner motion loop, and is well below
    S10's (the same impedance without the inner loop) on the same plant and task."""
    r11 = _tangential_rms_moving(s)
    s10 = _run_other("s10-k10000-tip2kg")
    r10 = _tangential_rms_moving(s10)
    ok = r11 <= 0.15e-3 and r11 <= 0.5 * r10 and s.fault() == 0 and s10.fault() == 0
    return ok, (f"plant payload +2 kg, model unchanged: RMS tangential error p_d,t - p_e,t while "
                f"sliding S11 {1000 * r11:.3f} mm (bound 0.15 mm) vs S10 {1000 * r10:.3f} mm "
                f"(bound: S11 <= 0.5 x S10; ratio {r11 / r10:.2f})")


def check_s20_est(s: Session) -> tuple[bool, str]:
    """S20 (4.57)-(4.59): the stiffness estimate 1/eps_hat (telemetry md_k_hat) moves from the
    design stiffness to the wall's true k during the force ramp: within 10 % of k at the end,
    and the force error -> 0 (as check_parallel)."""
    ok, msg = check_parallel(s, 0.1)
    k0 = float(s.params["s20_k0"])
    w = _track(s)
    kh = s.a["md_k_hat"][w]
    k_end = float(np.mean(kh[-500:]))
    moved = (k0 - k_end) / (k0 - s.k)
    pe = np.stack([s.a["x"][w], s.a["y"][w]], axis=1) @ s.n0
    fn = s.fn_tel(w)
    m = (fn > 8) & (fn < 19)
    k_seen = float(np.polyfit(pe[m], fn[m], 1)[0]) if m.sum() > 10 else float("nan")
    ok = ok and abs(k_end - s.k) <= 0.1 * s.k and abs(kh[0] - k0) <= 0.001 * k0
    return ok, (msg + f"; stiffness estimate 1/eps_hat {k0:.0f} -> {k_end:.0f} N/m (wall k = {s.k:.0f}: "
                f"{100 * (k_end - s.k) / s.k:+.1f} %, bound 10 %; {100 * moved:.0f} % of the way; the "
                f"stiffness the controller sees, f_n vs encoder p_e in the ramp, {k_seen:.0f} N/m)")


def check_observer(s: Session) -> tuple[bool, str]:
    """S25 / S26: the observer's velocity estimate (md_vhat: S25 theta, S26 nu) converges to the
    plant's true tip velocity (truth tip_vel) — while sliding within 10 % RMS of the true speed
    and within 2x the error of the firmware's own filtered q-dot (which these laws never read) —
    and at the end hold within 2 mm/s RMS; the force is regulated and the tangential error -> 0
    (check_parallel)."""
    ok, msg = check_parallel(s, 0.1)
    sl = _slide(s)
    vh, vt = s.a["md_vhat"][sl], s.b["tip_vel"][sl]
    ve = np.stack([s.a["vx"][sl], s.a["vy"][sl]], axis=1)
    r = _rms(vh - vt) / _rms(vt)
    r_fw = _rms(ve - vt) / _rms(vt)
    end = _hold_end(s)
    rest = _rms(s.a["md_vhat"][end] - s.b["tip_vel"][end])
    ok = ok and r <= 0.10 and r <= 2.0 * r_fw and rest <= 2e-3 and _rms(s.a["md_ve"][_track(s)]) == 0.0
    return ok, (msg + f"; velocity estimate while sliding: RMS |v_hat - v_true| = {100 * r:.1f} % of RMS "
                f"|v_true| ({1000 * _rms(vt):.1f} mm/s; bound 10 % and 2 x the filtered-q-dot figure "
                f"{100 * r_fw:.1f} %), at the end hold {1000 * rest:.2f} mm/s RMS (bound 2); the law's "
                f"J q-dot telemetry is 0 (no velocity measurement)")


def check_regulator_lag(s: Session) -> tuple[bool, str]:
    """S21/S25 are regulators (constant p_d, book Ch.5): while p_d slides at constant speed v
    they lag by k_Dp v / k_Pp (the damping term against the spring), measured along the tangent
    in the constant-speed part; at the hold the force and position errors -> 0 (check_parallel)."""
    ok, msg = check_parallel(s, 0.1)
    pre = "m21_" if s.sc["controller"]["mode"] == "regulator" else "m25_"
    dflt = {"m21_kpp": 20000.0, "m21_kdp": 1000.0, "m25_kpp": 20000.0, "m25_kdp": 1200.0}
    kpp = float(s.params.get(pre + "kpp", dflt[pre + "kpp"]))
    kdp = float(s.params.get(pre + "kdp", dflt[pre + "kdp"]))
    w = _track(s)
    sd = s.a["md_pd_d"][w] @ s.t0
    v = float(np.max(np.abs(sd)))
    cv = np.abs(np.abs(sd) - v) < 1e-9
    cv[: s.press_ticks + 200] = False
    e = (s.a["md_pd"][w] - s.a["md_pe"][w]) @ s.t0
    lag = float(np.mean(e[cv])) * np.sign(v if v else 1.0)
    expect = kdp * v / kpp
    ok = ok and abs(abs(lag) - expect) <= 0.15 * expect
    return ok, (msg + f"; lag while sliding at {1000 * v:.0f} mm/s: {1000 * abs(lag):.3f} mm vs k_Dp v/k_Pp = "
                f"{1000 * expect:.3f} mm (bound 15 %)")


def check_s24_mismatch(s: Session) -> tuple[bool, str]:
    """S24 vs S23 with a payload the model does not know (figure): RMS tangential error of the
    first and the last slide leg for both; the claim (S24 converges where S23 keeps an error)
    is evaluated and printed."""
    def legs(x: Session) -> tuple[float, float]:
        w = _track(x)
        e = (x.a["md_pd"][w] - x.a["md_pe"][w]) @ x.t0
        idx = np.nonzero(_moving(x))[0]
        br = np.nonzero(np.diff(idx) > 1)[0]
        st, en = np.r_[idx[0], idx[br + 1]], np.r_[idx[br], idx[-1]]
        return _rms(e[st[0]:en[0] + 1]), _rms(e[st[-1]:en[-1] + 1])
    other = s.sc["name"].replace("book-s24", "s23")
    s23 = _run_other(other)
    f24, l24 = legs(s)
    f23, l23 = legs(s23)
    claim = l24 < 0.5 * l23
    ok, msg = check_parallel(s, 0.1)
    # the estimates (telemetry md_pi) against the plant's own parameters (its MJCF variant)
    sys.path.insert(0, os.path.join(ROOT, "tools"))
    import gen_model
    model = s.plant.get("model.scara", "")
    true = gen_model.derive(os.path.join(SCEN, model) if model else os.path.join(ROOT, "sim", "models", "scara.xml"),
                            gen_model.read_plant_drive(os.path.join(ROOT, "sim", "models", "plant.cfg")))
    pi0, pi1 = s.a["md_pi"][s.i0], s.a["md_pi"][s.i1 - 1]
    est = ", ".join(f"{n} {a:.3f} -> {b:.3f} (plant {true[k]:.3f})"
                    for n, k, a, b in zip(("piA", "piB", "piC", "piD", "piE"), ("pa", "pb", "pc", "pd", "pe"), pi0, pi1))
    return ok and claim, (msg + f"; RMS tangential error first/last leg: S24 {1000 * f24:.3f}/{1000 * l24:.3f} mm, "
                          f"S23 {1000 * f23:.3f}/{1000 * l23:.3f} mm (claim: S24 last leg < 0.5 x S23); "
                          f"estimates {est}")


def _leg_rms(x: Session) -> list[float]:
    """RMS tangential error p_d,t - p_e,t (the law's p_e) of each slide leg."""
    w = _track(x)
    e = (x.a["md_pd"][w] - x.a["md_pe"][w]) @ x.t0
    idx = np.nonzero(_moving(x))[0]
    idx = idx[idx >= x.press_ticks]
    br = np.nonzero(np.diff(idx) > 1)[0]
    st, en = np.r_[idx[0], idx[br + 1]], np.r_[idx[br], idx[-1]]
    return [_rms(e[a:b + 1]) for a, b in zip(st, en)]


def check_s24_adapts(s: Session) -> tuple[bool, str]:
    """S24 (5.77)-(5.80) with a +2 kg plant payload its model does not know, on a task where the
    payload matters (lambda1 = 100: S23's last-leg RMS tangential error with the payload >= 2x the
    exact plant's, s23-k10000-l100), against S23 on the same plant (s23-k10000-tip2kg-l100): the
    last leg's error <= 0.5 x S23's (the book's claim, issue 9) and <= 2 x the exact-model S23's
    (book-spec's S24 test); the S24/S23 ratio of the last leg <= 0.5 x the first leg's (the
    adaptation is what closes the gap); the last leg <= 1.25 x S24's best leg (no drift back: the
    book's error (5.80) under the velocity filter's lag fails this, figure -book); force and end
    position as check_parallel."""
    ok, msg = check_parallel(s, 0.1)
    s23, ex = _run_other("s23-k10000-tip2kg-l100"), _run_other("s23-k10000-l100")
    l24, l23, lex = _leg_rms(s), _leg_rms(s23), _leg_rms(ex)
    if not (len(l24) == len(l23) == len(lex) >= 4):
        raise AssertionError(f"legs: S24 {len(l24)}, S23 {len(l23)}, exact {len(lex)} (expected the same, >= 4)")
    r_first, r_last = l24[0] / l23[0], l24[-1] / l23[-1]
    excited = l23[-1] >= 2.0 * lex[-1]
    drift = l24[-1] / min(l24)  # the last leg against the best one: no drift back up
    ok = (ok and excited and r_last <= 0.5 and r_last <= 0.5 * r_first and l24[-1] <= 2.0 * lex[-1]
          and drift <= 1.25 and s23.fault() == 0 and ex.fault() == 0)
    pi1 = s.a["md_pi"][s.i1 - 1]
    return ok, (msg + f"; RMS tangential error per leg [mm] S24 " + " ".join(f"{1000 * v:.3f}" for v in l24)
                + "; S23 same plant " + " ".join(f"{1000 * v:.3f}" for v in l23)
                + "; S23 exact plant " + " ".join(f"{1000 * v:.3f}" for v in lex)
                + f"; last leg: payload matters (S23 {1000 * l23[-1]:.3f} vs exact {1000 * lex[-1]:.3f} mm, bound 2x), "
                f"S24/S23 {r_last:.2f} (bound 0.5; first leg {r_first:.2f}, bound last <= 0.5 x first), S24 vs exact "
                f"S23 {l24[-1] / lex[-1]:.2f} (bound 2), S24 last / best leg {drift:.2f} (bound 1.25); S24 estimates at the end piA {pi1[0]:.3f} piB {pi1[1]:.3f} "
                f"piC {pi1[2]:.3f} piD {pi1[3]:.3f} piE {pi1[4]:.3f}")


def check_s18_decoupled(s: Session) -> tuple[bool, str]:
    """S18 (4.38): the force dynamics k_Ap p_c'' + k_Vp p_c' = Delta f do not depend on the inner
    position gains. The force response to the same f_d ramp after the same contact, with K_Pp,
    K_Dp = 6400, 160 (this session) and 2500, 90 (s18-k10000), over the first second: RMS of the
    difference <= 5 % of the RMS tracking error f_n - f_d itself (and the end state regulated).
    The bound discriminates: a 50 % change of a force gain (k_Ap 8 -> 12) gives 8.9 %."""
    ok, msg = check_parallel(s, 0.1)
    ref = _run_other("s18-k10000")
    if ref.i0 != s.i0:
        raise AssertionError(f"contact at tick {s.i0} vs {ref.i0}: the two runs are not comparable")
    w = s.win(0, 1000)
    fa, fb, fd = ref.fn_tel(w), s.fn_tel(w), ref.a["fn_ref"][w]
    d, e = _rms(fa - fb), _rms(fa - fd)
    ok = ok and d <= 0.05 * e
    return ok, (msg + f"; first 1 s after contact (f_d ramp 5 -> 20 N): RMS |f_n(K_Pp 6400) - f_n(K_Pp 2500)| "
                f"{d:.3f} N (max {float(np.max(np.abs(fa - fb))):.3f} N) vs RMS |f_n - f_d| {e:.3f} N "
                f"(bound 5 %: ratio {d / e:.3f})")


def check_s20_vs_fixed(s: Session) -> tuple[bool, str]:
    """S20: with the adaptation the force follows the 10 N/s ramp on the unknown 5000 N/m wall
    better than the same law with its estimate frozen at the design 15000 N/m (s20_adapt = 0,
    (4.53)): RMS f_n - f_d(t) from 0.5 to 1.5 s after contact at most half the fixed one's."""
    fixed = _run_other("s20-k5000-fixed")
    w = s.win(500, 1500)
    ea = _rms(s.fn_tel(w) - s.a["fn_ref"][w])
    wf = fixed.win(500, 1500)
    ef = _rms(fixed.fn_tel(wf) - fixed.a["fn_ref"][wf])
    ok = ea <= 0.5 * ef and s.fault() == 0 and fixed.fault() == 0
    return ok, (f"RMS f_n - f_d(t) 0.5-1.5 s after contact (ramp): adaptive {ea:.3f} N, fixed estimate "
                f"{ef:.3f} N (bound: adaptive <= 0.5 x fixed; ratio {ea / ef:.2f})")


# asserted cases (make test-book-hil runs these)
# ---- contour cases (issue 20, docs/modes-contour.md §4) -------------------------------------
# One short session per mode: 30 mm of disk C's contour (iron, 2.5e5 N/m) on the contour
# reference (mode_ref = 1) with the iron gain set, hil/scenarios/modes/ct-C-short/<row>.toml
# (tools/compare/scenarios.py). Asserted: the reference went the 30 mm along the contour and the
# tracking phase ended by its length without a fault or a contact loss, the probe stayed in
# contact (truth) for 90 % of it, and the RMS normal-force error while sliding (from 1 s after
# the slide's start: its acceleration is not the contour) is below the row's bound, derived
# from its gain: 10 % of f_d for every law (sensor noise and joint friction while sliding; the
# hybrid controller's lap of C is 0.5 N) plus k_eq x 0.1 mm for the laws that set the force
# through a position (k_eq = k K/(k + K), K the law's stiffness K_P or K_p: a 0.1 mm error of
# the reference's normal position, the lead's chord on the disk and the FK's error, costs
# k_eq x 0.1 mm). The laws with the inverse-dynamics inner loop (S11, S17, S18: K_Pp = 2500
# 1/s^2, K_Dp = 90 1/s) oscillate at about 2 Hz, +-5 N, over a part of C's arc (measured:
# docs/modes-contour.md §4): 25 % of f_d instead of 10 % for them, a measured bound, not a
# derived one. Not cases: S1 (no stiffness of its own, k_eq = k: it loses contact), S14/S15
# (no motion reference by the book's law), for the measured reasons in docs/modes-contour.md.
# S25 runs its iron set (k_Fp 0.5: its default k_Fp 3 faults at the contact of C).
CT_SCEN = os.path.join(ROOT, "hil", "scenarios", "modes", "ct-C-short")
CT_K = 2.5e5
CT_ROWS = {"s8": "s8_kp", "s10": "imp_kp", "s11": "imp_kp", "s16": None, "s17": None, "s18": None,
           "s20": None, "s21": None, "s23": None, "s24": None, "s25": None, "s26": None}


CT_ID_LOOP = ("s11", "s17", "s18")


def ct_bound(s: Session, gain: str | None, row: str) -> float:
    base = (0.25 if row in CT_ID_LOOP else 0.1) * float(s.sc["task"]["force_n"])
    if gain is None:
        return base
    kk = float(s.params[gain])
    return base + CT_K * kk / (CT_K + kk) * 1e-4


def check_contour(s: Session, row: str) -> tuple[bool, str]:
    a = s.a
    seg = np.arange(s.i0, s.i1)
    length = 0.001 * float(s.sc["task"]["length_mm"])
    path = float(a["path"][s.i1 - 1])
    sl = seg[(a["vt_ref"][seg] != 0) & (seg >= s.i0 + s.press_ticks + 1000)]
    if len(sl) < 1000:
        raise AssertionError(f"{row}: only {len(sl)} sliding ticks (the slide did not run)")
    fd = float(s.sc["task"]["force_n"])
    rms = _rms(a["fn"][sl] - fd)
    fn_true = np.sum(s.b["contact_force"] * s.b["contact_normal"], axis=1)
    incontact = fn_true[seg] > 1.0
    d = np.linalg.norm(np.diff(s.b["tip"][seg], axis=0), axis=1)
    contact_mm = 1000 * float(np.sum(d[incontact[1:] & incontact[:-1]]))
    bound = ct_bound(s, CT_ROWS[row], row)
    nxt = int(a["phase"][s.i1]) if s.i1 < len(a) else -1
    ended = nxt == 3 and int(a["reapproaches"].max()) == 0  # RETRACT after the hold
    ok = (rms <= bound and s.fault() == 0 and ended and path >= length - 1e-4 and
          contact_mm >= 0.9 * 1000 * length)
    return ok, (f"contour reference on C: path {1000 * path:.1f} / {1000 * length:.0f} mm, in contact "
                f"{contact_mm:.1f} mm (truth), RMS Δf sliding {rms:.3f} N (bound {bound:.2f} N), "
                f"fault {s.fault()}, re-approaches {int(a['reapproaches'].max())}, "
                f"{'ended by its length' if ended else 'did not end by its length'}")


def _contour_case(row: str):
    def f(s: Session) -> tuple[bool, str]:
        return check_contour(s, row)
    return f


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
    "s21-k10000": check_regulator_lag,
    "s25-k10000": check_observer,
    "s25-k10000/lag": check_regulator_lag,
    "s26-k10000/observer": check_observer,
    "s1-k10000": check_s1,
    "s10-k10000": check_s11,
    "s15-k10000": check_s14,
    "s17-k10000": check_s16,
    "s11-k10000-tip2kg": check_s11_mismatch,
    "s20-k5000-est": check_s20_est,
    "s20-k10000-est": check_s20_est,
    "s18-k10000-stiffpos": check_s18_decoupled,
    "s20-k5000-est/vs-fixed": check_s20_vs_fixed,
    # S24 with the plant's probe 50 % heavier than its model: force and position converge at the
    # hold after 8 legs (the comparison with S23 is the figure case of the same name)
    "s24-k10000-probe150/hold": check_s18,
    # S24 with +2 kg on a task that excites it (lambda1 = 100), with m5_adapt_match = 1 (the
    # adaptation error against the reference through the velocity filter's path; docs/modes5.md §7)
    "s24-k10000-tip2kg-l100": check_s24_adapts,
    **{f"ct-{row}": _contour_case(row) for row in CT_ROWS},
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
    "s15-k10000-book": figure(check_s15_book),
    "s15-k10000-c0-book": figure(check_s15_book),
    "s24-k10000-probe150": figure(check_s24_mismatch),
    "s24-k10000-tip2kg": figure(check_s24_mismatch),
    "s24-k10000-tip2kg-l100-book": figure(check_s24_adapts),  # the book's (5.80) error, no lag match
}


OPTS = {"build": "build", "out": ".", "stiction": False}  # set by main()
_DONE: dict[str, Session] = {}
JOINT_FRICTION_KEYS = ("j1.coulomb", "j1.static_friction", "j2.coulomb", "j2.static_friction")


def stiction_variant(scenario: str, out: str) -> str:
    """The scenario with the plant's default joint friction (Coulomb 3 / 1.5 N·m, static 4.5 /
    2.25 N·m, Stribeck) instead of the book's viscous-only joints, and ctl's friction
    compensation at the firmware's defaults (the scenario's fc1 = fc2 = fh1 = fh2 = 0 removed), as a user of
    the real arm would run it: written to out/, path returned."""
    src = os.path.join(SCEN, scenario + ".toml")
    text = open(src, encoding="utf-8").read()
    with open(src, "rb") as f:
        sc = tomllib.load(f)
    cfg_in = os.path.join(SCEN, sc["plant"]["config"])
    lines = []
    for line in open(cfg_in, encoding="utf-8").read().splitlines():
        key = line.split("#")[0].split("=")[0].strip()
        if key in JOINT_FRICTION_KEYS:
            continue
        if key == "model.scara":
            line = "model.scara = " + os.path.join(SCEN, line.split("=", 1)[1].split("#")[0].strip())
        lines.append(line)
    os.makedirs(out, exist_ok=True)
    cfg_out = os.path.join(out, scenario + "-stiction.cfg")
    with open(cfg_out, "w", encoding="utf-8") as f:
        f.write("# " + cfg_in + " with the plant's default joint friction (book_hil.py --stiction)\n")
        f.write("\n".join(lines) + "\n")
    text = text.replace(f'config = "{sc["plant"]["config"]}"', f'config = "{cfg_out}"')
    text = text.replace(", fc1 = 0, fc2 = 0, fh1 = 0, fh2 = 0 }", " }")
    scen_out = os.path.join(out, scenario + "-stiction.toml")
    with open(scen_out, "w", encoding="utf-8") as f:
        f.write(text)
    return scen_out


def _session(scenario: str, build: str, out: str) -> Session:
    """Run one scenario (hil/scenarios/book/<scenario>.toml, or its stiction_variant with
    --stiction) unless this process already did."""
    if scenario in _DONE:
        return _DONE[scenario]
    scen = os.path.join(SCEN, scenario + ".toml")
    if scenario.startswith("ct-"):  # a contour case: hil/scenarios/modes/ct-C-short/<row>.toml
        scen = os.path.join(CT_SCEN, scenario[3:] + ".toml")
    folder = os.path.join(out, scenario)
    if OPTS["stiction"] and not scenario.startswith("ct-"):  # the contour cases have it already
        scen = stiction_variant(scenario, out)
        folder += "-stiction"
    r = subprocess.run([sys.executable, "-m", "hil.runner", scen, "--out", folder, "--force",
                        "--build", build, "--no-build", "--quiet"], cwd=ROOT,
                       stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
    if r.returncode != 0:
        raise AssertionError(f"{scenario}: hil/run exit {r.returncode}: {r.stdout.strip().splitlines()[-3:]}")
    _DONE[scenario] = Session(folder, scen)
    return _DONE[scenario]


def _run_other(scenario: str) -> Session:
    """A second session a check compares with (same build and output folder)."""
    return _session(scenario, OPTS["build"], OPTS["out"])


def gain_conditions(scenario: str) -> tuple[bool, str]:
    """The book's Ch.5 sufficient conditions for the gains this scenario runs (tools/gaincheck.py
    --from-scenario): the condition under which the asserted property is claimed. (True, '')
    for the Ch.3-4 modes."""
    sys.path.insert(0, os.path.join(ROOT, "tools"))
    import gaincheck
    path = (os.path.join(CT_SCEN, scenario[3:] + ".toml") if scenario.startswith("ct-") else
            os.path.join(SCEN, scenario + ".toml"))
    vals, _ = gaincheck.scenario_set(path, [], ROOT)
    if vals is None:
        return True, ""
    b = gaincheck.bounds(_ARM_CACHE.setdefault("arm", _arm()), vals["q2_min"], vals["q2_max"], 61)
    res = gaincheck.check(vals, b)
    bad = [r["condition"] for r in res if not r["ok"]]
    names = ", ".join(sorted({r["condition"] for r in res if r["condition"] not in ("gains", "discrete")}))
    if bad:
        return False, f"S{vals['scheme']} gain conditions violated: {', '.join(bad)}"
    return True, f"S{vals['scheme']} gain conditions {names} hold (tools/gaincheck.py --from-scenario)"


_ARM_CACHE: dict = {}


# The model-mismatch plants: copies of sim/models/scara.xml that may differ from it only in the
# probe's <inertial> line (and their header comment), so that the mismatch is exactly the one the
# scenario says. variant file -> what its inertial line must be.
MODEL_VARIANTS = {
    "scara-probe150.xml": '<inertial pos="0 0 -0.08" mass="0.675" diaginertia="0.0015 0.0015 0.0003"/>',
    "scara-tip2kg.xml": '<inertial pos="0 0 -0.08" mass="2.45" diaginertia="0.0010 0.0010 0.0002"/>',
}
PROBE_INERTIAL = '<inertial pos="0 0 -0.08" mass="0.45" diaginertia="0.0010 0.0010 0.0002"/>'


def _body_lines(path: str) -> list[str]:
    """The file's lines after its leading <!-- ... --> comment, stripped."""
    text = open(path, encoding="utf-8").read()
    if text.lstrip().startswith("<!--"):
        text = text[text.index("-->") + 3:]
    return [ln.strip() for ln in text.splitlines()]


def check_model_variants() -> tuple[bool, str]:
    base = _body_lines(os.path.join(ROOT, "sim", "models", "scara.xml"))
    if base.count(PROBE_INERTIAL) != 1:
        return False, (f"sim/models/scara.xml: the probe's inertial line {PROBE_INERTIAL!r} is not "
                       "there exactly once: update MODEL_VARIANTS/PROBE_INERTIAL in book_hil.py")
    msgs = []
    for name, line in MODEL_VARIANTS.items():
        var = _body_lines(os.path.join(SCEN, name))
        want = [line if ln == PROBE_INERTIAL else ln for ln in base]
        if var != want:
            i = next((k for k, (a, b) in enumerate(zip(var, want)) if a != b), min(len(var), len(want)))
            got = var[i] if i < len(var) else "<end of file>"
            exp = want[i] if i < len(want) else "<end of file>"
            return False, (f"hil/scenarios/book/{name}: differs from sim/models/scara.xml beyond the "
                           f"probe's inertial at body line {i + 1}: {got!r}, expected {exp!r}")
        msgs.append(f"{name} = scara.xml with {line}")
    return True, "; ".join(msgs)


def run_case(name: str, build: str, out: str) -> tuple[bool, str, float]:
    """Case 'scenario' or 'scenario/aspect': the aspect names a second check of the same session.
    A Ch.5 case passes only if its gains satisfy the book's conditions (gain_conditions)."""
    t0 = time.monotonic()
    scenario = name.split("/")[0]
    if name == "model-variants":
        ok, msg = check_model_variants()
        return ok, msg, time.monotonic() - t0
    try:
        ok, msg = {**CASES, **FIGURES}[name](_session(scenario, build, out))
        gok, gmsg = gain_conditions(scenario)
        if gmsg:
            msg += "; " + gmsg
        ok = ok and (gok or name in FIGURES)
    except AssertionError as e:
        ok, msg = False, str(e)
    return ok, msg, time.monotonic() - t0


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--build", default="build")
    ap.add_argument("--out", required=True)
    ap.add_argument("--junit")
    ap.add_argument("--stiction", action="store_true",
                    help="run the cases with the plant's default joint friction and the firmware's "
                         "default friction compensation (figures only: "
                         "each case is evaluated and printed, passing needs only a clean run)")
    ap.add_argument("cases", nargs="*")
    o = ap.parse_args()
    OPTS["build"], OPTS["out"], OPTS["stiction"] = o.build, o.out, o.stiction
    names = o.cases or ["model-variants", *CASES]
    bad = [n for n in names if n not in CASES and n not in FIGURES and n != "model-variants"]
    if bad:
        print(f"book_hil: unknown case(s) {', '.join(bad)}; known: {', '.join([*CASES, *FIGURES])}", file=sys.stderr)
        return 2
    suite = ET.Element("testsuite", name="book-hil", tests=str(len(names)))
    nfail = 0
    for n in names:
        ok, msg, dt = run_case(n, o.build, o.out)
        if o.stiction:  # figures: the book's condition (no joint stiction) does not hold
            msg += " [within the bound]" if ok else " [NOT within the bound]"
            ok = "hil/run exit" not in msg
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
