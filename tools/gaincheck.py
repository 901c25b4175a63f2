#!/usr/bin/env python3
"""gaincheck.py — check the sufficient stability conditions of the book's Chapter 5 modes
(Siciliano & Villani, Robot Force Control, Ch.5; firmware/core/mode5_*.h) for this arm.

The conditions need bounds of the task-space dynamics over the workspace the run stays in:
  B_m, B_M   0 < B_m I ≤ B_p(q) ≤ B_M I        (5.6),  B_p = J⁻ᵀ B J⁻¹ (5.2)
  C_M        ‖C_p(q, v)‖ ≤ C_M ‖v‖             (5.12), C_p = J⁻ᵀ (C(q, J⁻¹v) − B J⁻¹ J̇(q, J⁻¹v)) J⁻¹
computed here over the region |q2| ∈ [q2_min, q2_max] (B_p's eigenvalues and ‖C_p‖ do not depend
on q1: a rotation of the whole arm), from the plant's own arm model: the masses, inertias and
drive parameters are read from sim/models/scara.xml and sim/models/plant.cfg exactly as
tools/gen_model.py does (it is imported). V_M is the scenario's largest desired speed ‖ṗ_d‖ (v_max, or --scenario: its
[task] velocity_mm_s).

Conditions (book-spec §6):
  S21  (5.30) k_Pp > μ² B_M²/B_m − μ k_Dp,  (5.31) k_Ip < μ k'_Fp,
       (5.35) 0 < Φ < (k_Dp − μ B_M)/(μ C_M)             — for some μ > 0 (searched here)
  S23, S24  (5.70) k_Pp² > (4/3) k_Ip k_max
  S25  (5.97) k_Ip² < B_m k_Pp k'_Fp²/(2 B_M²) · min{1, k_Pp/(α2 k_Dp)}
       (5.102) k_Ip < k_Pp k'_Fp · min{α1/(2 α2 k_Dp), B_m/(α1 B_M²)}
       (5.103) α2 k_Dp B_m > 2 k_Pp B_M   (so that 0 < Θ < (α2 k_Dp B_m − 2k_Pp B_M)/(2(k_Pp + k_Dp) C_M))
  S26  (5.70), (5.129) λ1 > C_M V_M, (5.130) k_O B_m > λ1 + C_M V_M   (⇒ 0 < Θ' < min{Θ1, Θ2}, (5.128))
  all  the firmware's discrete-time limits (α1·T < 1, (k_Pp + k_O)·T < 1), gains > 0 where needed.
k'_Fp = 1 + k_Fp. The conditions are sufficient only; a set that violates one is refused (exit 1)
with the condition named, because the book's guarantee no longer holds for it.

Usage:
  gaincheck.py SET_FILE [--set key=value ...] [--scenario SCENARIO.toml] [--mjcf F]
               [--plant-defaults F] [--plant-params F] [--json]
  gaincheck.py --from-scenario SCENARIO.toml [--set key=value ...] [...]
The second form checks what a HIL session would run: the scheme from the scenario's
[controller] mode (passivity 23, adaptive 24, output_feedback 26, regulator 21,
output_feedback_linear 25; other modes have no Ch.5 conditions: exit 0, said so), the gains from
the firmware's parameter table (firmware/params/params.csv defaults: m5_*, m21_*, m25_*, tick_us)
with the scenario's [controller] params over them, k_max = the contact stiffness of the
scenario's material (its [plant] config's contact.k_<material>, else sim/models/plant.cfg; paper
workpieces: A B E aluminium, C F iron, D wood), V_M = [task] velocity_mm_s, and the region of
the default sets (|q2| in [1.2, 2.0]) unless --set q2_min / q2_max.
SET_FILE lines are `key = value` (# comments). Keys: scheme (21 23 24 25 26), kpp, kdp, kfp, kip,
alpha1, alpha2, lambda1, lambda2, ko, k_max [N/m], v_max [m/s], q2_min, q2_max [rad], dt [s]
(default 0.001), grid (q2 samples, default 241). Units per scheme as docs/modes5.md §4.
Exit: 0 all conditions hold, 1 a condition is violated, 2 bad usage / file / model.
"""
import argparse
import json
import math
import os
import sys

import numpy as np

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import gen_model  # noqa: E402  (the plant's arm model, same reading as the firmware's constants)

