"""python -m hil.loopan.tables AFTER [--before BEFORE] — docs/loop-analysis.md's tables from sweeps.

The configurations are labelled by the sweep's nominal q2 (where the contact starts) and the
normal's angle from radial (n); the probe slides about 40 mm during the excitation, so q2 moves:
its mean and range over the window are given beside.

AFTER and BEFORE are bench-loop folders (make bench-loop LOOP_OUT=DIR): DIR/sweep.json (the walls),
DIR/disk-C/sweep.json and DIR/disk-C-degraded/sweep.json (disk C, nominal and degraded plant).
Prints markdown: the measured and modelled margins per configuration for each excitation, the
model's prediction errors, the summary per material and plant against the targets (PM ≥ 45°,
GM ≥ 6 dB), and with --before the before/after table of the same configurations.

Conventions: "–" for a gain margin = L_in does not cross the negative real axis inside the
measured band (0.98–60 Hz) with |L_in| < 1 (no phase crossover to measure there); the guaranteed
lower bound from the sensitivity peak, GM ≥ 20 log10(Ms / (Ms − 1)) and PM ≥ 2 asin(1 / (2 Ms)),
is printed beside the worst case.
"""
from __future__ import annotations

import argparse
import json
import math
import os
import sys

import numpy as np

from . import ident, session

PM_MIN, GM_MIN = 45.0, 6.0


def load(folder: str) -> list[dict]:
    rows = []
    for sub, plant in (("", "nominal"), ("disk-C", "nominal"), ("disk-C-degraded", "degraded")):
        p = os.path.join(folder, sub, "sweep.json")
        if not os.path.isfile(p):
            if sub == "":
                raise FileNotFoundError(f"{p}: no sweep.json (expected a make bench-loop LOOP_OUT folder)")
            continue
        with open(p, encoding="utf-8") as fh:
            for r in json.load(fh):
                r["plant"] = plant
                r["piece"] = "disk C" if sub else "wall"
                if sub:
                    r["material"] = "iron"
                if r["exc"] == 1 and "error" not in r:
                    r["wide"] = wide(r["folder"], os.path.join(folder, "hf", sub, r["name"] + "-hf", "session"))
                rows.append(r)
    return rows


def _frf(folder):
    with open(os.path.join(folder, "loop.json"), encoding="utf-8") as fh:
        fr = json.load(fh)["frf"]
    c = lambda k: np.array([complex(*v) for v in fr[k]])  # noqa: E731
    return np.array(fr["f_hz"]), c("L_in"), c("model_L_in"), np.array(fr["coherence"])


def wide(low: str, high: str):
    """the set-point session's lines joined with those of its high-band session (--params
    exc_f0=60,exc_f1=250 --tag=-hf) above the low band's last line: margins over 0.98-250 Hz,
    measured (all lines and those of coherence >= COH_MIN) and modelled; None without the latter"""
    if not os.path.isfile(os.path.join(high, "loop.json")):
        return None
    f1, L1, M1, c1 = _frf(low)
    f2, L2, M2, c2 = _frf(high)
    k = f2 > f1[-1]
    f, L, M, c = (np.concatenate([a, b[k]]) for a, b in ((f1, f2), (L1, L2), (M1, M2), (c1, c2)))
    out = {"measured": ident.margins(f, L), "model": ident.margins(f, M), "f_max": float(f[-1]),
           "lines": int(len(f))}
    g = c >= session.COH_MIN
    out["coherent"] = ident.margins(f[g], L[g]) if np.count_nonzero(g) >= 3 else None
    fp = out["measured"]["phase_crossover_hz"]
    out["coherence_at_phase_crossover"] = (None if fp is None else
                                          float(np.min(c[max(0, int(np.searchsorted(f, fp)) - 1):
                                                         int(np.searchsorted(f, fp)) + 1])))
    return out


def f(v, spec=".0f"):
    return "–" if v is None else format(v, spec)


def key(r):
    return (r["name"].replace("-degraded", ""), r["plant"])


def q2w(c) -> str:
    """q2's mean and range over the excitation window [deg]"""
    lo, hi = c.get("q2_range_deg") or (c["q2_deg"], c["q2_deg"])
    return f"{c['q2_deg']:.0f} ({lo:.0f}–{hi:.0f})"


def label(r):
    if r["piece"] == "disk C":
        return f"disk C ({r['plant']})"
    return f"{r['material']} q2 {r['q2_deg']:.0f} n {r['rel_deg']:+.0f}"


