"""compare.py — every interaction controller side by side in HIL (docs/comparison.md).

  python3 tools/compare/compare.py --build BUILD --out DIR [--jobs 2] [--tasks wall,C,...]
                                   [--rows hybrid,s16,...] [--ir-tasks wall] [--doc FILE]

Runs hil/scenarios/modes/<task>/<row>.toml (written by tools/compare/scenarios.py, checked to be
up to date first) through hil/run — scara-sil in process: the real MuJoCo plant, loopback,
lockstep — for every row on every task, then computes the same figures for every row from the
session's firmware telemetry and the plant's ground truth (definitions: FIGURES below and
docs/comparison.md), and counts the instructions of ctl_step per tick with valgrind callgrind by
replaying each session's recorded inputs (tools/compare/ctl_replay.c; the replay must reproduce
every recorded duty bit for bit, else no figure). Writes the sessions into DIR/<task>/<row>/ (replaced), DIR/comparison.md and
DIR/comparison.json; with --doc FILE, replaces FILE's text between the markers
<!-- compare:begin --> and <!-- compare:end --> with the tables.
Contour tasks (ct-*, issue 20, docs/modes-contour.md): one whole lap of each paper piece on the
contour reference, nominal and degraded plant; their own table (RMS Δf, RMS Δv_t, peak force,
faults, the lap completed or, if not, why: measured) and one plot per piece with every row's
force trace (DIR/plots/, with --doc also beside the doc), written between <!-- compare-contour:begin -->
and <!-- compare-contour:end -->; their session logs are deleted once analysed (a lap is
~80 MB of logs; --keep-logs keeps them) and a small trace.npz kept for the plots.
--tasks accepts the groups `straight` (wall, wall-jf, C, F) and `contour` (ct-*).
Exit 0 = every row measured (a row whose controller faulted or lost contact is a result, not
an error), 1 = a session or replay could not be run or analysed (named), 2 = usage.
"""
from __future__ import annotations

import argparse
import concurrent.futures as cf
import datetime
import hashlib
import json
import math
import os
import shutil
import subprocess
import sys
import time
import tomllib

import numpy as np

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(os.path.dirname(HERE))
sys.path.insert(0, ROOT)
sys.path.insert(0, HERE)
from hil import facts, kvfile  # noqa: E402
from hil.runner import lcmlog, telemetry  # noqa: E402
import scenarios as scen  # noqa: E402

from hil.facts import PHASE_APPROACH, PHASE_FAULT, PHASE_RETRACT, PHASE_TRACK  # noqa: E402
from hil.facts import PHASE_NAMES as PHASES  # noqa: E402
CMD_START, CMD_RESET = 1, 3
CONTACT_N = 1.0  # plant-truth normal force above which the probe is in contact [N]
IMPACT_WIN = (-300, 1000)  # ticks around the first TRACK tick (= contact) for the impact peak
STEADY_TICKS = 500  # the mean force error is taken over this many ticks
SLIDE_SKIP = 1000  # sliding ticks closer than this to the contact are not in the sliding RMS

FIGURES = """\
Figures (docs/comparison.md section 3): firmware telemetry unless "truth" (the plant's ground
truth); f_d = 20 N; t = 0 at the first tracking tick (contact detection).
- peak: largest normal force from -0.3 s to +1.0 s around the contact, truth.
- steady Δf: mean f_n - f_d over the last 0.5 s of the press (bk_press_s) before the slide;
  hybrid (¹): the last 0.5 s of the slide (it has no press).
- RMS Δf slide: over the ticks with a sliding set-point (ṡ ≠ 0) and t >= 1 s.
- Δf end: mean f_n - f_d over the last 0.5 s of tracking (book modes: the end hold).
- RMS Δv_t: v_t - v_t,ref over the sliding window [mm/s].
- e_t end: t0·(p_d - p_e) over the last 0.5 s of the end hold (position-based laws).
- in contact: path of the true ball centre while the true normal force > 1 N / task length.
- outcome: done, or the fault (value, joint, phase, time), or why tracking ended.
- Ir: instructions of ctl_step per tracking tick (callgrind, bit-exact replay of the session).
"""


def fault_names() -> dict[int, str]:
    return dict(facts.FAULT_NAMES)


# the tripping value in its unit (firmware/facts/faults.csv)
fault_value_text = facts.fault_value_text


# ---- sessions --------------------------------------------------------------------------------