sys.path.insert(0, os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
from hil import facts, kvfile  # noqa: E402  (the controller modes; the key = value reader)


class SetError(Exception):
    pass


SCHEMES = (21, 23, 24, 25, 26)
KEYS = {
    "scheme": None, "kpp": 0.0, "kdp": 0.0, "kfp": 0.0, "kip": 0.0, "alpha1": 0.0, "alpha2": 0.0,
    "lambda1": 0.0, "lambda2": 0.0, "ko": 0.0, "k_max": None, "v_max": 0.0, "q2_min": None,
    "q2_max": None, "dt": 0.001, "grid": 241,
}
# keys each scheme needs (must be given in the file or by --set)
NEEDS = {
    21: ("kpp", "kdp", "kip", "q2_min", "q2_max"),
    23: ("kpp", "kip", "lambda1", "k_max"),
    24: ("kpp", "kip", "lambda1", "k_max"),
    25: ("kpp", "kdp", "kip", "alpha1", "alpha2", "q2_min", "q2_max"),
    26: ("kpp", "kip", "lambda1", "ko", "k_max", "v_max", "q2_min", "q2_max"),
}


def parse_value(key, text, where):
    try:
        v = float(text)
    except ValueError:
        raise SetError(f"{where}: key '{key}' = '{text}': not a number")
    if not math.isfinite(v):
        raise SetError(f"{where}: key '{key}' = '{text}': expected a finite number")
    if key in ("scheme", "grid"):
        if v != int(v):
            raise SetError(f"{where}: key '{key}' = '{text}': expected an integer")
        v = int(v)
    return v


def _load_toml(path):
    import tomllib
    try:
        with open(path, "rb") as f:
            return tomllib.load(f)
    except OSError as e:
        raise SetError(f"{path}: cannot read: {e.strerror}")
    except tomllib.TOMLDecodeError as e:
        raise SetError(f"{path}: not valid TOML: {e}")


def _parse_items(items, overrides):
    """(key, text, where) items and the --set overrides → (values, keys given)."""
    for o in overrides:
        if "=" not in o:
            raise SetError(f"--set '{o}': expected key=value")
        k, v = (t.strip() for t in o.split("=", 1))
        items.append((k, v, f"--set {o}"))
    vals, given = {}, set()
    for k, v, where in items:
        if k not in KEYS:
            raise SetError(f"{where}: unknown key '{k}' (known: {', '.join(KEYS)})")
        vals[k] = parse_value(k, v, where)
        given.add(k)
    return vals, given


def scenario_speed(path):
    """V_M from a HIL scenario (hil/scenarios/*.toml): task.velocity_mm_s [mm/s] → [m/s]."""
    sc = _load_toml(path)
    v = sc.get("task", {}).get("velocity_mm_s") if isinstance(sc.get("task"), dict) else None
    if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v) or v <= 0:
        raise SetError(f"{path}: [task] velocity_mm_s = {v!r}: expected a number > 0 (V_M)")
    return v / 1000.0


def load_set(path, overrides, scenario=None):
    items = [(kv.key, kv.value, kv.where) for kv in kvfile.read(path, SetError)]
    if scenario is not None:
        items.append(("v_max", repr(scenario_speed(scenario)), f"{scenario}: [task] velocity_mm_s"))
    vals, given = _parse_items(items, overrides)
    if "scheme" not in vals:
        raise SetError(f"{path}: no 'scheme' (expected one of {SCHEMES})")
    if vals["scheme"] not in SCHEMES:
        raise SetError(f"{path}: scheme = {vals['scheme']}: expected one of {SCHEMES} "
                       "(S22 is not built: degenerate on a horizontal SCARA, docs/modes5.md §5)")
    for k in NEEDS[vals["scheme"]]:
        if k not in given:
            raise SetError(f"{path}: scheme {vals['scheme']} needs '{k}'")
    for k, d in KEYS.items():
        vals.setdefault(k, d)
    for k in ("kpp", "kdp", "kfp", "kip", "alpha1", "alpha2", "lambda1", "lambda2", "ko", "v_max"):
        if vals[k] < 0:
            raise SetError(f"{path}: {k} = {vals[k]:g}: expected ≥ 0")
    if vals["dt"] <= 0 or vals["dt"] > 0.1:
        raise SetError(f"{path}: dt = {vals['dt']:g}: expected 0 < dt ≤ 0.1 s")
    if vals["k_max"] is not None and vals["k_max"] <= 0:
        raise SetError(f"{path}: k_max = {vals['k_max']:g}: expected > 0 N/m")
    if vals["grid"] < 2 or vals["grid"] > 100000:
        raise SetError(f"{path}: grid = {vals['grid']}: expected 2 … 100000")
    if vals["q2_min"] is not None or vals["q2_max"] is not None:
        lo, hi = vals["q2_min"], vals["q2_max"]
        if lo is None or hi is None:
            raise SetError(f"{path}: give both q2_min and q2_max")
        if not 0 < lo < hi < math.pi:
            raise SetError(f"{path}: region q2_min = {lo:g}, q2_max = {hi:g} rad: expected "
                           f"0 < q2_min < q2_max < π (|q2| = 0 and π are singular)")
    return vals


