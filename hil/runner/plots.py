"""Session plots (matplotlib, Agg), made to be read at a glance (docs/report.md, "Plots"):

  force_first_last.png   measured normal force over the set-point, first and last repetition;
                         the plant's true force drawn thin and behind, the ILC's commanded
                         set-point when it differs; y axis on the data (robust), not 0..max
  force_error.png        the error fn_set - fn itself, raw and low-passed at 0.25 Hz, on a
                         symmetric y axis of 1.3 x P98 of |error| (transients clipped, counted)
  velocity.png           tangential velocity vs its set-point [mm/s]
  path.png               the probe path zoomed on the part, the part's outline drawn (A-F from
                         the plant's .wp files, user outlines from the scenario), the last
                         repetition coloured by its force error; an inset shows the workspace
  rms_vs_repetition.png  per-repetition RMS bars: raw, low-pass, high-pass, with the sensor floor
  ilc_table.png          the ILC correction on the paper's (q2, theta_r) grid, colour scale set
                         by the 98th percentile of |correction| (a few cells do not set it)
"""
from __future__ import annotations

import math
import os

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
from matplotlib.collections import LineCollection  # noqa: E402
import numpy as np  # noqa: E402

from . import metrics, workpiece  # noqa: E402
from .trace import PHASE_TRACK, Trace  # noqa: E402

# the ILC grid of the paper (§IV-B): N1 intervals over q2, N2 over 2*pi of theta_r
ILC_N1, ILC_N2 = 700, 360
DPI = 110
C_MEAS, C_REF, C_TRUE, C_CMD, C_LP = "C0", "k", "0.65", "C2", "C3"

# (key in report.json files, file name) in the order the HTML report shows them
PLOT_FILES = (("plot_force", "force_first_last.png"), ("plot_error", "force_error.png"),
              ("plot_velocity", "velocity.png"), ("plot_path", "path.png"),
              ("plot_rms", "rms_vs_repetition.png"), ("plot_ilc", "ilc_table.png"))


def _track(tr: Trace, rep: int) -> np.ndarray:
    return (tr["rep"] == rep) & (tr["phase"] == PHASE_TRACK)


def _shown(rows: list[dict]) -> list[int]:
    """The first and the last complete repetition (one when they are the same)."""
    done = [r["index"] for r in rows if r["complete"]]
    if not done:
        return []
    return [done[0], done[-1]] if done[-1] != done[0] else [done[0]]


def robust_limits(values, lo_pct: float = 0.5, hi_pct: float = 99.5, pad: float = 0.15,
                  min_span: float = 1e-6) -> tuple[float, float]:
    """Axis limits on the bulk of the data: the lo/hi percentiles of the finite values, padded by
    pad of their span (at least min_span wide), so that a few spikes do not squash the rest."""
    v = np.concatenate([np.ravel(np.asarray(x, dtype=float)) for x in values]) if values else np.array([])
    v = v[np.isfinite(v)]
    if v.size == 0:
        return -1.0, 1.0
    lo, hi = np.percentile(v, [lo_pct, hi_pct])
    span = max(hi - lo, min_span)
    return float(lo - pad * span), float(hi + pad * span)


def symmetric_limit(values, pct: float = 98.0, scale: float = 1.0, floor: float = 0.0) -> float:
    """scale x the pct-th percentile of |values| (finite ones), at least floor; when that is 0,
    the largest |value|, else 1: a symmetric axis or colour scale that a few outliers do not set."""
    v = np.abs(np.concatenate([np.ravel(np.asarray(x, dtype=float)) for x in values])) if len(values) else np.array([])
    v = v[np.isfinite(v)]
    lim = scale * float(np.percentile(v, pct)) if v.size else 0.0
    if lim <= 0:
        lim = float(v.max()) if v.size and v.max() > 0 else 1.0
    return max(lim, floor)


