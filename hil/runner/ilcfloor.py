"""What any ILC could remove at best: the learnable floor of a session (issue 6, docs/ilc.md §9).

usage: python -m hil.runner.ilcfloor SESSION [SESSION ...] [--grid N1xN2 ...] [--path-mm H ...]
                                    [--no-path-index]

SESSION is a session folder of the ILC **off** (e.g. the `paper-noilc` suite of `make bench-hil`)
with at least 2 complete repetitions. Its repetitions are the same task run again with nothing
learnt, so they show what a learner is up against:

- **non-repeatable part** σ_nr: every repetition's normal-force error e_k is resampled at the
  path positions of repetition 1 (nearest point of its path), the mean over the repetitions is
  the repeatable part m, and σ_nr = RMS of e_k − m (with the n/(n−1) correction). A learner
  that uses past repetitions cannot predict it.
- **not representable on the table**: the least-squares fit of m by any correction stored on the
  ILC grid and read back with the paper's weights (eqs. 7–11: cells (ĩ|ĩ+1, j̃|j̃+1),
  w = p⁺(1 − d)/Σp⁺(1 − d)) at repetition 1's (q2, θr) leaves the residual r; RMS(r) is what no
  correction stored on that grid can cancel, even with a perfect inverse of the force loop in
  one step (the noise left in the mean, σ_nr²/n, is taken out of RMS(r)²). The same with a 1-D table over the path length (linear interpolation, cells of H mm)
  shows what another index would allow.
- **the path index** (ilc_index = 1, firmware/core/ilc_path.h; on by default, --no-path-index
  leaves it out): the same fit on the contour-position learner's table as it reads it: cells of
  the session's ilc_cell along the path from the contact start, linear interpolation, the
  correction passed through its zero-phase triangular Q filter (M from ilc_qcut), fitted only
  where that learner learns (after the force ramp, fn ≥ ilc_fn_min).
- **floor** = √(σ_nr² + RMS(r)²) / RMS(e_1): an estimate of the smallest ratio rep k / rep 1 any
  learner on that index could reach. It is an estimate, not a strict bound: it takes the ILC-off
  error as a fixed disturbance, while the correction changes the contact itself (a learner can
  come out a little below it). The fit is solved by conjugate gradients (no dense matrix).
"""
from __future__ import annotations

import argparse
import json
import math
import os
import sys
from dataclasses import dataclass

import numpy as np

from . import lcmlog, metrics, params, telemetry
from .trace import PHASE_TRACK, Trace



class FloorError(ValueError):
    """A session the floor cannot be computed from; the message names the file and the reason."""


def nearest(x0: np.ndarray, y0: np.ndarray, x1: np.ndarray, y1: np.ndarray,
            dec: int = 20, win: int = 40) -> tuple[np.ndarray, np.ndarray]:
    """For each point of path 1, the index of the nearest point of path 0 and the distance.

    Coarse search on every dec-th point of path 0, refined within ±win points."""
    p0 = np.c_[x0, y0]
    p1 = np.c_[x1, y1]
    c0 = p0[::dec]
    nn = np.empty(len(p1), dtype=np.int64)
    for s in range(0, len(p1), 2000):
        d = ((p1[s:s + 2000, None, :] - c0[None, :, :]) ** 2).sum(-1)
        nn[s:s + 2000] = np.argmin(d, 1) * dec
    best = nn.copy()
    bd = np.full(len(p1), np.inf)
    for o in range(-win, win + 1):
        j = np.clip(nn + o, 0, len(p0) - 1)
        d = ((p1 - p0[j]) ** 2).sum(-1)
        m = d < bd
        bd[m] = d[m]
        best[m] = j[m]
    return np.sqrt(bd), best


def repeatable_split(errs: np.ndarray) -> tuple[np.ndarray, float]:
    """errs: repetitions × samples (aligned). The repeatable part (mean) and σ of the rest."""
    n = errs.shape[0]
    if n < 2:
        raise FloorError(f"need at least 2 repetitions to split repeatable and non-repeatable, have {n}")
    m = errs.mean(0)
    snr = math.sqrt(float(((errs - m) ** 2).sum(0).mean()) / (n - 1))
    return m, snr


