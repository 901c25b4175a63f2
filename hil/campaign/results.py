"""The campaign's results table (results.csv, results.parquet when pyarrow is installed), its
summary (summary.md) and plots.  The columns are documented in docs/campaigns.md (COLUMNS)."""
from __future__ import annotations

import csv
import json
import math
import os

# (column, unit, meaning); the varied keys' columns come after `seed`, named by their key
COLUMNS = [
    ("row_id", "", "row id (r0000 ...): the row's folder sessions/<row_id>/"),
    ("index", "", "row index in the expansion order (grid point major, sample draw minor)"),
    ("seed", "", "the session's seed, derived from the campaign seed and the index"),
    ("status", "", "passed, failed (the session ran; its checks failed), error (could not run)"),
    ("passed", "", "the session passed its checks (report.json `passed`)"),
    ("failure", "", "why it failed: the failing process or the failed checks"),
    ("reps", "", "repetitions that reached their tracking phase"),
    ("rms_fn_first_n", "N", "RMS normal-force error, first repetition (raw)"),
    ("rms_fn_last_n", "N", "RMS normal-force error, last repetition (raw)"),
    ("rms_fn_lp_first_n", "N", "the same after the 0.25 Hz low-pass, first repetition"),
    ("rms_fn_lp_last_n", "N", "the same after the 0.25 Hz low-pass, last repetition"),
    ("rms_fn_hp_first_n", "N", "the same after the 0.25 Hz high-pass, first repetition"),
    ("rms_fn_hp_last_n", "N", "the same after the 0.25 Hz high-pass, last repetition"),
    ("rms_vt_first_mm_s", "mm/s", "RMS tangential-velocity error, first repetition"),
    ("rms_vt_last_mm_s", "mm/s", "RMS tangential-velocity error, last repetition"),
    ("peak_fn_n", "N", "peak |normal force| while tracking, any repetition (report.json)"),
    ("osc_rms1s_max_n", "N", "max over the session of the 1-s sliding RMS of the normal-force error, "
                             "after the first 0.5 s of each contact (hil/campaign/osc.py)"),
    ("osc_rms1s_ratio", "", "osc_rms1s_max_n / force set-point (issue 14: <= 0.05)"),
    ("osc_rms1s_at_s", "s", "simulated time at the end of that worst 1-s window"),
    ("osc_peak_fn_n", "N", "peak |normal force| over the same samples (after 0.5 s of contact)"),
    ("osc_peak_ratio", "", "osc_peak_fn_n / force set-point (issue 14: <= 1.5)"),
    ("faults", "", "fault codes latched in the session (space-separated), empty = none"),
    ("frames_lost", "", "frames lost over the session"),
    ("sim_time_s", "s", "simulated time of the session"),
    ("session_wall_s", "s", "wall time of the session's processes (report.json wall_time_s)"),
    ("row_wall_s", "s", "wall time of the whole row on its worker (session + analysis + plots)"),
    ("worker", "", "the worker that ran the row (local-<slot> or dask:<worker name>@<host>)"),
    ("host", "", "host name of that worker"),
    ("spec_hash", "", "hash of the row's scenario and plant files (a changed row is rerun)"),
    ("git_commit", "", "git describe of the checkout that ran the session"),
]
ISSUE14_RMS1S = 0.05
ISSUE14_PEAK = 1.5


def columns(varied: list[str]) -> list[str]:
    names = [c for c, _, _ in COLUMNS]
    i = names.index("seed") + 1
    return names[:i] + list(varied) + names[i:]


def _cell(v):
    if v is None:
        return ""
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, float):
        return repr(v)
    if isinstance(v, (list, dict)):
        return json.dumps(v, separators=(",", ":"))
    return str(v)


def label(v):
    if isinstance(v, dict):
        return v.get("label") or v.get("name") or json.dumps(v, sort_keys=True, separators=(",", ":"))
    return v


def write_table(out_dir: str, rows: list[dict], varied: list[str]) -> list[str]:
    """results.csv (and results.parquet when pyarrow can be imported); returns the files."""
    cols = columns(varied)
    tmp = os.path.join(out_dir, "results.csv.tmp")
    with open(tmp, "w", newline="", encoding="utf-8") as fh:
        w = csv.writer(fh)
        w.writerow(cols)
        for r in rows:
            w.writerow([_cell(label(r.get(c))) for c in cols])
    os.replace(tmp, os.path.join(out_dir, "results.csv"))
    files = ["results.csv"]
    try:
        import pyarrow as pa
        import pyarrow.parquet as pq
    except ImportError:
        return files
    data = {c: [(_cell(label(r.get(c))) if isinstance(label(r.get(c)), (list, dict)) else label(r.get(c)))
                for r in rows] for c in cols}
    pq.write_table(pa.table(data), os.path.join(out_dir, "results.parquet"))
    return files + ["results.parquet"]


def read_table(path: str) -> list[dict]:
    with open(path, newline="", encoding="utf-8") as fh:
        return list(csv.DictReader(fh))


def _num(v):
    return v if isinstance(v, (int, float)) and not isinstance(v, bool) and math.isfinite(v) else None


def _f(v, fmt="{:.3f}"):
    return "—" if _num(v) is None else fmt.format(v)