def envelope(t: np.ndarray, y: np.ndarray, bins: int = 1500) -> tuple[np.ndarray, np.ndarray]:
    """(t, y) thinned for drawing: each of `bins` runs of samples becomes its minimum and its
    maximum, in time order, so the drawn line has the same extremes as the whole (a plot is
    ~1000 px wide; 30 000 samples a repetition take 2-3x longer to draw and look the same).
    Series with NaN, or short ones, are returned whole."""
    n = y.size
    if n <= 2 * bins or not np.isfinite(y).all():
        return t, y
    k = n // bins
    m = k * bins
    yb, tb = y[:m].reshape(bins, k), t[:m].reshape(bins, k)
    i0, i1 = yb.argmin(axis=1), yb.argmax(axis=1)
    lo, hi = np.minimum(i0, i1), np.maximum(i0, i1)
    r = np.arange(bins)
    tt = np.c_[tb[r, lo], tb[r, hi]].ravel()
    yy = np.c_[yb[r, lo], yb[r, hi]].ravel()
    return np.r_[tt, t[m:]], np.r_[yy, y[m:]]


def _save(fig, path: str, bbox: bool = False) -> str:
    """bbox: crop to what is drawn (an inset outside the axes, which tight_layout ignores)."""
    for ax in fig.axes:  # the data (clipped to the axes) need not be measured for the layout
        for art in list(ax.lines) + list(ax.collections) + list(ax.patches) + list(ax.images):
            art.set_in_layout(False)
    fig.tight_layout()
    fig.savefig(path, dpi=DPI, **({"bbox_inches": "tight", "pad_inches": 0.15} if bbox else {}))
    plt.close(fig)
    return path


def _rep_axes(n: int, height: float = 2.8):
    fig, axes = plt.subplots(n, 1, figsize=(9, 1.2 + height * n), sharex=True, squeeze=False)
    return fig, axes[:, 0]


def _rms_label(rows: list[dict], k: int, key: str, scale: float = 1.0, unit: str = "N") -> str:
    r = next((r for r in rows if r["index"] == k), None)
    v = r.get(key) if r else None
    return "" if v is None else f", RMS error {v * scale:.3f} {unit}"


def force_first_last(tr: Trace, rows: list[dict], path: str, title: str) -> str | None:
    show = _shown(rows)
    if not show:
        return None
    fig, axes = _rep_axes(len(show))
    lim_vals = []
    for ax, k in zip(axes, show):
        m = _track(tr, k)
        t = np.arange(int(m.sum())) / tr.tick_hz
        if tr.has_truth:
            ax.plot(*envelope(t, tr["fn_true"][m]), lw=0.6, color=C_TRUE, zorder=1, label="true contact force (plant)")
        ax.plot(*envelope(t, tr["fn"][m]), lw=0.6, color=C_MEAS, zorder=3, label="measured $f_n$")
        if np.any(tr["fn_cmd"][m] != tr["fn_ref"][m]):
            ax.plot(t, tr["fn_cmd"][m], lw=0.8, color=C_CMD, alpha=0.9, zorder=2, label="commanded (set-point + ILC)")
        ax.plot(t, tr["fn_ref"][m], "--", color=C_REF, lw=1.2, zorder=4, label="set-point $\\bar f_n$")
        lim_vals += [tr["fn"][m], tr["fn_ref"][m]]
        ax.set_ylabel("normal force [N]")
        ax.set_title(f"repetition {k}{_rms_label(rows, k, 'rms_fn')}", fontsize=9)
        ax.grid(True, alpha=0.3)
        ax.legend(loc="upper right", fontsize=7, ncol=2)
    lo, hi = robust_limits(lim_vals)
    for ax in axes:
        ax.set_ylim(lo, hi)
    axes[-1].set_xlabel("time since start of tracking [s]")
    fig.suptitle(f"{title}: measured normal force vs set-point, first and last repetition (cf. paper Fig. 9)",
                 fontsize=10)
    return _save(fig, path)