def run_session(build: str, scenario: str, folder: str) -> dict:
    """One session into folder (emptied first: a run cut short, e.g. by a full disk, leaves a
    folder hil/run does not overwrite)."""
    shutil.rmtree(folder, ignore_errors=True)
    t0 = time.monotonic()
    r = subprocess.run([sys.executable, "-m", "hil.runner", scenario, "--out", folder, "--force",
                        "--build", build, "--no-build", "--quiet"], cwd=ROOT,
                       stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
    return {"rc": r.returncode, "log": r.stdout.strip().splitlines()[-4:],
            "wall_s": time.monotonic() - t0}


class Session:
    """A session folder's telemetry and truth, row-aligned by tick."""

    def __init__(self, folder: str):
        self.folder = folder
        ev = lcmlog.read(os.path.join(folder, "telemetry.lcmlog"))
        self.a = telemetry._type("telemetry_t").decode(
            [e.data for e in ev if e.channel == telemetry.TELEMETRY_CHANNEL],
            telemetry.TELEMETRY_CHANNEL)
        if len(self.a) == 0:
            raise ValueError(f"{folder}/telemetry.lcmlog: no telemetry")
        tr = lcmlog.read(os.path.join(folder, "truth.lcmlog"))
        b = telemetry._type("plant_truth_t").decode(
            [e.data for e in tr if e.channel == telemetry.TRUTH_CHANNEL], telemetry.TRUTH_CHANNEL)
        idx = np.clip(np.searchsorted(b["tick"], self.a["tick"]), 0, len(b["tick"]) - 1)
        ok = b["tick"][idx] == self.a["tick"]
        fn = np.sum(b["contact_force"] * b["contact_normal"], axis=1)
        fn = np.where(b["in_contact"] != 0, fn, 0.0)
        self.fn_true = np.where(ok, fn[idx], np.nan)
        self.tip = np.where(ok[:, None], b["tip"][idx], np.nan)
        with open(os.path.join(folder, "scenario.toml"), "rb") as f:
            self.sc = tomllib.load(f)
        self.params = self.sc.get("controller", {}).get("params", {})


def analyse_rep(s: Session, rep: int, kind: str, length_m: float, fnames: dict[int, str]) -> dict:
    a = s.a
    fd = float(s.sc["task"]["force_n"])
    idx = np.nonzero(a["rep"] == rep)[0]
    out: dict = {"rep": rep}
    if len(idx) == 0:
        out["outcome"] = f"repetition {rep} never started"
        return out
    ph = a["phase"][idx]
    fault_ticks = idx[a["fault"][idx] != 0]
    fault = None
    if len(fault_ticks):
        j = int(fault_ticks[0])
        code = int(a["fault"][j])
        fault = {"code": code, "name": fnames.get(code, f"code {code}"),
                 "value": fault_value_text(code, int(a["fault_value"][j])),
                 "joint": int(a["fault_joint"][j]), "tick": j}
    track = idx[ph == PHASE_TRACK]
    if len(track) == 0:
        out["outcome"] = ("never tracked: " + (f"fault {fault['name']} ({fault['value']}) in "
                                              f"{PHASES.get(int(a['phase'][fault['tick'] - 1]), '?')}"
                                              if fault else "no contact"))
        out["fault"] = fault
        return out
    i0 = int(track[0])
    gaps = np.nonzero(np.diff(track) != 1)[0]
    i1 = int(track[gaps[0]]) + 1 if len(gaps) else int(track[-1]) + 1
    segments = 1 + len(gaps)
    n = i1 - i0
    press = int(round(float(s.params.get("bk_press_s", 0)) * 1000)) if kind != "hybrid" else 0
    # impact peak (truth and firmware)
    w = slice(max(i0 + IMPACT_WIN[0], 0), min(i0 + IMPACT_WIN[1], len(a)))
    out["peak_true"] = float(np.nanmax(s.fn_true[w]))
    out["peak_fw"] = float(np.max(a["fn"][w]))
    # steady force error
    if kind == "hybrid":
        if n >= 1500:
            sw = slice(i1 - STEADY_TICKS, i1)
            out["steady"] = float(np.mean(a["fn"][sw] - fd))
            out["steady_true"] = float(np.nanmean(s.fn_true[sw] - fd))
    elif n >= press:
        sw = slice(i0 + press - STEADY_TICKS, i0 + press)
        out["steady"] = float(np.mean(a["fn"][sw] - fd))
        out["steady_true"] = float(np.nanmean(s.fn_true[sw] - fd))
    # sliding
    seg = np.arange(i0, i1)
    if kind != "hold":
        sl = seg[(a["vt_ref"][seg] != 0) & (seg >= i0 + SLIDE_SKIP)]
        if len(sl) > 100:
            out["rms_slide"] = float(np.sqrt(np.mean((a["fn"][sl] - fd) ** 2)))
            out["rms_slide_true"] = float(np.sqrt(np.nanmean((s.fn_true[sl] - fd) ** 2)))
            out["rms_vt_mm_s"] = 1000 * float(np.sqrt(np.mean((a["vt"][sl] - a["vt_ref"][sl]) ** 2)))
            out["slide_ticks"] = int(len(sl))
    # contact along the path (truth), first tracking segment
    tk = np.arange(i0, i1)
    incontact = s.fn_true[tk] > CONTACT_N
    d = np.linalg.norm(np.diff(s.tip[tk], axis=0), axis=1)
    out["contact_mm"] = 1000 * float(np.nansum(d[incontact[1:] & incontact[:-1]]))
    out["reapproaches"] = int(a["reapproaches"][idx].max())
    out["track_segments"] = segments
    # force error at the end of tracking (book modes: the end hold; hybrid: = steady)
    if n >= STEADY_TICKS:
        ew = slice(i1 - STEADY_TICKS, i1)
        out["end"] = float(np.mean(a["fn"][ew] - fd))
    # end of tracking
    nxt = int(a["phase"][i1]) if i1 < len(a) else -1
    if kind == "hybrid":
        reached = bool(a["path"][i1 - 1] >= length_m - 1e-4)
    elif kind == "hold":
        reached = n >= press - 1
    else:
        # book modes: p_d has reached trk_len and been held bk_press_s
        reached = bool(a["path"][i1 - 1] >= length_m - 1e-4 and n >= 2 * press)
    if kind in ("position", "force") and reached:
        th0 = float(a["theta"][i0])
        t0 = np.array([math.sin(th0), -math.cos(th0)])
        ew = slice(i1 - STEADY_TICKS, i1)
        pe = np.stack([a["x"][ew], a["y"][ew]], axis=1)
        if "md_pd" in a.dtype.names:
            pd = a["md_pd"][ew]
        else:  # telemetry without the mode fields: p_d = p0 + L t0
            pd = np.array([a["x"][i0], a["y"][i0]]) + length_m * t0
        out["et_end_mm"] = 1000 * float(np.mean((pd - pe) @ t0))
    out["fault"] = fault
    out["track_s"] = n / 1000
    if fault:
        where = PHASES.get(int(a["phase"][fault["tick"] - 1]), "?")
        ftxt = (f"fault {fault['name']} ({fault['value']}, joint {fault['joint'] + 1}) in {where} "
                f"at t = {(fault['tick'] - i0) / 1000:.2f} s")
    if fault and fault["tick"] < i1 + 1:
        out["outcome"] = ftxt
        return out
    if reached:
        moved = out["contact_mm"] >= 0.5 * 1000 * length_m or kind == "hold"
        out["outcome"] = ("done" if segments == 1 and out["reapproaches"] == 0 else
                          f"done after {out['reapproaches']} re-approach(es) (contact lost)")
        if not moved:
            out["outcome"] += (f", but the probe slid only {out['contact_mm']:.0f} mm in contact "
                               f"(p_d went {1000 * length_m:.0f} mm)")
    else:
        why = {PHASE_APPROACH: "contact lost (re-approach)", PHASE_RETRACT: "retracted",
               PHASE_FAULT: "fault"}.get(nxt, PHASES.get(nxt, "log ended"))
        out["outcome"] = (f"tracking ended at t = {n / 1000:.2f} s, path "
                          f"{1000 * float(a['path'][i1 - 1]):.1f} of {1000 * length_m:.0f} mm: "
                          f"{why}; {out['reapproaches']} re-approach(es)")
    if fault:
        out["outcome"] += f"; then {ftxt}"
    return out


LOG_FILES = ("telemetry.lcmlog", "truth.lcmlog", "bus.candump")
TRACE_DECIM = 20  # every 20th tick (50 Hz) of the tracking phase in trace.npz


def save_trace(s: Session, folder: str) -> None:
    """The tracking ticks' force, path and position, decimated, for the per-piece plots."""
    a = s.a
    tk = np.nonzero(a["phase"] == PHASE_TRACK)[0][::TRACE_DECIM]
    np.savez_compressed(os.path.join(folder, "trace.npz"), tick=a["tick"][tk],
                        fn=a["fn"][tk], fn_true=s.fn_true[tk], path=a["path"][tk],
                        x=a["x"][tk], y=a["y"][tk], vt=a["vt"][tk])


def analyse_contour(s: Session, row: str, length_m: float, fnames: dict[int, str]) -> dict:
    """A lap on the contour reference: analyse_rep's figures, the peak force over the whole
    tracking phase (truth), and whether the lap was completed, and if not why (measured)."""
    kind = scen.ROWS[row][4]
    r = analyse_rep(s, 1, kind, length_m, fnames)
    a = s.a
    track = np.nonzero(a["phase"] == PHASE_TRACK)[0]
    if len(track) == 0:
        r["completed"] = False
        r["why"] = r.get("outcome", "never tracked")
        return r
    i0, i1 = int(track[0]), int(track[-1]) + 1
    r["peak_track_true"] = float(np.nanmax(s.fn_true[i0:i1]))
    L = 1000 * length_m
    contact = r.get("contact_mm", 0.0)
    fault = r.get("fault")
    r["completed"] = bool(r["outcome"].startswith("done") and fault is None and
                          contact >= 0.9 * L and kind != "hold")
    if r["completed"]:
        r["why"] = ""
        if r.get("reapproaches"):
            r["why"] = f"{r['reapproaches']} re-approach(es)"
        return r
    fd = float(s.sc["task"]["force_n"])
    if kind == "hold":
        r["why"] = ("no motion reference by the law (book Ch.4 §1: force regulation at the contact "
                    f"point p_c0): {contact:.0f} mm")
        return r
    if fault is not None and fault["tick"] < i1 + 1:
        at = 1000 * float(a["path"][max(fault["tick"] - 1, i0)])
        r["why"] = (f"fault {fault['name']} ({fault['value']}, joint {fault['joint'] + 1}) at "
                    f"s = {at:.0f} mm of {L:.0f}")
        return r
    # the last 2 s of the first tracking segment: speed, tangential lag, force
    gaps = np.nonzero(np.diff(track) != 1)[0]
    e1 = int(track[gaps[0]]) + 1 if len(gaps) else i1
    w = slice(max(e1 - 2000, i0), e1)
    vt = 1000 * float(np.mean(a["vt"][w]))
    th = a["theta"][w]
    tvec = np.stack([np.sin(th), -np.cos(th)], axis=1)
    pe = np.stack([a["x"][w], a["y"][w]], axis=1)
    lag = 1000 * float(np.mean(np.sum((a["md_pd"][w] - pe) * tvec, axis=1)))
    fn = float(np.mean(a["fn"][w]))
    at = 1000 * float(a["path"][e1 - 1])
    nxt = int(a["phase"][e1]) if e1 < len(a) else -1
    if r.get("reapproaches") or nxt == PHASE_APPROACH:
        fmin = float(np.min(a["fn"][w]))
        r["why"] = (f"contact lost at s = {at:.0f} mm of {L:.0f} (f_n fell to {fmin:.1f} N, "
                    f"{r.get('reapproaches', 0)} re-approach(es))")
    elif abs(vt) < 0.2 * float(s.sc["task"]["velocity_mm_s"]):
        r["why"] = (f"stalled at s = {at:.0f} mm of {L:.0f}: probe speed {vt:.2f} mm/s over the last "
                    f"2 s with p_d {lag:.1f} mm ahead along t (f_n {fn:.1f} N): the law's tangential "
                    f"action at that lag does not overcome the joints' friction")
    else:
        r["why"] = f"tracking ended at s = {at:.0f} mm of {L:.0f} ({r['outcome']})"
    if contact < 0.9 * L and r["outcome"].startswith("done"):
        r["why"] = (f"p_d went the lap but the probe was in contact for {contact:.0f} of {L:.0f} mm")
    return r


def contour_table(task: str, results: dict) -> str:
    t = scen.TASKS[task]
    lines = [f"### {task}: {t['title']}", "",
             "| controller | RMS Δf [N] | RMS Δv_t [mm/s] | peak f_n [N] | faults | in contact [mm] | "
             "lap completed | why not (measured) |", "|---|---|---|---|---|---|---|---|"]
    for row in scen.task_rows(task):
        res = results.get((task, row))
        if res is None:
            continue
        label = scen.ROWS[row][0]
        if "error" in res:
            lines.append(f"| {label} | — | — | — | — | — | — | not run: {res['error']} |")
            continue
        r = res["reps"][0]
        fault = r.get("fault")
        ftxt = "—" if fault is None else f"{fault['name']} ({fault['value']})"
        lines.append(
            f"| {label} | {f2(r.get('rms_slide'), '{:.3f}')} | {f2(r.get('rms_vt_mm_s'), '{:.2f}')} | "
            f"{f2(r.get('peak_track_true'), '{:.1f}')} | {ftxt} | "
            f"{f2(r.get('contact_mm'), '{:.0f}')} / {res['length_mm']:.0f} | "
            f"{'yes' if r.get('completed') else 'no'} | {r.get('why', '') or '—'} |")
    return "\n".join(lines)


def contour_summary(tasks: list[str], results: dict) -> str:
    """Rows × pieces: the lap completed and its RMS Δf, nominal / degraded."""
    pieces = sorted({scen.TASKS[t]["piece_name"] for t in tasks})
    head = "| controller | " + " | ".join(pieces) + " | completed |"
    lines = ["### Summary: RMS Δf [N] of the lap, nominal / degraded plant (✗ = not completed)", "",
             head, "|---|" + "---|" * (len(pieces) + 1)]
    for row in scen.ROWS:
        if row in scen.CONTOUR_SKIP_ROWS:
            continue
        cells, n_ok, n_all = [], 0, 0
        for p in pieces:
            parts = []
            for deg in ("", "-deg"):
                res = results.get((f"ct-{p}{deg}", row))
                if res is None:
                    continue
                n_all += 1
                if "error" in res:
                    parts.append("err")
                    continue
                r = res["reps"][0]
                ok = r.get("completed")
                n_ok += bool(ok)
                parts.append((f2(r.get("rms_slide"), "{:.2f}") if ok else "✗"))
            cells.append(" / ".join(parts) if parts else "—")
        if n_all:
            lines.append(f"| {scen.ROWS[row][0]} | " + " | ".join(cells) + f" | {n_ok} / {n_all} |")
    return "\n".join(lines)


def contour_plots(tasks: list[str], out: str, results: dict) -> list[str]:
    """One figure per piece: every row's normal force against the path, nominal (top) and
    degraded (bottom). Returns the PNG paths."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    os.makedirs(os.path.join(out, "plots"), exist_ok=True)
    made = []
    pieces = sorted({scen.TASKS[t]["piece_name"] for t in tasks})
    for p in pieces:
        variants = [t for t in (f"ct-{p}", f"ct-{p}-deg") if t in tasks]
        fig, axes = plt.subplots(len(variants), 1, figsize=(11, 4.2 * len(variants)), squeeze=False)
        for ax, t in zip(axes[:, 0], variants):
            rows = scen.task_rows(t)
            cmap = plt.get_cmap("tab20")
            for i, row in enumerate(rows):
                res = results.get((t, row))
                f = os.path.join(out, t, row, "trace.npz")
                if res is None or "error" in res or not os.path.exists(f):
                    continue
                z = np.load(f)
                done = res["reps"][0].get("completed")
                ax.plot(1000 * z["path"], z["fn"], lw=1.4 if row == "hybrid" else 0.8,
                        color="k" if row == "hybrid" else cmap(i % 20),
                        ls="-" if done else ":",
                        label=("hybrid" if row == "hybrid" else scen.ROWS[row][1]) + ("" if done else " ✗"))
            ax.axhline(scen.FORCE_N, color="grey", lw=0.6)
            ax.set_ylim(0, 2.5 * scen.FORCE_N)
            ax.set_xlabel("path s along the contour [mm] (firmware)")
            ax.set_ylabel("f_n [N] (firmware)")
            ax.set_title(f"{t}: {scen.TASKS[t]['title']}", fontsize=9)
            ax.grid(alpha=0.3)
            ax.legend(fontsize=7, ncol=4, loc="upper right")
        fig.tight_layout()
        path = os.path.join(out, "plots", f"ct-{p}.png")
        fig.savefig(path, dpi=80)
        plt.close(fig)
        made.append(path)
    return made


def replace_section(doc: str, begin: str, end: str, md: str) -> str | None:
    if begin not in doc or end not in doc:
        return None
    return doc[:doc.index(begin) + len(begin)] + "\n" + md + doc[doc.index(end):]


def gain_check_failures(folder: str) -> list[str]:
    """The Chapter 5 gain conditions hil/run found violated (its gaincheck.txt), e.g.
    '(5.70): k_Pp² = 1600 > (4/3) k_Ip k_max = 20000 ...'; [] if none or not checked."""
    try:
        with open(os.path.join(folder, "gaincheck.txt"), encoding="utf-8") as f:
            lines = f.read().splitlines()
    except OSError:
        return []
    return [" ".join(l.split()[1:]) for l in lines if l.strip().startswith("FAIL")]


# ---- instructions per tick -------------------------------------------------------------------

def replay_inputs(s: Session, path: str) -> None:
    """The ctl_inputs_t of every tick, with scara-fc's session logic for cmd (fw_node.c): START
    when the repetition counter advances, RESET the tick after a repetition ended in a fault."""
    a = s.a
    reps = int(s.sc["task"].get("repetitions", 1))
    mode = int(round(_param(s, "mode")))
    rep = a["rep"]
    ph = a["phase"]
    with open(path, "w", encoding="ascii") as f:
        prev_rep = 0
        reset_next = False
        running_fault = False
        for i in range(len(a)):
            cmd = 0
            if reset_next:
                cmd, reset_next = CMD_RESET, False
            elif rep[i] > prev_rep:
                cmd = CMD_START
                running_fault = False
            if ph[i] == PHASE_FAULT and not running_fault and rep[i] >= 1:
                running_fault = True
                reset_next = rep[i] < reps
            prev_rep = rep[i]
            d = np.round(a["duty"][i] * 32768).astype(int)
            f.write(f"{a['tick'][i]} {a['enc_raw'][i][0] & 0xFFFFFFFF} {a['enc_raw'][i][1] & 0xFFFFFFFF} "
                    f"{a['force_raw'][i][0]} {a['force_raw'][i][1]} {a['fresh'][i]} {cmd} {mode} "
                    f"{ph[i]} {d[0]} {d[1]}\n")


def _param(s: Session, name: str) -> float:
    v = kvfile.as_dict(os.path.join(s.folder, "firmware.params"), OSError, lenient=True).get(name)
    return 0.0 if v is None else float(v)


def count_instructions(replay: str, s: Session, work: str) -> dict:
    """Instructions of ctl_step per tracking tick: the replay dumps one callgrind part per
    tracking tick (the other phases run the same approach/retract/return code in every mode:
    `make bench-ctl` has their worst case)."""
    os.makedirs(work, exist_ok=True)
    inp = os.path.join(work, "inputs.txt")
    replay_inputs(s, inp)
    prof = os.path.join(work, "callgrind.out")
    cmd = ["valgrind", "--tool=callgrind", "--toggle-collect=ctl_step", "--combine-dumps=yes",
           "--dump-line=no", f"--callgrind-out-file={prof}", replay,
           os.path.join(s.folder, "firmware.params"), inp, str(PHASE_TRACK)]
    r = subprocess.run(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    if r.returncode != 0:
        err = [l for l in r.stderr.splitlines() if l.startswith("ctl_replay")] or r.stderr.splitlines()[-3:]
        raise RuntimeError(f"replay of {s.folder}: {' '.join(err)}")
    dumped = len(r.stdout.split())
    g = subprocess.run(["grep", "-a", "^totals:", prof], stdout=subprocess.PIPE, text=True)
    counts = [int(l.split()[1]) for l in g.stdout.splitlines()]
    os.remove(prof)
    # one part per dumped step, then the part of the exit (the steps after the last dump)
    if len(counts) == dumped + 1:
        counts = counts[:-1]
    if len(counts) != dumped:
        raise RuntimeError(f"replay of {s.folder}: {len(counts)} profile parts for {dumped} steps")
    tr = np.array(counts)
    if len(tr) == 0:
        return {"track_mean": None, "track_max": None, "ticks": int(len(s.a)), "track_ticks": 0}
    return {"track_mean": float(tr.mean()), "track_max": int(tr.max()),
            "track_p99": float(np.percentile(tr, 99)), "ticks": int(len(s.a)),
            "track_ticks": int(len(tr))}


# ---- tables ------------------------------------------------------------------------------------

def f2(v, fmt="{:.2f}"):
    return "—" if v is None else fmt.format(v)


def table(task: str, results: dict) -> str:
    t = scen.TASKS[task]
    lines = [f"### {task}: {t['title']}", "",
             "| controller | peak [N] | steady Δf [N] | RMS Δf slide [N] | Δf end [N] | "
             "RMS Δv_t [mm/s] | e_t end [mm] | in contact [mm] | outcome |",
             "|---|---|---|---|---|---|---|---|---|"]
    notes = []
    for row in scen.ROWS:
        res = results.get((task, row))
        label = scen.ROWS[row][0]
        if res is None:
            continue
        if "error" in res:
            lines.append(f"| {label} | — | — | — | — | — | — | — | not run: {res['error']} |")
            continue
        reps = res["reps"]
        kind = scen.ROWS[row][4]
        for r in reps:
            name = label if len(reps) == 1 else f"{label}, rep {r['rep']}"
            steady = f2(r.get("steady"), "{:+.3f}")
            if kind == "hybrid" and "steady" in r:
                steady += "¹"
            contact = ("holds" if kind == "hold" else
                       f2(r.get("contact_mm"), "{:.0f}") + f" / {res['length_mm']:.0f}")
            if r.get("reapproaches"):
                contact += f", {r['reapproaches']} re-app."
            lines.append(
                f"| {name} | {f2(r.get('peak_true'), '{:.1f}')} | {steady} | "
                f"{f2(r.get('rms_slide'), '{:.3f}')} | {f2(r.get('end'), '{:+.3f}')} | "
                f"{f2(r.get('rms_vt_mm_s'), '{:.2f}')} | {f2(r.get('et_end_mm'), '{:+.3f}')} | "
                f"{contact} | {r['outcome']} |")
        if res.get("by_rep"):
            notes.append(f"{label}, every repetition: " + "; ".join(
                f"{i + 1}: {f2(x.get('rms_slide'), '{:.3f}')} N"
                + ("" if x["outcome"] == "done" else f" ({x['outcome']})")
                for i, x in enumerate(res["by_rep"])) + " (RMS Δf slide, outcome if not done)")
    return "\n".join(lines + ([""] + notes if notes else []))


def ir_table(task: str, results: dict) -> str:
    lines = [f"### Instructions per tracking tick of ctl_step (callgrind, replay of the {task} sessions)",
             "", "| controller | mean | 99th percentile | max | tracking ticks (of all ticks) |",
             "|---|---|---|---|---|"]
    for row in scen.ROWS:
        res = results.get((task, row))
        if res is None:
            continue
        label = scen.ROWS[row][0]
        ir = res.get("ir")
        if ir and ir.get("track_mean") is not None:
            lines.append(f"| {label} | {ir['track_mean']:.0f} | {ir['track_p99']:.0f} | {ir['track_max']} | "
                         f"{ir['track_ticks']} ({ir['ticks']}) |")
        else:
            why = res.get("ir_error") or res.get("error") or ("no tracking tick" if ir else "not replayed")
            lines.append(f"| {label} | not measured: {why} | — | — | — |")
    return "\n".join(lines)


def git_commit() -> str:
    """HEAD (+ a note when firmware/sim/hil have uncommitted changes); a tree exported without
    .git (git archive, to measure exactly one commit in a shared checkout) names it in
    SCARA_COMMIT."""
    if os.environ.get("SCARA_COMMIT"):
        return os.environ["SCARA_COMMIT"] + " (exported tree)"
    try:
        c = subprocess.run(["git", "rev-parse", "--short", "HEAD"], cwd=ROOT, capture_output=True,
                           text=True).stdout.strip()
        dirty = subprocess.run(["git", "status", "--porcelain", "--untracked-files=no", "--",
                                "firmware", "sim", "hil", "tools/compare"], cwd=ROOT,
                               capture_output=True, text=True).stdout.strip()
        return c + (" + uncommitted changes in firmware/sim/hil" if dirty else "")
    except OSError:
        return "?"


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--build", default="build")
    ap.add_argument("--out", required=True)
    ap.add_argument("--jobs", type=int, default=2, help="sessions at a time (default 2)")
    ap.add_argument("--tasks", default=",".join(scen.REPORT_TASKS),
                    help="tasks or the groups 'straight', 'contour' (default: every task)")
    ap.add_argument("--resume", action="store_true",
                    help="keep the contour sessions already analysed in --out (their compare.json) "
                         "whose scenario file is unchanged; run the others")
    ap.add_argument("--keep-logs", action="store_true",
                    help="keep the contour tasks' session logs (deleted once analysed)")
    ap.add_argument("--rows", default=",".join(scen.ROWS))
    ap.add_argument("--ir-tasks", default="wall",
                    help="tasks whose sessions are replayed under callgrind (default wall; "
                         "'' = none)")
    ap.add_argument("--doc", help="replace the compare:begin/end section of this file")
    ap.add_argument("--no-run", action="store_true",
                    help="analyse the session folders already in --out (no new sessions)")
    o = ap.parse_args()
    groups = {"straight": scen.STRAIGHT_TASKS, "contour": scen.CONTOUR_TASKS}
    tasks = [x for t in o.tasks.split(",") if t for x in groups.get(t, [t])]
    rows = [r for r in o.rows.split(",") if r]
    bad = [t for t in tasks if t not in scen.TASKS] + [r for r in rows if r not in scen.ROWS]
    if bad or not 1 <= o.jobs <= 2:
        print(f"compare.py: unknown task/row {', '.join(bad)} (tasks: {', '.join(scen.TASKS)}; rows: "
              f"{', '.join(scen.ROWS)}) or --jobs {o.jobs} not in 1..2" if bad else
              f"compare.py: --jobs {o.jobs}: expected 1 or 2 (this machine is shared)", file=sys.stderr)
        return 2
    ir_tasks = [t for t in o.ir_tasks.split(",") if t]
    stale = scen.check()
    if stale:
        for b in stale:
            print(f"compare.py: {b}: run python3 tools/compare/scenarios.py --write", file=sys.stderr)
        return 1
    replay = os.path.join(ROOT, o.build, "host", "tools", "compare", "ctl_replay")
    if ir_tasks and (shutil.which("valgrind") is None or not os.path.exists(replay)):
        print(f"compare.py: needs valgrind and {replay} (make BUILD={o.build} report-compare builds it)",
              file=sys.stderr)
        return 1
    os.makedirs(o.out, exist_ok=True)
    fnames = fault_names()
    jobs = [(t, r) for t in tasks for r in rows if r in scen.task_rows(t)]
    t_start = time.monotonic()
    results: dict = {}

    def one(job):
        task, row = job
        sc_path = os.path.join(scen.OUT, task, row + ".toml")
        folder = os.path.join(o.out, task, row)
        with open(sc_path, "rb") as f:
            sc_hash = hashlib.sha256(f.read()).hexdigest()
        cached = os.path.join(folder, "compare.json")
        if (o.resume or o.no_run) and os.path.exists(cached):
            with open(cached, encoding="utf-8") as f:
                old = json.load(f)
            if old.get("scenario_sha256") == sc_hash:
                old["reused"] = True
                return job, old
        if o.no_run:
            ok = os.path.exists(os.path.join(folder, "telemetry.lcmlog"))
            run = {"rc": 0 if ok else 3, "log": [f"{folder}: no session (--no-run)"], "wall_s": 0.0}
        else:
            run = run_session(o.build, sc_path, folder)
        res = {"scenario": os.path.relpath(sc_path, ROOT), "rc": run["rc"], "wall_s": run["wall_s"]}
        if run["rc"] not in (0, 1) or not os.path.exists(os.path.join(folder, "telemetry.lcmlog")):
            res["error"] = f"hil/run exit {run['rc']}: " + " / ".join(run["log"][-2:])
            return job, res
        # a session that failed as a session (a process crashed, hung or was stopped, the runner
        # could not read a log) is an error of the run, not a result of the controller; a
        # controller that faulted or never tracked is a result (the scenarios allow faults)
        try:
            with open(os.path.join(folder, "report.json"), encoding="utf-8") as f:
                failure = json.load(f).get("failure")
        except (OSError, ValueError) as e:
            failure = {"process": "runner", "reason": f"report.json: {e}"}
        if failure:
            res["error"] = (f"session failed ({failure.get('process', '?')}): "
                            f"{failure.get('reason', failure)}")
            return job, res
        try:
            s = Session(folder)
            kind = scen.ROWS[row][4]
            L = _param(s, "trk_len")  # [m]: the task's length, or its laps' (hil/run derives it)
            res["length_mm"] = 1000 * L
            nrep = int(s.sc["task"].get("repetitions", 1))
            reps = [1] if nrep == 1 else [1, nrep]
            if scen.TASKS[task].get("contour"):
                res["reps"] = [analyse_contour(s, row, L, fnames)]
                save_trace(s, folder)
                if not o.keep_logs:
                    for n in LOG_FILES:
                        if os.path.exists(os.path.join(folder, n)):
                            os.remove(os.path.join(folder, n))
            else:
                res["reps"] = [analyse_rep(s, r, kind, L, fnames) for r in reps]
            fails = gain_check_failures(folder)
            if fails:
                res["gain_check"] = fails
                for r in res["reps"]:
                    r["outcome"] += "; gain condition " + "; ".join(fails) + " not met"
            if nrep > 1:
                res["by_rep"] = [analyse_rep(s, r, kind, L, fnames) for r in range(1, nrep + 1)]
            if task in ir_tasks:
                try:
                    res["ir"] = count_instructions(replay, s, os.path.join(o.out, "replay", task, row))
                except RuntimeError as e:
                    res["ir_error"] = str(e)
        except (OSError, ValueError, KeyError, lcmlog.LogError) as e:
            res["error"] = f"analysis of {folder}: {e}"
        if scen.TASKS[task].get("contour") and "error" not in res:
            res["scenario_sha256"] = sc_hash
            with open(cached, "w", encoding="utf-8") as f:
                json.dump(res, f, indent=1)
        return job, res

    with cf.ThreadPoolExecutor(max_workers=o.jobs) as ex:
        for job, res in ex.map(one, jobs):
            results[job] = res
            first = res.get("reps", [{}])[0]
            took = "kept" if res.get("reused") else f"{res['wall_s']:.1f} s"
            print(f"compare: {job[0]}/{job[1]}: {res.get('error') or first.get('outcome')}  [{took}]",
                  flush=True)
    wall = time.monotonic() - t_start
    stamp = datetime.datetime.now(datetime.timezone.utc).strftime("%Y-%m-%d %H:%M UTC")
    reused = sum(1 for v in results.values() if v.get("reused"))
    ran = len(jobs) - reused
    session_s = sum(v.get("wall_s", 0.0) for v in results.values())
    head = (f"Measured {stamp}, commit {git_commit()}, `make report-compare` "
            f"({len(jobs)} sessions: {ran} run now, {wall / 60:.1f} min wall with {o.jobs} at a time"
            + (f"; {reused} analysed earlier into the same --out and kept by --resume" if reused else "")
            + f"; the sessions' own wall times sum to {session_s / 60:.1f} min).")
    straight = [t for t in tasks if not scen.TASKS[t].get("contour")]
    contour = [t for t in tasks if scen.TASKS[t].get("contour")]
    md_s = "\n\n".join([head] + [table(t, results) for t in straight] +
                         [ir_table(t, results) for t in ir_tasks if t in straight]) + "\n"
    plots = contour_plots(contour, o.out, results) if contour else []
    md_c = ""
    if contour:
        md_c = "\n\n".join([head, contour_summary(contour, results)] +
                            [contour_table(t, results) for t in contour]) + "\n"
    md = (md_s if straight else "") + ("\n" + md_c if contour else "")
    with open(os.path.join(o.out, "comparison.md"), "w", encoding="utf-8") as f:
        f.write("# Comparison of the interaction controllers\n\n" + FIGURES + "\n" + md)
    with open(os.path.join(o.out, "comparison.json"), "w", encoding="utf-8") as f:
        json.dump({"measured": stamp, "commit": git_commit(),
                   "results": {f"{t}/{r}": v for (t, r), v in results.items()}}, f, indent=1)
    print(md)
    if o.doc:
        with open(o.doc, encoding="utf-8") as f:
            doc = f.read()
        sections = []
        if straight:
            sections.append(("<!-- compare:begin -->", "<!-- compare:end -->", md_s))
        if contour:
            # the plots beside the doc, linked from the section
            pdir = os.path.join(os.path.dirname(os.path.abspath(o.doc)), "comparison-contour")
            os.makedirs(pdir, exist_ok=True)
            links = []
            for pth in plots:
                shutil.copy(pth, os.path.join(pdir, os.path.basename(pth)))
                n = os.path.basename(pth)
                links.append(f"![{n}](comparison-contour/{n})")
            sections.append(("<!-- compare-contour:begin -->", "<!-- compare-contour:end -->",
                             md_c + ("\nForce traces (firmware f_n against the path; dotted: lap not "
                                     "completed; black: hybrid):\n\n" + "\n".join(links) + "\n"
                                     if links else "")))
        for b, e, text in sections:
            new = replace_section(doc, b, e, text)
            if new is None:
                print(f"compare.py: {o.doc}: no {b} ... {e} section", file=sys.stderr)
                return 1
            doc = new
        with open(o.doc, "w", encoding="utf-8") as f:
            f.write(doc)
        print(f"compare.py: tables written into {o.doc}")
    errors = [f"{t}/{r}: {v['error']}" for (t, r), v in results.items() if "error" in v]
    errors += [f"{t}/{r}: {v['ir_error']}" for (t, r), v in results.items() if "ir_error" in v]
    for e in errors:
        print(f"compare.py: {e}", file=sys.stderr)
    return 1 if errors else 0


if __name__ == "__main__":
    sys.exit(main())
