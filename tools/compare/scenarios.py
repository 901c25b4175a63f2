"""The comparison's scenarios: every controller row on every task (docs/comparison.md).

This file is the single source of hil/scenarios/modes/<task>/<row>.toml:

  python3 tools/compare/scenarios.py --write     (re)write the files
  python3 tools/compare/scenarios.py --check     exit 1 if a file differs from what this writes

tools/compare/compare.py runs the check before it runs anything, so the report always runs the
files a user finds in hil/scenarios/modes/ (`hil/run hil/scenarios/modes/C/s16.toml --out D`).

Rows: the paper's hybrid controller (mode 0) with the ILC off and on (10 repetitions), and every
book mode with its documented gains (firmware/params/params.csv defaults = docs/modes.md section 5,
docs/modes5.md section 4), with the only per-task settings the laws need:
  - bk_press_s: the press (hold) time before the slide; the position laws need longer because p_d
    is moved into the surface at the approach speed (10 mm/s);
  - bk_press: for the position laws (S1, S8, S10, S11) the commanded depth that gives f_d at rest,
    f_d / k_eq with k_eq = k K / (k + K) and the task's true contact stiffness k (these laws set a
    force only through a known stiffness; K = s8_kp for S8, imp_kp for S10/S11; S1 is a motion
    controller with no stiffness of its own: it gets the depth of an ideal position servo, f_d/k);
  - on the `wall` task (the book's model: the plant's joints have no Coulomb/static friction)
    fc1 = fc2 = 0 for every row — compensating a friction the plant lacks is a model error — as
    in hil/scenarios/book/*-nojf; on the other tasks every row runs the firmware's friction
    compensation (hybrid: Coulomb + viscous; book modes: ctl's Coulomb term, docs/modes.md 10).
Task settings that every row of a task shares are in TASKS[task]["params"].
Tasks: the book's wall (k = 10^4 N/m, frictionless wall, joints without Coulomb/static friction:
the book's model), the same wall with the plant's default joint friction, the paper's disk C and
rectangle F (iron, 2.5e5 N/m) over a part of their contour that, on F, passes a corner.

Contour tasks (issue 20, docs/modes-contour.md): ct-A .. ct-F, one whole lap of each paper piece
with every mode on the contour reference (mode_ref = 1, firmware/core/mode_contour.h), and
ct-A-deg .. ct-F-deg the same on the degraded plant of hil/campaigns/force-loop-degraded.toml
(2x backlash, 1.5x breakaway friction on both joints: hil/scenarios/modes/degraded.cfg, written
here). Every book row runs the gain set of its piece's material (CONTOUR_GAINS: the book's
conditions for that stiffness and the campaign sweeps of docs/modes-contour.md).
"""
from __future__ import annotations

import argparse
import csv
import os
import sys

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
OUT = os.path.join(ROOT, "hil", "scenarios", "modes")
PARAMS_CSV = os.path.join(ROOT, "firmware", "params", "params.csv")

FORCE_N = 20.0
SPEED_MM_S = 10.0
ILC_REPS = 10

# name, wall/piece description, [workpiece]+[start] text, plant config, true k [N/m], slide [mm]
WALL_PIECE = """[workpiece]
outline = { kind = "polygon", points_mm = [[450, -150], [560, -150], [560, 150], [450, 150]] }
material = "wood"
x_mm = 0
y_mm = 0
phi_deg = 0

[start]
x_mm = 436
y_mm = 0
elbow = "up"
approach_deg = 0
approach_mm_s = 10
"""
# F (sim/models/workpieces/F.wp: 100 x 60 mm, pose 190, 210 mm, 15 deg): the start 10 mm outside
# the long face nearest the base at local x = +15 mm (ball centre local (15, -44) mm), approach
# along the face's inward normal (15 + 90 deg): ccw, the corner at local x = 50 is 35 mm ahead.
# (The derived start would be at local x = -47 mm, 3 mm from a corner.) One lap, not a part of
# the contour: after a part that passes a corner, the return (a joint-space move from the
# retract point to the start) cuts the corner and the hybrid + ILC row faults in RETURN at the
# end of repetition 1. C's 60 mm arc: the same with the default 10 mm retract, ret_dist = 30 mm
# clears it.
F_PIECE = """[workpiece]
name = "F"

[start]
x_mm = 215.9
y_mm = 171.4
approach_deg = 105
approach_mm_s = 10
"""
TASKS = {
    "wall": dict(
        title="book wall, k = 10^4 N/m, frictionless, joints without Coulomb/static friction",
        piece=WALL_PIECE, plant="../../book/wall-k10000-mu0-nojf.cfg", k=1e4, length_mm=20.0,
        params={"fc1": 0, "fc2": 0}),
    "wall-jf": dict(
        title="book wall, k = 10^4 N/m, frictionless, the plant's default joint friction",
        piece=WALL_PIECE, plant="../../book/wall-k10000-mu0.cfg", k=1e4, length_mm=20.0),
    "C": dict(
        title="paper disk C (iron, 2.5e5 N/m, diameter 90 mm), 60 mm of its contour",
        piece='[workpiece]\nname = "C"\n\n[start]\napproach_mm_s = 10\n', plant=None, k=2.5e5,
        length_mm=60.0, params={"ret_dist": 0.03}),
    "F": dict(
        title="paper rectangle F (iron, 2.5e5 N/m, sharp corners), one lap (345 mm, 4 corners) "
              "from 35 mm before a corner",
        piece=F_PIECE, plant=None, k=2.5e5, laps=1),
}


