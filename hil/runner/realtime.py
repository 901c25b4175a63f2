"""The real-time part of a session's report (docs/realtime.md): what each process asked the
system for (SCHED_FIFO and its priority, locked memory, the CPU) and what it was granted, and
why not; the wake-up latency of every firmware tick against its ideal instant (from the
telemetry's jitter_us) and of every SYNC's arrival at the plant (the plant's log); the deadline
misses, from the telemetry and from the firmware's own log (they must agree).

The processes print (hil/rt/rtsched.h):
  <prog>: realtime: requested policy=P priority=N mlock=0|1 cpu=C; granted policy=... [; not granted: WHY]
  <prog>: wake-up latency: n=N p50_us=A p99_us=B max_us=C late=L      (scara-fc)
  <prog>: SYNC latency: n=N p50_us=A p99_us=B max_us=C late=L         (scara-plant)
and scara-fc's last line "...; deadline misses N, max jitter X us".
"""
from __future__ import annotations

import os
import re

import numpy as np

MISS_DEFINITION = ("a tick misses its deadline when its Drive_Command is handed to the transport after "
                   "the ideal instant of the next SYNC (t0 + (k+1) x tick_us): the drives then apply it a "
                   "tick late; counted in that tick's own telemetry record")
LATENCY_DEFINITION = ("firmware: wake-up of tick k minus its ideal instant t0 + k x tick_us "
                      "(clock_nanosleep TIMER_ABSTIME on CLOCK_MONOTONIC); plant: arrival of SYNC k minus "
                      "the same ideal instant (t0 on a whole millisecond of CLOCK_MONOTONIC), i.e. the "
                      "firmware's wake-up latency plus the transport")

_GRANT = re.compile(r"^(scara-fc|scara-plant): realtime: requested (?P<req>[^;]*); granted (?P<got>[^;]*)"
                    r"(?:; not granted: (?P<why>.*))?$", re.M)
_LAT = re.compile(r"^(scara-fc|scara-plant): (wake-up latency|SYNC latency): (?P<kv>n=.*)$", re.M)
_MISSES = re.compile(r"^scara-fc: .*; deadline misses (\d+), max jitter", re.M)
_ROLE = {"scara-fc": "firmware", "scara-plant": "plant"}


def _kv(text: str) -> dict:
    out = {}
    for k, v in re.findall(r"(\w+)=(\S+)", text):
        try:
            out[k] = int(v)
        except ValueError:
            out[k] = v
    return out


def _sched(kv: dict) -> dict:
    return {"policy": kv.get("policy"), "priority": kv.get("priority"),
            "mlock": bool(kv.get("mlock")), "cpu": None if kv.get("cpu", -1) < 0 else kv.get("cpu")}


def _logs(out: str) -> str:
    text = ""
    for role in ("firmware", "plant", "sil"):
        try:
            with open(os.path.join(out, f"{role}.log"), encoding="utf-8", errors="replace") as fh:
                text += fh.read()
        except OSError:
            pass
    return text


def stats(values) -> dict:
    """n, p50, p99, max [µs] of latency samples (NaN dropped); the quantile is the smallest sample
    with at least q·n samples at or below it (as hil_lat_quantile)."""
    v = np.asarray(values, dtype=float)
    v = v[np.isfinite(v)]
    if v.size == 0:
        return {"n": 0, "p50_us": None, "p99_us": None, "max_us": None}
    return {"n": int(v.size), "p50_us": float(np.quantile(v, 0.5, method="inverted_cdf")),
            "p99_us": float(np.quantile(v, 0.99, method="inverted_cdf")), "max_us": float(v.max())}


def stalls(jitter_us, tick_us: int = 1000) -> dict:
    """The loop's stalls: runs of ticks that woke a whole period or more late; the first tick of
    a run woke `longest` late (the loop did not run for that long), the others catch up."""
    j = np.nan_to_num(np.asarray(jitter_us, dtype=float))
    late = j >= tick_us
    first = np.nonzero(late & ~np.concatenate([[False], late[:-1]]))[0]
    peaks = j[first]
    return {"events": int(len(first)), "late_ticks": int(late.sum()), "total_s": float(peaks.sum() / 1e6),
            "longest_ms": float(peaks.max() / 1000.0) if len(peaks) else 0.0}


def fault_context(tr, before: int = 50) -> list[dict]:
    """Each latched fault (its first tick) with the longest wake-up latency of the `before` ticks
    up to it: a fault just after a stall of the machine says so."""
    if not len(tr):
        return []
    f = np.asarray(tr["fault"]).astype(int)
    j = np.nan_to_num(np.asarray(tr["jitter_us"], dtype=float))
    starts = np.nonzero((f != 0) & (np.concatenate([[0], f[:-1]]) == 0))[0]
    return [{"tick": int(tr["tick"][i]), "fault": int(f[i]),
             "max_latency_us_before": float(j[max(0, i - before):i + 1].max())} for i in starts]