def per_config(rows, exc) -> str:
    """the measured figures per configuration"""
    out = ["| configuration | q2 in the window [deg] | θr [deg] | PM [deg] | GM [dB] | Ms | f_c [Hz] | coherence at f_c (median) | "
           "γ² ≥ 0.5 lines: PM [deg], GM [dB], Ms | joint near q̇ = 0 | unexcited peak [N @ Hz] |\n",
           "|---|---|---|---|---|---|---|---|---|---|---|\n"]
    for r in rows:
        if r["exc"] != exc:
            continue
        if "error" in r:
            out.append(f"| {label(r)} | failed: {r['error'][:150]} ||||||||||\n")
            continue
        c, m = r["config"], r["measured"]
        out.append(f"| {label(r)} | {q2w(c)} | {c['theta_r_deg']:.0f} | {f(m['phase_margin_deg'])} | "
                   f"{f(m['gain_margin_db'], '.1f')} | {m['ms']:.2f} | {f(m['crossover_hz'], '.1f')} | "
                   f"{f(m.get('coherence_at_crossover'), '.2f')} ({m['coherence_median']:.2f}) | {coherent(m)} | "
                   f"{stick(c)} | {r['self_excited']['amplitude_n']:.2f} @ {r['self_excited']['hz']:.1f} |\n")
    return "".join(out)


def wide_config(rows) -> str:
    """set-point excitation, the two bands joined (0.98-250 Hz)"""
    out = ["| configuration | q2 in the window [deg] | PM [deg] | f_c [Hz] | GM [dB] | phase crossover [Hz] (coherence) | Ms | at [Hz] | "
           "γ² ≥ 0.5 lines: PM [deg], GM [dB], Ms | model PM [deg] | GM [dB] | phase crossover [Hz] | Ms |\n",
           "|---|---|---|---|---|---|---|---|---|---|---|---|---|\n"]
    for r in rows:
        w = r.get("wide")
        if r["exc"] != 1 or not w:
            continue
        m, mm, g = w["measured"], w["model"], w["coherent"]
        gs = "–" if not g else f"{f(g['phase_margin_deg'])}, {f(g['gain_margin_db'], '.1f')}, {g['ms']:.2f}"
        out.append(f"| {label(r)} | {q2w(r['config'])} | {f(m['phase_margin_deg'])} | {f(m['crossover_hz'], '.1f')} | "
                   f"{f(m['gain_margin_db'], '.1f')} | {f(m['phase_crossover_hz'], '.0f')} "
                   f"({f(w['coherence_at_phase_crossover'], '.2f')}) | {m['ms']:.2f} | {m['ms_hz']:.0f} | {gs} | "
                   f"{f(mm['phase_margin_deg'])} | {f(mm['gain_margin_db'], '.1f')} | "
                   f"{f(mm['phase_crossover_hz'], '.0f')} | {mm['ms']:.2f} |\n")
    return "".join(out)


def model_config(rows, exc) -> str:
    """the model beside the measurement per configuration, and the viscous-only variant's fit"""
    out = ["| configuration | measured PM [deg], Ms, f_c [Hz] | model PM [deg] | GM [dB] | Ms | f_c [Hz] "
           "| ΔPM [deg] | Δf_c [%] | ‖L‖ err rms [dB] | ∠L err rms [deg] | viscous-only model: PM [deg], Ms, "
           "‖L‖ err [dB], ∠L err [deg] | model b_motor j1, j2 [N·m·s/rad] |\n",
           "|---|---|---|---|---|---|---|---|---|---|---|---|\n"]
    for r in rows:
        if r["exc"] != exc or "error" in r:
            continue
        m, mm, fit = r["measured"], r["model"], r["fit"]
        dpm = (None if m["phase_margin_deg"] is None or mm["phase_margin_deg"] is None
               else mm["phase_margin_deg"] - m["phase_margin_deg"])
        dfc = (None if m["crossover_hz"] is None or mm["crossover_hz"] is None
               else 100 * (mm["crossover_hz"] / m["crossover_hz"] - 1))
        v = r["variants"]["viscous_only"]
        vfit = (f"{f(v['phase_margin_deg'])}, {v['ms']:.2f}, {v['L_db_rms']:.1f}, {v['L_phase_deg_rms']:.0f}"
                if "L_db_rms" in v else "–")
        bm = r["model"].get("b_motor") or [None, None]
        out.append(f"| {label(r)} | {f(m['phase_margin_deg'])}, {m['ms']:.2f}, {f(m['crossover_hz'], '.1f')} | "
                   f"{f(mm['phase_margin_deg'])} | {f(mm['gain_margin_db'], '.1f')} | {mm['ms']:.2f} | "
                   f"{f(mm['crossover_hz'], '.1f')} | {f(dpm, '+.0f')} | {f(dfc, '+.0f')} | "
                   f"{fit['L_db_rms']:.1f} | {fit['L_phase_deg_rms']:.0f} | {vfit} | {f(bm[0])}, {f(bm[1])} |\n")
    return "".join(out)


