"""python -m hil.tune — an Optuna study over the force loop's gains (issue 14 item 5;
docs/tuning-optuna.md).

Each trial runs the study's campaign files (default hil/tune/nominal.toml and degraded.toml: six
workpieces on the nominal and the degraded plant, 12 sessions) through hil.campaign with the
trial's gains in [set] as controller.params.NAME, on the local pool (--workers) or on a Dask
cluster (--scheduler), the campaign engine unchanged.

objective   mean over the sessions of rms_fn_first_n (RMS normal-force error of repetition 1) [N]
constraints (Optuna constraints_func; feasible when every value <= 0)
  c_sessions  sessions that did not pass, latched a fault or have no figure (must be 0)
  c_peak      max over sessions of osc_peak_fn_n / set-point - the allowed ratio: 1.5 (--limits
              absolute), or (relative, the default) max(1.5, the defaults' ratio in that session)
  c_vt        max over sessions of rms_vt_first_mm_s / (the defaults' value) - 1.10
  c_pm, c_gm  the linear loop model's (hil/loopan/model.py) phase / gain margin at the
              configurations of MODEL_CONFIGS against the required one: required - margin [deg, dB].
              Required (--limits relative, the default): 45 deg / 6 dB where the defaults meet them
              in the model, else the defaults' model margin less --margin-slack (2 deg, 0.5 dB):
              "not worse than the defaults" where they do not; --limits absolute: 45 deg / 6 dB.
Model margins stand in for measured ones: a measured margin costs a chirp session per
configuration and material (hil.loopan.sweep, 27 sessions); the model costs milliseconds.
A trial whose model margins already break the constraint is not run on the engine (its objective
is recorded as the placeholder INFEASIBLE_OBJECTIVE, its sessions as not run).

Trial 0 is the defaults (firmware/params/params.csv), enqueued, so that the report compares with
them. The study (TPE, seeded) is kept in DIR/study.db (SQLite): run again with the same DIR to
resume; --trials N is the total number of finished trials wanted. Each trial's campaigns are in
DIR/trials/<hash of the gains>/, so an interrupted trial resumes its finished sessions.
Outputs: DIR/best.params (firmware parameter file), DIR/best.toml ([controller.params] snippet),
DIR/report.md, DIR/trials.csv.
"""
from __future__ import annotations

import argparse
import csv
import dataclasses
import hashlib
import json
import math
import os
import subprocess
import sys
import time

try:
    import tomllib
except ModuleNotFoundError:  # pragma: no cover
    import tomli as tomllib

import tomli_w

from hil import kvfile
from hil.runner import params as rparams

ROOT = rparams.ROOT
HERE = os.path.dirname(os.path.abspath(__file__))
DEFAULT_CAMPAIGNS = (os.path.join(HERE, "nominal.toml"), os.path.join(HERE, "degraded.toml"))
STUDY_NAME = "force-loop-gains"
INFEASIBLE_OBJECTIVE = 100.0  # [N] placeholder objective of a trial not run (model constraint broken)
PEAK_MAX = 1.5  # peak force / set-point
VT_TOL = 1.10  # tangential RMS error / the defaults'
PM_MIN, GM_MIN = 45.0, 6.0  # [deg], [dB]

# The search space: name -> (low, high, log). Around the shipped defaults (kp_v 900, ki_v 20000,
# kp_f 0.1, ki_f 30, kvfb 900, jd1 = jd2 = 40), within the table's ranges, about 0.5x..2x.
SPACE = {
    "kp_f": (0.05, 0.2, True),
    "ki_f": (15.0, 60.0, True),
    "kvfb": (450.0, 1800.0, True),
    "jd1": (0.0, 80.0, False),
    "jd2": (0.0, 80.0, False),
    "kp_v": (600.0, 1400.0, False),
    "ki_v": (10000.0, 30000.0, True),
}