# ---- a HIL scenario as a gain set (--from-scenario) ------------------------------------------------
MODE_SCHEME = {r["name"]: int(r["book"].lstrip("S")) for r in facts.MODES_TABLE if r["ch5"]}
# gain-set key ← firmware parameter, per scheme
PARAM_KEYS = {
    21: {"kpp": "m21_kpp", "kdp": "m21_kdp", "kfp": "m21_kfp", "kip": "m21_kip"},
    25: {"kpp": "m25_kpp", "kdp": "m25_kdp", "kfp": "m25_kfp", "kip": "m25_kip",
         "alpha1": "m25_alpha1", "alpha2": "m25_alpha2"},
    23: {"kpp": "m5_kpp", "kip": "m5_kip", "lambda1": "m5_lambda1", "lambda2": "m5_lambda2"},
    24: {"kpp": "m5_kpp", "kip": "m5_kip", "lambda1": "m5_lambda1", "lambda2": "m5_lambda2"},
    26: {"kpp": "m5_kpp", "kip": "m5_kip", "lambda1": "m5_lambda1", "lambda2": "m5_lambda2",
         "ko": "m5_ko"},
}
PAPER_MATERIAL = {"A": "aluminium", "B": "aluminium", "C": "iron", "D": "wood", "E": "aluminium",
                  "F": "iron"}
DEFAULT_REGION = (1.2, 2.0)


def _param_defaults(csv_path):
    import csv
    out = {}
    try:
        with open(csv_path, encoding="utf-8") as f:
            rows = [r for r in csv.reader(l for l in f if not l.startswith("#"))]
    except OSError as e:
        raise SetError(f"{csv_path}: cannot read: {e.strerror}")
    for r in rows[1:]:
        if len(r) >= 7 and r[3] not in ("angle",):
            try:
                out[r[0]] = float(r[6])
            except ValueError:
                pass
    return out


def _kv_file(path):
    kv = {}
    try:
        lines = open(path, encoding="utf-8").read().splitlines()
    except OSError as e:
        raise SetError(f"{path}: cannot read: {e.strerror}")
    for line in lines:
        t = line.split("#", 1)[0].strip()
        if "=" in t:
            k, v = (x.strip() for x in t.split("=", 1))
            kv[k] = v
    return kv


def scenario_set(path, overrides, root):
    """The gain set a HIL scenario runs: (vals, note), vals None if its mode has no Ch.5 scheme."""
    sc = _load_toml(path)
    ctl = sc.get("controller", {}) if isinstance(sc.get("controller"), dict) else {}
    mode = ctl.get("mode", "hybrid")
    if mode not in MODE_SCHEME:
        return None, f"{path}: [controller] mode = {mode!r} has no Chapter 5 gain conditions"
    scheme = MODE_SCHEME[mode]
    par = _param_defaults(os.path.join(root, "firmware", "params", "params.csv"))
    user = ctl.get("params", {}) if isinstance(ctl.get("params"), dict) else {}
    for k, v in user.items():
        if isinstance(v, bool) or not isinstance(v, (int, float)):
            raise SetError(f"{path}: [controller] params {k} = {v!r}: expected a number")
        par[k] = float(v)
    items = [("scheme", str(scheme), f"{path}: [controller] mode = {mode!r}")]
    for key, pname in PARAM_KEYS[scheme].items():
        if pname not in par:
            raise SetError(f"{path}: firmware parameter '{pname}' unknown (params.csv)")
        items.append((key, repr(par[pname]), f"{path}: firmware parameter {pname}"))
    items.append(("dt", repr(par.get("tick_us", 1000.0) * 1e-6), f"{path}: tick_us"))
    items.append(("q2_min", repr(DEFAULT_REGION[0]), "default region"))
    items.append(("q2_max", repr(DEFAULT_REGION[1]), "default region"))
    # k_max: the scenario's contact material and its stiffness
    wp = sc.get("workpiece", {}) if isinstance(sc.get("workpiece"), dict) else {}
    mat = wp.get("material") or PAPER_MATERIAL.get(str(wp.get("name", "")), "aluminium")
    key = f"contact.k_{mat}"
    plant = _kv_file(os.path.join(root, "sim", "models", "plant.cfg"))
    src = "sim/models/plant.cfg"
    cfg = sc.get("plant", {}).get("config") if isinstance(sc.get("plant"), dict) else None
    if cfg:
        cpath = cfg if os.path.isabs(cfg) else os.path.join(os.path.dirname(os.path.abspath(path)), cfg)
        over = _kv_file(cpath)
        if key in over:
            plant[key], src = over[key], cpath
    if key not in plant:
        raise SetError(f"{path}: no contact stiffness '{key}' for material {mat!r}")
    items.append(("k_max", plant[key], f"{src}: {key}"))
    if scheme == 26:
        items.append(("v_max", repr(scenario_speed(path)), f"{path}: [task] velocity_mm_s"))
    vals, _ = _parse_items(items, overrides)
    for k, d in KEYS.items():
        vals.setdefault(k, d)
    return vals, (f"mode {mode} = S{scheme}, gains from the parameter table + the scenario, "
                  f"k_max = {vals['k_max']:g} N/m ({key}), region |q2| in "
                  f"[{vals['q2_min']:g}, {vals['q2_max']:g}] rad")