def force_error(tr: Trace, rows: list[dict], path: str, title: str) -> str | None:
    show = _shown(rows)
    if not show:
        return None
    fig, axes = _rep_axes(len(show))
    errs = [(tr["fn_ref"] - tr["fn"])[_track(tr, k)] for k in show]
    # symmetric, 1.3 x the 98th percentile of |error|: the bulk fills the axis, the transients at
    # corners and contact changes are clipped (and counted) instead of setting the scale
    lim = symmetric_limit(errs, 98.0, 1.3, 0.05)
    b, a = metrics.butter2(0.25, tr.tick_hz, "low")
    for ax, k, e in zip(axes, show, errs):
        t = np.arange(e.size) / tr.tick_hz
        ax.axhline(0.0, color="k", lw=0.8)
        ax.plot(*envelope(t, e), lw=0.4, color=C_MEAS, alpha=0.7, label="$\\bar f_n - f_n$ (raw)")
        if e.size:
            ax.plot(t, metrics.filt(b, a, e), lw=1.6, color=C_LP, label="low-pass 0.25 Hz (what the ILC can learn)")
        out = int(np.sum(np.abs(e) > lim))
        if out:
            ax.text(0.01, 0.04, f"{out} samples ({100.0 * out / e.size:.2f} %) beyond ±{lim:.2f} N, clipped",
                    transform=ax.transAxes, fontsize=7, color="0.3")
        ax.set_ylim(-lim, lim)
        ax.set_ylabel("force error [N]")
        ax.set_title(f"repetition {k}{_rms_label(rows, k, 'rms_fn')}"
                     f"{_rms_label(rows, k, 'rms_fn_lp').replace('RMS error', 'LP')}", fontsize=9)
        ax.grid(True, alpha=0.3)
        ax.legend(loc="upper right", fontsize=7)
    axes[-1].set_xlabel("time since start of tracking [s]")
    fig.suptitle(f"{title}: normal-force error (nominal set-point − measured)", fontsize=10)
    return _save(fig, path)


def velocity(tr: Trace, rows: list[dict], path: str, title: str) -> str | None:
    show = _shown(rows)
    if not show:
        return None
    fig, axes = _rep_axes(len(show), 2.4)
    vals = []
    for ax, k in zip(axes, show):
        m = _track(tr, k)
        t = np.arange(int(m.sum())) / tr.tick_hz
        ax.plot(*envelope(t, tr["vt"][m] * 1000.0), lw=0.5, color=C_MEAS, alpha=0.8, label="measured $v_t$")
        if m.any():
            b, a = metrics.butter2(1.0, tr.tick_hz, "low")
            ax.plot(t, metrics.filt(b, a, tr["vt"][m]) * 1000.0, lw=1.4, color=C_LP, label="low-pass 1 Hz")
        ax.plot(t, tr["vt_ref"][m] * 1000.0, "--", color=C_REF, lw=1.2, label="set-point $\\bar v_t$")
        vals += [tr["vt"][m] * 1000.0, tr["vt_ref"][m] * 1000.0]
        ax.set_ylabel("tangential velocity [mm/s]")
        ax.set_title(f"repetition {k}{_rms_label(rows, k, 'rms_vt', 1000.0, 'mm/s')}", fontsize=9)
        ax.grid(True, alpha=0.3)
        ax.legend(loc="upper right", fontsize=7)
    lo, hi = robust_limits(vals, min_span=0.5)
    for ax in axes:
        ax.set_ylim(lo, hi)
    axes[-1].set_xlabel("time since start of tracking [s]")
    fig.suptitle(f"{title}: tangential velocity vs set-point", fontsize=10)
    return _save(fig, path)