# ---- contour tasks (issue 20) ------------------------------------------------------------------
# the plant's contact stiffness per material (sim/params.cc contact.k_*), the expected k of the
# contour reference (ct_k)
MATERIAL_K = {"aluminium": 1.5e5, "iron": 2.5e5, "wood": 4e4}
PIECE_MATERIAL = {"A": "aluminium", "B": "aluminium", "C": "iron", "D": "wood", "E": "aluminium",
                  "F": "iron"}
PIECE_TITLE = {"A": "bar A (aluminium, 200 x 25 mm)", "B": "bar B (aluminium, 160 x 30 mm)",
               "C": "disk C (iron, diameter 90 mm)",
               "D": "piece D (wood: slanted flank, convex and concave corners)",
               "E": "piece E (aluminium)", "F": "rectangle F (iron, 100 x 60 mm, sharp corners)"}
# the degraded plant of hil/campaigns/force-loop-degraded.toml as absolute values: 2x backlash,
# 1.5x breakaway (static) friction, both joints (sim/models/plant.cfg defaults 0.00029 rad,
# 4.5 / 2.25 N·m)
DEGRADED_CFG = """# Degraded plant of hil/campaigns/force-loop-degraded.toml (issue 14), as absolute values of
# sim/models/plant.cfg: 2x backlash, 1.5x breakaway (static) friction on both joints.
# Written by tools/compare/scenarios.py (the contour tasks ct-*-deg, docs/modes-contour.md).
j1.backlash = 0.00058
j2.backlash = 0.00058
j1.static_friction = 6.75
j2.static_friction = 3.375
"""
DEGRADED_PATH = os.path.join(OUT, "degraded.cfg")
# the contour tasks slide at the force-loop benchmark's 20 mm/s (issue 14, docs/force-loop.md);
# the approach stays at 10 mm/s; the short test-book-hil cases at 10 mm/s
CONTOUR_SPEED_MM_S = 20.0
# Gain sets of the book rows on the contour reference, per material (docs/modes-contour.md §3):
# what is not here is the firmware default. ct_lead: the reference's lead over the probe.
#  - S15/S17 Routh bound k_Ip < k_Dp (k_Pp/k + k_Fp) (docs/modes.md §5): 12.2 iron, 12.7 aluminium,
#    16.9 wood for the defaults k_Dp 90, k_Pp 2500, k_Fp 0.125: id_kip 2/3 of it;
#  - S23/S24/S26 (5.70) k_Pp^2 > (4/3) k_Ip k_max: with the default k_Pp = 40 that leaves
#    k_Ip < 0.0048 on iron, and that set faulted (force limit) on F and, S24/S26, on C in the
#    sweep (hil/campaigns/contour-gains.toml); k_Pp = 100 ((k_Pp + k_O) T = 0.3 < 1) allows
#    k_Ip < 3 k_Pp^2 / (4 k): 0.03 iron, 0.05 aluminium, 0.19 wood; m5_kip 3/4 of it (wood: the
#    default 0.06);
#  - S24: the S23 set with the adaptation 50x (inertia, m5_gamma_pi 0.2) and 10x (viscous friction,
#    m5_gamma_f 2) slower than the default: with 10 / 20 the estimates drift while joint 2 sticks
#    at its velocity reversal (its Coulomb/static friction is not in the regressor) until a torque
#    fault (B, E, C degraded); the sweep hil/campaigns/contour-s24s25-*.toml (§3);
#  - S25 by the book's design order: k_Pp 20000, k_Dp 1200 (the defaults) hold (5.103); k_Fp from
#    the sweep (k_Fp k at most ~1.5e5 N/m: k_Fp 1 on iron faulted at the contact of C), k_Ip 3/4
#    of the (5.102) bound k_Pp (1 + k_Fp) B_m / (alpha1 B_M^2); wood keeps the defaults (k_Fp 3,
#    k_Ip 1.5, the best k_Fp of its sweep);
#  - S20: the design stiffness s20_k0 = the material's k (bounds widened to hold it);
#  - position laws (S8, S10, S11, S1): the lead and the stiffness from the sweep (§3).
M5_IRON = {"m5_kpp": 100, "m5_kip": 0.0225}
M5_ALU = {"m5_kpp": 100, "m5_kip": 0.0375}
M5_WOOD = {"m5_kpp": 100, "m5_kip": 0.06}
S24_GAMMA = {"m5_gamma_pi": 0.2, "m5_gamma_f": 2}
CONTOUR_GAINS = {
    "iron": {
        "s15": {"id_kip": 8.0}, "s17": {"id_kip": 8.0},
        "s23": M5_IRON, "s24": {**M5_IRON, **S24_GAMMA}, "s26": M5_IRON,
        "s25": {"m25_kfp": 0.5, "m25_kip": 0.45},
        "s20": {"s20_k0": 250000, "s20_kmax": 1000000},
    },
    "aluminium": {
        "s15": {"id_kip": 8.5}, "s17": {"id_kip": 8.5},
        "s23": M5_ALU, "s24": {**M5_ALU, **S24_GAMMA}, "s26": M5_ALU,
        "s25": {"m25_kfp": 1, "m25_kip": 0.6},
        "s20": {"s20_k0": 150000, "s20_kmax": 1000000},
    },
    "wood": {
        "s15": {"id_kip": 11.0}, "s17": {"id_kip": 11.0},
        "s23": M5_WOOD, "s24": {**M5_WOOD, **S24_GAMMA}, "s26": M5_WOOD,
        "s20": {"s20_k0": 40000},
    },
}
# per row, every material (the position laws' lead and stiffness: docs/modes-contour.md §3)
CONTOUR_ROW = {
    "s8": {"s8_kp": 30000, "ct_lead": 0.002}, "s1": {"ct_lead": 0.002},
    "s10": {"imp_kp": 2000, "ct_lead": 0.005}, "s11": {"imp_kp": 2000, "ct_lead": 0.002},
}
for _p, _m in PIECE_MATERIAL.items():
    for _deg in (False, True):
        TASKS[f"ct-{_p}" + ("-deg" if _deg else "")] = dict(
            title=f"paper {PIECE_TITLE[_p]}, one lap on the contour reference"
                  + (", degraded plant (2x backlash, 1.5x breakaway friction)" if _deg else ""),
            piece=(F_PIECE if _p == "F" else
                   f'[workpiece]\nname = "{_p}"\n\n[start]\napproach_mm_s = 10\n'),
            plant="../degraded.cfg" if _deg else None, k=MATERIAL_K[_m], laps=1, contour=True,
            speed=CONTOUR_SPEED_MM_S,
            material=_m, piece_name=_p, degraded=_deg)