# ---- the arm's task-space bounds -----------------------------------------------------------------
class Arm:
    def __init__(self, pi):
        self.l1, self.l2 = pi["l1"], pi["l2"]
        self.pa, self.pb, self.pc, self.pd = pi["pa"], pi["pb"], pi["pc"], pi["pd"]
        self.pe, self.pek = pi["pe"], pi["pek"]

    def mass(self, q2):
        c, s = math.cos(q2), math.sin(q2)
        u = self.l1 * (c * self.pc - s * self.pd)
        b12 = self.pb + u + self.pek
        return np.array([[self.pa + self.pb + 2 * u, b12], [b12, self.pb + self.pe]])

    def jac(self, q1, q2):
        s1, c1 = math.sin(q1), math.cos(q1)
        s12, c12 = math.sin(q1 + q2), math.cos(q1 + q2)
        return np.array([[-self.l1 * s1 - self.l2 * s12, -self.l2 * s12],
                         [self.l1 * c1 + self.l2 * c12, self.l2 * c12]])

    def coriolis(self, q2, v):
        h = self.l1 * (math.sin(q2) * self.pc + math.cos(q2) * self.pd)
        return np.array([[-h * v[1], -h * (v[0] + v[1])], [h * v[0], 0.0]])

    def jdot(self, q1, q2, v):
        s1, c1 = math.sin(q1), math.cos(q1)
        s12, c12 = math.sin(q1 + q2), math.cos(q1 + q2)
        v12 = v[0] + v[1]
        return np.array([[-self.l1 * c1 * v[0] - self.l2 * c12 * v12, -self.l2 * c12 * v12],
                         [-self.l1 * s1 * v[0] - self.l2 * s12 * v12, -self.l2 * s12 * v12]])

    def bp(self, q1, q2):
        ji = np.linalg.inv(self.jac(q1, q2))
        return ji.T @ self.mass(q2) @ ji

    def cp(self, q1, q2, v):
        """C_p(p, v) for a task velocity v (5.3), with the joint velocity J⁻¹ v."""
        ji = np.linalg.inv(self.jac(q1, q2))
        qv = ji @ v
        return ji.T @ (self.coriolis(q2, qv) - self.mass(q2) @ ji @ self.jdot(q1, q2, qv)) @ ji


def bounds(arm, q2_min, q2_max, grid, q1=0.0, nv=361):
    """B_m, B_M, C_M over |q2| ∈ [q2_min, q2_max] (both elbow signs). C_p is linear in v, so
    ‖C_p(v)‖ for unit v = (cos a, sin a) is ‖cos a C_p(e1) + sin a C_p(e2)‖, sampled over a."""
    bm, bM, cM = math.inf, 0.0, 0.0
    angs = np.linspace(0.0, math.pi, nv)
    ca, sa = np.cos(angs)[:, None, None], np.sin(angs)[:, None, None]
    for sign in (1.0, -1.0):
        for q2 in np.linspace(q2_min, q2_max, grid):
            q2 = sign * q2
            e = np.linalg.eigvalsh(arm.bp(q1, q2))
            bm, bM = min(bm, e[0]), max(bM, e[1])
            c1 = arm.cp(q1, q2, np.array([1.0, 0.0]))
            c2 = arm.cp(q1, q2, np.array([0.0, 1.0]))
            cM = max(cM, float(np.max(np.linalg.norm(ca * c1 + sa * c2, 2, axis=(1, 2)))))
    return bm, bM, cM