# Configurations of the loop model: the 27 of the force-loop sweep (make bench-loop,
# hil.loopan.sweep: q2 40/90/130 deg x normal -60/0/+60 deg from radial x aluminium/iron/wood),
# their configuration as measured in the shipped controller's sweep (mean q2, theta_r, gs_n, gs_t,
# joint velocities and their spread; loop.json of sessions/loop-jdamp/*-exc1), excitation peak 2.86 N.
# (label, q2 [deg], theta_r [deg], gs_n, gs_t, qd [rad/s], qd_std [rad/s]); materials below.
_POS = (
    ("q40-r-60", 53.1, -31.9, 0.654, 2.523, (-0.0378, 0.0579), (0.0065, 0.0086)),
    ("q40-r0", 39.4, 22.6, 1.987, 0.393, (-0.0135, -0.005), (0.0019, 0.003)),
    ("q40-r60", 53.0, 85.1, 0.892, 0.700, (-0.0201, 0.0579), (0.0034, 0.0047)),
    ("q90-r-60", 97.1, -9.4, 0.683, 2.060, (-0.0293, 0.0342), (0.0026, 0.0055)),
    ("q90-r0", 89.6, 48.8, 1.088, 0.554, (-0.0197, -0.0032), (0.0018, 0.0032)),
    ("q90-r60", 82.1, 102.8, 1.013, 0.584, (0.011, -0.0408), (0.0033, 0.003)),
    ("q130-r-60", 135.6, 11.7, 0.812, 1.445, (-0.0361, 0.0271), (0.0024, 0.0048)),
    ("q130-r0", 129.5, 71.6, 0.860, 1.091, (-0.0331, -0.0042), (0.0017, 0.0041)),
    ("q130-r60", 124.0, 124.9, 1.552, 0.513, (0.0008, -0.0306), (0.0017, 0.0014)),
)
MATERIALS = ("aluminium", "iron", "wood")
EXC_PEAK_N = 2.864


class TuneError(RuntimeError):
    pass


# -- search space -------------------------------------------------------------------------------
def parse_space(items: list[str] | None, only: str | None, table: dict) -> dict:
    """SPACE restricted to --only and changed by --space NAME=LO:HI[:log|:lin]; every name is checked
    against the firmware's table and the range against the parameter's range and its default."""
    space = dict(SPACE)
    if only:
        names = [n.strip() for n in only.split(",") if n.strip()]
        for n in names:
            if n not in space:
                raise TuneError(f"--only: {n!r} is not in the search space; expected some of {', '.join(SPACE)} "
                                f"(or add it with --space {n}=LO:HI)")
        space = {n: space[n] for n in names}
    for it in items or []:
        name, eq, rng = it.partition("=")
        name = name.strip()
        parts = rng.split(":")
        if not eq or len(parts) not in (2, 3):
            raise TuneError(f"--space {it!r}: expected NAME=LO:HI or NAME=LO:HI:log")
        if name not in table:
            near = [k for k in table if k[:2] == name[:2]][:6]
            raise TuneError(f"--space: {name!r} is not a firmware parameter (firmware/params/params.csv)"
                            + (f"; similar: {', '.join(near)}" if near else ""))
        try:
            lo, hi = float(parts[0]), float(parts[1])
        except ValueError:
            raise TuneError(f"--space {it!r}: LO and HI must be numbers") from None
        log = len(parts) == 3 and parts[2] == "log"
        if len(parts) == 3 and parts[2] not in ("log", "lin"):
            raise TuneError(f"--space {it!r}: the third field must be 'log' or 'lin', not {parts[2]!r}")
        space[name] = (lo, hi, log)
    for name, (lo, hi, log) in space.items():
        p = table.get(name)
        if p is None:
            raise TuneError(f"search space: {name!r} is not a firmware parameter (firmware/params/params.csv)")
        if not (lo < hi):
            raise TuneError(f"search space: {name}: low {lo:g} must be < high {hi:g}")
        if lo < p.lo or hi > p.hi:
            raise TuneError(f"search space: {name}: [{lo:g}, {hi:g}] leaves the parameter's range [{p.lo:g}, {p.hi:g}] {p.unit}")
        if log and lo <= 0:
            raise TuneError(f"search space: {name}: a log range needs low > 0, not {lo:g}")
        if not (lo <= p.default <= hi):
            raise TuneError(f"search space: {name}: [{lo:g}, {hi:g}] does not hold the default {p.default:g} "
                            "(trial 0 is the defaults)")
    return space


def round_gain(v: float) -> float:
    """3 significant digits (the firmware holds Q15.16; the parameter file stays readable)."""
    if v == 0:
        return 0.0
    return float(f"{v:.3g}")