# make test-book-hil's contour cases (tests/book/book_hil.py): 30 mm of disk C's contour, each
# row with the iron gain set (not a report task)
TASKS["ct-C-short"] = dict(
    title="paper disk C (iron, diameter 90 mm), 30 mm of its contour on the contour reference",
    piece='[workpiece]\nname = "C"\n\n[start]\napproach_mm_s = 10\n', plant=None, k=2.5e5,
    length_mm=30.0, contour=True, material="iron", piece_name="C", degraded=False, short=True)
CONTOUR_TASKS = [t for t in TASKS if TASKS[t].get("contour") and not TASKS[t].get("short")]
STRAIGHT_TASKS = [t for t in TASKS if not TASKS[t].get("contour")]
REPORT_TASKS = STRAIGHT_TASKS + CONTOUR_TASKS
# the contour tasks run every row but the 10-repetition ILC one (ILC learns a repeated error;
# the comparison is of the laws on the first lap)
CONTOUR_SKIP_ROWS = ("hybrid-ilc",)


def task_rows(task: str) -> list[str]:
    return [r for r in ROWS if not (TASKS[task].get("contour") and r in CONTOUR_SKIP_ROWS)]


def param_defaults() -> dict[str, float]:
    with open(PARAMS_CSV, newline="", encoding="utf-8") as f:
        rows = [r for r in csv.reader(f) if r and not r[0].startswith("#")]
    head = rows[0]
    i_name, i_def = head.index("name"), head.index("default")
    out = {}
    for r in rows[1:]:
        try:
            out[r[i_name]] = float(r[i_def])
        except ValueError:
            pass
    return out