def _filleted(points: list, f: float, n: int = 8) -> list:
    """A polygon's corners rounded with radius f (each corner replaced by an arc of n+1 points
    tangent to both edges; convex and concave alike), as the plant's part is."""
    if f <= 0:
        return points
    p = np.asarray(points, dtype=float)
    out = []
    for i in range(len(p)):
        a, b, c = p[i - 1], p[i], p[(i + 1) % len(p)]
        u1, u2 = (a - b) / np.linalg.norm(a - b), (c - b) / np.linalg.norm(c - b)
        half = 0.5 * math.acos(float(np.clip(np.dot(u1, u2), -1.0, 1.0)))
        if half < 1e-6 or half > math.pi / 2 - 1e-9:  # a spike or a straight 'corner'
            out.append(b.tolist())
            continue
        d = min(f / math.tan(half), 0.5 * np.linalg.norm(a - b), 0.5 * np.linalg.norm(c - b))
        r = d * math.tan(half)
        bis = (u1 + u2) / np.linalg.norm(u1 + u2) if np.linalg.norm(u1 + u2) > 1e-12 else np.array([-u1[1], u1[0]])
        ctr = b + bis * (r / math.sin(half))
        p1, p2 = b + u1 * d, b + u2 * d
        t1, t2 = math.atan2(*(p1 - ctr)[::-1]), math.atan2(*(p2 - ctr)[::-1])
        dt = (t2 - t1 + math.pi) % (2 * math.pi) - math.pi  # the short way round
        out += [(ctr + r * np.array([math.cos(t1 + dt * k / n), math.sin(t1 + dt * k / n)])).tolist()
                for k in range(n + 1)]
    return out


def outline_xy(wp: dict) -> np.ndarray | None:
    """The workpiece outline in frame 0 [m], closed (last point = first), polygon corners rounded
    by the part's fillet: A-F from the plant's .wp files, user outlines from the scenario; None
    for an MJCF workpiece."""
    try:
        o = workpiece.outline_of(wp)
        if o["kind"] == "polygon" and o.get("fillet_mm", 0.0) > 0:
            o = dict(o, points_mm=_filleted(o["points_mm"], float(o["fillet_mm"])))
        pts = workpiece.outline_world_m(o)
    except (workpiece.WorkpieceError, KeyError, TypeError, ValueError, ZeroDivisionError):
        return None
    a = np.array(pts + pts[:1], dtype=float)
    return a if a.ndim == 2 and len(a) > 2 else None


