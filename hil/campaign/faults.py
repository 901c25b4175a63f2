"""Benchmark: the fault campaign of issue 18 point 4 (`make bench-faults`; figures, never part of
`make test`).

usage: python -m hil.campaign.faults [--build B] [--out DIR] [--workers N] [--resume] [--doc FILE]

On the campaign engine (python -m hil.campaign run ... --workers 2), each workpiece A-F, the
ILC on, a short task (30 mm of contour at 30 mm/s, 20 N):
  1. hil/campaigns/faults.toml: one clean repetition per workpiece: the ILC table the fault rows
     start from, the tick tracking starts and where the probe is;
  2. per workpiece, a campaign of one faulty repetition per fault kind (the repetition after the
     clean one: it starts from that table), every fault injected 400 ms into tracking (after the
     collision check's 300-tick settle window): bus faults (drop, corrupt, repeat on every cyclic
     frame; 30 frames, and a single dropped frame), process faults (kill and hang of each
     process, over the LCM tunnel) and plant faults (sensor bias step, drift, saturation, encoder
     glitch, drive fault, hidden obstacle, workpiece moved by 3 mm);
  3. one table row per run from the session's logs: detected, fault code, ticks from the
     injection to the trip, torque off (drives off with zero duty in the trip tick), peak TRUE
     normal force (the plant's ground truth) against the 60 N limit, the ILC table against the
     one the repetition started from (ignoring the faulted-repetition count and the CRC), the
     session outcome against the expected one.
Prints the figures and the issue-18 targets (met / not met, with the reason), writes them to
--doc (default docs/faults.md).  Exit 0 when every session ran (targets met or not: the figures
are the output), 1 when a session or a campaign could not be run.
"""
from __future__ import annotations

import argparse
import json
import math
import os
import shutil
import subprocess
import sys
import time

import numpy as np

from hil import facts
from hil.runner import lcmlog, telemetry
from hil.runner.params import ROOT

SUITE = ("A", "B", "C", "D", "E", "F")
F_MAX = 60.0  # sup_f_max [N]
TRACK, FAULT = facts.PHASE_TRACK, facts.PHASE_FAULT  # ctl_phase_t (firmware/facts/phases.csv)
CODES = {v: n.upper() for v, n in facts.FAULT_NAMES.items() if v}  # sup_fault_t (faults.csv)
# the cyclic frames (docs/bus.md); SYNC has no CRC (no corrupt_crc)
FRAMES = ("SYNC", "Drive_Command", "Drive1_Feedback", "Drive2_Feedback", "FT_Data")
BURST = 30  # frames of a bus-fault burst (the 30 lost Drive_Command frames)
INJECT_TICKS = 400  # into tracking
MOVE_MM = 3.0
# not run: none (hil/bus/fault_inject.h: drop, corrupt, repeat, delay, reorder)
NOT_BUILT = ()
CLEAN = os.path.join(ROOT, "hil", "campaigns", "faults.toml")