def grid_basis(q2: np.ndarray, theta_r: np.ndarray, q2_min: float, q2_max: float,
               n1: int, n2: int) -> tuple[np.ndarray, np.ndarray]:
    """The paper's read-back weights (eqs. 7–11) at each sample: cell numbers and weights, n × 4."""
    q2t = np.clip((q2 - q2_min) / (q2_max - q2_min) * n1, 0.0, float(n1))
    tht = np.mod(theta_r, 2 * math.pi) / (2 * math.pi) * n2
    i0 = np.floor(q2t).astype(np.int64)
    j0 = np.floor(tht).astype(np.int64)
    cells = np.empty((len(q2), 4), dtype=np.int64)
    w = np.empty((len(q2), 4))
    k = 0
    for di in (0, 1):
        for dj in (0, 1):
            cells[:, k] = (i0 + di) * n2 + (j0 + dj) % n2
            w[:, k] = np.maximum(0.0, 1.0 - np.hypot(q2t - (i0 + di), tht - (j0 + dj)))
            k += 1
    return cells, w / w.sum(1, keepdims=True)


def path_basis(x: np.ndarray, y: np.ndarray, cell_m: float) -> tuple[np.ndarray, np.ndarray]:
    """A 1-D table over the path length from the first sample, linear interpolation: n × 2."""
    s = np.concatenate([[0.0], np.cumsum(np.hypot(np.diff(x), np.diff(y)))]) / cell_m
    k0 = np.floor(s).astype(np.int64)
    fr = s - k0
    return np.c_[k0, k0 + 1], np.c_[1.0 - fr, fr]


def path_q_m(qcut_per_mm: float, cell_m: float) -> int:
    """The path learner's Q filter length M (ilc_path_qf_m_from_cut): round(0.44295 / (fc·Δ[mm])), 1..32."""
    if qcut_per_mm <= 0 or cell_m <= 0:
        return 1
    return int(min(32, max(1, round(0.44295 / (qcut_per_mm * cell_m * 1000.0)))))


def path_q_basis(x: np.ndarray, y: np.ndarray, cell_m: float, m: int) -> tuple[np.ndarray, np.ndarray]:
    """The path learner's read-back: a = H·c (triangular h_k = M − |k|, Σh = M²), read by linear
    interpolation at the path length: n × 2(2M − 1) cells and weights (cells clipped at 0)."""
    c0, w0 = path_basis(x, y, cell_m)
    ks = np.arange(1 - m, m)
    h = (m - np.abs(ks)) / float(m * m)
    cells = np.clip(c0[:, :, None] + ks[None, None, :], 0, None).reshape(len(x), -1)
    w = (w0[:, :, None] * h[None, None, :]).reshape(len(x), -1)
    return cells, w


def ls_residual(cells: np.ndarray, w: np.ndarray, y: np.ndarray, fit_mask: np.ndarray,
                iters: int = 3000, tol: float = 1e-12) -> tuple[np.ndarray, int]:
    """Residual y − W·c of the least-squares c over the samples in fit_mask (W applied to all
    samples). Jacobi-preconditioned conjugate gradients on the normal equations; returns (residual, number of cells)."""
    uc, inv = np.unique(cells[fit_mask], return_inverse=True)
    inv = inv.reshape(-1, cells.shape[1])
    wf, yf = w[fit_mask], y[fit_mask]
    n = len(uc)

    def normal(c: np.ndarray) -> np.ndarray:
        r = (wf * c[inv]).sum(1)
        return np.bincount(inv.ravel(), weights=(wf * r[:, None]).ravel(), minlength=n) + 1e-9 * c

    b = np.bincount(inv.ravel(), weights=(wf * yf[:, None]).ravel(), minlength=n)
    dinv = 1.0 / (np.bincount(inv.ravel(), weights=(wf * wf).ravel(), minlength=n) + 1e-9)  # Jacobi
    c = np.zeros(n)
    r = b.copy()
    z = dinv * r
    p = z.copy()
    rz = float(r @ z)
    b2 = float(b @ b) or 1.0
    for _ in range(iters):
        if float(r @ r) <= tol * b2:
            break
        ap = normal(p)
        alpha = rz / float(p @ ap)
        c += alpha * p
        r -= alpha * ap
        z = dinv * r
        rz_new = float(r @ z)
        p = z + (rz_new / rz) * p
        rz = rz_new
    # read back at every sample; a cell never seen by the fit reads 0 (as a never-visited cell)
    full = np.zeros(int(cells.max()) + 1)
    full[uc] = c
    return y - (w * full[cells]).sum(1), n