# row id -> (label, scheme, controller.mode, variant params, kind)
#   kind: 'hybrid', 'position' (force through a commanded depth), 'force' (explicit force law,
#   slides), 'hold' (force regulation without a trajectory: S14/S15 hold their pose)
ROWS = {
    "hybrid": ("hybrid, ILC off", "paper eq. 2", "hybrid", {}, "hybrid"),
    "hybrid-ilc": (f"hybrid + ILC (g = 0.5, {ILC_REPS} reps)", "paper eq. 2 + §IV", "hybrid", {},
                   "hybrid"),
    "s8": ("S8 active compliance", "S8", "compliance", {}, "position"),
    "s1": ("S1 inverse dynamics (motion control)", "S1", "impedance", {"imp_variant": 1},
           "position"),
    "s10": ("S10 impedance, force measurement", "S10", "impedance", {"imp_variant": 10},
            "position"),
    "s11": ("S11 impedance, inner motion loop", "S11", "impedance", {"imp_variant": 11},
            "position"),
    "s14": ("S14 force regulation, static comp.", "S14", "force_regulation",
            {"freg_variant": 14}, "hold"),
    "s15": ("S15 force regulation, dynamic comp.", "S15", "force_regulation",
            {"freg_variant": 15}, "hold"),
    "s16": ("S16 parallel force/position regulator", "S16", "parallel", {"par_variant": 16},
            "force"),
    "s17": ("S17 parallel, inverse dynamics", "S17", "parallel", {"par_variant": 17}, "force"),
    "s18": ("S18 full parallel composition", "S18", "parallel", {"par_variant": 18}, "force"),
    "s20": ("S20 force tracking, stiffness adaptation", "S20", "force_tracking",
            {"s20_adapt": 1}, "force"),
    "s21": ("S21 task-space force/position regulator", "S21", "regulator", {}, "force"),
    "s23": ("S23 passivity-based", "S23", "passivity", {}, "force"),
    "s24": ("S24 adaptive passivity-based", "S24", "adaptive", {}, "force"),
    "s25": ("S25 output feedback, linear observer", "S25", "output_feedback_linear", {},
            "force"),
    "s26": ("S26 passivity + nonlinear observer", "S26", "output_feedback", {}, "force"),
}

PRESS_S = {"force": 2.0, "hold": 3.0, "position": 2.5}


def press(row: str, k: float, d: dict[str, float]) -> tuple[float, float | None]:
    """(bk_press_s, bk_press [m] or None) of a book row on a surface of stiffness k."""
    kind = ROWS[row][4]
    if kind != "position":
        return PRESS_S[kind], None
    if row == "s8":
        kk = d["s8_kp"]
    elif row in ("s10", "s11"):
        kk = d["imp_kp"]
    else:  # S1: an ideal position servo
        kk = float("inf")
    keq = k if kk == float("inf") else k * kk / (k + kk)
    depth = FORCE_N / keq
    # p_d moves at app_speed from the contact point: hold 1.5 s after it is there
    return round(depth / (SPEED_MM_S / 1000.0) + 1.5, 1), round(depth, 5)


def fmt(v: float) -> str:
    return repr(int(v)) if float(v).is_integer() else repr(float(v))


def contour_params(task: str, row: str, d: dict[str, float]) -> tuple[dict, str]:
    """The firmware parameters of a book row on a contour task, and the description's words."""
    t = TASKS[task]
    kind = ROWS[row][4]
    gains = dict(CONTOUR_GAINS[t["material"]].get(row, {}))
    gains.update(CONTOUR_ROW.get(row, {}))
    params = {"mode_ref": 1, "ct_k": int(t["k"])}
    params.update(gains)
    # the press: p_d goes from the contact force's depth to f_d (1/k + 1/K) at app_speed
    # (10 mm/s), then 1 s to settle; the force laws 1 s
    kk = {"s8": gains.get("s8_kp", d["s8_kp"]), "s10": gains.get("imp_kp", d["imp_kp"]),
          "s11": gains.get("imp_kp", d["imp_kp"])}.get(row)
    depth = FORCE_N / t["k"] + (FORCE_N / kk if kk else 0.0)
    params["bk_press_s"] = (PRESS_S["hold"] if kind == "hold" else
                            round(depth / (SPEED_MM_S / 1000.0) + 1.0, 1))
    what = (f" contour reference (ct_k = {t['k']:.0f} N/m, inward offset {depth * 1000:.2f} mm),"
            f" press {params['bk_press_s']} s,")
    return params, what