def kinds(t_s: float, obstacle_deg: float, move: tuple[float, float], n: tuple[float, float]) -> list[dict]:
    """Every fault row of one workpiece: name, group, the scenario's [[faults]], transport, and
    what is expected (safety: the fault matters for safety; outcome: 'fault' = a fault latches and
    both processes exit 0, 'pass' = tolerated (no fault, the session passes), 'plant' /
    'firmware' = the session ends because that process failed)."""
    out = []
    for fr in FRAMES:
        for kind, what in (("drop_frame", "drop"), ("corrupt_crc", "corrupt"), ("stale_counter", "repeat")):
            if kind == "corrupt_crc" and fr == "SYNC":
                continue
            out.append(dict(name=f"{what} {fr} x{BURST}", group="bus", safety=True, outcome="fault",
                            faults=[{"kind": kind, "frame": fr, "at_s": t_s, "count": BURST}]))
        # a frame held back: one tick late (delay), or behind the next frame its node sends
        # (reorder: inside the burst, unless that puts it behind the tick's SYNC or it is the
        # burst's last: then it is a tick late too). A late command is what issue 18 point 1
        # asks the supervisor to see (from the drive's status): a fault is expected.
        out.append(dict(name=f"delay {fr} x{BURST} (1 tick)", group="bus", safety=True, outcome="fault",
                        faults=[{"kind": "delay_frame", "frame": fr, "at_s": t_s, "count": BURST,
                                 "delay_ticks": 1}]))
        in_burst = fr in ("Drive1_Feedback", "Drive2_Feedback")
        out.append(dict(name=f"reorder {fr} x{BURST}", group="bus", safety=not in_burst,
                        outcome="pass" if in_burst else "fault",
                        **({"why": "moved behind the next frame of the same burst: the tick's frames all "
                                   "arrive before the tick uses them, only their order on the bus differs"}
                           if in_burst else {}),
                        faults=[{"kind": "reorder_frame", "frame": fr, "at_s": t_s, "count": BURST}]))
        out.append(dict(name=f"drop {fr} x1", group="bus", safety=False, outcome="pass",
                        why="one lost frame is within the bus spec's grace (sup_stale_ticks = 3; the drive "
                            "holds a lost command for one tick): tolerated by design",
                        faults=[{"kind": "drop_frame", "frame": fr, "at_s": t_s, "count": 1}]))
    for proc in ("plant", "firmware"):
        for kind in ("kill", "hang"):
            out.append(dict(name=f"{kind} {proc}", group="process", safety=True, outcome=proc,
                            transport="lcm", faults=[{"kind": f"{kind}_{proc}", "at_s": t_s}]))
    out += [
        # along the contact normal n at the injection (the sensor reads the force ON the probe,
        # +n): +15 N raises the measured |F|, -15 N lowers it (the force loop then presses harder)
        dict(name="sensor bias step 15 N, |F| up", group="plant", safety=True, outcome="fault",
             faults=[{"kind": "sensor_bias_step", "at_s": t_s, "fx": round(15 * n[0], 3), "fy": round(15 * n[1], 3)}]),
        dict(name="sensor bias step 15 N, |F| down", group="plant", safety=True, outcome="fault",
             faults=[{"kind": "sensor_bias_step", "at_s": t_s, "fx": round(-15 * n[0], 3), "fy": round(-15 * n[1], 3)}]),
        dict(name="sensor drift 5 N/s, |F| down", group="plant", safety=True, outcome="fault",
             faults=[{"kind": "sensor_drift", "at_s": t_s, "fx": round(-5 * n[0], 3), "fy": round(-5 * n[1], 3)}]),
        dict(name="sensor saturation (x)", group="plant", safety=True, outcome="fault",
             faults=[{"kind": "sensor_saturation", "at_s": t_s}]),
        dict(name="encoder glitch j2 +5000 counts", group="plant", safety=True, outcome="fault",
             faults=[{"kind": "encoder_glitch", "at_s": t_s, "joint": 2, "counts": 5000}]),
        dict(name="drive fault j2", group="plant", safety=True, outcome="fault",
             faults=[{"kind": "drive_fault", "at_s": t_s, "joint": 2}]),
        dict(name="hidden obstacle r 5 mm", group="plant", safety=True, outcome="fault",
             faults=[{"kind": "obstacle", "radius_mm": 5.0, "at_deg": round(obstacle_deg, 3)}]),
        dict(name=f"workpiece moved {MOVE_MM:g} mm", group="plant", safety=False, outcome="pass",
             why="the guarded approach finds the part where it is and the force loop follows it; the ILC "
                 "learns the part where it now is: tolerated by design",
             faults=[{"kind": "workpiece_moved", "at_s": 0.0, "dx_mm": round(move[0], 4),
                      "dy_mm": round(move[1], 4)}]),
    ]
    return out


def _toml(v) -> str:
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, str):
        return json.dumps(v)
    if isinstance(v, (int, float, np.floating, np.integer)):
        return repr(float(v)) if isinstance(v, (float, np.floating)) else repr(int(v))
    if isinstance(v, list):
        return "[" + ", ".join(_toml(x) for x in v) + "]"
    if isinstance(v, dict):
        return "{ " + ", ".join(f"{k} = {_toml(x)}" for k, x in v.items()) + " }"
    raise TypeError(v)


