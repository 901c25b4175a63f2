"""hil.loopan on synthetic signals with known answers: the H1 estimate at the multisine's lines,
the margins of loop gains whose margins are known in closed form, and the session analysis of a
simulated closed force loop (a mass-spring contact under the hybrid law's PI + k_v,fb with a
one-tick delay) against the plant identified open-loop; the model's pieces (backlash describing
function, the friction's equivalent gain, the apparent mass of gen_schedule)."""
import json
import math
import os

import numpy as np
import pytest

from hil.loopan import ident, model, session
from hil.runner import lcmlog, telemetry
from hil.runner.trace import PHASE_TRACK

P = ident.PERIOD
TS = 1e-3


def multisine(k, amp_rms, n_per):
    """excite.c's signal in double: Schroeder phases, RMS amp_rms."""
    L = len(k)
    a = amp_rms * math.sqrt(2.0 / L)
    m = np.arange(n_per * P) % P
    i = np.arange(L)
    ph = -math.pi * i * (i + 1) / L
    return a * np.sin(2 * math.pi * np.outer(m, k) / P + ph).sum(axis=1)


def iir(b, a, x):
    y = np.zeros(len(x))
    for n in range(len(x)):
        acc = sum(b[j] * x[n - j] for j in range(len(b)) if n - j >= 0)
        acc -= sum(a[j] * y[n - j] for j in range(1, len(a)) if n - j >= 0)
        y[n] = acc / a[0]
    return y


def tf(b, a, f):
    z1 = np.exp(-2j * math.pi * np.asarray(f) * TS)
    return (sum(bj * z1 ** j for j, bj in enumerate(b)) / sum(aj * z1 ** j for j, aj in enumerate(a)))


def test_lines_are_those_of_excite_c():
    k = ident.lines(2.0, 60.0)
    assert k[0] == 3 and k[-1] == 61 and len(k) == 59  # as tests/unit/test_excite.c
    k = ident.lines(1.0, 400.0)
    assert k[0] == 2 and np.all(np.diff(k) == 7) and len(k) <= 64
    with pytest.raises(ValueError, match="no harmonic"):
        ident.lines(2.1, 2.5)


def test_h1_recovers_a_known_filter_and_output_noise_only_lowers_the_coherence():
    k = ident.lines(2.0, 60.0)
    r = multisine(k, 1.0, 5)
    b, a = [0.02, 0.03], [1.0, -1.6, 0.65]  # a resonant 2nd-order filter, 1 tick delay
    y = iir(b, a, r)
    want = tf(b, a, k / (P * TS))
    est = ident.h1(r[P:], y[P:], k)  # the first period is the transient
    assert np.max(np.abs(est.h / want - 1)) < 1e-9
    assert np.min(est.coh) > 1 - 1e-9
    rng = np.random.default_rng(1)
    noisy = ident.h1(r[P:], y[P:] + 0.3 * rng.standard_normal(4 * P), k)
    assert np.median(np.abs(noisy.h / want - 1)) < 0.1
    assert np.median(noisy.coh) < 0.995  # noise shows in the coherence, not as a bias


def _phase_cross(fun, lo, hi):
    for _ in range(200):
        mid = 0.5 * (lo + hi)
        if fun(lo) * fun(mid) <= 0:
            hi = mid
        else:
            lo = mid
    return 0.5 * (lo + hi)


def test_margins_of_an_integrator_with_delay_and_lag():
    # L = K e^{-s tau} / (s (1 + s Tl)): closed-form crossover and phase crossover by bisection
    K, tau, Tl = 120.0, 0.004, 0.01
    f = np.linspace(2, 60, 59)
    L = lambda fr: K * np.exp(-2j * math.pi * fr * tau) / (2j * math.pi * fr * (1 + 2j * math.pi * fr * Tl))  # noqa: E731
    m = ident.margins(f, L(f))
    fc = _phase_cross(lambda fr: abs(L(fr)) - 1, 2, 60)
    pm = 180 + math.degrees(np.angle(L(fc)))
    fp = _phase_cross(lambda fr: (np.angle(L(fr) * -1)), 5, 60)  # ∠L = −180°: L real negative
    gm = -20 * math.log10(abs(L(fp)))
    assert m["crossover_hz"] == pytest.approx(fc, rel=0.01)
    assert m["phase_margin_deg"] == pytest.approx(pm, abs=1.0)
    assert m["phase_crossover_hz"] == pytest.approx(fp, rel=0.01)
    assert m["gain_margin_db"] == pytest.approx(gm, abs=0.2)
    s = np.abs(1 / (1 + L(f)))
    assert m["ms"] == pytest.approx(s.max())
    # no crossover in the band: None, not a number
    m2 = ident.margins(f, 0.01 * L(f))
    assert m2["crossover_hz"] is None and m2["phase_margin_deg"] is None


