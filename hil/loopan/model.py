"""A linear model of the hybrid controller's force loop along the contact normal.

At a configuration (q2, θr = θ − q1; the model is written in the frame of link 1, so q1 = 0 and
the contact normal is n = (cos θr, sin θr), the tangent t = (sin θr, −cos θr)) the plant is the
arm as two-mass system per joint, linearised about the tracking state:

  motor side  s² Mm qm + s Bm qm + (K N_bl + s D)(qm − ql) = Jᵀ (n F_n + t u_t) · G_act(s)
  link side   s² Ml ql + (K N_bl + s D)(ql − qm) + Jᵀ n (k_c + s c_c) nᵀ J ql = 0

  Mm = diag(jN.rotor_inertia · N²) (reflected rotor inertia; Ml + Mm is the mass matrix of
       tools/gen_schedule.py, which gives m(q2, φ) = 1/(uᵀ J M⁻¹ Jᵀ u) — reused, not copied);
  Ml = the links and the probe (gen_schedule.mass_matrix with zero rotor inertia);
  K, D = diag(jN.hd_stiffness, jN.hd_damping) (joint side); N_bl = the backlash describing
       function per joint (below); Bm = the friction's slope on the motor shaft at the joint
       velocity q̇_j of the tracking motion: Fv + d/dq̇[(Fs − Fc) exp(−(q̇/vs)²)], i.e. viscous
       plus the Stribeck decay's negative slope (−(Fs − Fc) 2|q̇|/vs² exp(−(q̇/vs)²), up to
       −64 N·m·s/rad on joint 1 at |q̇| = vs/√2 against Fv = 6: anti-damping); the Coulomb level
       adds no linear damping; the commanded-velocity friction compensation is a feed-forward,
       outside the loop;
  k_c, c_c = contact.k_<material>, contact.damping (sim/models/plant.cfg);
  G_act = ZOH(s) · exp(−s sim.cmd_delay_us) / (1 + s jN.current_tau): the command of tick k,
       computed from the samples latched at SYNC k, acts from SYNC k + cmd_delay and is held for
       one tick (docs/bus.md: the frames of tick k show the command of tick k − 1). Until the
       loop analysis of docs/loop-analysis.md this had one more tick, exp(−s (T + cmd_delay)):
       the measured L_in refuted it (phase error 50–60° rms over 60–250 Hz with it, 6–10°
       without it, at the configurations where no joint sticks).

Measured signals (what the controller sees):
  fn_meas = H_dsp(s) exp(−s / (2 dsp.rate_hz)) (k_c + s c_c) nᵀ J ql   (Butterworth 2nd order at
            dsp.cutoff_hz; the asynchronous read-out of the 7.8 kHz register adds half a DSP
            sample on average)
  v_meas  = J D(z) H_vel(z) qm   (motor encoders / N; backward difference D(z) = (1 − z⁻¹)/T;
            H_vel the firmware's bilinear 2nd-order low-pass vel_lp_fc, vel_lp_zeta)

The controller (firmware/core/ctl.c, TRACK, at z = e^{sT}):
  u_t = −C_t(z) vt_meas,  C_t = (kp_v + ki_v T/(1 − z⁻¹)) · gs_t   (the tangential PID, closed)
  F_n = −C_f(z) fn_meas − kvfb gs_n vn_meas + (kfff + C_f) f̄n,  C_f = kp_f + ki_f T/(1 − z⁻¹)
  τ_d = −diag(jd1, jd2) H_jd(z) (q̇_meas − q̇_c)   (the joint damping, firmware/core/jdamp.c,
       added to Jᵀ(u_t t + u_n n) in TRACK only; closed inside the plant like the tangential
       loop). q̇_meas = D(z) H_vel(z) qm, the same estimate as v_meas; H_jd = (1 − a)/(1 − a z⁻¹),
       a = exp(−2π jd_fc T) (jdamp_config_init's fc·T in Q16 rounded down), H_jd = 1 at
       jd_fc = 0 (the default: no filter). q̇_c = J⁻¹ v̄t t is the reference: it enters as a
       feed-forward (its variation with q at 10 mm/s is neglected), so only −d H_jd q̇_meas is
       in the loop. The torque clamp (sup_tau_max) is not reached by the small signal.

The loop broken at the normal command F_n (all feedback: the force PI and k_v,fb, with the
tangential loop and the joint damping closed inside the plant):
  L_in(jω) = C_f P_f + kvfb gs_n P_v,   P_f = fn_meas / F_n,  P_v = vn_meas / F_n
and, for the set-point excitation r added to f̄n: T = (kfff + C_f) P_f / (1 + L_in), S = 1 − T.

Backlash: joint j's Harmonic Drive carries the static joint torque τ0 = Jᵀ n f̄n; with a joint
deflection oscillating with amplitude A, the (dual-input) describing function of the dead band
b (spring k) is N = b1 / (k A), b1 the first harmonic of k·dz(δ0 + A sin φ), with the mean δ0
such that the mean torque is τ0 (computed numerically). N = 1 while A < |τ0|/k (the flank never
lifts); an unloaded joint (τ0 = 0) has N = 1 − (2/π)(asin(β) + β√(1−β²)), β = b/(2A) (the
classic dead zone). A follows from a force amplitude along n (a_force_n): A_j = |(Jᵀ n)_j| a / k_j.
Not modelled: the tool mass seen by the sensor, the encoder quantisation, stick-slip (the
Karnopp stick band), the tangential contact friction, the Coriolis terms at the tracking speed.
"""
from __future__ import annotations

