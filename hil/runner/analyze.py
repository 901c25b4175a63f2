"""From a session trace to per-repetition figures and pass/fail checks."""
from __future__ import annotations

import math

import numpy as np

from . import metrics
from .trace import COUNTERS, PHASE_TRACK, Trace


def repetition_rows(tr: Trace, expected: int | None = None) -> list[dict]:
    """One dict per repetition found in the trace (index, figures, faults, counters)."""
    rows = []
    reps = tr.repetitions()
    if expected is not None:
        reps = sorted(set(reps) | set(range(1, expected + 1))) if reps else list(range(1, expected + 1))
    for k in reps:
        in_rep = tr["rep"] == k
        idx = np.flatnonzero(in_rep)
        track = in_rep & (tr["phase"] == PHASE_TRACK)
        row: dict = {"index": k, "complete": bool(idx.size and track.any())}
        if track.any():
            m = metrics.repetition_metrics(tr["fn"][track], tr["fn_ref"][track], tr["vt"][track],
                                           tr["vt_ref"][track], tr.tick_hz)
        else:
            m = {k2: None for k2 in ("rms_fn", "rms_fn_lp", "rms_fn_hp", "rms_vt", "peak_fn",
                                     "mean_fn_error")} | {"track_time_s": 0.0}
        row.update(m)
        # peak over the whole repetition (approach impact included) for the safety view
        row["peak_fn_all"] = float(np.max(np.abs(tr["fn"][in_rep]))) if idx.size else None
        if idx.size and tr.has_truth and track.any():
            ft = tr["fn_true"][track]
            ok = np.isfinite(ft)
            # the sensor chain's own error (noise + quantisation + DSP lag): the floor under rms_fn
            row["rms_fn_sensor"] = metrics.rms((tr["fn"][track] - ft)[ok]) if ok.any() else None
            row["rms_fn_true"] = metrics.rms((tr["fn_ref"][track] - ft)[ok]) if ok.any() else None
        else:
            row["rms_fn_sensor"] = None
            row["rms_fn_true"] = None
        for c in COUNTERS:
            # counters are cumulative from 0 at process start: a repetition counts from the
            # tick before its first one
            if idx.size == 0:
                row[c] = 0
                continue
            base = int(tr[c][idx[0] - 1]) if idx[0] > 0 else 0
            row[c] = int(tr[c][idx[-1]]) - base
        f = tr["fault"][idx] if idx.size else np.array([], dtype=np.int64)
        row["faults"] = sorted({int(v) for v in f if v != 0})
        row["ilc_correction_rms"] = (metrics.rms((tr["fn_cmd"] - tr["fn_ref"])[track])
                                     if track.any() else None)
        rows.append(row)
    return rows


def _ratio(a, b):
    if a is None or b is None or b == 0 or not math.isfinite(a) or not math.isfinite(b):
        return None
    return a / b


def summary(rows: list[dict]) -> dict:
    done = [r for r in rows if r["complete"]]
    if not done:
        return {"repetitions_complete": 0}
    first, last = done[0], done[-1]
    s = {"repetitions_complete": len(done), "first": first["index"], "last": last["index"]}
    for k in ("rms_fn", "rms_fn_lp", "rms_fn_hp", "rms_vt"):
        s[f"{k}_first"] = first[k]
        s[f"{k}_last"] = last[k]
        s[f"{k}_ratio"] = _ratio(last[k], first[k])
    s["peak_fn_max"] = max(r["peak_fn"] for r in done)
    return s


def checks(rows: list[dict], limits: dict, failure: dict | None, totals: dict,
           expected_reps: int) -> list[dict]:
    """The pass/fail checks of a session.  Each: name, value, limit, passed, what."""
    out = []

    def add(name, value, limit, passed, what):
        out.append({"name": name, "value": value, "limit": limit, "passed": bool(passed), "what": what})

    s = summary(rows)
    ilc = totals.get("ilc_table") or {}
    if ilc.get("refused"):
        # the scenario asked to start from a table; the firmware refused it and learned from
        # zero: not the session that was asked for, whatever else it shows
        add("ilc_table", "; ".join(ilc["refused"]), "loaded", False,
            "the requested starting ILC table was loaded")
    expect = limits.get("expect_failure")
    if expect is not None:
        got = failure["process"] if failure else None
        add("expect_failure", got, expect, got == expect,
            f"the session ends because the {expect} process failed")
        return out
    add("processes", failure["reason"] if failure else "ok", "ok", failure is None,
        "both processes ran and exited 0")
    add("repetitions", s.get("repetitions_complete", 0), expected_reps,
        s.get("repetitions_complete", 0) == expected_reps, "every repetition reached its tracking phase")
    add("telemetry_gaps", totals["telemetry_gaps"], 0, totals["telemetry_gaps"] == 0,
        "the telemetry log has a row for every tick")
    if not limits.get("faults_allowed"):
        fl = sorted({f for r in rows for f in r["faults"]})
        add("faults", fl, [], not fl, "no fault latched")
    for key, col, what in (
            ("max_rms_fn_last_n", "rms_fn_last", "raw RMS normal-force error at the last repetition [N]"),
            ("max_rms_fn_ratio", "rms_fn_ratio", "raw RMS normal-force error, last/first"),
            ("max_rms_fn_lp_ratio", "rms_fn_lp_ratio", "low-pass RMS normal-force error, last/first"),
            ("max_rms_vt_ratio", "rms_vt_ratio", "tangential-velocity RMS error, last/first"),
            ("max_peak_fn_n", "peak_fn_max", "peak normal force while tracking [N]")):
        lim = limits.get(key)
        if lim is not None:
            v = s.get(col)
            add(key, v, lim, v is not None and v <= lim, what)
    if limits.get("max_rms_vt_mm_s") is not None:
        v = s.get("rms_vt_last")
        v = None if v is None else v * 1000.0
        add("max_rms_vt_mm_s", v, limits["max_rms_vt_mm_s"], v is not None and v <= limits["max_rms_vt_mm_s"],
            "tangential-velocity RMS error at the last repetition [mm/s]")
    for key, col, what in (("max_frames_lost", "frames_lost", "frames lost over the session"),
                           ("max_deadline_misses", "deadline_misses", "deadline misses over the session")):
        lim = limits.get(key)
        if lim is not None:
            add(key, totals[col], lim, totals[col] <= lim, what)
    rt = totals.get("realtime") or {}
    if rt.get("deadline_misses_log") is not None:
        # the telemetry's count and the firmware's own must be the same number (issue 18)
        add("deadline_misses_log", totals["deadline_misses"], rt["deadline_misses_log"],
            totals["deadline_misses"] == rt["deadline_misses_log"],
            "deadline misses in the telemetry = in the firmware's log")
    for key, col, what in (("min_crc_errors", "crc_errors", "bad-CRC frames detected"),
                           ("min_stale_frames", "stale_frames", "sensor samples missing at their deadline"),
                           ("min_alive_errors", "alive_errors", "frames with a repeated alive counter detected")):
        lim = limits.get(key)
        if lim is not None:
            add(key, totals[col], lim, totals[col] >= lim, what)
    return out


def totals(tr: Trace) -> dict:
    # cumulative counters start at 0 when the processes start: the session total is the last value
    t = {c: (int(tr[c][-1]) if len(tr) else 0) for c in COUNTERS}
    t["telemetry_gaps"] = tr.tick_gaps()
    t["ticks"] = len(tr)
    return t