def plots(out_dir: str, rows: list[dict], varied: list[str]) -> list[str]:
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    files = []
    ratios = [r["osc_rms1s_ratio"] * 100 for r in rows if _num(r.get("osc_rms1s_ratio")) is not None]
    if ratios:
        fig, ax = plt.subplots(figsize=(6, 3.5))
        ax.hist(ratios, bins=min(40, max(5, len(ratios) // 3)), color="#4477aa")
        ax.axvline(ISSUE14_RMS1S * 100, color="r", ls="--", label="issue 14 limit (5 %)")
        ax.set_xlabel("max 1-s sliding RMS of the force error / set-point [%]")
        ax.set_ylabel("sessions")
        ax.legend()
        fig.tight_layout()
        fig.savefig(os.path.join(out_dir, "hist_rms1s.png"), dpi=100)
        plt.close(fig)
        files.append("hist_rms1s.png")
    if ratios and varied:
        n = len(varied)
        cols = min(3, n)
        nr = (n + cols - 1) // cols
        fig, axs = plt.subplots(nr, cols, figsize=(4.2 * cols, 3.2 * nr), squeeze=False)
        for ax, k in zip(axs.flat, varied):
            pts = [(label(r.get(k)), r["osc_rms1s_ratio"] * 100) for r in rows
                   if _num(r.get("osc_rms1s_ratio")) is not None]
            xs = [p[0] for p in pts]
            if all(_num(x) is not None for x in xs):
                ax.scatter(xs, [p[1] for p in pts], s=12)
            else:  # categories
                cats = sorted({str(x) for x in xs})
                ax.scatter([cats.index(str(x)) for x in xs], [p[1] for p in pts], s=12)
                ax.set_xticks(range(len(cats)), [c[:12] for c in cats], rotation=45, fontsize=7)
            ax.axhline(ISSUE14_RMS1S * 100, color="r", ls="--", lw=0.8)
            ax.set_xlabel(k, fontsize=8)
            ax.set_ylabel("max 1-s RMS / set-point [%]", fontsize=8)
        for ax in list(axs.flat)[n:]:
            ax.axis("off")
        fig.tight_layout()
        fig.savefig(os.path.join(out_dir, "scatter_rms1s.png"), dpi=90)
        plt.close(fig)
        files.append("scatter_rms1s.png")
    return files


def summary_md(meta: dict, rows: list[dict], varied: list[str], runs: list[dict], pngs: list[str]) -> str:
    done = [r for r in rows if r.get("status") in ("passed", "failed")]
    passed = [r for r in done if r.get("passed")]
    over_rms = [r for r in done if (_num(r.get("osc_rms1s_ratio")) or 0) > ISSUE14_RMS1S]
    over_peak = [r for r in done if (_num(r.get("osc_peak_ratio")) or 0) > ISSUE14_PEAK]
    L = [f"# Campaign {meta['name']}", "", meta.get("description") or "", "",
         f"- campaign file: `{meta['source']}`, seed {meta['seed']}, {meta['rows']} rows",
         f"- complete: {len(done)} of {meta['rows']}; passed {len(passed)}, failed {len(done) - len(passed)}",
         f"- issue 14 oscillation limits (after 0.5 s of contact): 1-s sliding RMS of the force error "
         f"> 5 % of the set-point in {len(over_rms)} session(s); peak force > 1.5x the set-point in "
         f"{len(over_peak)} session(s)", ""]
    r_ok = [r for r in done if _num(r.get("osc_rms1s_ratio")) is not None]
    if r_ok:
        vals = sorted(r["osc_rms1s_ratio"] for r in r_ok)
        L += [f"max 1-s RMS / set-point over the sessions: median {vals[len(vals) // 2] * 100:.2f} %, "
              f"max {vals[-1] * 100:.2f} %", ""]
    if runs:
        L += ["## Engine", "", "| run | engine | workers | sessions | driver wall [s] | sum of row times [s] | "
              "sessions/min | overhead [% of the sessions' time] |", "|---|---|---|---|---|---|---|---|"]
        for i, e in enumerate(runs[-5:]):
            L.append(f"| {e['started_utc']} | {e['engine']} | {e['workers']} | {e['sessions']} | "
                     f"{e['driver_wall_s']:.1f} | {e['sum_row_wall_s']:.1f} | {_f(e.get('sessions_per_min'), '{:.1f}')} | "
                     f"{_f(e.get('overhead_pct'), '{:.1f}')} |")
        L.append("")
    worst = sorted(r_ok, key=lambda r: -r["osc_rms1s_ratio"])[:15]
    show = rows if len(rows) <= 40 else worst
    L += ["## Rows" if len(rows) <= 40 else "## The 15 rows with the largest 1-s RMS / set-point", "",
          "| row | " + " | ".join(varied) + " | status | rms fn 1st / last [N] | rms vt last [mm/s] | "
          "peak [N] | max 1-s RMS [N] (% of set-point) | peak / set-point | faults | wall [s] | worker |",
          "|---|" + "---|" * len(varied) + "---|---|---|---|---|---|---|---|---|"]
    for r in show:
        L.append(f"| {r['row_id']} | " + " | ".join(str(label(r.get(k))) for k in varied) +
                 f" | {r.get('status')} | {_f(r.get('rms_fn_first_n'))} / {_f(r.get('rms_fn_last_n'))} | "
                 f"{_f(r.get('rms_vt_last_mm_s'), '{:.2f}')} | {_f(r.get('peak_fn_n'), '{:.1f}')} | "
                 f"{_f(r.get('osc_rms1s_max_n'))} ({_f((_num(r.get('osc_rms1s_ratio')) or float('nan')) * 100, '{:.1f}')} %) | "
                 f"{_f(r.get('osc_peak_ratio'), '{:.2f}')} | {r.get('faults') or ''} | "
                 f"{_f(r.get('row_wall_s'), '{:.1f}')} | {r.get('worker', '')} |")
    L.append("")
    for p in pngs:
        L += [f"![{p}]({p})", ""]
    L += ["Columns of results.csv: docs/campaigns.md. Rerun a row alone: "
          "`.venv/bin/python -m hil.campaign rerun DIR ROW_ID`.", ""]
    return "\n".join(L)