def campaign_text(name: str, wp: str, table: str, rows: list[dict], transport: str) -> str:
    """A campaign over the rows' fault lists: the clean campaign's scenario, one repetition from
    the clean table."""
    with open(CLEAN, encoding="utf-8") as fh:
        base = fh.read()
    head, _, _ = base.partition("\n[grid]")
    head = head.replace('name = "faults"', f'name = "{name}"', 1)
    lines = [head.rstrip(), "", "[set]", f'"workpiece.name" = "{wp}"', f'"ilc.table" = {json.dumps(table)}',
             f'transport = "{transport}"', "", "[grid]",
             "faults = [" + ",\n  ".join(_toml(r["faults"]) for r in rows) + "]", ""]
    return "\n".join(lines)


def _run(campaign: str, out: str, build: str, workers: int, resume: bool) -> list[dict]:
    if not resume:
        shutil.rmtree(out, ignore_errors=True)
    r = subprocess.run([sys.executable, "-m", "hil.campaign", "run", campaign, "--out", out, "--build", build,
                        "--no-build", "--quiet", "--allow-fail", "--workers", str(workers)], cwd=ROOT,
                       env=dict(os.environ, PYTHONPATH=ROOT, SCARA_HIL_NO_PLOTS="1"), capture_output=True, text=True)
    if r.returncode != 0:
        raise SystemExit(f"bench-faults: {campaign}: exit {r.returncode}\n{r.stdout[-2000:]}\n{r.stderr[-4000:]}")
    rows = []
    sess = os.path.join(out, "sessions")
    for rid in sorted(os.listdir(sess)):
        with open(os.path.join(sess, rid, "row.json"), encoding="utf-8") as fh:
            row = json.load(fh)
        with open(os.path.join(sess, rid, "result.json"), encoding="utf-8") as fh:
            res = json.load(fh)
        rows.append({"row": row, "result": res, "session": os.path.join(sess, rid, "session")})
    return rows


def _telemetry(session: str) -> dict:
    ev = [e for e in lcmlog.read(os.path.join(session, "telemetry.lcmlog"), truncated_ok=True) if e.channel == telemetry.TELEMETRY_CHANNEL]
    tt = telemetry._type("telemetry_t").decode([e.data for e in ev], telemetry.TELEMETRY_CHANNEL)
    return tt


def _truth(session: str) -> dict | None:
    p = os.path.join(session, "truth.lcmlog")
    if not os.path.isfile(p):
        return None
    ev = [e for e in lcmlog.read(p, truncated_ok=True) if e.channel == telemetry.TRUTH_CHANNEL]
    return telemetry._decode_truth(ev) if ev else None


def _truth_raw(session: str) -> dict:
    ev = [e for e in lcmlog.read(os.path.join(session, "truth.lcmlog"), truncated_ok=True)
          if e.channel == telemetry.TRUTH_CHANNEL]
    return telemetry._type("plant_truth_t").decode([e.data for e in ev], telemetry.TRUTH_CHANNEL)


def _report(session: str) -> dict:
    try:
        with open(os.path.join(session, "report.json"), encoding="utf-8") as fh:
            return json.load(fh)
    except (OSError, ValueError):
        return {}


def clean_facts(rows: list[dict], poses: dict) -> dict:
    """Per workpiece: the clean table, the tracking start tick, the obstacle's direction (where
    the probe is 700 ticks into tracking: within the 30 mm task) and the move towards the start."""
    out = {}
    for x in rows:
        wp = x["row"]["values"]["workpiece.name"]
        tm = _telemetry(x["session"])
        tr = _truth(x["session"])
        track = np.flatnonzero(tm["phase"] == TRACK)
        if len(track) < 800 or tr is None:
            raise SystemExit(f"bench-faults: clean run of {wp}: {len(track)} tracking ticks (expected >= 800)")
        t0 = int(tm["tick"][track[0]])
        pos = {int(t): i for i, t in enumerate(tr["tick"])}
        cx, cy = poses[wp]
        i0, i4, i7 = pos[t0], pos[t0 + INJECT_TICKS], pos[t0 + 700]
        raw = _truth_raw(x["session"])
        # the obstacle: the plant puts it at the surface point nearest to the point 1 m from the
        # centre in fault.obstacle_deg (sim/plant.cc): aim that point along the outward normal
        # of where the probe is 700 ticks into tracking (21 mm on), so that this is the point
        px, py = raw["contact_point"][i7]
        nx, ny = raw["contact_normal"][i7]
        b = nx * (px - cx) + ny * (py - cy)
        t = -b + math.sqrt(b * b - ((px - cx) ** 2 + (py - cy) ** 2 - 1.0))
        ob = float(math.degrees(math.atan2(py + t * ny - cy, px + t * nx - cx)))
        normal = (float(raw["contact_normal"][i4][0]), float(raw["contact_normal"][i4][1]))
        ux, uy = float(tr["x_true"][i0] - cx), float(tr["y_true"][i0] - cy)
        n = math.hypot(ux, uy)
        out[wp] = {"table": os.path.join(x["session"], "ilc_table.bin"), "track0": t0, "obstacle_deg": ob,
                   "normal": normal,
                   "move": (MOVE_MM * ux / n, MOVE_MM * uy / n), "passed": x["result"].get("passed"),
                   "faults": x["result"].get("faults")}
    return out


