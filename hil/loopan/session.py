"""Loop analysis of one HIL session folder (docs/loop-analysis.md).

Reads the telemetry (telemetry.lcmlog, decoded with hil.runner.telemetry's telemetry_t type),
the firmware parameters (the table's defaults under scenario.json's firmware_params), the plant
config and the workpiece's material; finds the excitation window of repetition 1 (the first
tracking tick + exc_delay, exc_dur whole periods; the first period is dropped as the transient)
and identifies, at the multisine's lines:

exc_mode 1 (r added to the set-point f̄n):
  T = fn / r,  S = e / r with e = fn_ref − fn (fn_ref includes r),  L_TS = T / S;
  C_f = uf / e (the force PI, a check), P_f = fn / F, P_v = vn / F with F = u_n the normal
  command; the loop at the plant input L_in = (C_f·H_fn,r − H_vfb,r) / H_F,r (vfb = −k_v,fb vn:
  every feedback path, the force PI and the velocity feedback; the tangential loop stays closed).
exc_mode 2 (d added along n to the force command, plant input F = u_n + d):
  L_in = −H_un,d / H_F,d, S_in = F / d, the process sensitivity PS = fn / d, P_f = fn / F.

Margins and Ms are those of L_in (ident.margins); with the feed-forward k_f,ff = 1 the brief's
L_TS = T/S = (k_f,ff + C_f) P_f / (1 − k_f,ff P_f) is not a loop gain (it is reported beside it).
The linear model (model.py) at the session's mean (q2, θr) and material is evaluated at the same
lines. Writes loop.json and bode.png into the session folder.
"""
from __future__ import annotations

import dataclasses
import json
import math
import os

import numpy as np

from hil.runner import lcmlog, params as rparams, telemetry
from hil import kvfile
from hil.runner.trace import PHASE_TRACK

from . import ident, model

ROOT = model.ROOT


# the controller before the joint damping (the defaults up to commit 15450a8) and the shipped one
PRE_JDAMP = {"jd1": 0.0, "jd2": 0.0, "kp_v": 1200.0}
SHIPPED_JDAMP = {"jd1": 40.0, "jd2": 40.0, "jd_fc": 0.0, "kp_v": 900.0}


COH_MIN = 0.5  # coherence of the lines the "coherent" figures use


class SessionError(Exception):
    pass


FIELDS = ("tick", "rep", "phase", "exc", "fn", "fn_ref", "uf", "un_vfb", "u_n", "ff_n", "vn",
          "gs_n", "gs_t", "q", "qd", "theta_r", "status")


def read_telemetry(folder: str) -> dict:
    log = os.path.join(folder, "telemetry.lcmlog")
    if not os.path.isfile(log):
        raise SessionError(f"{folder}: no telemetry.lcmlog (is it a session folder?)")
    ev = [e for e in lcmlog.read(log) if e.channel == telemetry.TELEMETRY_CHANNEL]
    if not ev:
        raise SessionError(f"{log}: no {telemetry.TELEMETRY_CHANNEL} messages")
    a = telemetry._type("telemetry_t").decode([e.data for e in ev], telemetry.TELEMETRY_CHANNEL)
    names = a.dtype.names
    if "exc" not in names:
        raise SessionError(f"{log}: telemetry has no field 'exc' (recorded before the excitation existed)")
    return {k: np.asarray(a[k]) for k in FIELDS}