def coherent(m) -> str:
    g = m.get("coherent")
    if not g:
        return "–"
    return (f"{f(g['phase_margin_deg'])}, {f(g['gain_margin_db'], '.1f')}, {g['ms']:.2f} "
            f"({g['lines']} lines)")


def stick(c) -> str:
    """joints whose velocity comes near zero in the window (|mean| < 2 × its spread): stick-slip
    and the Coulomb step, where the friction's linear gain (model.friction_slope) does not hold"""
    return ",".join(f"j{i + 1}" for i in range(2) if abs(c["qd"][i]) < 2 * c["qd_std"][i]) or "–"


def ok(m) -> bool:
    pm_ok = m["phase_margin_deg"] is None or m["phase_margin_deg"] >= PM_MIN
    gm_ok = m["gain_margin_db"] is None or m["gain_margin_db"] >= GM_MIN
    return pm_ok and gm_ok


def worst(rows, which="measured"):
    good = [r for r in rows if "error" not in r]
    pms = [(r[which]["phase_margin_deg"], r) for r in good if r[which]["phase_margin_deg"] is not None]
    gms = [(r[which]["gain_margin_db"], r) for r in good if r[which]["gain_margin_db"] is not None]
    mss = [(r[which]["ms"], r) for r in good]
    return (min(pms, key=lambda t: t[0]) if pms else None, min(gms, key=lambda t: t[0]) if gms else None,
            max(mss, key=lambda t: t[0]) if mss else None, sum(ok(r[which]) for r in good), len(good),
            len(rows) - len(good))


def summary(rows, title="") -> str:
    out = [f"| {title or 'set'} | excitation | sessions | meet PM ≥ 45° and GM ≥ 6 dB | worst PM [deg] (where) | "
           "worst GM [dB] (where) | worst Ms (where) | GM, PM bound from worst Ms [dB, deg] | "
           "γ² ≥ 0.5 lines: worst PM, GM, Ms | model: worst PM, GM, Ms |\n",
           "|---|---|---|---|---|---|---|---|---|---|\n"]
    groups = []
    for mat in ("aluminium", "iron", "wood"):
        groups.append((f"{mat} walls", [r for r in rows if r["piece"] == "wall" and r["material"] == mat]))
    groups.append(("disk C, nominal plant", [r for r in rows if r["piece"] == "disk C" and r["plant"] == "nominal"]))
    groups.append(("disk C, degraded plant", [r for r in rows if r["piece"] == "disk C" and r["plant"] == "degraded"]))
    for name, g in groups:
        for exc in (1, 3, 2):
            if exc == 3:  # the set-point sessions with their high band joined
                sel = [dict(r, measured=dict(r["wide"]["measured"], coherent=r["wide"]["coherent"]),
                            model=r["wide"]["model"]) for r in g if r["exc"] == 1 and r.get("wide")]
            else:
                sel = [r for r in g if r["exc"] == exc]
            if not sel:
                continue
            pm, gm, ms, n_ok, n, n_err = worst(sel)
            mpm, mgm, mms, _, _, _ = worst(sel, "model")
            bound = "–"
            if ms is not None and ms[0] > 1:
                bound = f"{20 * math.log10(ms[0] / (ms[0] - 1)):.1f}, {math.degrees(2 * math.asin(1 / (2 * ms[0]))):.0f}"
            where = lambda t, spec: "–" if t is None else f"{format(t[0], spec)} ({label(t[1])})"  # noqa: E731
            exc_name = {1: "set-point, 1–60 Hz", 3: "set-point, 1–250 Hz", 2: "disturbance, 1–60 Hz"}[exc]
            out.append(f"| {name} | {exc_name} | {n}"
                       f"{f' (+{n_err} failed)' if n_err else ''} | {n_ok}/{n} | {where(pm, '.0f')} | "
                       f"{where(gm, '.1f')} | {where(ms, '.2f')} | {bound} | {coh_worst(sel)} | "
                       f"{f(mpm and mpm[0])}, {f(mgm and mgm[0], '.1f')}, {f(mms and mms[0], '.2f')} |\n")
    return "".join(out)


