"""Session plots (matplotlib, Agg): the paper's Fig. 9, Fig. 10 and Fig. 5, and the path."""
from __future__ import annotations

import math
import os

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from .trace import PHASE_TRACK, Trace  # noqa: E402

# the ILC grid of the paper (§IV-B): N1 intervals over q2, N2 over 2*pi of theta_r
ILC_N1, ILC_N2 = 700, 360


def _track(tr: Trace, rep: int) -> np.ndarray:
    return (tr["rep"] == rep) & (tr["phase"] == PHASE_TRACK)


def force_first_last(tr: Trace, rows: list[dict], path: str, title: str) -> str | None:
    done = [r["index"] for r in rows if r["complete"]]
    if not done:
        return None
    first, last = done[0], done[-1]
    show = (first, last) if last != first else (first,)
    fig, axes = plt.subplots(len(show), 1, figsize=(9, 3 + 3 * len(show)), sharex=True, sharey=True,
                             squeeze=False)
    axes = axes[:, 0]
    for ax, k in zip(axes, show):
        m = _track(tr, k)
        t = (np.arange(int(m.sum())) / tr.tick_hz)
        ax.plot(t, tr["fn"][m], lw=0.6, label="measured $f_n$")
        ax.plot(t, tr["fn_ref"][m], "k--", lw=1.0, label="set-point $\\bar f_n$")
        if np.any(tr["fn_cmd"][m] != tr["fn_ref"][m]):
            ax.plot(t, tr["fn_cmd"][m], lw=0.8, alpha=0.8, label="commanded (ILC)")
        if tr.has_truth:
            ax.plot(t, tr["fn_true"][m], lw=0.5, alpha=0.6, label="true contact force")
        ax.set_ylabel("normal force [N]")
        ax.set_title(f"repetition {k}")
        ax.grid(True, alpha=0.3)
        ax.legend(loc="upper right", fontsize=7)
    axes[-1].set_xlabel("time since start of tracking [s]")
    fig.suptitle(f"{title}: normal force, first and last repetition (cf. paper Fig. 9)")
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def rms_vs_repetition(rows: list[dict], path: str, title: str) -> str | None:
    done = [r for r in rows if r["complete"]]
    if not done:
        return None
    k = [r["index"] for r in done]
    fig, ax = plt.subplots(figsize=(7, 4.5))
    for key, lab, sty in (("rms_fn", "raw", "o-"), ("rms_fn_lp", "low-pass 0.25 Hz", "s-"),
                          ("rms_fn_hp", "high-pass 0.25 Hz", "^-")):
        ax.plot(k, [r[key] for r in done], sty, label=lab)
    floor = [r["rms_fn_sensor"] for r in done if r["rms_fn_sensor"] is not None]
    if floor:
        ax.axhline(float(np.mean(floor)), color="gray", ls=":", label="sensor noise floor")
    ax.set_xlabel("repetition")
    ax.set_ylabel("RMS normal-force error [N]")
    ax.set_xticks(k)
    ax.set_ylim(bottom=0)
    ax.grid(True, alpha=0.3)
    ax.legend()
    ax.set_title(f"{title}: RMS normal-force error vs repetition (cf. paper Fig. 10)", fontsize=10)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def _outline_xy(wp: dict) -> np.ndarray | None:
    ol = wp.get("outline")
    if not ol:
        return None
    if ol["kind"] == "circle":
        a = np.linspace(0, 2 * math.pi, 200)
        pts = np.c_[ol["radius_mm"] * np.cos(a), ol["radius_mm"] * np.sin(a)]
    elif ol["kind"] == "ellipse":
        a = np.linspace(0, 2 * math.pi, 200)
        pts = np.c_[ol["a_mm"] * np.cos(a), ol["b_mm"] * np.sin(a)]
    else:
        pts = np.array(ol["points_mm"] + [ol["points_mm"][0]], dtype=float)
    phi = math.radians(wp.get("phi_deg") or 0.0)
    c, s = math.cos(phi), math.sin(phi)
    rot = pts @ np.array([[c, s], [-s, c]])
    return (rot + np.array([wp["x_mm"], wp["y_mm"]])) / 1000.0