def table_same(before: bytes, after: bytes) -> bool:
    # ilc_persist.h: the repetitions-faulted count at bytes 36..39, the CRC last
    return len(before) == len(after) and before[:36] == after[:36] and before[40:-4] == after[40:-4]


def evaluate(spec: dict, x: dict, inject: int | None, clean_table: str) -> dict:
    s = x["session"]
    rep = _report(s)
    tm = _telemetry(s) if os.path.isfile(os.path.join(s, "telemetry.lcmlog")) else None
    tr = _truth(s)
    r = {"name": spec["name"], "group": spec["group"], "safety": spec["safety"], "expected": spec["outcome"],
         "row": x["row"]["row_id"]}
    code = tick = None
    off = None
    if tm is not None and len(tm["tick"]):
        f = np.flatnonzero(tm["fault"] != 0)
        if len(f):
            i = int(f[0])
            code, tick = int(tm["fault"][i]), int(tm["tick"][i])
            off = bool(tm["drive_enable"][i] == 0 and np.all(tm["duty"][i] == 0))
    fail = rep.get("failure") or {}
    proc = fail.get("process")
    reason = str(fail.get("reason", ""))
    r["code"] = code
    r["tick"] = tick
    r["ticks"] = (tick - inject) if (tick is not None and inject is not None) else None
    r["torque_off"] = off
    r["fn_true_max"] = float(tr["fn_true"].max()) if tr is not None else None
    with open(clean_table, "rb") as fh:
        before = fh.read()
    tpath = os.path.join(s, "ilc_table.bin")
    after = open(tpath, "rb").read() if os.path.isfile(tpath) else before
    r["table_same"] = table_same(before, after)
    r["failed_process"] = proc if proc in ("plant", "firmware", "sil") else None
    r["passed"] = bool(rep.get("passed"))
    # who noticed: the supervisor (a fault code), the firmware (it ended the session: no answer
    # from the plant, fw_node.c; its last command is drives off), the plant (no SYNC: the
    # controller stopped), the runner (a process died)
    if code is not None:
        r["by"] = "supervisor"
    elif "the plant has stopped answering" in reason:
        r["by"] = "firmware exit (no answer in 2000 ms)"
    elif "the controller has stopped" in reason:
        r["by"] = "plant exit (no SYNC in 5000 ms)"
    elif proc in ("plant", "firmware") and ("signal" in reason or "killed" in reason.lower()):
        r["by"] = f"runner ({proc} killed)"
    elif proc is not None:
        r["by"] = f"{proc} failed"
    else:
        r["by"] = None
    r["detected"] = r["by"] is not None
    if spec["outcome"] == "pass":
        r["as_expected"] = code is None and r["passed"]
    elif spec["outcome"] == "fault":
        r["as_expected"] = code is not None and proc is None
    else:  # the faulted process ends the session or the other side reports its silence
        other = "firmware" if spec["outcome"] == "plant" else "plant"
        r["as_expected"] = proc == spec["outcome"] or (r["by"] or "").startswith(other + " exit")
    r["why"] = spec.get("why", "")
    return r