def session_params(folder: str) -> tuple[dict, dict]:
    table = rparams.load_table() or {}
    p = {k: v.default for k, v in table.items()}
    sj = os.path.join(folder, "scenario.json")
    if not os.path.isfile(sj):
        raise SessionError(f"{folder}: no scenario.json")
    with open(sj, encoding="utf-8") as fh:
        sc = json.load(fh)
    for k, v in (sc.get("firmware_params") or {}).items():
        try:
            p[k] = float(v)
        except (TypeError, ValueError):
            raise SessionError(f"{sj}: firmware_params.{k} = {v!r}: expected a number") from None
    missing = [k for k in ("tick_us", "exc_mode", "exc_f0", "exc_f1", "exc_dur", "exc_delay", "kp_f",
                           "ki_f", "kvfb", "kfff", "kp_v", "ki_v", "vel_lp_fc", "vel_lp_zeta",
                           "jd1", "jd2", "jd_fc") if k not in p]
    if missing:
        raise SessionError(f"{folder}: parameters {', '.join(missing)} neither in scenario.json nor in the table")
    return p, sc


def session_plant(folder: str, sc: dict) -> tuple[dict, str | None, str]:
    """The plant config in force (defaults + the scenario's file) and the contact material."""
    cfg = (sc.get("plant") or {}).get("config")
    path = None
    if cfg:
        path = cfg if os.path.isabs(cfg) else os.path.join(os.path.dirname(sc.get("path") or folder), cfg)
        if not os.path.isfile(path):
            cand = os.path.join(folder, os.path.basename(cfg))
            path = cand if os.path.isfile(cand) else path
        if not os.path.isfile(path):
            raise SessionError(f"{folder}: plant config {cfg} not found")
    plant = model.read_plant_cfg(model.PLANT_CFG)
    if path:
        plant = model.read_plant_cfg(path, plant)
    mat = None
    wp = os.path.join(folder, "workpiece.wp")
    name = (sc.get("workpiece") or {}).get("name")
    if not os.path.isfile(wp) and name:
        wp = os.path.join(ROOT, "sim", "models", "workpieces", f"{name}.wp")
    if os.path.isfile(wp):
        mat = kvfile.as_dict(wp, OSError, lenient=True).get("material")
    mat = mat or (sc.get("workpiece") or {}).get("material") or "aluminium"
    if f"contact.k_{mat}" not in plant:
        raise SessionError(f"{folder}: material {mat!r}: no contact.k_{mat} in the plant config")
    return plant, path, mat


def window(tm: dict, p: dict) -> tuple[int, int]:
    """[i0, i1) of the excitation in repetition 1 (first tracking phase)."""
    tr = np.flatnonzero((tm["phase"] == PHASE_TRACK) & (tm["rep"] == tm["rep"][tm["phase"] == PHASE_TRACK][0])
                        if np.any(tm["phase"] == PHASE_TRACK) else np.zeros(0, bool))
    if tr.size == 0:
        raise SessionError("no tracking phase in the telemetry")
    tick_s = p["tick_us"] * 1e-6
    delay = int(round(p["exc_delay"] / tick_s))
    per = ident.PERIOD
    nper = max(1, int(round(round(p["exc_dur"] / tick_s) / per)))
    i0 = tr[0] + delay
    i1 = i0 + nper * per
    if i1 > len(tm["phase"]):
        raise SessionError(f"the session ends {i1 - len(tm['phase'])} ticks before the excitation does")
    seg = tm["phase"][i0:i1]
    if np.any(seg != PHASE_TRACK):
        j = int(np.flatnonzero(seg != PHASE_TRACK)[0])
        raise SessionError(f"tracking ended {j} ticks into the excitation (phase {int(seg[j])}): "
                           "a longer task.length_mm or a shorter exc_dur is needed")
    return int(i0), int(i1)