# ---- a simulated closed loop written as a session folder ------------------------------------------

def _plant(F, dt=TS, sub=20, m=4.0, k=1.2e5, c=60.0):
    """Mass m pushed by F (applied one tick late, held) against a contact k, c; fn = k x + c v,
    measured at the tick; vn the mass's velocity. Integrated with sub substeps (semi-implicit)."""
    def step(state, f):
        x, v = state
        h = dt / sub
        for _ in range(sub):
            v += h * (f - k * x - c * v) / m
            x += h * v
        return (x, v)
    return step, (lambda st: k * st[0] + c * st[1]), (lambda st: st[1])


def simulate(n_ticks, r, kp=0.1, ki=30.0, kv=300.0, kfff=1.0, fset=20.0, d=None, noise=0.0, seed=2):
    step, fmeas, vmeas = _plant(None)
    st = (fset / 1.2e5, 0.0)
    rng = np.random.default_rng(seed)
    integ = fset * (1 - kfff)  # the integrator holds what the feed-forward leaves
    u_prev = fset
    out = {c: np.zeros(n_ticks) for c in ("fn", "fn_ref", "uf", "un_vfb", "u_n", "ff_n", "vn", "exc")}
    for n in range(n_ticks):
        fn = fmeas(st) + noise * rng.standard_normal()
        vn = vmeas(st)
        fref = fset + (r[n] if d is None else 0.0)
        e = fref - fn
        integ += ki * e * TS
        uf = kp * e + integ
        vfb = -kv * vn
        ff = kfff * fref
        u = uf + vfb + ff
        dd = d[n] if d is not None else 0.0
        for c, v in (("fn", fn), ("fn_ref", fref), ("uf", uf), ("un_vfb", vfb), ("u_n", u), ("ff_n", ff),
                     ("vn", vn), ("exc", r[n] if d is None else dd)):
            out[c][n] = v
        st = step(st, u_prev)  # the command of tick n acts from tick n+1
        u_prev = u + dd
    return out


def write_session(folder, sig, exc_mode, delay, dur_s):
    t = telemetry._type("telemetry_t")
    n = len(sig["fn"])
    rows = np.zeros(n, dtype=t.dtype)
    rows["tick"] = np.arange(n)
    rows["rep"] = 1
    rows["phase"] = PHASE_TRACK
    for c, v in sig.items():
        rows[c] = v
    rows["gs_n"] = rows["gs_t"] = 1.0
    rows["q"][:, 1] = math.radians(90)
    rows["theta_r"] = math.radians(45)
    os.makedirs(folder, exist_ok=True)
    w = lcmlog.Writer(os.path.join(folder, "telemetry.lcmlog"))
    for i, p in enumerate(t.encode(rows)):
        w.write(telemetry.TELEMETRY_CHANNEL, p, i * 1000)
    w.close()
    fp = {"exc_mode": exc_mode, "exc_amp": 1.0, "exc_f0": 2, "exc_f1": 60, "exc_dur": dur_s,
          "exc_delay": delay * TS, "kp_f": 0.1, "ki_f": 30.0, "kvfb": 300.0, "kfff": 1.0, "ilc_enable": 0}
    with open(os.path.join(folder, "scenario.json"), "w", encoding="utf-8") as fh:
        json.dump({"firmware_params": fp, "plant": {"config": None}, "workpiece": {"material": "iron"}}, fh)
    return folder