@dataclass
class Floor:
    session: str
    reps: int
    rms1: float
    repeatable: float
    sigma_nr: float
    rows: list  # (label, cells, not representable [N])

    def ratio(self, unrep: float) -> float:
        return math.hypot(unrep, self.sigma_nr) / self.rms1 if self.rms1 > 0 else float("nan")


def load_session(folder: str) -> tuple[Trace, dict[int, np.ndarray], dict[str, float]]:
    """The session's trace (telemetry.read_trace), the tracking ticks of each repetition, and
    the grid parameters: the table's defaults under the session's own (scenario.json)."""
    log = os.path.join(folder, "telemetry.lcmlog")
    if not os.path.isfile(log):
        raise FloorError(f"{log}: no telemetry log (is {folder} a session folder?)")
    try:
        tr = telemetry.read_trace([log])
    except lcmlog.LogError as e:
        raise FloorError(f"{log}: {e}") from None
    reps = {}
    for r in tr.repetitions():
        idx = np.flatnonzero((tr["rep"] == r) & (tr["phase"] == PHASE_TRACK))
        if len(idx) > 100:
            reps[int(r)] = idx
    table = params.load_table() or {}
    vals = {k: (table[k].default if k in table else None)
            for k in ("q2_min", "q2_max", "ilc_n1", "ilc_n2", "ilc_fn_min", "ilc_enable", "ilc_cell",
                      "ilc_qcut", "fn_set")}
    sfile = os.path.join(folder, "scenario.json")
    try:
        with open(sfile, encoding="utf-8") as fh:
            own = json.load(fh).get("firmware_params") or {}
    except (OSError, ValueError) as e:
        raise FloorError(f"{sfile}: cannot read the session's parameters ({e})") from None
    vals.update({k: float(v) for k, v in own.items() if k in vals})
    missing = [k for k, v in vals.items() if v is None]
    if missing:
        raise FloorError(f"{folder}: parameters {', '.join(missing)} neither in scenario.json nor in the table")
    return tr, reps, vals


