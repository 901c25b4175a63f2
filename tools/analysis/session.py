"""A session's telemetry as arrays, split into repetitions of tracking, and the analyses of
tools.analysis (formerly the lab scripts of tools/tuning, docs/tuning.md)."""
import numpy as np

from hil.facts import PHASE_TRACK as TRACK  # ctl_phase_t: tracking (firmware/facts/phases.csv)
from hil.runner import export, ilcfloor, metrics

BANDS = [(0, .25), (.25, 1), (1, 3), (3, 10), (10, 30), (30, 100), (100, 500)]  # [Hz]
nearest = ilcfloor.nearest  # one copy: hil/runner/ilcfloor.py


class AnalysisError(Exception):
    """A session that lacks what an analysis needs (exit 1)."""


def load(folder):
    """The decoded telemetry_t rows of a session folder (export.ExportError names what is wrong)."""
    tel, _truth = export.session_arrays(folder)
    return tel


def reps(a):
    """{repetition: indices of its tracking ticks}, repetitions with tracking only."""
    out = {}
    for r in sorted(set(a['rep'].tolist())):
        idx = np.flatnonzero((a['rep'] == r) & (a['phase'] == TRACK))
        if len(idx):
            out[r] = idx
    return out


def error(a):
    """The normal-force error against the nominal set-point (the set-point without the ILC's
    correction), as the paper's metric counts it [N]."""
    return (a['fn_ref'] - a['fn_ilc']) - a['fn']


def filtfilt(b, a, x):
    y = metrics.filt(b, a, x)
    return metrics.filt(b, a, y[::-1])[::-1]


def rep_rows(a, R):
    """One dict per repetition (see `reps` in __main__'s usage)."""
    e_all = error(a)
    bl, al = metrics.butter2(0.25, 1000, 'low')
    bh, ah = metrics.butter2(0.25, 1000, 'high')
    rows = []
    for r, idx in R.items():
        e = e_all[idx]
        E = np.abs(np.fft.rfft(e - e.mean())) ** 2
        f = np.fft.rfftfreq(len(e), 1e-3)
        tot = E.sum() or 1.0
        rows.append({
            'rep': r, 'n': len(idx), 'rms': metrics.rms(e), 'lp': metrics.rms(metrics.filt(bl, al, e)),
            'hp': metrics.rms(metrics.filt(bh, ah, e)), 'mean': float(e.mean()),
            'vt_mm_s': metrics.rms(a['vt_ref'][idx] - a['vt'][idx]) * 1e3,
            'ilc_rms': metrics.rms(a['fn_ilc'][idx]),
            'peak_hz': float(f[np.argmax(E * (f > 0.5))]) if len(f) > 1 else 0.0,
            'bands': [(lo, hi, 100.0 * E[(f >= lo) & (f < hi)].sum() / tot) for lo, hi in BANDS],
            'q2_deg': float(np.degrees(a['q'][idx[0], 1])), 'theta_deg': float(np.degrees(a['theta_r'][idx[0]])),
            'x_mm': float(a['x'][idx[0]] * 1e3), 'y_mm': float(a['y'][idx[0]] * 1e3)})
    return rows


def repeatability(a, R, cut=(0.25, 1, 3, 10, 1000)):
    """Pairs of repetitions k -> k+1, each point of k+1 paired with the nearest point of k's
    path: [k, k+1, median offset mm, (fc, corr, rms, repeatable, non-repeatable) per cut-off]."""
    e_all = error(a)
    keys = list(R)
    res = []
    for k0, k1 in zip(keys, keys[1:]):
        i0, i1 = R[k0], R[k1]
        dist, nn = nearest(a['x'][i0], a['y'][i0], a['x'][i1], a['y'][i1])
        row = [k0, k1, float(np.median(dist) * 1e3)]
        for fc in cut:
            e0, e1 = e_all[i0], e_all[i1]
            if fc < 500:
                b, aa = metrics.butter2(fc, 1000, 'low')
                e0, e1 = filtfilt(b, aa, e0), filtfilt(b, aa, e1)  # zero phase: no position skew
            x, y = e0[nn], e1
            nr = metrics.rms(y - x) / np.sqrt(2)  # non-repeatable: independent between repetitions
            rr = np.sqrt(max(metrics.rms((x + y) / 2) ** 2 - nr ** 2 / 2, 0.0))
            row.append((fc, float(np.corrcoef(x, y)[0, 1]), metrics.rms(y), rr, nr))
        res.append(row)
    return res


def lag(a, R, rep):
    """(rows [(tau, corr, gain)], best row, rms du) of the change of fn against the change of
    the correction, repetition rep against rep-1 at the same place."""
    if rep not in R or rep - 1 not in R:
        raise AnalysisError(f"repetitions {rep - 1} and {rep} needed, the session has {sorted(R)}")
    i0, i1 = R[rep - 1], R[rep]
    _, nn = nearest(a['x'][i0], a['y'][i0], a['x'][i1], a['y'][i1])
    du = a['fn_ilc'][i1] - a['fn_ilc'][i0][nn]
    dfn = a['fn'][i1] - a['fn'][i0][nn]
    if not np.any(du):
        raise AnalysisError(f"the ILC correction did not change between repetitions {rep - 1} and {rep}")
    rows = []
    for tau in range(0, min(151, len(du) - 10), 5):
        x = du[:len(du) - tau] if tau else du
        y = dfn[tau:]
        ok = np.isfinite(x) & np.isfinite(y)
        rows.append((tau, float(np.corrcoef(x[ok], y[ok])[0, 1]), float(np.dot(x[ok], y[ok]) / np.dot(x[ok], x[ok]))))
    return rows, max(rows, key=lambda r: r[1]), metrics.rms(du)


def learning(a, R, fc=3.0):
    """Per pair k -> k+1: (k, k+1, median offset mm, corr(du, LP e_k), slope, rms u_{k+1}, start distance mm)."""
    e = error(a)
    b, aa = metrics.butter2(fc, 1000, 'low')
    keys = list(R)
    out = []
    for k0, k1 in zip(keys, keys[1:]):
        i0, i1 = R[k0], R[k1]
        dist, nn = nearest(a['x'][i0], a['y'][i0], a['x'][i1], a['y'][i1])
        du = a['fn_ilc'][i1] - a['fn_ilc'][i0][nn]
        ek = filtfilt(b, aa, e[i0])[nn]
        ok = a['fn'][i1] > 5
        if ok.sum() < 3 or not np.any(du[ok]):
            c, slope = float('nan'), 0.0
        else:
            c = float(np.corrcoef(du[ok], ek[ok])[0, 1])
            slope = float(np.polyfit(ek[ok], du[ok], 1)[0])
        out.append((k0, k1, float(np.median(dist) * 1e3), c, slope, metrics.rms(a['fn_ilc'][i1]),
                    float(np.hypot(a['x'][i1[0]] - a['x'][i0[0]], a['y'][i1[0]] - a['y'][i0[0]]) * 1e3)))
    return out