def open_loop_plant(k):
    """P_f and P_v of the simulated plant, identified open-loop (input u, output fn / vn)."""
    step, fmeas, vmeas = _plant(None)
    u = 20.0 + 3.0 * multisine(k, 1.0, 4) / 1.0
    st = (20.0 / 1.2e5, 0.0)
    fn, vn = np.zeros(len(u)), np.zeros(len(u))
    u_prev = 20.0
    for n in range(len(u)):
        fn[n], vn[n] = fmeas(st), vmeas(st)
        st = step(st, u_prev)
        u_prev = u[n]
    return ident.h1(u[P:], fn[P:], k).h, ident.h1(u[P:], vn[P:], k).h


@pytest.mark.parametrize("exc_mode", [1, 2])
def test_session_analysis_of_a_simulated_loop(tmp_path, exc_mode):
    k = ident.lines(2.0, 60.0)
    delay, nper = 500, 4
    x = np.concatenate([np.zeros(delay), multisine(k, 1.0, nper), np.zeros(300)])
    sig = simulate(len(x), x if exc_mode == 1 else np.zeros(len(x)), d=None if exc_mode == 1 else x,
                   noise=0.01)
    folder = write_session(str(tmp_path / f"s{exc_mode}"), sig, exc_mode, delay, nper * P * TS)
    res = session.analyse(folder, plots=True)
    assert os.path.isfile(os.path.join(folder, "bode.png"))
    assert os.path.isfile(os.path.join(folder, "loop.json"))
    f = np.array(res["frf"]["f_hz"])
    L = np.array([complex(*c) for c in res["frf"]["L_in"]])
    pf, pv = open_loop_plant(k)
    z1 = np.exp(-2j * math.pi * f * TS)
    c_f = 0.1 + 30.0 * TS / (1 - z1)
    want = c_f * pf + 300.0 * pv
    err = np.abs(L / want - 1)
    assert np.median(err) < 0.02, err
    assert np.max(err) < 0.1, err
    mw = ident.margins(f, want)
    assert res["measured"]["ms"] == pytest.approx(mw["ms"], rel=0.03)
    assert res["measured"]["crossover_hz"] == pytest.approx(mw["crossover_hz"], rel=0.03)
    assert res["measured"]["phase_margin_deg"] == pytest.approx(mw["phase_margin_deg"], abs=2.0)
    assert res["excitation"]["periods_used"] == nper - 1
    assert res["config"]["material"] == "iron"
    if exc_mode == 1:
        T = np.array([complex(*c) for c in res["frf"]["T"]])
        S = np.array([complex(*c) for c in res["frf"]["S"]])
        assert np.max(np.abs(T + S - 1)) < 1e-9  # e = r_total − fn: S = 1 − T exactly
        # with the feed-forward T = (kfff + C) P / (1 + L)
        assert np.median(np.abs(T / ((1 + c_f) * pf / (1 + want)) - 1)) < 0.03


def test_session_refusals(tmp_path):
    with pytest.raises(session.SessionError, match="no telemetry.lcmlog"):
        session.analyse(str(tmp_path))
    k = ident.lines(2.0, 60.0)
    x = np.concatenate([np.zeros(500), multisine(k, 1.0, 2)])
    folder = write_session(str(tmp_path / "s"), simulate(len(x), x), 0, 500, 2 * P * TS)
    with pytest.raises(session.SessionError, match="exc_mode = 0"):
        session.analyse(folder)
    # the excitation runs past the end of the log
    folder = write_session(str(tmp_path / "t"), simulate(len(x), x), 1, 500, 3 * P * TS)
    with pytest.raises(session.SessionError, match="before the excitation does"):
        session.analyse(folder)


# ---- the model's pieces --------------------------------------------------------------------------

