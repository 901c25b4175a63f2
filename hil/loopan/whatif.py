"""python -m hil.loopan.whatif SESSION_DIR... — the linear model's margins over 0.98–250 Hz at a
session's configuration with one controller or plant ingredient changed (docs/loop-analysis.md,
"What limits the margins"). The session gives the configuration (mean q2, θr, material, gs_n,
gs_t, the joint velocities and their spread) and the parameters; the model (model.py) does the rest.
"""
from __future__ import annotations

import argparse
import dataclasses
import json
import math
import os
import sys

import numpy as np

from . import ident, model, session

# (name, firmware parameter changes, plant changes, Config changes); factors of the session's value
# are written as callables of the parameter table p
VARIANTS = (
    ("as run", {}, {}, {}),
    ("jd1 = jd2 = 0", {"jd1": 0.0, "jd2": 0.0}, {}, {}),
    ("pre-jdamp (jd 0, kp_v 1200)", {"jd1": 0.0, "jd2": 0.0, "kp_v": 1200.0}, {}, {}),
    ("jd_fc = 30 Hz", {"jd_fc": 30.0}, {}, {}),
    ("kvfb × 0.5", {"kvfb": lambda p: p["kvfb"] / 2}, {}, {}),
    ("kp_v × 0.5", {"kp_v": lambda p: p["kp_v"] / 2}, {}, {}),
    ("vel_lp_fc 400 Hz", {"vel_lp_fc": 400.0}, {}, {}),
    ("vel_lp_fc 100 Hz", {"vel_lp_fc": 100.0}, {}, {}),
    ("sim.cmd_delay_us = 0", {}, {"sim.cmd_delay_us": 0.0}, {}),
    ("gs_t = 1 (no tangential schedule)", {}, {}, {"gs_t": 1.0}),
    ("viscous friction only", {}, {}, {"stribeck": False}),
)


def lines_wide() -> np.ndarray:
    """the sweep's two bands: harmonics 1…61 and every 4th from 62 to 256 of 1/1.024 s"""
    return np.concatenate([np.arange(1, 62), np.arange(62, 257, 4)]) / (ident.PERIOD * 1e-3)


def whatif(folder: str) -> list[tuple[str, dict]]:
    with open(os.path.join(folder, "loop.json"), encoding="utf-8") as fh:
        r = json.load(fh)
    p, sc = session.session_params(folder)
    plant, pp, _ = session.session_plant(folder, sc)
    c = r["config"]
    cfg = model.Config(q2=math.radians(c["q2_deg"]), theta_r=math.radians(c["theta_r_deg"]),
                       k_contact=c["k_contact"], fn_set=p.get("fn_set", 20.0), gs_n=c["gs_n"], gs_t=c["gs_t"],
                       a_force_n=r["excitation"]["peak_n"], qd=tuple(c["qd"]), qd_std=tuple(c["qd_std"]))
    arm = model.arm_model(pp)
    f = lines_wide()
    out = []
    for name, pk, plk, ck in VARIANTS:
        pv = dict(p, **{k: (v(p) if callable(v) else v) for k, v in pk.items()})
        L = model.LoopModel(pv, dict(plant, **plk), arm).response(dataclasses.replace(cfg, **ck), f)["L_in"]
        out.append((name, ident.margins(f, L)))
    return out


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog="python -m hil.loopan.whatif", description=__doc__.split("\n")[0])
    ap.add_argument("folders", nargs="+", metavar="SESSION_DIR", help="analysed session folders (loop.json)")
    a = ap.parse_args(argv)
    rc = 0
    fm = lambda v, s=".0f": "–" if v is None else format(v, s)  # noqa: E731
    for d in a.folders:
        try:
            res = whatif(d)
        except (OSError, KeyError, ValueError, session.SessionError) as e:
            print(f"hil.loopan.whatif: {d}: {e}", file=sys.stderr)
            rc = 1
            continue
        print(f"\n{d}\n\n| model variant | PM [deg] @ f_c [Hz] | GM [dB] @ phase crossover [Hz] | Ms @ [Hz] |\n|---|---|---|---|")
        for name, m in res:
            print(f"| {name} | {fm(m['phase_margin_deg'])} @ {fm(m['crossover_hz'], '.1f')} | "
                  f"{fm(m['gain_margin_db'], '.1f')} @ {fm(m['phase_crossover_hz'])} | {m['ms']:.2f} @ {m['ms_hz']:.0f} |")
    return rc


if __name__ == "__main__":
    sys.exit(main())