# -- the linear model's margins -------------------------------------------------------------------
class Margins:
    def __init__(self, table: dict):
        from hil.loopan import ident, model
        from hil.loopan.whatif import lines_wide
        self.ident, self.model = ident, model
        self.p0 = {k: v.default for k, v in table.items()}
        self.plant = model.read_plant_cfg(model.PLANT_CFG)
        self.arm = model.arm_model()
        self.f = lines_wide()
        self.cfgs = []
        for mat in MATERIALS:
            k = float(self.plant[f"contact.k_{mat}"])
            for lab, q2, th, gn, gt, qd, qs in _POS:
                self.cfgs.append((f"{mat}-{lab}", model.Config(
                    q2=math.radians(q2), theta_r=math.radians(th), k_contact=k, fn_set=20.0, gs_n=gn, gs_t=gt,
                    a_force_n=EXC_PEAK_N, qd=qd, qd_std=qs)))

    def of(self, gains: dict) -> dict[str, tuple[float | None, float | None]]:
        """{config label: (phase margin [deg] or None, gain margin [dB] or None)}; None: no crossover."""
        p = dict(self.p0, **gains)
        lm = self.model.LoopModel(p, self.plant, self.arm)
        out = {}
        for lab, cfg in self.cfgs:
            m = self.ident.margins(self.f, lm.response(cfg, self.f)["L_in"])
            out[lab] = (m["phase_margin_deg"], m["gain_margin_db"])
        return out


def required(m0: dict, mode: str, slack: tuple[float, float] = (0.0, 0.0)) -> dict[str, tuple[float, float]]:
    """{config: (required PM [deg], required GM [dB])}: absolute 45 / 6; relative: the target where
    the defaults meet it in the model, else the defaults' margin less the slack."""
    out = {}
    for lab, (pm, gm) in m0.items():
        if mode == "absolute":
            out[lab] = (PM_MIN, GM_MIN)
        else:
            out[lab] = (PM_MIN if pm is None or pm >= PM_MIN else pm - slack[0],
                        GM_MIN if gm is None or gm >= GM_MIN else gm - slack[1])
    return out


def margin_violation(m: dict, req: dict) -> tuple[float, float, str, str]:
    """(max over configs of required PM - PM, the same for GM, the worst configs)."""
    vp, vg, wp, wg = -math.inf, -math.inf, "", ""
    for lab, (pm, gm) in m.items():
        rp, rg = req[lab]
        dp = -math.inf if pm is None else rp - pm
        dg = -math.inf if gm is None else rg - gm
        if dp > vp:
            vp, wp = dp, lab
        if dg > vg:
            vg, wg = dg, lab
    return vp, vg, wp, wg


# -- one trial on the campaign engine -------------------------------------------------------------
def gains_hash(gains: dict) -> str:
    return hashlib.sha256(json.dumps(gains, sort_keys=True).encode()).hexdigest()[:10]


def load_campaigns(paths: list[str], space: dict) -> list[tuple[str, dict]]:
    out = []
    for p in paths:
        try:
            with open(p, "rb") as fh:
                doc = tomllib.load(fh)
        except (OSError, tomllib.TOMLDecodeError) as e:
            raise TuneError(f"--campaign {p}: cannot read: {e}") from None
        if isinstance(doc.get("scenario"), str):  # relative to the campaign file; the trial's copy is elsewhere
            doc["scenario"] = os.path.abspath(os.path.join(os.path.dirname(os.path.abspath(p)), doc["scenario"]))
        for sect in ("set", "grid", "sample"):
            for k in (doc.get(sect) or {}):
                if k.startswith("controller.params.") and k.split(".", 2)[2] in space:
                    raise TuneError(f"--campaign {p}: [{sect}] sets {k}, a gain of the search space")
            if sect == "grid" and "controller" in (doc.get(sect) or {}):
                raise TuneError(f"--campaign {p}: [grid] varies `controller`; the study sets the controller's gains")
        name = os.path.splitext(os.path.basename(p))[0]
        if any(n == name for n, _ in out):
            raise TuneError(f"--campaign {p}: two campaign files named {name!r}")
        out.append((name, doc))
    return out


def run_campaigns(tdir: str, campaigns, gains: dict, a) -> list[dict]:
    """Runs every campaign with the gains; returns one dict per session (campaign/row label)."""
    os.makedirs(tdir, exist_ok=True)
    sessions = []
    for name, doc in campaigns:
        d = json.loads(json.dumps(doc))
        st = d.setdefault("set", {})
        for k, v in gains.items():
            st[f"controller.params.{k}"] = float(v)
        cf = os.path.join(tdir, f"{name}.toml")
        with open(cf, "wb") as fh:
            tomli_w.dump(d, fh)
        out = os.path.join(tdir, name)
        cmd = [sys.executable, "-m", "hil.campaign", "run", cf, "--out", out, "--build", a.build, "--no-build",
               "--quiet", "--allow-fail"]
        cmd += ["--scheduler", a.scheduler] if a.scheduler else ["--workers", str(a.workers)]
        env = dict(os.environ, PYTHONPATH=ROOT + os.pathsep + os.environ.get("PYTHONPATH", ""))
        r = subprocess.run(cmd, cwd=ROOT, env=env, capture_output=True, text=True)
        if r.returncode not in (0, 1):
            raise TuneError(f"campaign {cf} failed (exit {r.returncode}):\n{r.stderr[-3000:]}")
        with open(os.path.join(out, "results.csv"), encoding="utf-8") as fh:
            rows = list(csv.DictReader(fh))
        varied = []
        if rows:
            cols = list(rows[0])
            varied = cols[cols.index("seed") + 1:cols.index("status")]
        for row in rows:
            lab = "/".join([name] + [row[k] for k in varied]) if varied else f"{name}/{row['row_id']}"
            sessions.append({"label": lab, "row": row, "fset": _fset(d)})
    return sessions