def path_over_workpiece(tr: Trace, rows: list[dict], wp: dict, path: str, title: str) -> str | None:
    if len(tr) == 0:
        return None
    fig, ax = plt.subplots(figsize=(9, 7))
    ol = outline_xy(wp)
    show = _shown(rows)
    track = np.zeros(len(tr), dtype=bool)
    for k in show:
        track |= _track(tr, k)
    if ol is not None:
        ax.fill(ol[:, 0], ol[:, 1], color="0.88", ec="0.25", lw=1.2, zorder=1,
                label=f"workpiece {wp['name']} (sim/models/workpieces/{wp['name']}.wp)" if wp.get("name")
                else "workpiece (the scenario's outline)")
    if tr.has_truth:
        ok = track & np.isfinite(tr["x_true"])
        ax.plot(tr["x_true"][ok], tr["y_true"][ok], ".", ms=0.6, color="0.55", zorder=2,
                label="true ball centre (plant)")
    ax.plot(tr["x"], tr["y"], lw=0.4, color="C7", alpha=0.5, zorder=2, label="whole session (FK)")
    if show:
        m = _track(tr, show[0])
        ax.plot(tr["x"][m], tr["y"][m], lw=1.0, color="C0", zorder=3, label=f"tracking, repetition {show[0]}")
        m = _track(tr, show[-1])
        e = (tr["fn_ref"] - tr["fn"])[m]
        lim = symmetric_limit([e], 99.0, floor=0.05)
        xy = np.c_[tr["x"][m], tr["y"][m]][::5]
        ax.plot(xy[:, 0], xy[:, 1], lw=4.2, color="k", zorder=4, solid_capstyle="round")
        lc = LineCollection(np.stack([xy[:-1], xy[1:]], axis=1), cmap="coolwarm", zorder=5, lw=3.0,
                            label=f"tracking, repetition {show[-1]}, coloured by its force error")
        lc.set_array(e[::5][:-1])
        lc.set_clim(-lim, lim)
        ax.add_collection(lc)
        fig.colorbar(lc, ax=ax, shrink=0.55, anchor=(0.0, 1.0), extend="both",
                     label=f"force error $\\bar f_n - f_n$ [N], repetition {show[-1]} (±P99)")
    # zoom on the part and the tracked path
    xs = [tr["x"][track], tr["y"][track]]
    if ol is not None:
        xs = [np.r_[xs[0], ol[:, 0]], np.r_[xs[1], ol[:, 1]]]
    if xs[0].size == 0:
        xs = [tr["x"], tr["y"]]
    x0, x1, y0, y1 = np.nanmin(xs[0]), np.nanmax(xs[0]), np.nanmin(xs[1]), np.nanmax(xs[1])
    span = max(x1 - x0, y1 - y0, 0.01)
    cx, cy = (x0 + x1) / 2, (y0 + y1) / 2
    half = 0.5 * span * 1.15
    ax.set_xlim(cx - half, cx + half)
    ax.set_ylim(cy - half, cy + half)
    ax.set_aspect("equal", adjustable="box")
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize=7, loc="upper left", markerscale=4)
    # the workspace, small: where the part is relative to the robot base
    # beside the plot, under the colour bar: over the plot it would hide a corner of the part
    ins = ax.inset_axes([1.04, 0.0, 0.36, 0.36])
    if ol is not None:
        ins.fill(ol[:, 0], ol[:, 1], color="0.7")
    ins.plot(tr["x"], tr["y"], lw=0.4, color="C7")
    ins.plot([0], [0], "k+", ms=8)
    ins.add_patch(plt.Rectangle((cx - half, cy - half), 2 * half, 2 * half, fill=False, ec="C3", lw=0.8))
    ins.set_aspect("equal", adjustable="datalim")
    ins.set_xticks([])
    ins.set_yticks([])
    ins.set_title("workspace (+ = base)", fontsize=6)
    ax.set_title(f"{title}: probe path on the part", fontsize=10)
    return _save(fig, path, bbox=True)


def rms_vs_repetition(rows: list[dict], path: str, title: str) -> str | None:
    done = [r for r in rows if r["complete"]]
    if not done:
        return None
    k = np.array([r["index"] for r in done])
    fig, ax = plt.subplots(figsize=(max(6.0, 2.0 + 0.7 * len(k)), 4.5))
    w = 0.27
    for off, (key, lab, col) in zip((-w, 0.0, w), (("rms_fn", "raw", "C0"), ("rms_fn_lp", "low-pass 0.25 Hz", "C3"),
                                                  ("rms_fn_hp", "high-pass 0.25 Hz", "C2"))):
        v = np.array([r[key] if r[key] is not None else np.nan for r in done])
        bars = ax.bar(k + off, v, w, label=lab, color=col)
        if key == "rms_fn":
            ax.bar_label(bars, fmt="%.3f", fontsize=7, padding=1)
    floor = [r["rms_fn_sensor"] for r in done if r["rms_fn_sensor"] is not None]
    if floor:
        ax.axhline(float(np.mean(floor)), color="k", ls=":", label="sensor noise floor (measured − true)")
    ax.set_xlabel("repetition")
    ax.set_ylabel("RMS normal-force error [N]")
    ax.set_xticks(k)
    ax.set_ylim(bottom=0)
    ax.grid(True, axis="y", alpha=0.3)
    ax.legend(fontsize=8)
    ax.set_title(f"{title}: RMS normal-force error per repetition (cf. paper Fig. 10)", fontsize=10)
    return _save(fig, path)