def coh_worst(sel) -> str:
    g = [r["measured"]["coherent"] for r in sel if "error" not in r and r["measured"].get("coherent")]
    if not g:
        return "–"
    pm = [x["phase_margin_deg"] for x in g if x["phase_margin_deg"] is not None]
    gm = [x["gain_margin_db"] for x in g if x["gain_margin_db"] is not None]
    return f"{f(min(pm) if pm else None)}, {f(min(gm) if gm else None, '.1f')}, {max(x['ms'] for x in g):.2f}"


def wide_pair(o, r) -> str:
    if not (o.get("wide") and r.get("wide")):
        return "–"
    a, b = o["wide"]["measured"], r["wide"]["measured"]
    return (f"{f(a['phase_margin_deg'])}, {f(a['gain_margin_db'], '.1f')}, {a['ms']:.2f} → "
            f"{f(b['phase_margin_deg'])}, {f(b['gain_margin_db'], '.1f')}, {b['ms']:.2f}")


def before_after(after, before) -> str:
    b = {(key(r), r["exc"]): r for r in before}
    out = ["| configuration | excitation | measured PM before → after [deg] | GM [dB] | Ms | f_c [Hz] "
           "| model PM before → after [deg] | model Ms | 1–250 Hz: PM, GM [dB], Ms before → after |\n",
           "|---|---|---|---|---|---|---|---|---|\n"]
    for r in after:
        o = b.get((key(r), r["exc"]))
        if o is None or "error" in r or "error" in o:
            continue
        m, mo, mm, mmo = r["measured"], o["measured"], r["model"], o["model"]
        out.append(f"| {label(r)} | {'set-point' if r['exc'] == 1 else 'disturbance'} | "
                   f"{f(mo['phase_margin_deg'])} → {f(m['phase_margin_deg'])} | "
                   f"{f(mo['gain_margin_db'], '.1f')} → {f(m['gain_margin_db'], '.1f')} | "
                   f"{mo['ms']:.2f} → {m['ms']:.2f} | {f(mo['crossover_hz'], '.1f')} → {f(m['crossover_hz'], '.1f')} | "
                   f"{f(mmo['phase_margin_deg'])} → {f(mm['phase_margin_deg'])} | {mmo['ms']:.2f} → {mm['ms']:.2f} | "
                   f"{wide_pair(o, r)} |\n")
    return "".join(out)