def _fset(doc: dict) -> float:
    for sect in ("set",):
        v = (doc.get(sect) or {}).get("task.force_n")
        if v is not None:
            return float(v)
    sc = doc.get("scenario")
    if isinstance(sc, dict):
        return float((sc.get("task") or {}).get("force_n", 20.0))
    return 20.0


def _num(s) -> float | None:
    try:
        v = float(s)
        return v if math.isfinite(v) else None
    except (TypeError, ValueError):
        return None


def session_figures(sessions: list[dict]) -> dict:
    out = {}
    for s in sessions:
        r = s["row"]
        out[s["label"]] = {
            "status": r.get("status"), "faults": r.get("faults") or "",
            "rms_fn": _num(r.get("rms_fn_first_n")), "rms1s": _num(r.get("osc_rms1s_max_n")),
            "peak": _num(r.get("osc_peak_fn_n")), "vt": _num(r.get("rms_vt_first_mm_s")), "fset": s["fset"],
        }
    return out


# -- the study ------------------------------------------------------------------------------------
CONSTRAINTS = ("c_sessions", "c_peak", "c_vt", "c_pm", "c_gm")


def _set_constraints(trial, values: list[float]) -> None:
    """Optuna 5's Trial.set_constraint (constraints_func is deprecated there; the same meaning:
    feasible when every value <= 0); a copy in user_attrs for the report."""
    for k, v in zip(CONSTRAINTS, values):
        trial.set_constraint(k, float(v))
    trial.set_user_attr("constraints", [float(v) for v in values])


def make_study(out: str, seed: int):
    import optuna
    optuna.logging.set_verbosity(optuna.logging.WARNING)
    storage = f"sqlite:///{os.path.abspath(os.path.join(out, 'study.db'))}"
    sampler = optuna.samplers.TPESampler(seed=seed, n_startup_trials=5)
    return optuna.create_study(study_name=STUDY_NAME, storage=storage, sampler=sampler,
                               direction="minimize", load_if_exists=True)


def _check_meta(out: str, meta: dict) -> None:
    path = os.path.join(out, "study.json")
    if os.path.isfile(path):
        with open(path, encoding="utf-8") as fh:
            old = json.load(fh)
        for k in ("space", "campaigns", "limits", "margin_slack"):
            if old.get(k) != meta.get(k):
                raise TuneError(f"{out}: the study there has another {k} ({json.dumps(old.get(k))}); "
                                f"use a new --out, or the same options ({k} now: {json.dumps(meta.get(k))})")
    with open(path, "w", encoding="utf-8") as fh:
        json.dump(meta, fh, indent=1)