def floor(folder: str, grids: list[tuple[int, int]] | None = None,
          path_mm: list[float] | None = None, path_index: bool = False) -> Floor:
    a, reps, p = load_session(folder)
    if p["ilc_enable"]:
        raise FloorError(f"{folder}: ilc_enable = {p['ilc_enable']:g}, expected 0: the floor is computed "
                         "from a session with the ILC off (repetitions that learnt nothing)")
    if len(reps) < 2:
        raise FloorError(f"{folder}: {len(reps)} repetition(s) with a tracking phase, expected at least 2")
    e_all = a["fn_ref"] - a["fn"]  # the trace's fn_ref is the nominal set-point (eq. 14)
    keys = sorted(reps)
    i1 = reps[keys[0]]
    errs = [e_all[i1]]  # repetition 1 as it is; the others resampled at its positions
    for k in keys[1:]:
        _, nn = nearest(a["x"][reps[k]], a["y"][reps[k]], a["x"][i1], a["y"][i1])
        errs.append(e_all[reps[k]][nn])
    errs = np.array(errs)
    m, snr = repeatable_split(errs)
    rms1 = metrics.rms(errs[0])
    rep = math.sqrt(max(metrics.rms(m) ** 2 - snr ** 2 / len(keys), 0.0))
    ok = a["fn"][i1] >= p["ilc_fn_min"]

    def unrepresentable(r: np.ndarray) -> float:
        # m still holds σ_nr/√n of noise, which no table fits: take it out of the residual
        return math.sqrt(max(metrics.rms(r) ** 2 - snr ** 2 / len(keys), 0.0))

    rows = []
    deg = math.pi / 180.0
    for n1, n2 in grids or [(int(p["ilc_n1"]), int(p["ilc_n2"]))]:
        theta_r = a["theta"][i1] - a["q1"][i1]  # θr = θ − q1, as ctl computes it
        cells, w = grid_basis(a["q2"][i1], theta_r, p["q2_min"] * deg, p["q2_max"] * deg, n1, n2)
        r, n = ls_residual(cells, w, m, ok)
        rows.append((f"(q2, θr) {n1} × {n2}", n, unrepresentable(r)))
    for h in path_mm or []:
        cells, w = path_basis(a["x"][i1], a["y"][i1], h / 1000.0)
        r, n = ls_residual(cells, w, m, ok)
        rows.append((f"path length, {h:g} mm cells", n, unrepresentable(r)))
    if path_index:
        qm = path_q_m(p["ilc_qcut"], p["ilc_cell"])
        cells, w = path_q_basis(a["x"][i1], a["y"][i1], p["ilc_cell"], qm)
        learns = ok & (a["fn_ref"][i1] >= p["fn_set"] - 1e-3)  # not in the force ramp
        # only the cells the learner holds data for are free (the others keep a = 0: a cell of
        # the ramp reads only the filter's spill from its learnt neighbours)
        k0 = cells[:, qm - 1]  # the tap k = 0 of the first interpolation cell
        free = np.zeros(int(cells.max()) + 2, dtype=bool)
        free[k0[learns]] = True
        w = np.where(free[cells], w, 0.0)
        r, n = ls_residual(cells, w, m, learns)
        rows.append((f"path index, {p['ilc_cell'] * 1000:g} mm cells, Q filter M = {qm}", n, unrepresentable(r)))
    return Floor(folder, len(keys), rms1, rep, snr, rows)


def _grid(s: str) -> tuple[int, int]:
    try:
        n1, n2 = (int(t) for t in s.lower().split("x"))
    except ValueError:
        raise argparse.ArgumentTypeError(f"--grid {s!r}: expected N1xN2, e.g. 700x360") from None
    if not (1 <= n1 <= 4096 and 4 <= n2 <= 4096):
        raise argparse.ArgumentTypeError(f"--grid {s!r}: N1 must be in 1..4096 and N2 in 4..4096")
    return n1, n2


def _mm(s: str) -> float:
    try:
        v = float(s)
    except ValueError:
        v = float("nan")
    if not (0.01 <= v <= 100):
        raise argparse.ArgumentTypeError(f"--path-mm {s!r}: expected a cell length in 0.01..100 mm")
    return v


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(prog="ilcfloor", description=__doc__.split("\n\n")[0])
    ap.add_argument("sessions", nargs="+")
    ap.add_argument("--grid", type=_grid, action="append", help="N1xN2 (default: the session's ilc_n1 × ilc_n2)")
    ap.add_argument("--path-mm", type=_mm, action="append", help="also a path-length table of this cell [mm]")
    ap.add_argument("--no-path-index", action="store_true",
                    help="leave out the path index's floor (ilc_index = 1: ilc_cell, its Q filter, no ramp)")
    a = ap.parse_args(argv)
    rc = 0
    for s in a.sessions:
        try:
            f = floor(s, a.grid, a.path_mm, not a.no_path_index)
        except FloorError as e:
            print(f"ilcfloor: {e}", file=sys.stderr)
            rc = 1
            continue
        print(f"{s}: {f.reps} repetitions, ILC off; rms rep 1 {f.rms1:.3f} N, repeatable {f.repeatable:.3f} N, "
              f"non-repeatable σ {f.sigma_nr:.3f} N ({f.sigma_nr / f.rms1:.3f} of rep 1)")
        for label, n, un in f.rows:
            print(f"  {label}: {n} cells, not representable {un:.3f} N ({un / f.rms1:.3f}); "
                  f"floor {f.ratio(un):.3f}")
    return rc


if __name__ == "__main__":
    sys.exit(main())