def fit_summary(rows) -> str:
    """how well the model predicts, per excitation: medians and worst of the errors"""
    out = ["| model | joints | excitation | sessions | PM error model−meas: median abs, worst [deg] | f_c error: median abs, worst [%] "
           "| ‖L‖ err rms: median, worst [dB] | ∠L err rms: median, worst [deg] | Ms error: median abs [−] |\n",
           "|---|---|---|---|---|---|---|---|---|\n"]
    for which, st, exc in ((w, t, e) for w in ("model", "viscous_only") for t in (False, True) for e in (1, 2)):
        sel = [r for r in rows if r["exc"] == exc and "error" not in r
               and (which == "model" or "L_db_rms" in r["variants"][which])
               and (stick(r["config"]) != "–") == st]
        mod = {id(r): (r["model"] if which == "model" else r["variants"][which]) for r in sel}
        fit = {id(r): (r["fit"] if which == "model" else r["variants"][which]) for r in sel}
        dpm = [mod[id(r)]["phase_margin_deg"] - r["measured"]["phase_margin_deg"] for r in sel
               if mod[id(r)]["phase_margin_deg"] is not None and r["measured"]["phase_margin_deg"] is not None]
        dfc = [100 * (mod[id(r)]["crossover_hz"] / r["measured"]["crossover_hz"] - 1) for r in sel
               if mod[id(r)]["crossover_hz"] is not None and r["measured"]["crossover_hz"] is not None]
        db = [fit[id(r)]["L_db_rms"] for r in sel]
        ph = [fit[id(r)]["L_phase_deg_rms"] for r in sel]
        dms = [abs(mod[id(r)]["ms"] - r["measured"]["ms"]) for r in sel]

        def med(v):
            v = sorted(v)
            return None if not v else (v[len(v) // 2] if len(v) % 2 else 0.5 * (v[len(v) // 2 - 1] + v[len(v) // 2]))

        def wst(v):
            return None if not v else max(v, key=abs)
        out.append(f"| {'linear (Stribeck slope / Booton gain)' if which == 'model' else 'viscous friction only'} | "
                   f"{'a joint near zero velocity' if st else 'all moving'} | "
                   f"{'set-point' if exc == 1 else 'disturbance'} | {len(sel)} | "
                   f"{f(med([abs(x) for x in dpm]))}, {f(wst(dpm), '+.0f')} ({len(dpm)} with both) | "
                   f"{f(med([abs(x) for x in dfc]))}, {f(wst(dfc), '+.0f')} | {f(med(db), '.1f')}, {f(wst(db), '.1f')} | "
                   f"{f(med(ph))}, {f(wst(ph))} | {f(med(dms), '.2f')} |\n")
    return "".join(out)


def quiet(after_dir: str, before_dir: str | None) -> str:
    """the sessions without excitation (sweep --no-excitation --out DIR/quiet), before → after:
    the issue's self-excitation figures (1-s RMS of the force error ≤ 1 N at 20 N, peak ≤ 30 N)"""
    def rows(d):
        p = os.path.join(d, "quiet", "sweep.json") if d else None
        if not p or not os.path.isfile(p):
            return None
        with open(p, encoding="utf-8") as fh:
            return {r["name"]: r for r in json.load(fh)}
    a, b = rows(after_dir), rows(before_dir)
    if a is None:
        return ""
    two = b is not None
    arrow = " before → after" if two else ""
    out = [f"| configuration | q2 over the run [deg] | max 1-s RMS of fn − fn_ref [N]{arrow} | peak fn [N]{arrow} "
           f"| largest sinusoid above 20 Hz [N @ Hz]{arrow} |\n", "|---|---|---|---|---|\n"]

    def one(r):
        if r is None or "error" in r:
            return ("failed",) * 3
        o = r["oscillation"]
        pk = "–" if o["peak_n"] is None else f"{o['peak_n']:.2f} @ {o['peak_hz']:.0f}"
        return f"{o['max_sliding_rms_n']:.2f}", f"{o['fn_max']:.1f}", pk
    for name, r in a.items():
        lab = f"{r['material']} q2 {r['q2_deg']:.0f} n {r['rel_deg']:+.0f}"
        q2 = "–" if "error" in r else f"{r['oscillation']['q2_deg']:.0f} (mean)"
        x = one(r)
        if two:
            y = one(b.get(name))
            x = tuple(f"{u} → {v}" for u, v in zip(y, x))
        out.append(f"| {lab} | {q2} | {x[0]} | {x[1]} | {x[2]} |\n")
    return "".join(out)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog="python -m hil.loopan.tables", description=__doc__.split("\n")[0])
    ap.add_argument("after", help="bench-loop folder (the controller under test)")
    ap.add_argument("--before", help="bench-loop folder of the comparison controller")
    a = ap.parse_args(argv)
    try:
        after = load(a.after)
        before = load(a.before) if a.before else None
    except (OSError, ValueError) as e:
        print(f"hil.loopan.tables: {e}", file=sys.stderr)
        return 2
    print("### Summary against the targets\n")
    print(summary(after))
    if before:
        print("\n### Summary, comparison controller\n")
        print(summary(before))
    print("\n### Per configuration, set-point excitation, 0.98–250 Hz (the high band's session joined)\n")
    print(wide_config(after))
    print("\n### Model vs measurement\n")
    print(fit_summary(after))
    for exc, name in ((1, "set-point excitation (exc_mode 1)"), (2, "force disturbance (exc_mode 2)")):
        print(f"\n### Per configuration, {name}: measured\n")
        print(per_config(after, exc))
    for exc, name in ((1, "set-point excitation (exc_mode 1)"), (2, "force disturbance (exc_mode 2)")):
        print(f"\n### Per configuration, {name}: model vs measured\n")
        print(model_config(after, exc))
    if before:
        print("\n### Before → after\n")
        print(before_after(after, before))
    q = quiet(a.after, a.before)
    if q:
        print("\n### Without excitation\n")
        print(q)
    return 0


if __name__ == "__main__":
    sys.exit(main())