import dataclasses
import importlib.util
import math
import os

import numpy as np

ROOT = os.path.abspath(os.path.join(os.path.dirname(__file__), "..", ".."))
PLANT_CFG = os.path.join(ROOT, "sim", "models", "plant.cfg")
MJCF = os.path.join(ROOT, "sim", "models", "scara.xml")
ARM_CFG = os.path.join(ROOT, "firmware", "params", "arm.cfg")


def _gen_schedule():
    spec = importlib.util.spec_from_file_location("gen_schedule", os.path.join(ROOT, "tools", "gen_schedule.py"))
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


GS = _gen_schedule()


def read_plant_cfg(path: str | None = None, base: dict | None = None) -> dict:
    """key = value pairs of a plant config (floats where they parse), over base."""
    out = dict(base or {})
    if path:
        out.update(GS.read_kv(path))
    return out


def arm_model(plant_cfg: str | None = None):
    """gen_schedule's arm model (its sources: the MJCF, the plant config, arm.cfg)."""
    args = type("A", (), {"mjcf": MJCF, "plant_cfg": plant_cfg or PLANT_CFG, "arm": ARM_CFG})()
    v, _ = GS.model(args)
    return v


def backlash_df(b: float, k: float, tau0: float, amp: float, n: int = 720) -> float:
    """Describing function N (0 … 1) of a spring k with dead band b (total) that carries the mean
    torque tau0, for a deflection oscillating with amplitude amp (the dual-input describing
    function: the mean deflection δ0 is the one whose cycle-averaged torque is tau0, found by
    bisection; N = b1 / (k amp), b1 the first harmonic of the torque). tau0 = 0 gives the
    classic dead zone; |tau0|/k > amp keeps the flank closed (N = 1)."""
    if b <= 0 or amp <= 0:
        return 1.0
    phi = (np.arange(n) + 0.5) * (2 * math.pi / n)
    sn = np.sin(phi)

    def torque(d0):
        x = d0 + amp * sn
        return np.where(x > b / 2, k * (x - b / 2), np.where(x < -b / 2, k * (x + b / 2), 0.0))

    lo, hi = 0.0, b / 2 + abs(tau0) / k + amp
    for _ in range(60):
        mid = 0.5 * (lo + hi)
        if np.mean(torque(mid)) < abs(tau0):
            lo = mid
        else:
            hi = mid
    b1 = 2.0 / n * np.sum(torque(0.5 * (lo + hi)) * sn)
    return float(b1 / (k * amp))