# ---- the conditions ------------------------------------------------------------------------------
def cond(name, ok, text):
    return {"condition": name, "ok": bool(ok), "detail": text}


def check(vals, b):
    s = vals["scheme"]
    kpp, kdp, kfp, kip = vals["kpp"], vals["kdp"], vals["kfp"], vals["kip"]
    kfp1 = 1.0 + kfp
    out = []
    T = vals["dt"]
    if s in (21, 25):
        out.append(cond("gains", kpp > 0 and kdp > 0, f"k_Pp = {kpp:g} N/m > 0, k_Dp = {kdp:g} N·s/m > 0"))
    else:
        out.append(cond("gains", kpp > 0 and vals["lambda1"] > 0,
                        f"k_Pp = {kpp:g} 1/s > 0, λ1 = {vals['lambda1']:g} N·s/m > 0"))
    if s == 21:
        Bm, BM, CM = b
        a = BM * BM / Bm
        mu31 = kip / kfp1
        mu35 = kdp / BM
        mu30 = (kdp + math.sqrt(kdp * kdp + 4 * a * kpp)) / (2 * a)
        lo, hi = mu31, min(mu30, mu35)
        if lo < hi:
            mu = 0.5 * (lo + hi)
            phi = (kdp - mu * BM) / (mu * CM)
            txt = (f"μ = {mu:.4g} satisfies all: k_Ip/k'_Fp = {mu31:.4g} < μ < min(μ(5.30) = "
                   f"{mu30:.4g}, k_Dp/B_M = {mu35:.4g}); region ‖z‖ < Φ = {phi:.4g}")
            out += [cond("(5.30)", True, txt), cond("(5.31)", True, txt), cond("(5.35)", True, txt)]
        else:
            if mu31 >= mu30:
                out.append(cond("(5.30)", False,
                                f"no μ satisfies (5.30) with (5.31): (5.31) needs μ > k_Ip/k'_Fp = "
                                f"{mu31:.4g}, (5.30) k_Pp = {kpp:g} > μ² B_M²/B_m − μ k_Dp needs "
                                f"μ < {mu30:.4g}"))
            if mu31 >= mu35:
                out.append(cond("(5.31)", False,
                                f"no μ satisfies (5.31) with (5.35): (5.31) needs μ > k_Ip/k'_Fp = "
                                f"{mu31:.4g}, (5.35) needs μ < k_Dp/B_M = {mu35:.4g}"))
    if s in (23, 24, 26):
        k = vals["k_max"]
        out.append(cond("(5.70)", kpp * kpp > 4.0 / 3.0 * kip * k,
                        f"k_Pp² = {kpp * kpp:.6g} > (4/3) k_Ip k_max = {4.0 / 3.0 * kip * k:.6g} "
                        f"(k_max = {k:g} N/m; holds up to k = {3 * kpp * kpp / (4 * kip) if kip > 0 else math.inf:.6g})"))
    if s == 25:
        Bm, BM, CM = b
        a1, a2 = vals["alpha1"], vals["alpha2"]
        out.append(cond("gains", a1 > 0 and a2 > 0, f"α1 = {a1:g}, α2 = {a2:g} 1/s > 0"))
        if a1 > 0 and a2 > 0:
            r97 = Bm * kpp * kfp1 ** 2 / (2 * BM * BM) * min(1.0, kpp / (a2 * kdp))
            out.append(cond("(5.97)", kip * kip < r97,
                            f"k_Ip² = {kip * kip:.6g} < B_m k_Pp k'_Fp²/(2B_M²)·min(1, k_Pp/(α2 k_Dp)) = {r97:.6g}"))
            r102 = kpp * kfp1 * min(a1 / (2 * a2 * kdp), Bm / (a1 * BM * BM))
            out.append(cond("(5.102)", kip < r102,
                            f"k_Ip = {kip:.6g} < k_Pp k'_Fp·min(α1/(2α2 k_Dp), B_m/(α1 B_M²)) = {r102:.6g}"))
            num = a2 * kdp * Bm - 2 * kpp * BM
            out.append(cond("(5.103)", num > 0,
                            f"α2 k_Dp B_m = {a2 * kdp * Bm:.6g} > 2 k_Pp B_M = {2 * kpp * BM:.6g}; "
                            f"Θ < {num / (2 * (kpp + kdp) * CM):.4g}"))
            out.append(cond("discrete", a1 * T < 1.0, f"α1·T = {a1 * T:.4g} < 1 (forward Euler filters)"))
    if s == 26:
        Bm, BM, CM = b
        l1, ko, vm = vals["lambda1"], vals["ko"], vals["v_max"]
        out.append(cond("gains", ko > 0, f"k_O = {ko:g} 1/s > 0"))
        den = CM * (2 * kpp + kip + 1)
        th1 = (l1 - CM * vm) / den
        th2 = (ko * Bm - l1 - CM * vm) / den
        out.append(cond("(5.129)", th1 > 0, f"λ1 = {l1:g} > C_M V_M = {CM * vm:.4g} (Θ1 = {th1:.4g})"))
        out.append(cond("(5.130)", th2 > 0,
                        f"k_O B_m = {ko * Bm:.6g} > λ1 + C_M V_M = {l1 + CM * vm:.6g} (Θ2 = {th2:.4g})"))
        if th1 > 0 and th2 > 0:
            out.append(cond("(5.128)", True, f"0 < Θ' < min(Θ1, Θ2) = {min(th1, th2):.4g}"))
        out.append(cond("discrete", (kpp + ko) * T < 1.0,
                        f"(k_Pp + k_O)·T = {(kpp + ko) * T:.4g} < 1 (forward Euler observer)"))
    return out