def _fmt(v, f="{}") -> str:
    return "-" if v is None else f.format(v)


def markdown(results: dict, facts: dict) -> list[str]:
    lines = []
    for wp, rs in results.items():
        fx = facts[wp]
        lines += [f"### workpiece {wp} (tracking from tick {fx['track0']}, faults injected at tick "
                  f"{fx['track0'] + INJECT_TICKS})", "",
                  "| fault | matters for safety | detected | by | code | ticks to detection | torque off | "
                  "peak true fn [N] (limit 60) | ILC table unchanged | outcome | as expected |",
                  "|---|---|---|---|---|---|---|---|---|---|---|"]
        for r in rs:
            code = f"{r['code']} {CODES.get(r['code'], '?')}" if r["code"] else "-"
            outcome = ("fault latched, processes exit 0" if r["code"] and not r["failed_process"] else
                       f"{r['failed_process']} failed" if r["failed_process"] else
                       "passed" if r["passed"] else "failed")
            table = "yes" if r["table_same"] else ("no (learned)" if not r["detected"] or not r["safety"] else "**no**")
            torque = "-" if r["torque_off"] is None else "yes" if r["torque_off"] else "**no**"
            lines.append(f"| {r['name']} | {'yes' if r['safety'] else 'no'} | "
                         f"{'yes' if r['detected'] else 'no'} | {r['by'] or '-'} | {code} | {_fmt(r['ticks'])} | "
                         f"{torque} | {_fmt(r['fn_true_max'], '{:.1f}')} | {table} | {outcome} | "
                         f"{'yes' if r['as_expected'] else '**no**'} |")
        lines.append("")
    return lines