@dataclasses.dataclass
class Config:
    q2: float  # [rad]
    theta_r: float  # [rad]
    k_contact: float  # [N/m]
    fn_set: float = 20.0
    gs_n: float | None = None  # k_v,fb schedule factor (None: from the arm model, as the table)
    gs_t: float | None = None
    a_force_n: float = 2.5  # force amplitude along n for the backlash describing function [N]
    qd: tuple = (0.0, 0.0)  # joint velocities of the tracking motion [rad/s] (friction slope)
    qd_std: tuple = (0.0, 0.0)  # their spread under the excitation [rad/s] (equivalent gain)
    stribeck: bool = True  # linearise the Stribeck friction about qd (else viscous only)


class LoopModel:
    def __init__(self, params: dict, plant: dict, arm: dict):
        self.p = params
        self.pl = plant
        self.arm = arm
        self.T = params["tick_us"] * 1e-6

    @classmethod
    def from_files(cls, params: dict, plant_cfg: str | None = None):
        plant = read_plant_cfg(PLANT_CFG)
        if plant_cfg:
            plant = read_plant_cfg(plant_cfg, plant)
        return cls(params, plant, arm_model(plant_cfg))

    # -- pieces -----------------------------------------------------------------------------
    def schedule(self, q2: float, phi: float) -> float:
        """m(q2, φ)/m_ref as the firmware's table (clamped to [1/4, 4])."""
        v = self.arm
        m_ref = np.mean([GS.apparent_mass(v, math.pi / 2, 2 * math.pi * k / 32) for k in range(32)])
        r = GS.apparent_mass(v, abs(q2), phi if q2 >= 0 else -phi) / m_ref
        return min(max(r, GS.RATIO_MIN), GS.RATIO_MAX)

    def matrices(self, q2: float):
        v = dict(self.arm)
        m_full = np.array(GS.mass_matrix(v, q2))
        v0 = dict(v)
        v0["j1.rotor_inertia"] = 0.0
        v0["j2.rotor_inertia"] = 0.0
        ml = np.array(GS.mass_matrix(v0, q2))
        mm = m_full - ml
        l1, l2 = v["l1"], v["l2"]
        c2, s2 = math.cos(q2), math.sin(q2)
        J = np.array([[-l2 * s2, -l2 * s2], [l1 + l2 * c2, l2 * c2]])
        return mm, ml, J

    def _pl(self, key, default=None):
        if key in self.pl:
            return float(self.pl[key])
        if default is None:
            raise KeyError(f"plant config: no value for '{key}'")
        return default

    def friction(self, j: int, w: np.ndarray) -> np.ndarray:
        """The plant's sliding friction of joint j (joint-side) at the joint velocity w."""
        fc, fs = self._pl(f"j{j + 1}.coulomb"), self._pl(f"j{j + 1}.static_friction")
        vs, fv = self._pl(f"j{j + 1}.stribeck_velocity"), self._pl(f"j{j + 1}.viscous")
        return np.sign(w) * (fc + (fs - fc) * np.exp(-(w / vs) ** 2)) + fv * w

    def friction_slope(self, j: int, qd: float, qd_std: float = 0.0) -> float:
        """The friction's linear gain [N·m·s/rad] at the joint velocity qd: with qd_std = 0 the
        slope (viscous + the Stribeck decay's, negative near vs/√2: anti-damping; inside the
        stick band the slope at its edge, the linearisation does not hold there); with a spread
        qd_std the equivalent gain for a Gaussian velocity N(qd, qd_std²) (Booton):
        E[f(w) (w − qd)] / qd_std², which also counts the Coulomb step's share when the velocity
        reaches zero."""
        if qd_std > 0:
            x = np.linspace(-6, 6, 4001)
            pdf = np.exp(-x * x / 2)
            pdf /= pdf.sum()
            w = qd + qd_std * x
            return float(np.sum(self.friction(j, w) * (w - qd) * pdf) / qd_std ** 2)
        fc, fs = self._pl(f"j{j + 1}.coulomb"), self._pl(f"j{j + 1}.static_friction")
        vs, fv = self._pl(f"j{j + 1}.stribeck_velocity"), self._pl(f"j{j + 1}.viscous")
        w = max(abs(qd), self._pl(f"j{j + 1}.stick_velocity", 0.0))
        return fv - (fs - fc) * 2 * w / (vs * vs) * math.exp(-(w / vs) ** 2)

    def jdamp(self) -> tuple[np.ndarray, float]:
        """(d1, d2) [N·m·s/rad] and the low-pass coefficient a of the joint damping, from the
        parameters jd1, jd2, jd_fc as jdamp_config_init computes them (a = 0: no filter); bad
        values are refused as the firmware refuses them."""
        for k in ("jd1", "jd2", "jd_fc"):
            if k not in self.p:
                raise KeyError(f"loop model: parameter '{k}' missing (expected the firmware's "
                               "params.csv defaults under the scenario's overrides)")
        d = np.array([float(self.p["jd1"]), float(self.p["jd2"])])
        for j in range(2):
            if d[j] < 0:
                raise ValueError(f"loop model: jd{j + 1} = {d[j]:g} N·m·s/rad: expected ≥ 0")
        fc = float(self.p["jd_fc"])
        if fc <= 0:
            return d, 0.0
        tick_us = float(self.p["tick_us"])
        if fc < 1.0 or fc * tick_us >= 200000.0:  # fc·T ≥ 1/5, as jdamp_config_init
            raise ValueError(f"loop model: jd_fc = {fc:g} Hz: expected 0 (no filter) or in "
                             f"[1 Hz, {0.2e6 / tick_us:g} Hz) (a fifth of the tick rate)")
        fcdt = math.floor(fc * 65536 * tick_us / 1e6) / 65536  # fc·T in Q16, rounded down
        return d, math.exp(-2 * math.pi * fcdt)

    def response(self, cfg: Config, f_hz: np.ndarray) -> dict:
        """P_f, P_v, C_f, L_in, T, S, S_in at the frequencies f_hz."""
        p = self.p
        T = self.T
        mm, ml, J = self.matrices(cfg.q2)
        n = np.array([math.cos(cfg.theta_r), math.sin(cfg.theta_r)])
        t = np.array([math.sin(cfg.theta_r), -math.cos(cfg.theta_r)])
        jn, jt = J.T @ n, J.T @ t
        kh = np.array([self._pl("j1.hd_stiffness"), self._pl("j2.hd_stiffness")])
        dh = np.array([self._pl("j1.hd_damping"), self._pl("j2.hd_damping")])
        bl = np.array([self._pl("j1.backlash"), self._pl("j2.backlash")])
        bm = np.diag([self.friction_slope(j, cfg.qd[j], cfg.qd_std[j]) if cfg.stribeck
                      else self._pl(f"j{j + 1}.viscous")
                      for j in range(2)])
        tau_i = np.array([self._pl("j1.current_tau"), self._pl("j2.current_tau")])
        tau0 = jn * cfg.fn_set
        amp = np.abs(jn) * cfg.a_force_n / kh
        nbl = np.array([backlash_df(bl[j], kh[j], tau0[j], amp[j]) for j in range(2)])
        K = np.diag(kh * nbl)
        D = np.diag(dh)
        kc, cc = cfg.k_contact, self._pl("contact.damping")
        gs_n = cfg.gs_n if cfg.gs_n is not None else math.sqrt(self.schedule(cfg.q2, cfg.theta_r))
        gs_t = cfg.gs_t if cfg.gs_t is not None else self.schedule(cfg.q2, cfg.theta_r - math.pi / 2)
        fc_dsp = self._pl("dsp.cutoff_hz")
        rate_dsp = self._pl("dsp.rate_hz")
        cmd_delay = self._pl("sim.cmd_delay_us") * 1e-6
        kp_f, ki_f = p["kp_f"], p["ki_f"]
        kv = p["kvfb"] * gs_n
        kp_t, ki_t = p["kp_v"] * gs_t, p["ki_v"] * gs_t
        jd, a_jd = self.jdamp()
        # velocity filter: the firmware's bilinear biquad
        K_ = math.tan(math.pi * p["vel_lp_fc"] * T)
        z_ = p["vel_lp_zeta"]
        Dd = 1 + 2 * z_ * K_ + K_ * K_
        b = np.array([K_ * K_, 2 * K_ * K_, K_ * K_]) / Dd
        a = np.array([1.0, 2 * (K_ * K_ - 1) / Dd, (1 - 2 * z_ * K_ + K_ * K_) / Dd])
        wc = 2 * math.pi * fc_dsp
        out = {k: np.zeros(len(f_hz), dtype=complex) for k in ("P_f", "P_v", "C_f", "L_in", "T", "S", "S_in")}
        out["nbl"] = nbl.tolist()
        out["b_motor"] = [float(bm[0, 0]), float(bm[1, 1])]
        out["gs_n"] = gs_n
        out["gs_t"] = gs_t
        out["jd"] = jd.tolist()
        out["jd_a"] = a_jd
        out["m_n"] = GS.apparent_mass(self.arm, abs(cfg.q2), cfg.theta_r if cfg.q2 >= 0 else -cfg.theta_r)
        for i, f in enumerate(np.asarray(f_hz, dtype=float)):
            w = 2 * math.pi * f
            s = 1j * w
            z1 = np.exp(-s * T)  # z^-1
            zoh = (1 - z1) / (s * T)
            g_act = zoh * np.exp(-s * cmd_delay) / (1 + s * tau_i)  # per joint
            h_vel = (b[0] + b[1] * z1 + b[2] * z1 * z1) / (a[0] + a[1] * z1 + a[2] * z1 * z1)
            dv = (1 - z1) / T * h_vel  # velocity estimate per unit joint angle
            h_dsp = wc * wc / (s * s + math.sqrt(2) * wc * s + wc * wc) * np.exp(-s * 0.5 / rate_dsp)
            c_f = kp_f + ki_f * T / (1 - z1)
            c_t = kp_t + ki_t * T / (1 - z1)
            kd = K + s * D
            Z = np.zeros((4, 4), dtype=complex)
            Z[:2, :2] = s * s * mm + s * bm + kd
            Z[:2, 2:] = -kd
            Z[2:, :2] = -kd
            Z[2:, 2:] = s * s * ml + kd + (kc + s * cc) * np.outer(jn, jn)
            # tangential loop: u_t = −c_t · tᵀ J dv qm, applied through G_act to the motors
            Z[:2, :2] += np.outer(g_act * jt, jt) * c_t * dv
            # joint damping: τ_d = −d H_jd q̇_meas on each motor, through G_act
            h_jd = (1 - a_jd) / (1 - a_jd * z1)
            Z[:2, :2] += np.diag(g_act * jd * h_jd * dv)
            B = np.concatenate([g_act * jn, np.zeros(2)])
            q = np.linalg.solve(Z, B)
            pf = h_dsp * (kc + s * cc) * (jn @ q[2:])
            pv = dv * (jn @ q[:2])
            L = c_f * pf + kv * pv
            out["P_f"][i] = pf
            out["P_v"][i] = pv
            out["C_f"][i] = c_f
            out["L_in"][i] = L
            out["S_in"][i] = 1 / (1 + L)
            out["T"][i] = (p["kfff"] + c_f) * pf / (1 + L)
            out["S"][i] = 1 - out["T"][i]
        return out