def test_backlash_describing_function():
    k, b = 31000.0, 2.9e-4
    # preloaded far beyond the amplitude: the flank never lifts
    assert model.backlash_df(b, k, tau0=6.0, amp=1e-5) == pytest.approx(1.0, abs=1e-6)
    # unloaded: the classic dead zone 1 − (2/π)(asin β + β √(1 − β²)), β = b / (2A)
    for amp in (2e-4, 5e-4, 2e-3):
        beta = b / (2 * amp)
        want = 1 - 2 / math.pi * (math.asin(beta) + beta * math.sqrt(1 - beta * beta))
        assert model.backlash_df(b, k, tau0=0.0, amp=amp, n=20000) == pytest.approx(want, abs=2e-3)
    # inside the dead band without preload: no stiffness at all
    assert model.backlash_df(b, k, tau0=0.0, amp=1e-4) == pytest.approx(0.0, abs=1e-9)
    # a small preload: between the two, rising with the preload
    n1 = model.backlash_df(b, k, tau0=1.0, amp=2e-4)
    n2 = model.backlash_df(b, k, tau0=3.0, amp=2e-4)
    assert 0.166 < n1 < n2 < 1.0


def test_friction_equivalent_gain():
    lm = model.LoopModel.from_files({"tick_us": 1000})
    # far above the Stribeck velocity: the viscous coefficient
    assert lm.friction_slope(0, 0.5) == pytest.approx(6.0, abs=1e-3)
    # at vs/√2 the decay's slope is the steepest: Fv − (Fs − Fc) √2 / vs e^{−1/2}
    vs = 0.02
    assert lm.friction_slope(0, vs / math.sqrt(2)) == pytest.approx(6 - 1.5 * math.sqrt(2) / vs * math.exp(-0.5), rel=1e-9)
    # the Gaussian equivalent gain tends to the slope for a small spread
    assert lm.friction_slope(0, 0.014, 1e-4) == pytest.approx(lm.friction_slope(0, 0.014), rel=0.01)
    # a spread that reaches zero velocity picks up the Coulomb step: strongly positive
    assert lm.friction_slope(0, 0.0, 0.005) > 300


def test_model_mass_along_the_normal_is_gen_schedules():
    lm = model.LoopModel.from_files({"tick_us": 1000})
    mm, ml, J = lm.matrices(math.radians(90))
    v = lm.arm
    n = np.array([math.cos(0.3), math.sin(0.3)])
    w = J.T @ n
    m = 1 / (w @ np.linalg.solve(mm + ml, w))
    assert m == pytest.approx(model.GS.apparent_mass(v, math.radians(90), 0.3), rel=1e-12)
    assert np.all(np.diag(mm) > 0) and np.all(np.linalg.eigvalsh(ml) > 0)


# ---- the joint damping (firmware/core/jdamp.c) in the model ----------------------------------------

def _defaults(**kw):
    from hil.runner import params as rparams
    p = {k: v.default for k, v in rparams.load_table().items()}
    p.update(kw)
    return p


def _lm(params, plant=None):
    return model.LoopModel(params, plant or model.read_plant_cfg(model.PLANT_CFG), model.arm_model())


def test_model_reads_the_shipped_joint_damping_and_refuses_bad_values():
    p = _defaults()
    d, a = _lm(p).jdamp()
    assert d.tolist() == [p["jd1"], p["jd2"]] and a == 0.0  # params.csv: 40, 40, no filter
    assert p["kp_v"] == 900.0
    # the filter's coefficient as jdamp_config_init: exp(−2π fc·T), fc·T in Q16 rounded down
    _, a = _lm(_defaults(jd_fc=20.0)).jdamp()
    assert a == pytest.approx(math.exp(-2 * math.pi * math.floor(20 * 65536 * 1e-3) / 65536), rel=1e-12)
    for fc in (0.5, 200.0):  # below 1 Hz, at a fifth of the 1 kHz tick
        with pytest.raises(ValueError, match=f"jd_fc = {fc:g} Hz: expected 0"):
            _lm(_defaults(jd_fc=fc)).jdamp()
    with pytest.raises(ValueError, match="jd2 = -1 N·m·s/rad: expected ≥ 0"):
        _lm(_defaults(jd2=-1.0)).jdamp()
    p = _defaults()
    del p["jd1"]
    with pytest.raises(KeyError, match="'jd1' missing"):
        _lm(p).jdamp()