def scenario_text(task: str, row: str, d: dict[str, float]) -> str:
    t = TASKS[task]
    label, scheme, mode, variant, kind = ROWS[row]
    ilc = row == "hybrid-ilc"
    reps = ILC_REPS if ilc else 1
    params = dict(variant)
    params.update(t.get("params", {}))
    what = ""
    if kind != "hybrid" and t.get("contour"):
        cp, what = contour_params(task, row, d)
        params.update(cp)
    elif kind != "hybrid":
        ps, depth = press(row, t["k"], d)
        params["bk_press_s"] = ps
        if depth is not None:
            params["bk_press"] = depth
            what = (f" p_d pressed {depth * 1000:.2f} mm (f_d / k_eq for k = {t['k']:.0f} N/m)"
                    f" in {ps} s,")
        else:
            what = f" press/hold {ps} s,"
    speed = t.get("speed", SPEED_MM_S)
    dist = f"{t['laps']} lap" if "laps" in t else f"{t['length_mm']:.0f} mm"
    slide = ("then holds its pose (no trajectory)" if kind == "hold" else
             f"slide {dist} at {speed:.0f} mm/s" +
             (", hold" if kind != "hybrid" else ""))
    desc = f"Comparison {task}/{row}: {label} ({scheme}) on the {t['title']}:{what} {slide}"
    lines = [
        f"# {desc}",
        "# Written by tools/compare/scenarios.py (the single source: edit it, then run it with",
        "# --write); run by `make report-compare` (docs/comparison.md). faults_allowed: a latched",
        "# fault is a result of the comparison, recorded in its row, not a failed run.",
        f'name = "cmp-{task}-{row}"',
        f'description = "{desc}"',
        "seed = 1",
        'transport = "loopback"',
        "",
        t["piece"].rstrip("\n"),
        "",
        "[controller]",
        f'mode = "{mode}"',
    ]
    if params:
        lines.append("params = { " + ", ".join(f"{k} = {fmt(v)}" for k, v in params.items()) + " }")
    lines += [
        "",
        "[task]",
        f"force_n = {fmt(FORCE_N)}",
        f"velocity_mm_s = {fmt(speed)}",
        f"laps = {t['laps']}" if "laps" in t else f"length_mm = {fmt(t['length_mm'])}",
        f"repetitions = {reps}",
        "",
        "[ilc]",
        f"enabled = {'true' if ilc else 'false'}",
    ]
    if ilc:
        lines.append("gain = 0.5")
    if t["plant"]:
        lines += ["", "[plant]", f'config = "{t["plant"]}"']
    lines += [
        "",
        "[timing]",
        'mode = "lockstep"',
        "hang_timeout_s = 30",
        f"max_wall_s = {300 if ilc or t.get('contour') else 120}",
        "",
        "[limits]",
        "faults_allowed = true",
        "",
    ]
    return "\n".join(lines)


def all_files() -> dict[str, str]:
    d = param_defaults()
    files = {os.path.join(OUT, task, row + ".toml"): scenario_text(task, row, d)
             for task in TASKS for row in task_rows(task)}
    files[DEGRADED_PATH] = DEGRADED_CFG
    return files


def check() -> list[str]:
    """Files that differ from what this module writes, or are missing, or are extra."""
    want = all_files()
    bad = []
    for path, text in want.items():
        try:
            with open(path, encoding="utf-8") as f:
                if f.read() != text:
                    bad.append(f"{os.path.relpath(path, ROOT)}: differs")
        except FileNotFoundError:
            bad.append(f"{os.path.relpath(path, ROOT)}: missing")
    for task in TASKS:
        folder = os.path.join(OUT, task)
        for n in sorted(os.listdir(folder)) if os.path.isdir(folder) else []:
            p = os.path.join(folder, n)
            if n.endswith(".toml") and p not in want:
                bad.append(f"{os.path.relpath(p, ROOT)}: not a row of tools/compare/scenarios.py")
    return bad


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    g = ap.add_mutually_exclusive_group(required=True)
    g.add_argument("--write", action="store_true")
    g.add_argument("--check", action="store_true")
    o = ap.parse_args()
    if o.write:
        for path, text in all_files().items():
            os.makedirs(os.path.dirname(path), exist_ok=True)
            with open(path, "w", encoding="utf-8") as f:
                f.write(text)
        print(f"scenarios.py: wrote {len(all_files())} files under {os.path.relpath(OUT, ROOT)}/")
        return 0
    bad = check()
    for b in bad:
        print(f"scenarios.py: {b} (run: python3 tools/compare/scenarios.py --write)", file=sys.stderr)
    return 1 if bad else 0


if __name__ == "__main__":
    sys.exit(main())
