"""Run a suite of scenarios (the paper's A-F) and tabulate their reports.

usage: python -m hil.runner.suite --out DIR [--build B] [--no-build] SCENARIO.toml ...
       python -m hil.runner.suite --summarize DIR      (tables from the reports already in DIR)

Each scenario runs as `hil/run S --out DIR/<name>`; then DIR/summary.md and DIR/summary.json
hold one row per session: RMS normal-force error at the first and last repetition (raw, LP, HP)
and its ratio, tangential-velocity error, peak force, sensor floor, simulated / wall time.
Exit status 0 when every session passed, 1 otherwise.
"""
from __future__ import annotations

import argparse
import glob
import json
import os
import sys

from . import cli

COLS = [("session", "{}"), ("workpiece", "{}"), ("v [mm/s]", "{:g}"), ("ILC λ", "{}"), ("reps", "{}"),
        ("rms fn 1st [N]", "{:.3f}"), ("rms fn last [N]", "{:.3f}"), ("ratio", "{:.3f}"),
        ("LP 1st", "{:.3f}"), ("LP last", "{:.3f}"), ("LP ratio", "{:.3f}"),
        ("HP 1st", "{:.3f}"), ("HP last", "{:.3f}"), ("HP ratio", "{:.3f}"),
        ("rms vt 1st [mm/s]", "{:.2f}"), ("rms vt last [mm/s]", "{:.2f}"), ("vt ratio", "{:.3f}"),
        ("peak fn [N]", "{:.1f}"), ("sensor floor [N]", "{:.3f}"), ("sim [s]", "{:.1f}"),
        ("wall [s]", "{:.1f}"), ("× real time", "{:.1f}"), ("passed", "{}")]


def row_of(doc: dict) -> dict:
    s = doc["summary"]
    sc = doc["scenario"]
    lam = sc["ilc"].get("memory")
    floor = [r["rms_fn_sensor"] for r in doc["repetitions"] if r.get("rms_fn_sensor") is not None]
    vt = lambda k: None if s.get(k) is None else s[k] * 1000.0  # noqa: E731
    return {
        "session": sc["name"], "workpiece": sc["workpiece"].get("name") or "user",
        "v [mm/s]": sc["task"]["velocity_mm_s"],
        "ILC λ": ("off" if not sc["ilc"]["enabled"] else ("default" if lam is None else f"{lam:g}")),
        "reps": s.get("repetitions_complete", 0),
        "rms fn 1st [N]": s.get("rms_fn_first"), "rms fn last [N]": s.get("rms_fn_last"),
        "ratio": s.get("rms_fn_ratio"),
        "LP 1st": s.get("rms_fn_lp_first"), "LP last": s.get("rms_fn_lp_last"), "LP ratio": s.get("rms_fn_lp_ratio"),
        "HP 1st": s.get("rms_fn_hp_first"), "HP last": s.get("rms_fn_hp_last"), "HP ratio": s.get("rms_fn_hp_ratio"),
        "rms vt 1st [mm/s]": vt("rms_vt_first"), "rms vt last [mm/s]": vt("rms_vt_last"),
        "vt ratio": s.get("rms_vt_ratio"), "peak fn [N]": s.get("peak_fn_max"),
        "sensor floor [N]": (sum(floor) / len(floor)) if floor else None,
        "sim [s]": doc["sim_time_s"], "wall [s]": doc["wall_time_s"], "× real time": doc["speed"],
        "passed": "yes" if doc["passed"] else "**no**" + (f" ({doc['failure']['process']})" if doc["failure"] else ""),
    }


def table(rows: list[dict]) -> str:
    out = ["| " + " | ".join(c for c, _ in COLS) + " |", "|" + "---|" * len(COLS)]
    for r in rows:
        out.append("| " + " | ".join("—" if r[c] is None else f.format(r[c]) for c, f in COLS) + " |")
    return "\n".join(out) + "\n"


def summarize(folder: str) -> tuple[list[dict], bool]:
    docs = []
    for p in sorted(glob.glob(os.path.join(folder, "*", "report.json"))):
        with open(p, encoding="utf-8") as fh:
            docs.append(json.load(fh))
    rows = [row_of(d) for d in docs]
    ok = bool(docs) and all(d["passed"] for d in docs)
    with open(os.path.join(folder, "summary.json"), "w", encoding="utf-8") as fh:
        json.dump(rows, fh, indent=2)
    with open(os.path.join(folder, "summary.md"), "w", encoding="utf-8") as fh:
        fh.write(f"# HIL suite summary ({len(docs)} sessions)\n\n"
                 "RMS normal-force error over the tracking phase at the first and the last repetition, "
                 "raw and 0.25 Hz low-/high-pass (docs/report.md); ratio = last / first.\n\n" + table(rows))
    return rows, ok


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(prog="hil-suite")
    ap.add_argument("scenarios", nargs="*")
    ap.add_argument("--out", required=False)
    ap.add_argument("--build", default=os.environ.get("BUILD", "build"))
    ap.add_argument("--no-build", action="store_true")
    ap.add_argument("--summarize", metavar="DIR")
    ap.add_argument("--transport", help="run every scenario on this transport instead of its own")
    a = ap.parse_args(argv)
    if a.summarize:
        rows, ok = summarize(a.summarize)
        print(table(rows))
        return 0 if ok else 1
    if not a.out or not a.scenarios:
        print("hil-suite: --out DIR and at least one scenario are required", file=sys.stderr)
        return 2
    os.makedirs(a.out, exist_ok=True)
    built = a.no_build
    for s in a.scenarios:
        try:
            sc = cli.load_scenario(s, a.transport)
        except cli.scenario.ScenarioError as e:
            print(f"hil-suite: bad scenario: {e}", file=sys.stderr)
            return 2
        print(f"== {sc.name}", flush=True)
        args = [s, "--out", os.path.join(a.out, sc.name), "--build", a.build, "--force"]
        if built:
            args.append("--no-build")
        if a.transport:
            args += ["--transport", a.transport]
        rc = cli.main(args)
        built = True  # build once
        if rc in (2, 3):
            return rc
    rows, ok = summarize(a.out)
    print(table(rows))
    print(f"suite: {os.path.join(a.out, 'summary.md')}")
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())