def summary(sc, out: str, tr, misses: int) -> dict | None:
    """report.json's `realtime` object of a session folder (None in lockstep)."""
    if sc.timing["mode"] != "realtime":
        return None
    text = _logs(out)
    procs = {}
    for m in _GRANT.finditer(text):
        procs[_ROLE[m.group(1)]] = {"requested": _sched(_kv(m.group("req"))), "granted": _sched(_kv(m.group("got"))),
                                    "not_granted": m.group("why")}
    for m in _LAT.finditer(text):
        kv = _kv(m.group("kv"))
        procs.setdefault(_ROLE[m.group(1)], {})["log_latency_us"] = {
            "n": kv.get("n"), "p50_us": kv.get("p50_us"), "p99_us": kv.get("p99_us"), "max_us": kv.get("max_us"),
            "late": kv.get("late")}
    fw = procs.setdefault("firmware", {})
    fw["latency_us"] = stats(tr["jitter_us"]) if len(tr) else stats([])
    pl = procs.get("plant", {})
    if "log_latency_us" in pl:
        pl["latency_us"] = {k: pl["log_latency_us"][k] for k in ("n", "p50_us", "p99_us", "max_us")}
    logged = [int(x) for x in _MISSES.findall(text)]
    tick_us = int(sc.firmware_params.get("tick_us", 1000))
    return {"tick_us": tick_us,
            "stalls": stalls(tr["jitter_us"] if len(tr) else [], tick_us),
            "faults": fault_context(tr),
            "deadline_misses": misses, "deadline_misses_log": logged[-1] if logged else None,
            "miss_definition": MISS_DEFINITION, "latency_definition": LATENCY_DEFINITION,
            "processes": procs}


def _fmt(v) -> str:
    return "—" if v is None else (f"{v:.0f}" if isinstance(v, float) else str(v))


def _sched_text(s: dict | None) -> str:
    if not s:
        return "—"
    t = s["policy"] + (f" {s['priority']}" if s.get("priority") else "")
    t += ", memory locked" if s.get("mlock") else ", memory not locked"
    t += f", CPU {s['cpu']}" if s.get("cpu") is not None else ", any CPU"
    return t


def _rows(rt: dict):
    """(role, requested, granted, not granted, latency) of each process that reported."""
    for role in ("firmware", "plant"):
        p = rt["processes"].get(role)
        if p:
            yield (role, _sched_text(p.get("requested")), _sched_text(p.get("granted")), p.get("not_granted"),
                   p.get("latency_us") or {})


def markdown(rt: dict | None) -> list[str]:
    """The report.md section (empty in lockstep)."""
    if not rt:
        return []
    lines = ["", "## Real time", "",
             "| process | requested | granted | not granted (why) | latency p50 [µs] | p99 [µs] | max [µs] | samples |",
             "|---|---|---|---|---:|---:|---:|---:|"]
    for role, req, got, why, lat in _rows(rt):
        lines.append(f"| {role} | {req} | {got} | {why or '—'} | {_fmt(lat.get('p50_us'))} | "
                     f"{_fmt(lat.get('p99_us'))} | {_fmt(lat.get('max_us'))} | {_fmt(lat.get('n'))} |")
    st = rt.get("stalls") or {}
    lines += ["", f"Deadline misses: **{rt['deadline_misses']}** (firmware log: {_fmt(rt['deadline_misses_log'])}). "
              f"Stalls (the loop woke a period or more late): {st.get('events', 0)}, {st.get('total_s', 0.0):.3f} s in all, "
              f"the longest {st.get('longest_ms', 0.0):.1f} ms."]
    for f in rt.get("faults") or []:
        lines.append(f"Fault {f['fault']} at tick {f['tick']}: the longest wake-up latency in the 50 ticks before it "
                     f"was {f['max_latency_us_before']:.0f} µs.")
    lines += ["", f"A miss: {rt['miss_definition']}. Latency: {rt['latency_definition']}."]
    return lines


def console(rt: dict | None) -> list[str]:
    """Lines for hil/run's result."""
    if not rt:
        return []
    out = [f"  real time, {role}: requested {req}; granted {got}" + (f"; NOT granted: {why}" if why else "")
           + f"; latency p50/p99/max {_fmt(lat.get('p50_us'))}/{_fmt(lat.get('p99_us'))}/{_fmt(lat.get('max_us'))} µs"
           for role, req, got, why, lat in _rows(rt)]
    st = rt.get("stalls") or {}
    out.append(f"  real time: deadline misses {rt['deadline_misses']} (firmware log: {_fmt(rt['deadline_misses_log'])}); "
               f"stalls {st.get('events', 0)} ({st.get('total_s', 0.0):.3f} s, longest {st.get('longest_ms', 0.0):.1f} ms)")
    out += [f"  real time: fault {f['fault']} at tick {f['tick']}, longest wake-up latency in the 50 ticks before it "
            f"{f['max_latency_us_before']:.0f} µs" for f in rt.get("faults") or []]
    return out