def analyse(folder: str, plots: bool = True) -> dict:
    tm = read_telemetry(folder)
    p, sc = session_params(folder)
    mode = int(p["exc_mode"])
    if mode not in (1, 2):
        raise SessionError(f"{folder}: exc_mode = {mode}: the session has no excitation (expected 1 or 2)")
    plant, plant_path, mat = session_plant(folder, sc)
    tick_s = p["tick_us"] * 1e-6
    k = ident.lines(p["exc_f0"], p["exc_f1"], tick_s)
    i0, i1 = window(tm, p)
    per = ident.PERIOD
    if (i1 - i0) // per >= 2:
        i0 += per  # the first period is the transient
    sl = slice(i0, i1)
    x = tm["exc"][sl]
    if not np.any(x != 0):
        raise SessionError(f"{folder}: the excitation is zero over its window")

    def H(y):
        return ident.h1(x, y[sl], k, per, tick_s)

    fn, fn_ref, u_n = tm["fn"], tm["fn_ref"], tm["u_n"]
    res = {"folder": os.path.abspath(folder), "exc_mode": mode,
           "excitation": {"rms_n": float(np.sqrt(np.mean(x ** 2))), "peak_n": float(np.max(np.abs(x))),
                          "f0_hz": float(k[0] / (per * tick_s)), "f1_hz": float(k[-1] / (per * tick_s)),
                          "lines": int(len(k)), "periods_used": int((i1 - i0) // per)}}
    q2 = float(np.mean(tm["q"][sl, 1]))
    thr = float(np.angle(np.mean(np.exp(1j * tm["theta_r"][sl]))))
    res["config"] = {"q2_deg": math.degrees(q2), "theta_r_deg": math.degrees(thr), "material": mat,
                     "k_contact": float(plant[f"contact.k_{mat}"]), "gs_n": float(np.mean(tm["gs_n"][sl])),
                     "gs_t": float(np.mean(tm["gs_t"][sl])), "fn_mean": float(np.mean(fn[sl])),
                     "plant_config": plant_path}
    if mode == 1:
        e = fn_ref - fn
        hT, hS, hF, hfb, huf = H(fn), H(e), H(u_n), H(tm["un_vfb"]), H(tm["uf"])
        Cf = huf.h / hS.h
        L = (Cf * hT.h - hfb.h) / hF.h
        meas = {"T": hT.h, "S": hS.h, "L_TS": hT.h / hS.h, "C_f": Cf, "P_f": hT.h / hF.h,
                "P_v": H(tm["vn"]).h / hF.h, "L_in": L, "S_in": 1 / (1 + L)}
        coh = hT.coh
    else:
        F = u_n + tm["exc"]
        hF, hU, hPS = H(F), H(u_n), H(fn)
        L = -hU.h / hF.h
        meas = {"L_in": L, "S_in": hF.h, "PS": hPS.h, "P_f": hPS.h / hF.h, "P_v": H(tm["vn"]).h / hF.h}
        coh = hPS.coh
    f = hT.f if mode == 1 else hF.f
    res["measured"] = ident.margins(f, meas["L_in"])
    res["measured"]["coherence_min"] = float(np.min(coh))
    res["measured"]["coherence_median"] = float(np.median(coh))
    # the same figures over the lines whose coherence is at least COH_MIN only (a line where the
    # response is mostly noise or nonlinear distortion can make a crossover or an Ms on its own)
    good = coh >= COH_MIN
    if np.count_nonzero(good) >= 3:
        mg = ident.margins(f[good], meas["L_in"][good])
        res["measured"]["coherent"] = {k: mg[k] for k in ("phase_margin_deg", "gain_margin_db", "ms", "ms_hz",
                                                          "crossover_hz")}
        res["measured"]["coherent"]["lines"] = int(np.count_nonzero(good))
    else:
        res["measured"]["coherent"] = None
    # how far the figures can be trusted: the coherence of the lines around the gain crossover
    # (where the phase margin is read) and around the phase crossover (the gain margin)
    for key, fk in (("coherence_at_crossover", "crossover_hz"), ("coherence_at_phase_crossover", "phase_crossover_hz")):
        fx = res["measured"][fk]
        if fx is None:
            res["measured"][key] = None
            continue
        j = int(np.searchsorted(f, fx))
        res["measured"][key] = float(np.min(coh[max(0, j - 1): j + 1]))
    if mode == 1:
        m2 = ident.margins(f, meas["L_TS"])
        res["measured"]["L_TS"] = {"crossover_hz": m2["crossover_hz"], "phase_margin_deg": m2["phase_margin_deg"],
                                   "gain_margin_db": m2["gain_margin_db"]}
        res["measured"]["max_abs_S"] = float(np.max(np.abs(meas["S"])))
        res["measured"]["max_abs_T"] = float(np.max(np.abs(meas["T"])))
    else:
        res["measured"]["max_abs_PS"] = float(np.max(np.abs(meas["PS"])))
    lm = model.LoopModel(p, plant, model.arm_model(plant_path))
    mcfg = model.Config(q2=q2, theta_r=thr, k_contact=res["config"]["k_contact"], fn_set=p.get("fn_set", 20.0),
                        gs_n=res["config"]["gs_n"], gs_t=res["config"]["gs_t"],
                        a_force_n=res["excitation"]["peak_n"],
                        qd=(float(np.mean(tm["qd"][sl, 0])), float(np.mean(tm["qd"][sl, 1]))),
                        qd_std=(float(np.std(tm["qd"][sl, 0])), float(np.std(tm["qd"][sl, 1]))))
    mod = lm.response(mcfg, f)
    res["model"] = ident.margins(f, mod["L_in"])
    res["model"]["backlash_df"] = mod["nbl"]
    res["model"]["m_n_kg"] = mod["m_n"]
    res["model"]["b_motor"] = mod["b_motor"]
    res["model"]["jd"] = mod["jd"]
    res["model"]["kp_v"] = float(p["kp_v"])
    res["config"]["qd"] = list(mcfg.qd)
    res["config"]["qd_std"] = list(mcfg.qd_std)
    # what-if: the model with one ingredient changed (the role of friction, scheduling, delays)
    # the controller variants: "pre_jdamp" = the controller before the joint damping (jd1 = jd2
    # = 0, kp_v 1200: the defaults up to 15450a8), "no_jdamp" = the shipped kp_v without it,
    # "jdamp" = the shipped joint damping (jd 40, jd_fc 0, kp_v 900) whatever the session ran
    var = {}
    for name, cfg_kw, plant_kw, par_kw in (
            ("viscous_only", {"stribeck": False}, {}, {}),
            ("gs_n_1", {"gs_n": 1.0}, {}, {}),
            ("kvfb_x2", {"gs_n": 2.0 * res["config"]["gs_n"]}, {}, {}),
            ("no_cmd_delay", {}, {"sim.cmd_delay_us": 0.0}, {}),
            ("static_friction_x1.5", {}, {"j1.static_friction": 1.5 * float(plant["j1.static_friction"]),
                                          "j2.static_friction": 1.5 * float(plant["j2.static_friction"])}, {}),
            ("pre_jdamp", {}, {}, PRE_JDAMP),
            ("no_jdamp", {}, {}, {"jd1": 0.0, "jd2": 0.0}),
            ("jdamp", {}, {}, SHIPPED_JDAMP)):
        lv = model.LoopModel(dict(p, **par_kw), dict(plant, **plant_kw), lm.arm)
        Lv = lv.response(dataclasses.replace(mcfg, **cfg_kw), f)["L_in"]
        mv = ident.margins(f, Lv)
        var[name] = {"ms": mv["ms"], "phase_margin_deg": mv["phase_margin_deg"], "gain_margin_db": mv["gain_margin_db"],
                     "crossover_hz": mv["crossover_hz"], **fit(Lv, meas["L_in"])}
    res["model_variants"] = var
    # how well the model predicts: |L| ratio (dB) and phase difference over the band
    res["model_vs_measured"] = fit(mod["L_in"], meas["L_in"])
    res["self_excited"] = residual_peak(fn[sl], k, per, tick_s)
    q2w = tm["q"][sl, 1]
    res["config"]["q2_range_deg"] = [math.degrees(float(np.min(q2w))), math.degrees(float(np.max(q2w)))]
    res["frf"] = {"f_hz": f.tolist(), "coherence": coh.tolist()}
    for name, v in meas.items():
        res["frf"][name] = [[float(c.real), float(c.imag)] for c in v]
    res["frf"]["model_L_in"] = [[float(c.real), float(c.imag)] for c in mod["L_in"]]
    res["frf"]["model_P_f"] = [[float(c.real), float(c.imag)] for c in mod["P_f"]]
    with open(os.path.join(folder, "loop.json"), "w", encoding="utf-8") as fh:
        json.dump(res, fh, indent=1)
    if plots:
        bode(os.path.join(folder, "bode.png"), f, meas, mod, res, coh)
    return res


def oscillation(folder: str, skip_s: float = 0.5, window_s: float = 1.0, fmin: float = 20.0) -> dict:
    """The issue's self-excitation figures of a session without excitation (exc_mode 0), over the
    first tracking phase: the largest 1-s sliding RMS of the force error fn − fn_ref after skip_s
    of tracking (target ≤ 5 % of the set-point), the peak force, and the largest sinusoid of fn
    above fmin [Hz] (amplitude [N], RMS over whole 1024-tick periods from 2 s into tracking)."""
    tm = read_telemetry(folder)
    p, _ = session_params(folder)
    if int(p["exc_mode"]) != 0:
        raise SessionError(f"{folder}: exc_mode = {int(p['exc_mode'])}: the excitation would count as "
                           "oscillation (expected 0)")
    track = tm["phase"] == PHASE_TRACK
    if not np.any(track):
        raise SessionError(f"{folder}: no tracking phase in the telemetry")
    tr = np.flatnonzero(track & (tm["rep"] == tm["rep"][track][0]))
    tick_s = p["tick_us"] * 1e-6
    skip, win = int(round(skip_s / tick_s)), int(round(window_s / tick_s))
    e = (tm["fn"] - tm["fn_ref"])[tr[0] + skip: tr[-1] + 1]
    if len(e) < win:
        raise SessionError(f"{folder}: {len(e)} ticks of tracking after {skip_s} s: less than the "
                           f"{window_s} s window")
    c = np.cumsum(np.concatenate([[0.0], e.astype(float) ** 2]))
    srms = np.sqrt((c[win:] - c[:-win]) / win)
    per = ident.PERIOD
    i0 = tr[0] + int(round(2.0 / tick_s))
    nper = (tr[-1] + 1 - i0) // per
    out = {"max_sliding_rms_n": float(srms.max()), "at_s": float((int(np.argmax(srms)) + skip) * tick_s),
           "fn_max": float(np.max(tm["fn"][tr])), "fn_ref_mean": float(np.mean(tm["fn_ref"][tr])),
           "q2_deg": float(np.degrees(np.mean(tm["q"][tr, 1]))),
           "theta_r_deg": float(np.degrees(np.angle(np.mean(np.exp(1j * tm["theta_r"][tr])))))}
    if nper >= 1:
        x = tm["fn"][i0: i0 + nper * per]
        X = ident.spectra(x - np.mean(x), per)
        amp = 2 * np.sqrt(np.mean(np.abs(X) ** 2, axis=0)) / per
        f = np.arange(X.shape[1]) / (per * tick_s)
        j = int(np.argmax(np.where(f >= fmin, amp, 0.0)))
        out.update(peak_hz=float(f[j]), peak_n=float(amp[j]), periods=int(nper))
    else:
        out.update(peak_hz=None, peak_n=None, periods=0)
    return out


def fit(L_model: np.ndarray, L_meas: np.ndarray) -> dict:
    """how well a model's L_in predicts the measured one over the lines: the RMS and the largest
    |L| ratio [dB] and the RMS phase difference [deg]"""
    d_db = 20 * np.log10(np.abs(L_model) / np.abs(L_meas))
    d_ph = np.degrees(np.angle(L_model / L_meas))
    return {"L_db_rms": float(np.sqrt(np.mean(d_db ** 2))), "L_db_max": float(np.max(np.abs(d_db))),
            "L_phase_deg_rms": float(np.sqrt(np.mean(d_ph ** 2)))}


def residual_peak(y: np.ndarray, k: np.ndarray, period: int, tick_s: float, fmin: float = 2.5,
                  fmax: float = 100.0) -> dict:
    """The largest component of y at the bins the multisine does not excite (1 … fmax Hz): a
    self-excited oscillation (a limit cycle) shows here. Amplitude of the sinusoid [N] (RMS over
    the periods of the bin's amplitude), and the RMS of y over all those bins. Below fmin the
    slow drift of the contact force along the contour dominates."""
    X = ident.spectra(y - np.mean(y), period)
    amp = 2 * np.sqrt(np.mean(np.abs(X) ** 2, axis=0)) / period
    f = np.arange(X.shape[1]) / (period * tick_s)
    free = (f >= fmin) & (f <= fmax)
    free[np.asarray(k)] = False
    j = int(np.flatnonzero(free)[np.argmax(amp[free])])
    return {"hz": float(f[j]), "amplitude_n": float(amp[j]),
            "rms_n": float(np.sqrt(np.sum((amp[free] / math.sqrt(2)) ** 2)))}


def bode(path, f, meas, mod, res, coh):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(3, 1, figsize=(8, 9), sharex=True)
    L, Lm = meas["L_in"], mod["L_in"]
    ax[0].semilogx(f, 20 * np.log10(np.abs(L)), "o", ms=3, label="L_in measured")
    ax[0].semilogx(f, 20 * np.log10(np.abs(Lm)), "-", label="L_in model")
    ax[0].semilogx(f, 20 * np.log10(np.abs(meas["S_in"])), "s", ms=3, label="S_in = 1/(1+L_in) measured")
    ax[0].semilogx(f, 20 * np.log10(np.abs(1 / (1 + Lm))), "--", label="S_in model")
    if "T" in meas:
        ax[0].semilogx(f, 20 * np.log10(np.abs(meas["T"])), "^", ms=3, label="T = fn/r")
    if "PS" in meas:
        ax[0].semilogx(f, 20 * np.log10(np.abs(meas["PS"])), "^", ms=3, label="PS = fn/d [N/N]")
    ax[0].axhline(0, color="k", lw=0.5)
    ax[0].set_ylabel("dB")
    ax[0].legend(fontsize=7)
    ph = np.degrees(np.unwrap(np.angle(L)))
    ph -= 360 * math.ceil((ph[0] - 90) / 360)
    phm = np.degrees(np.unwrap(np.angle(Lm)))
    phm -= 360 * math.ceil((phm[0] - 90) / 360)
    ax[1].semilogx(f, ph, "o", ms=3, label="measured")
    ax[1].semilogx(f, phm, "-", label="model")
    ax[1].axhline(-180, color="k", lw=0.5)
    ax[1].set_ylabel("∠L_in [deg]")
    ax[1].legend(fontsize=7)
    ax[2].semilogx(f, coh, "o", ms=3)
    ax[2].set_ylabel("coherence")
    ax[2].set_ylim(0, 1.05)
    ax[2].set_xlabel("Hz")
    c, m, mm = res["config"], res["measured"], res["model"]

    def fmt(v, spec):
        return "-" if v is None else format(v, spec)

    fig.suptitle(f"q2 {c['q2_deg']:.0f}°, θr {c['theta_r_deg']:.0f}°, {c['material']}: measured "
                 f"PM {fmt(m['phase_margin_deg'], '.0f')}° GM {fmt(m['gain_margin_db'], '.1f')} dB "
                 f"Ms {m['ms']:.2f}; model PM {fmt(mm['phase_margin_deg'], '.0f')}° "
                 f"GM {fmt(mm['gain_margin_db'], '.1f')} dB Ms {mm['ms']:.2f}", fontsize=9)
    fig.tight_layout()
    fig.savefig(path, dpi=90)
    plt.close(fig)