def path_over_workpiece(tr: Trace, rows: list[dict], wp: dict, path: str, title: str) -> str | None:
    if len(tr) == 0:
        return None
    fig, ax = plt.subplots(figsize=(6.5, 6.5))
    ol = _outline_xy(wp)
    if ol is not None:
        ax.fill(ol[:, 0], ol[:, 1], color="0.85", ec="0.4", label="workpiece (scenario outline)")
    if tr.has_truth:
        ok = np.isfinite(tr["x_true"])
        ax.plot(tr["x_true"][ok], tr["y_true"][ok], ".", ms=0.5, color="0.5", label="true probe position")
    ax.plot(tr["x"], tr["y"], lw=0.4, color="C7", alpha=0.6, label="whole session (FK)")
    done = [r["index"] for r in rows if r["complete"]]
    for k, col in zip((done[:1] + done[-1:]) if done else [], ("C0", "C3")):
        m = _track(tr, k)
        ax.plot(tr["x"][m], tr["y"][m], lw=1.0, color=col, label=f"tracking, repetition {k}")
    ax.plot([0], [0], "k+", ms=12, label="robot base")
    ax.set_aspect("equal", adjustable="datalim")
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize=7, loc="best")
    ax.set_title(f"{title}: probe path", fontsize=10)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def ilc_heatmap(tr: Trace, rows: list[dict], path: str, title: str,
                q2_range: tuple[float, float] = (math.radians(10.0), math.radians(165.0))) -> str | None:
    """The ILC correction applied in the last repetition, binned on the paper's (q2, theta_r) grid.

    This is what the table returned along the path (fn_cmd - fn_ref), not a dump of the
    firmware's storage: the same cells, seen through the telemetry.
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
    fig, ax = plt.subplots(figsize=(7, 5))
    dq = (hi - lo) / ILC_N1
    ext = [math.degrees(j0 * 2 * math.pi / ILC_N2), math.degrees(j1 * 2 * math.pi / ILC_N2),
           math.degrees(lo + i0 * dq), math.degrees(lo + i1 * dq)]
    lim = float(np.nanmax(np.abs(sub))) if np.isfinite(sub).any() else 1.0
    im = ax.imshow(sub, origin="lower", aspect="auto", extent=ext, cmap="coolwarm",
                   vmin=-lim or -1, vmax=lim or 1, interpolation="nearest")
    fig.colorbar(im, ax=ax, label="ILC set-point correction [N]")
    ax.set_xlabel("θr = θ − q1 [deg]")
    ax.set_ylabel("q2 [deg]")
    ax.set_title(f"{title}: learned ILC correction on the (q2, θr) grid, repetition {done[-1]} "
                 f"(cf. paper Fig. 5)", fontsize=9)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def all_plots(tr: Trace, rows: list[dict], wp: dict, outdir: str, title: str,
              q2_range_deg: tuple[float, float] = (10.0, 165.0)) -> dict[str, str]:
    """q2_range_deg: the ILC grid's q2 interval (the firmware's q2_min, q2_max)."""
    out = {}
    q2r = (math.radians(q2_range_deg[0]), math.radians(q2_range_deg[1]))
    for key, fn in (("plot_force", lambda p: force_first_last(tr, rows, p, title)),
                    ("plot_rms", lambda p: rms_vs_repetition(rows, p, title)),
                    ("plot_path", lambda p: path_over_workpiece(tr, rows, wp, p, title)),
                    ("plot_ilc", lambda p: ilc_heatmap(tr, rows, p, title, q2r))):
        name = {"plot_force": "force_first_last.png", "plot_rms": "rms_vs_repetition.png",
                "plot_path": "path.png", "plot_ilc": "ilc_table.png"}[key]
        p = fn(os.path.join(outdir, name))
        if p:
            out[key] = name
    return out