def test_joint_damping_enters_as_a_joint_velocity_feedback_on_the_right_joint():
    # with the contact tangent along link 2, Jᵀt = (l1 sin q2, 0): the tangential P loop kp_v
    # (ki_v = 0, gs_t = 1) is then a joint-1 velocity feedback of gain kp_v (l1 sin q2)², through
    # the same actuator and velocity estimate as the joint damping: the two loops must be the same
    q2 = math.radians(90)
    cfg = model.Config(q2=q2, theta_r=q2 + math.pi / 2, k_contact=150000.0, gs_n=1.0, gs_t=1.0,
                       stribeck=False)
    f = np.array([1.0, 5.0, 12.0, 30.0, 60.0, 200.0])
    l1 = model.arm_model()["l1"]
    d_eq = 900.0 * (l1 * math.sin(q2)) ** 2
    tang = _lm(_defaults(kp_v=900.0, ki_v=0.0, jd1=0.0, jd2=0.0)).response(cfg, f)["L_in"]
    jd = _lm(_defaults(kp_v=0.0, ki_v=0.0, jd1=d_eq, jd2=0.0)).response(cfg, f)["L_in"]
    assert np.max(np.abs(jd / tang - 1)) < 1e-9
    wrong = _lm(_defaults(kp_v=0.0, ki_v=0.0, jd1=0.0, jd2=d_eq)).response(cfg, f)["L_in"]
    assert np.max(np.abs(wrong / tang - 1)) > 0.5  # the test tells the joints apart


@pytest.mark.parametrize("jd_fc", [0.0, 20.0])
def test_joint_damping_changes_the_loop_gain_as_a_delayed_viscous_friction(jd_fc):
    # at low frequency τ_d = −d H_jd q̇_meas is the joint viscous friction d, delayed by the loop's
    # pieces: ZOH T/2, sim.cmd_delay, the backward difference T/2, the velocity biquad 2ζ/ω_n, and
    # with jd_fc the low-pass a T/(1 − a). So the change of L_in that d = 40 N·m·s/rad
    # makes is that of +40 on j1/j2.viscous times e^{−jωτ}: the expected amount, in the model
    p = _defaults(jd1=0.0, jd2=0.0, jd_fc=jd_fc)
    plant = model.read_plant_cfg(model.PLANT_CFG)
    cfg = model.Config(q2=math.radians(90), theta_r=0.5, k_contact=150000.0, gs_n=1.0, gs_t=1.0,
                       stribeck=False)
    f = np.array([0.2, 0.5])
    L0 = _lm(p, plant).response(cfg, f)["L_in"]
    Lj = _lm(dict(p, jd1=40.0, jd2=40.0), plant).response(cfg, f)["L_in"]
    pv = dict(plant, **{"j1.viscous": plant["j1.viscous"] + 40.0, "j2.viscous": plant["j2.viscous"] + 40.0})
    Lv = _lm(p, pv).response(cfg, f)["L_in"]
    T = p["tick_us"] * 1e-6
    _, a = _lm(dict(p, jd1=40.0, jd2=40.0)).jdamp()
    tau = (T / 2 + plant["sim.cmd_delay_us"] * 1e-6 + T / 2
           + 2 * p["vel_lp_zeta"] / (2 * math.pi * p["vel_lp_fc"]) + a * T / (1 - a))
    ratio = (Lj - L0) / (Lv - L0)
    want = np.exp(-2j * math.pi * f * tau)
    assert np.max(np.abs(ratio - want)) < 3e-3, (ratio, want)
    # the delay itself within 10 % (one tick more or less is 35 % of it)
    delay = -np.angle(ratio) / (2 * math.pi * f)
    assert np.max(np.abs(delay / tau - 1)) < 0.1, (delay, tau)
    assert np.min(np.abs(Lj - L0) / np.abs(L0)) > 5e-3  # not a negligible change
    # and a measurable one at the crossover's decade: |L_in| 5 Hz falls by more than 1 dB
    f5 = np.array([5.0])
    drop = 20 * np.log10(abs(_lm(p, plant).response(cfg, f5)["L_in"][0])
                         / abs(_lm(dict(p, jd1=40.0, jd2=40.0), plant).response(cfg, f5)["L_in"][0]))
    assert drop > 1.0 if jd_fc == 0.0 else drop > 0.5