def ilc_heatmap(tr: Trace, rows: list[dict], path: str, title: str,
                q2_range: tuple[float, float] = (math.radians(10.0), math.radians(165.0))) -> str | None:
    """The ILC correction applied in the last repetition, binned on the paper's (q2, theta_r) grid.

    This is what the table returned along the path (fn_cmd - fn_ref), not a dump of the
    firmware's storage: the same cells, seen through the telemetry.  The colour scale is
    symmetric, ±(98th percentile of |correction| over the visited cells): a few extreme cells
    saturate (the colour bar's arrows) instead of washing out the rest.
    """
    done = [r["index"] for r in rows if r["complete"]]
    if not done:
        return None
    m = _track(tr, done[-1])
    if not m.any():
        return None
    corr = (tr["fn_cmd"] - tr["fn_ref"])[m]
    q2 = tr["q2"][m]
    thr = np.mod(tr["theta"][m] - tr["q1"][m], 2 * math.pi)
    lo, hi = q2_range
    i = np.clip(((q2 - lo) / (hi - lo) * ILC_N1).astype(int), 0, ILC_N1 - 1)
    j = np.clip((thr / (2 * math.pi) * ILC_N2).astype(int), 0, ILC_N2 - 1)
    s = np.zeros((ILC_N1, ILC_N2))
    n = np.zeros((ILC_N1, ILC_N2))
    np.add.at(s, (i, j), corr)
    np.add.at(n, (i, j), 1.0)
    img = np.where(n > 0, s / np.maximum(n, 1), np.nan)
    # zoom on the visited band (with a margin) so the cells are visible
    vi, vj = np.nonzero(n)
    i0, i1 = max(vi.min() - 10, 0), min(vi.max() + 11, ILC_N1)
    j0, j1 = max(vj.min() - 10, 0), min(vj.max() + 11, ILC_N2)
    sub = img[i0:i1, j0:j1]
    fig, ax = plt.subplots(figsize=(7.5, 5))
    dq = (hi - lo) / ILC_N1
    ext = [math.degrees(j0 * 2 * math.pi / ILC_N2), math.degrees(j1 * 2 * math.pi / ILC_N2),
           math.degrees(lo + i0 * dq), math.degrees(lo + i1 * dq)]
    lim = symmetric_limit([sub], 98.0)
    cmap = plt.get_cmap("coolwarm").with_extremes(bad="white")
    im = ax.imshow(sub, origin="lower", aspect="auto", extent=ext, cmap=cmap, vmin=-lim, vmax=lim,
                   interpolation="nearest")
    fig.colorbar(im, ax=ax, extend="both", label=f"ILC set-point correction [N] (±P98 = ±{lim:.2f} N)")
    ax.set_xlabel("θr = θ − q1 [deg]")
    ax.set_ylabel("q2 [deg]")
    ax.set_title(f"{title}: learned ILC correction on the (q2, θr) grid, repetition {done[-1]} "
                 f"(cf. paper Fig. 5)", fontsize=9)
    return _save(fig, path)


def all_plots(tr: Trace, rows: list[dict], wp: dict, outdir: str, title: str,
              q2_range_deg: tuple[float, float] = (10.0, 165.0)) -> dict[str, str]:
    """The plots that have data, as {report.json files key: file name} (PLOT_FILES' order).
    q2_range_deg: the ILC grid's q2 interval (the firmware's q2_min, q2_max)."""
    q2r = (math.radians(q2_range_deg[0]), math.radians(q2_range_deg[1]))
    make = {"plot_force": lambda p: force_first_last(tr, rows, p, title),
            "plot_error": lambda p: force_error(tr, rows, p, title),
            "plot_velocity": lambda p: velocity(tr, rows, p, title),
            "plot_path": lambda p: path_over_workpiece(tr, rows, wp, p, title),
            "plot_rms": lambda p: rms_vs_repetition(rows, p, title),
            "plot_ilc": lambda p: ilc_heatmap(tr, rows, p, title, q2r)}
    out = {}
    for key, name in PLOT_FILES:
        p = os.path.join(outdir, name)
        if make[key](p):
            out[key] = name
        elif os.path.exists(p):
            os.remove(p)  # a re-analysis must not leave a stale plot beside the new report
    return out