def run(a) -> int:
    import optuna
    from optuna.trial import TrialState
    table = rparams.load_table()
    if not table:
        raise TuneError("the firmware's parameter table firmware/params/params.csv is missing")
    space = parse_space(a.space, a.only, table)
    campaigns = load_campaigns(a.campaign or list(DEFAULT_CAMPAIGNS), space)
    os.makedirs(a.out, exist_ok=True)
    meta = {"space": {k: list(v) for k, v in space.items()},
            "campaigns": [os.path.relpath(os.path.abspath(p), ROOT) for p in (a.campaign or DEFAULT_CAMPAIGNS)],
            "limits": a.limits, "margin_slack": list(a.margin_slack), "seed": a.seed}
    _check_meta(a.out, meta)
    defaults = {k: table[k].default for k in space}
    mg = Margins(table)
    m0 = mg.of(defaults)
    req = required(m0, a.limits, a.margin_slack)
    study = make_study(a.out, a.seed)
    # a trial left RUNNING by an interrupted run: failed, and its gains enqueued again (its
    # campaign folder keeps the sessions that finished)
    for t in study.get_trials(deepcopy=False, states=(TrialState.RUNNING,)):
        study._storage.set_trial_state_values(t._trial_id, TrialState.FAIL)
        if t.params:
            study.enqueue_trial(t.params, skip_if_exists=False)
        if not a.quiet:
            print(f"tune: trial {t.number} was interrupted; its gains are queued again", flush=True)
    if not study.trials:
        study.enqueue_trial(defaults)

    def objective(trial):
        gains = {}
        for k, (lo, hi, log) in space.items():
            gains[k] = round_gain(trial.suggest_float(k, lo, hi, log=log))
        gains = {k: min(max(v, space[k][0]), space[k][1]) for k, v in gains.items()}
        trial.set_user_attr("gains", gains)
        m = mg.of(gains)
        vp, vg, wp, wg = margin_violation(m, req)
        vp = max(vp, -90.0)
        vg = max(vg, -60.0)
        trial.set_user_attr("model", {"min_pm": min((x for x, _ in m.values() if x is not None), default=None),
                                      "min_gm": min((y for _, y in m.values() if y is not None), default=None),
                                      "worst_pm_config": wp, "worst_gm_config": wg, "pm_violation": vp, "gm_violation": vg})
        is_default = gains == defaults
        trial.set_user_attr("is_default", is_default)
        t0 = time.time()
        if (vp > 0 or vg > 0) and not is_default:
            trial.set_user_attr("sessions_run", False)
            _set_constraints(trial, [0.0, 0.0, 0.0, vp / PM_MIN, vg / GM_MIN])
            if not a.quiet:
                print(f"tune: trial {trial.number}: {_fg(gains)}: model margins break the constraint "
                      f"(PM {vp:+.1f} deg at {wp}, GM {vg:+.1f} dB at {wg}); not run", flush=True)
            return INFEASIBLE_OBJECTIVE
        sess = run_campaigns(os.path.join(a.out, "trials", gains_hash(gains)), campaigns, gains, a)
        fig = session_figures(sess)
        trial.set_user_attr("sessions_run", True)
        trial.set_user_attr("sessions", fig)
        trial.set_user_attr("wall_s", round(time.time() - t0, 1))
        bad = sum(1 for f in fig.values() if f["status"] != "passed" or f["faults"] or f["rms_fn"] is None)
        ref = default_sessions(study) if not is_default else fig

        def allowed(k):
            r0 = ref.get(k, {})
            if a.limits == "absolute" or r0.get("peak") is None:
                return PEAK_MAX
            return max(PEAK_MAX, r0["peak"] / r0["fset"])
        peaks = [f["peak"] / f["fset"] - allowed(k) for k, f in fig.items() if f["peak"] is not None]
        c_peak = max(peaks) if len(peaks) == len(fig) and peaks else math.inf
        pk = max((f["peak"] / f["fset"] for f in fig.values() if f["peak"] is not None), default=math.inf)
        trial.set_user_attr("peak_ratio_max", pk)
        vts = [fig[k]["vt"] / ref[k]["vt"] for k in fig
               if k in ref and fig[k]["vt"] is not None and ref[k]["vt"]]
        c_vt = (max(vts) if vts else math.inf) - VT_TOL
        cons = [float(bad), min(c_peak, 10.0), min(c_vt, 10.0), vp / PM_MIN, vg / GM_MIN]
        _set_constraints(trial, cons)
        vals = [f["rms_fn"] for f in fig.values() if f["rms_fn"] is not None]
        obj = sum(vals) / len(vals) if vals else INFEASIBLE_OBJECTIVE
        r1 = [f["rms1s"] for f in fig.values() if f["rms1s"] is not None]
        trial.set_user_attr("rms1s_max", max(r1) if r1 else None)
        if not a.quiet:
            print(f"tune: trial {trial.number}: {_fg(gains)}: mean rms_fn {obj:.3f} N, "
                  f"{'feasible' if all(c <= 0 for c in cons) else 'infeasible'} "
                  f"(bad {bad}, peak {pk:.2f}x, vt {c_vt + VT_TOL:.2f}x, model PM {vp:+.1f}, GM {vg:+.1f}) "
                  f"[{time.time() - t0:.0f} s]", flush=True)
        return obj

    def complete():
        return [t for t in study.get_trials(deepcopy=False) if t.state == TrialState.COMPLETE]

    def done():  # trials run on the engine (a trial rejected by the model costs milliseconds)
        return sum(1 for t in complete() if t.user_attrs.get("sessions_run"))

    cap = len(complete()) + a.max_model_rejects
    while done() < a.trials:
        if len(complete()) >= cap:
            print(f"hil.tune: {a.max_model_rejects} trials in a row rejected by the model margins before "
                  f"{a.trials} ran on the engine (--max-model-rejects); stopping", file=sys.stderr)
            break
        n0 = done()
        study.optimize(objective, n_trials=1, catch=())
        if done() > n0:
            cap = len(complete()) + a.max_model_rejects
    write_outputs(a.out, study, space, defaults, m0, req, meta)
    if not a.quiet:
        print(f"tune: {done()} trials; {os.path.join(a.out, 'report.md')}, {os.path.join(a.out, 'best.params')}")
    return 0