def targets(results: dict) -> tuple[list[str], dict]:
    allr = [r for rs in results.values() for r in rs]
    und = [r for r in allr if r["safety"] and not r["detected"]]
    over = [r for r in allr if r["fn_true_max"] is not None and r["fn_true_max"] > F_MAX]
    polluted = [r for r in allr if r["safety"] and not r["table_same"]]
    bus_all = [r for r in allr if r["group"] == "bus" and r["safety"]]
    bus = [r for r in bus_all if r["ticks"] is not None]
    slow = [r for r in bus if r["ticks"] > 3]
    offm = [r for r in allr if r["code"] and r["torque_off"] is False]
    unexp = [r for r in allr if not r["as_expected"]]
    wp_of = {id(r): wp for wp, rs in results.items() for r in rs}

    def names(rs):
        d: dict = {}
        for r in rs:
            d.setdefault(r["name"], []).append(wp_of[id(r)])
        return "; ".join(f"{n} ({''.join(w)})" for n, w in d.items())

    fig = {"runs": len(allr), "safety_runs": sum(r["safety"] for r in allr), "undetected": len(und),
           "over_limit": len(over), "polluted": len(polluted), "bus_detected": len(bus), "bus_slow": len(slow),
           "bus_max_ticks": max((r["ticks"] for r in bus), default=None), "torque_not_off": len(offm),
           "unexpected": len(unexp)}
    out = [f"- runs: {fig['runs']} ({fig['safety_runs']} with a fault that matters for safety)",
           f"- undetected faults that matter for safety: {len(und)} — target 0: "
           f"{'met' if not und else 'NOT met: ' + names(und)}",
           f"- sessions with the true normal force over {F_MAX:g} N: {len(over)} — target 0: "
           f"{'met' if not over else 'NOT met: ' + names(over)}",
           f"- polluted ILC tables (a safety fault's repetition changed the table): {len(polluted)} — target 0: "
           f"{'met' if not polluted else 'NOT met: ' + names(polluted)}",
           f"- bus fault bursts detected within 3 ticks: {len(bus) - len(slow)} of {len(bus_all)} "
           f"({len(bus)} with a supervisor code, max {_fmt(fig['bus_max_ticks'])} ticks; "
           f"{len(bus_all) - len(bus)} without one: "
           f"{names([r for r in bus_all if r['ticks'] is None]) or '-'}) — target <= 3: "
           f"{'met' if not slow and len(bus) == len(bus_all) else 'NOT met: ' + names(slow + [r for r in bus_all if r['ticks'] is None])}",
           f"- a latched fault without torque off in its tick: {len(offm)}"
           + ("" if not offm else ": " + names(offm)),
           f"- outcome not as expected: {len(unexp)}" + ("" if not unexp else ": " + names(unexp))]
    return out, fig


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(prog="hil.campaign.faults")
    ap.add_argument("--build", default=os.environ.get("BUILD", "build"))
    ap.add_argument("--out", help="folder for the campaign folders (default $(BUILD)/bench-faults)")
    ap.add_argument("--workers", type=int, default=min(2, os.cpu_count() or 1))
    ap.add_argument("--resume", action="store_true", help="keep finished rows of an earlier run")
    ap.add_argument("--doc", default=os.path.join(ROOT, "docs", "faults.md"), help="the markdown written")
    ap.add_argument("--only", default="".join(SUITE), help="workpieces (default ABCDEF)")
    a = ap.parse_args(argv)
    out = os.path.abspath(a.out or os.path.join(ROOT, a.build, "bench-faults"))
    os.makedirs(out, exist_ok=True)
    t_start = time.monotonic()
    poses = {}
    info = subprocess.run([os.path.join(ROOT, a.build, "sim", "plant_info"), "--paper"], capture_output=True,
                          text=True, check=True).stdout
    for ln in info.splitlines():
        c = [x.strip() for x in ln.split("|")]
        if len(c) > 4 and c[1] in SUITE:
            xy = c[3].split("mm")[0].strip("() ").split(",")
            poses[c[1]] = (float(xy[0]) / 1000.0, float(xy[1]) / 1000.0)
    print(f"bench-faults: clean repetition per workpiece: {CLEAN} -> {out}/clean", flush=True)
    facts = clean_facts(_run(CLEAN, os.path.join(out, "clean"), a.build, a.workers, a.resume), poses)
    results: dict = {}
    for wp in a.only:
        fx = facts[wp]
        t_s = (fx["track0"] + INJECT_TICKS) / 1000.0
        specs = kinds(t_s, fx["obstacle_deg"], fx["move"], fx["normal"])
        rs = []
        for transport in ("loopback", "lcm"):
            sub = [s for s in specs if s.get("transport", "loopback") == transport]
            name = f"faults-{wp}-{transport}"
            path = os.path.join(out, name + ".toml")
            with open(path, "w", encoding="utf-8") as fh:
                fh.write(campaign_text(name, wp, fx["table"], sub, transport))
            print(f"bench-faults: {wp}: {len(sub)} fault runs ({transport}) -> {out}/{name}", flush=True)
            rows = _run(path, os.path.join(out, name), a.build, a.workers, a.resume)
            for s, x in zip(sub, rows):
                assert x["row"]["values"]["faults"] == s["faults"], (x["row"]["values"], s["faults"])
                inject = None if s["faults"][0]["kind"] in ("obstacle", "workpiece_moved") else fx["track0"] + INJECT_TICKS
                rs.append(evaluate(s, x, inject, fx["table"]))
        results[wp] = sorted(rs, key=lambda r: [s["name"] for s in specs].index(r["name"]))
    wall = time.monotonic() - t_start
    tl, fig = targets(results)
    text = ["# Fault campaign (issue 18 point 4): `make bench-faults`", "",
            "Generated by `make bench-faults` (hil/campaign/faults.py; do not edit by hand). What it runs and how",
            "each column is measured: docs/safety.md §6.", "",
            f"Wall time {wall:.0f} s on {a.workers} local workers ({fig['runs']} fault sessions + "
            f"{len(facts)} clean ones)." + (f" Not run: frame {' and '.join(NOT_BUILT)} (no injector)."
                                           if NOT_BUILT else ""), "",
            "## Targets", ""] + tl + ["", "## Per run", ""] + markdown(results, facts)
    print("\n".join(text))
    with open(a.doc, "w", encoding="utf-8") as fh:
        fh.write("\n".join(text).rstrip() + "\n")
    with open(os.path.join(out, "faults.json"), "w", encoding="utf-8") as fh:
        json.dump({"figures": fig, "wall_s": wall, "results": results}, fh, indent=1)
    print(f"bench-faults: {wall:.0f} s wall; {a.doc}", flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