def main(argv=None):
    here = os.path.dirname(os.path.abspath(__file__))
    root = os.path.dirname(here)
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0],
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("set_file", nargs="?")
    ap.add_argument("--from-scenario", metavar="SCENARIO",
                    help="check the gains a HIL scenario runs (instead of a SET_FILE)")
    ap.add_argument("--set", action="append", default=[], metavar="KEY=VALUE")
    ap.add_argument("--scenario", help="HIL scenario (TOML): V_M = its [task] velocity_mm_s "
                    "(overrides the set file's v_max; --set still overrides it)")
    ap.add_argument("--mjcf", default=os.path.join(root, "sim", "models", "scara.xml"))
    ap.add_argument("--plant-defaults", default=os.path.join(root, "sim", "models", "plant.cfg"))
    ap.add_argument("--plant-params")
    ap.add_argument("--json", action="store_true", help="machine-readable result on stdout")
    a = ap.parse_args(argv)
    if (a.set_file is None) == (a.from_scenario is None):
        print("gaincheck.py: give either SET_FILE or --from-scenario SCENARIO", file=sys.stderr)
        return 2
    try:
        if a.from_scenario is not None:
            vals, note = scenario_set(a.from_scenario, a.set, root)
            if vals is None:
                print(note)
                return 0
            a.set_file = a.from_scenario
            print(note, file=sys.stderr if a.json else sys.stdout)
        else:
            vals = load_set(a.set_file, a.set, a.scenario)
        drive = gen_model.read_plant_drive(a.plant_defaults)
        if a.plant_params:
            gen_model.apply_plant_params(a.plant_params, drive)
        arm = Arm(gen_model.derive(a.mjcf, drive))
    except (SetError, gen_model.ModelError) as e:
        print(f"gaincheck.py: {e}", file=sys.stderr)
        return 2
    b = None
    if vals["q2_min"] is not None:
        b = bounds(arm, vals["q2_min"], vals["q2_max"], vals["grid"])
    res = check(vals, b)
    bad = [r for r in res if not r["ok"]]
    if a.json:
        print(json.dumps({"scheme": vals["scheme"], "bounds": None if b is None else
                          {"B_m": b[0], "B_M": b[1], "C_M": b[2]}, "conditions": res,
                          "ok": not bad}, indent=1))
    else:
        print(f"S{vals['scheme']}: {a.set_file}")
        if b is not None:
            print(f"  bounds over |q2| ∈ [{vals['q2_min']:g}, {vals['q2_max']:g}] rad: "
                  f"B_m = {b[0]:.4f} kg, B_M = {b[1]:.4f} kg, C_M = {b[2]:.4f} kg/m")
        for r in res:
            print(f"  {'ok  ' if r['ok'] else 'FAIL'} {r['condition']:9s} {r['detail']}")
    for r in bad:
        print(f"gaincheck.py: {a.set_file}: S{vals['scheme']} violates {r['condition']}: "
              f"required {r['detail']} — not satisfied", file=sys.stderr)
    return 1 if bad else 0


if __name__ == "__main__":
    sys.exit(main())