def _fg(g: dict) -> str:
    return " ".join(f"{k}={v:g}" for k, v in g.items())


def default_sessions(study) -> dict:
    from optuna.trial import TrialState
    for t in study.get_trials(deepcopy=False, states=(TrialState.COMPLETE,)):
        if t.user_attrs.get("is_default") or (t.number == 0 and t.user_attrs.get("sessions")):
            return t.user_attrs.get("sessions") or {}
    raise TuneError("the defaults' trial (trial 0) has no figures; it must finish first")


def feasible(t) -> bool:
    return t.user_attrs.get("sessions_run", False) and all(c <= 0 for c in t.user_attrs.get("constraints", [1]))


def write_outputs(out, study, space, defaults, m0, req, meta) -> None:
    from optuna.trial import TrialState
    trials = [t for t in study.get_trials(deepcopy=False) if t.state == TrialState.COMPLETE]
    # the defaults' trial: trial 0, or the first complete one with the defaults (trial 0 interrupted)
    t0 = next((t for t in trials if t.number == 0), None) or next(
        (t for t in trials if t.user_attrs.get("is_default")), None)
    feas = [t for t in trials if feasible(t)]
    best = min(feas, key=lambda t: t.value) if feas else None
    ran = [t for t in trials if t.user_attrs.get("sessions_run")]
    viol = lambda t: sum(max(c, 0.0) for c in t.user_attrs.get("constraints", [math.inf]))  # noqa: E731
    # the trial compared per session: the best feasible, else the run trial that breaks the constraints least
    # (when the best is the defaults: the best other feasible trial, else the least-violating other one)
    others = [t for t in ran if t is not t0]
    cmp_ = best if best is not None and best is not t0 else (
        min((t for t in others if feasible(t)), key=lambda t: t.value, default=None)
        or min(others, key=lambda t: (viol(t), t.value), default=None))
    keys = list(space)
    # trials.csv
    with open(os.path.join(out, "trials.csv"), "w", newline="", encoding="utf-8") as fh:
        w = csv.writer(fh)
        w.writerow(["trial"] + keys + ["objective_rms_fn_mean_n", "rms1s_max_n", "feasible", "sessions_run",
                                        "c_sessions", "c_peak", "c_vt", "c_pm", "c_gm", "model_min_pm_deg",
                                        "model_min_gm_db"])
        for t in trials:
            g = t.user_attrs.get("gains", {})
            c = t.user_attrs.get("constraints", [None] * 5)
            md = t.user_attrs.get("model", {})
            w.writerow([t.number] + [g.get(k) for k in keys] +
                       [f"{t.value:.4f}" if t.user_attrs.get("sessions_run") else "", t.user_attrs.get("rms1s_max"),
                        feasible(t), t.user_attrs.get("sessions_run")] + [None if x is None else round(x, 4) for x in c]
                       + [md.get("min_pm"), md.get("min_gm")])
    # the parameter file: the defaults of the searched gains when no trial beats them
    bg = (best.user_attrs["gains"] if best else defaults)
    src = f"trial {best.number}" if best else "no feasible trial: the defaults"
    rparams.write_param_file(os.path.join(out, "best.params"), bg,
                             f"hil.tune study {os.path.abspath(out)}: best feasible gains ({src}); "
                             "the other parameters are the table's defaults")
    with open(os.path.join(out, "best.toml"), "w", encoding="utf-8") as fh:
        fh.write(f"# hil.tune: best feasible gains ({src}); paste into a scenario\n[controller.params]\n")
        for k in keys:
            fh.write(f"{k} = {rparams.format_value(bg[k])}\n")
    # report.md
    fm = lambda v, s=".3f": "–" if v is None else format(v, s)  # noqa: E731
    L = [f"# Tuning study {os.path.basename(os.path.abspath(out))}", "",
         f"{len(trials)} complete trials ({sum(1 for t in trials if t.user_attrs.get('sessions_run'))} run on the "
         f"engine, {len(feas)} feasible); campaigns: {', '.join(meta['campaigns'])}; limits: {meta['limits']} (margin slack {meta.get('margin_slack')}); "
         f"sampler TPE seed {meta['seed']}.", "",
         "Objective: mean over sessions of rms_fn_first_n [N]. Constraints: every session passed without a fault; "
         f"peak force ≤ {PEAK_MAX}× set-point (relative limits: or the defaults' peak where it is higher); tangential RMS error ≤ {VT_TOL:.2f}× the defaults' per session; "
         "the linear model's phase/gain margin at 27 configurations ≥ the required one (see docs/tuning-optuna.md).", "",
         f"Best feasible: {src}.", ""]
    if best and t0 is not None:
        L += [f"Mean rms_fn: defaults {t0.value:.3f} N, best {best.value:.3f} N "
              f"({100 * (best.value / t0.value - 1):+.1f} %).", ""]
    L += ["## Gains", "", "| gain | range | default | best |", "|---|---|---|---|"]
    for k in keys:
        lo, hi, log = space[k]
        L.append(f"| {k} | {lo:g} … {hi:g}{' (log)' if log else ''} | {defaults[k]:g} | {bg[k]:g} |")
    L += ["", "## Trials", "", "| trial | " + " | ".join(keys) +
          " | mean rms_fn [N] | max 1-s RMS [N] | max peak / set | max vt / default | model min PM [deg] | model min GM [dB] | feasible |",
          "|" + "---|" * (len(keys) + 8)]
    for t in trials:
        g = t.user_attrs.get("gains", {})
        c = t.user_attrs.get("constraints", [None] * 5)
        md = t.user_attrs.get("model", {})
        run_ = t.user_attrs.get("sessions_run")
        L.append(f"| {t.number} | " + " | ".join(f"{g.get(k, 0):g}" for k in keys) +
                 f" | {fm(t.value) if run_ else 'not run'} | {fm(t.user_attrs.get('rms1s_max'))} | "
                 f"{fm(t.user_attrs.get('peak_ratio_max') if run_ else None, '.2f')} | {fm(c[2] + VT_TOL if run_ else None, '.2f')} | "
                 f"{fm(md.get('min_pm'), '.1f')} | {fm(md.get('min_gm'), '.1f')} | {'yes' if feasible(t) else 'no'} |")
    if cmp_ is not None and cmp_ is not best:
        what = "feasible" if feasible(cmp_) else "least-violating"
        L += ["", f"{'No feasible trial' if not best else 'The defaults are the best feasible trial'}: "
              f"compared below with the best {what} other trial, {cmp_.number} (objective {cmp_.value:.3f} N, "
              f"sum of constraint violations {viol(cmp_):.3f})."]
    if cmp_ and t0 is not None:
        best_ = cmp_
        s0, s1 = t0.user_attrs.get("sessions", {}), best_.user_attrs.get("sessions", {})
        L += ["", f"## Per session: defaults (trial {t0.number}) vs trial {best_.number}", "",
              "| session | rms_fn rep 1 [N] | max 1-s RMS [N] | peak [N] | rms vt [mm/s] |", "|---|---|---|---|---|"]
        for k in s0:
            a0, a1 = s0[k], s1.get(k, {})
            L.append(f"| {k} | {fm(a0['rms_fn'])} → {fm(a1.get('rms_fn'))} | {fm(a0['rms1s'])} → {fm(a1.get('rms1s'))} | "
                     f"{fm(a0['peak'], '.1f')} → {fm(a1.get('peak'), '.1f')} | {fm(a0['vt'], '.2f')} → {fm(a1.get('vt'), '.2f')} |")
        L += ["", "## Model margins (the worst of the 27 configurations)", ""]
        md0, md1 = t0.user_attrs.get("model", {}), best_.user_attrs.get("model", {})
        L.append(f"defaults: min PM {fm(md0.get('min_pm'), '.1f')} deg ({md0.get('worst_pm_config')}), min GM "
                 f"{fm(md0.get('min_gm'), '.1f')} dB ({md0.get('worst_gm_config')}); trial {best_.number}: min PM "
                 f"{fm(md1.get('min_pm'), '.1f')} deg ({md1.get('worst_pm_config')}), min GM {fm(md1.get('min_gm'), '.1f')} dB "
                 f"({md1.get('worst_gm_config')}).")
    with open(os.path.join(out, "report.md"), "w", encoding="utf-8") as fh:
        fh.write("\n".join(L) + "\n")


def read_param_file(path: str, table: dict) -> dict[str, float]:
    """A firmware parameter file (name = value lines, # comments), each value checked by the table."""
    out = {}
    for kv in kvfile.read(path, TuneError):
        try:
            x = float(kv.value)
        except ValueError:
            raise TuneError(f"{kv.where}: {kv.key} = {kv.value!r}: not a number") from None
        why = rparams.check_value(table, kv.key, x)
        if why:
            raise TuneError(f"{kv.where}: {why}")
        out[kv.key] = x
    return out


def _slack(s: str) -> tuple[float, float]:
    try:
        a, b = (float(x) for x in s.split(","))
    except ValueError:
        raise argparse.ArgumentTypeError(f"{s!r}: expected DEG,DB (two numbers >= 0)") from None
    if a < 0 or b < 0:
        raise argparse.ArgumentTypeError(f"{s!r}: expected DEG,DB >= 0")
    return a, b


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(prog="python -m hil.tune", description=__doc__.split("\n")[0],
                                 formatter_class=argparse.RawDescriptionHelpFormatter,
                                 epilog="search space (default): " + ", ".join(
                                     f"{k} {lo:g}..{hi:g}{' log' if lg else ''}" for k, (lo, hi, lg) in SPACE.items()))
    ap.add_argument("--out", required=True, help="the study folder (study.db, trials/, report.md, best.params)")
    ap.add_argument("--trials", type=int, default=20,
                    help="trials run on the engine wanted in the study in all, trial 0 included (default 20); "
                         "trials that the model margins reject are not counted")
    ap.add_argument("--max-model-rejects", type=int, default=50, metavar="K",
                    help="stop after K trials in a row rejected by the model margins (default 50)")
    ap.add_argument("--campaign", action="append", metavar="FILE",
                    help="a campaign file of the sessions of a trial (repeatable; default hil/tune/nominal.toml "
                         "and hil/tune/degraded.toml)")
    ap.add_argument("--space", action="append", metavar="NAME=LO:HI[:log]", help="add or change a gain's range")
    ap.add_argument("--only", metavar="NAME,...", help="search only these gains of the space (the others stay at the default)")
    ap.add_argument("--limits", choices=("relative", "absolute"), default="relative",
                    help="the peak-force and model-margin constraints: absolute 1.5x set-point, 45 deg, 6 dB; "
                         "relative (default): those where the defaults meet them, not worse than the defaults "
                         "where they do not")
    ap.add_argument("--margin-slack", type=_slack, default=(2.0, 0.5), metavar="DEG,DB",
                    help="relative limits: how much of the defaults' model margin below 45 deg / 6 dB a "
                         "trial may lose (default 2,0.5)")
    ap.add_argument("--seed", type=int, default=14, help="the TPE sampler's seed (default 14)")
    ap.add_argument("--workers", type=int, default=2, help="local pool workers (default 2)")
    ap.add_argument("--scheduler", metavar="tcp://HOST:PORT", help="run the sessions on this Dask cluster")
    ap.add_argument("--build", default="build", help="build folder of the binaries (default build)")
    ap.add_argument("--no-build", action="store_true", help="do not build the binaries first")
    ap.add_argument("--report-only", action="store_true", help="rewrite report.md, trials.csv, best.params from the study folder and stop")
    ap.add_argument("--quiet", action="store_true")
    a = ap.parse_args(argv)
    if a.trials < 1:
        print(f"hil.tune: --trials {a.trials}: expected at least 1", file=sys.stderr)
        return 2
    try:
        if not a.no_build and not a.report_only:
            from hil.campaign import cli as ccli
            ccli.build_all(a.build, a.quiet, os.path.join(a.out, "build"))
        if a.report_only:
            table = rparams.load_table()
            try:
                with open(os.path.join(a.out, "study.json"), encoding="utf-8") as fh:
                    meta = json.load(fh)
            except (OSError, ValueError) as e:
                raise TuneError(f"{a.out}: not a study folder (study.json: {e})") from None
            space = {k: tuple(v) for k, v in meta["space"].items()}
            defaults = {k: table[k].default for k in space}
            write_outputs(a.out, make_study(a.out, a.seed), space, defaults, None, None, meta)
            return 0
        return run(a)
    except TuneError as e:
        print(f"hil.tune: {e}", file=sys.stderr)
        return 2
    except Exception as e:  # the campaign engine's set-up failure (build, plant table)
        if type(e).__name__ != "SetupFailure":
            raise
        print(f"hil.tune: set-up failure: {e}", file=sys.stderr)
        return 3
    except KeyboardInterrupt:
        print("hil.tune: interrupted; run again with the same --out to resume", file=sys.stderr)
        return 130
