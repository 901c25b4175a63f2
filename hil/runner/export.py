"""A session as one table: the firmware's telemetry and the plant's ground truth, one row per tick.

    hil/run --export csv|parquet|npz DIR [--export-out FILE]     (or python -m hil.runner.export)

writes DIR/session.csv, DIR/session.parquet or DIR/session.npz.  Columns (docs/export.md, which
`python -m hil.runner.export --columns-md` regenerates; a test checks it is current):

  - every member of scara.telemetry_t (hil/lcm/telemetry_t.lcm) under its own name; an array
    member m[N] becomes m_0 .. m_{N-1} (q_0 = joint 1); units from the .lcm file's comments;
  - every member of scara.plant_truth_t (hil/lcm/plant_truth_t.lcm) as truth_<name>, joined on
    the tick (the truth message answering the SYNC of that tick); float64 whatever the member's
    type, NaN where the plant sent no truth for the tick (truth_present = 0);
  - derived: t_s (tick / 1 kHz), fn_set (the nominal set-point fn_ref - fn_ilc, paper eq. 14),
    fn_err (fn_set - fn, what the report's RMS is of), truth_fn (the true normal contact force).

load(path) returns a pandas DataFrame from any of the three files (the loader is the documented
way to read them: it restores the column types the CSV loses); session_frame(folder) builds the
same DataFrame straight from a session folder's logs.
"""
from __future__ import annotations

import argparse
import os
import re
import sys

import numpy as np

from . import lcmlog, lcmtype, procs, telemetry

FORMATS = ("csv", "parquet", "npz")
TICK_HZ = 1000.0
LCM_DIR = telemetry.LCM_DIR


class ExportError(RuntimeError):
    """A session that cannot be exported, or an export file that cannot be loaded."""


def _units(lcm_path: str) -> dict[str, tuple[str, str]]:
    """member -> (unit, comment) from the .lcm file's trailing comments: the unit is the [..] of
    the member's comment ("various" when it names several); a member without a comment, of the
    same type as the member just before it, shares its unit and comment (`double x; // tip
    position [m]` then `double y;`)."""
    out: dict[str, tuple[str, str]] = {}
    prev = ("", "", "", "")  # name, type, unit, comment
    with open(lcm_path, encoding="utf-8") as fh:
        text = fh.read()
    lines = text[text.index("{") + 1:].splitlines()
    for i, ln in enumerate(lines):
        m = re.match(r"\s*(\w+)\s+(\w+)\s*(\[\s*\d+\s*\])?\s*;\s*(?://\s*(.*))?$", ln)
        if not m:
            continue
        typ, name, comment = m.group(1), m.group(2), (m.group(4) or "").strip()
        j = i + 1  # a comment continued on the following comment-only lines
        while comment and j < len(lines) and re.match(r"\s{8,}//", lines[j]):
            comment += " " + lines[j].strip()[2:].strip()
            j += 1
        if comment:
            units = sorted({u.strip() for u in re.findall(r"\[([^\]]*)\]", comment)
                            if not re.fullmatch(r"[-\d., ]+\)?", u)})
            unit = units[0] if len(units) == 1 else ("various" if units else "")
            prev = (name, typ, unit, comment)
            out[name] = (unit, comment)
        elif typ == prev[1] == "double" and prev[3]:
            out[name] = (prev[2], f"as {prev[0]}: {prev[3]}")
        else:
            prev = (name, typ, "", "")
            out[name] = ("", "")
    return out


def _flat(struct: lcmtype.LcmStruct, arr: np.ndarray, prefix: str = "") -> dict[str, np.ndarray]:
    cols = {}
    for _typ, name, dims in struct.members:
        v = arr[name]
        if dims:
            for k in range(int(dims[0])):
                cols[f"{prefix}{name}_{k}"] = v[:, k]
        else:
            cols[f"{prefix}{name}"] = v
    return cols


def columns() -> list[tuple[str, str, str, str]]:
    """(column, dtype, unit, what) of the table, in order."""
    out = []
    for typ_name, prefix, src in (("telemetry_t", "", "telemetry_t"), ("plant_truth_t", "truth_", "plant_truth_t")):
        st = telemetry._type(typ_name)
        units = _units(os.path.join(LCM_DIR, f"{typ_name}.lcm"))
        for typ, name, dims in st.members:
            if prefix and name == "tick":
                continue  # the join key: the row's tick
            unit, what = units.get(name, ("", ""))
            dt = np.dtype(lcmtype._PRIM[typ]).newbyteorder("=").name if not prefix else "float64"
            if dims:
                for k in range(int(dims[0])):
                    out.append((f"{prefix}{name}_{k}", dt, unit, f"{src}.{name}[{k}]" + (f": {what}" if what else "")))
            else:
                out.append((f"{prefix}{name}", dt, unit, f"{src}.{name}" + (f": {what}" if what else "")))
        if prefix:
            out.append(("truth_present", "int8", "", "1 where the plant's truth for this tick is in the log, else 0 "
                        "(then every truth_* column is NaN)"))
            out.append(("truth_fn", "float64", "N", "derived: true normal contact force, truth_contact_force "
                        "projected on truth_contact_normal, 0 out of contact (what report.json's rms_fn_sensor "
                        "compares fn with)"))
    out.insert(2, ("t_s", "float64", "s", "derived: tick / 1 kHz (the firmware's clock; lockstep and "
                   "real time alike)"))
    out += [("fn_set", "float64", "N", "derived: nominal normal-force set-point fn_ref - fn_ilc (after the ramp, "
             "without the ILC correction; paper eq. 14)"),
            ("fn_err", "float64", "N", "derived: normal-force error fn_set - fn (report.json's rms_fn is its RMS "
             "over a repetition's tracking phase, phase == 2)")]
    return out


def table(tel: np.ndarray, truth: np.ndarray | None) -> dict[str, np.ndarray]:
    """The table's columns (order of columns()) from decoded telemetry_t / plant_truth_t rows."""
    ts = telemetry._type("telemetry_t")
    cols = _flat(ts, tel)
    cols = {k: np.asarray(v).astype(np.dtype(v.dtype).newbyteorder("="), copy=False) for k, v in cols.items()}
    n = len(tel)
    tick = cols["tick"]
    ps = telemetry._type("plant_truth_t")
    idx = np.full(n, -1, dtype=np.int64)
    if truth is not None and len(truth):
        pos = {int(t): i for i, t in enumerate(truth["tick"])}
        idx = np.array([pos.get(int(t), -1) for t in tick], dtype=np.int64)
    ok = idx >= 0
    tcols = _flat(ps, truth if truth is not None else np.zeros(0, dtype=ps.dtype), "truth_")
    for k, v in tcols.items():
        if k == "truth_tick":
            continue
        col = np.full(n, np.nan)
        if ok.any():
            col[ok] = np.asarray(v, dtype=np.float64)[idx[ok]]
        cols[k] = col
    cols["truth_present"] = ok.astype(np.int8)
    fn_true = np.full(n, np.nan)
    if ok.any():
        f = (cols["truth_contact_force_0"] * cols["truth_contact_normal_0"]
             + cols["truth_contact_force_1"] * cols["truth_contact_normal_1"])
        fn_true[ok] = np.where(cols["truth_in_contact"][ok] != 0, f[ok], 0.0)
    cols["truth_fn"] = fn_true
    cols["t_s"] = tick.astype(np.float64) / TICK_HZ
    cols["fn_set"] = cols["fn_ref"] - cols["fn_ilc"]
    cols["fn_err"] = cols["fn_set"] - cols["fn"]
    order = [c for c, *_ in columns()]
    missing = [c for c in order if c not in cols]
    if missing:
        raise ExportError(f"internal: columns {missing} not built")
    return {c: cols[c] for c in order}


def session_arrays(folder: str) -> tuple[np.ndarray, np.ndarray | None]:
    """The decoded telemetry_t and plant_truth_t rows of a session folder (truth None when the
    session has no truth log)."""
    if not os.path.isdir(folder):
        raise ExportError(f"{folder}: no such folder (expected a session folder written by hil/run)")
    tel_p = os.path.join(folder, procs.F_TELEMETRY)
    if not os.path.isfile(tel_p):
        raise ExportError(f"{tel_p}: no such file (the folder has no telemetry to export)")
    out = []
    for p, ch, typ in ((tel_p, telemetry.TELEMETRY_CHANNEL, "telemetry_t"),
                       (os.path.join(folder, procs.F_TRUTH), telemetry.TRUTH_CHANNEL, "plant_truth_t")):
        if not os.path.isfile(p):
            out.append(None)
            continue
        try:
            evs = lcmlog.read(p, truncated_ok=True)
            out.append(telemetry._type(typ).decode([e.data for e in evs if e.channel == ch], ch))
        except (lcmlog.LogError, lcmtype.LcmTypeError) as e:
            raise ExportError(f"{p}: {e}") from None
    if not len(out[0]):
        raise ExportError(f"{tel_p}: no {telemetry.TELEMETRY_CHANNEL} message in the log")
    return out[0], out[1]


def session_frame(folder: str):
    """The session's table as a pandas DataFrame, straight from its logs."""
    import pandas as pd
    return pd.DataFrame(table(*session_arrays(folder)))


def _need(mod: str, fmt: str):
    try:
        return __import__(mod)
    except ImportError:
        raise ExportError(f"format {fmt} needs the Python package {mod}, which is not installed in this "
                          f"interpreter ({sys.executable}); run `make deps` (tools/requirements.txt pins it)") from None


def write(cols: dict[str, np.ndarray], fmt: str, path: str) -> str:
    if fmt not in FORMATS:
        raise ExportError(f"export format {fmt!r}: expected one of {', '.join(FORMATS)}")
    tmp = path + ".tmp"
    if fmt == "npz":
        with open(tmp, "wb") as fh:
            np.savez_compressed(fh, **cols)
    else:
        pd = _need("pandas", fmt)
        df = pd.DataFrame(cols)
        if fmt == "csv":
            # Python's shortest round-trip repr of each double: load() reads back the same bits
            df.to_csv(tmp, index=False, lineterminator="\n")
        else:
            _need("pyarrow", fmt)
            df.to_parquet(tmp, index=False, engine="pyarrow", compression="zstd")
    os.replace(tmp, path)
    return path


def export(folder: str, fmt: str, dest: str | None = None) -> str:
    """Write the session folder's table as DIR/session.<fmt> (or dest) and return its path."""
    if fmt not in FORMATS:
        raise ExportError(f"export format {fmt!r}: expected one of {', '.join(FORMATS)}")
    cols = table(*session_arrays(folder))
    return write(cols, fmt, dest or os.path.join(folder, f"session.{fmt}"))


def load(path: str):
    """A file written by export() as a pandas DataFrame, with the column types of columns()."""
    import pandas as pd
    if not os.path.isfile(path):
        raise ExportError(f"{path}: no such file")
    ext = os.path.splitext(path)[1].lstrip(".")
    want = {c: dt for c, dt, *_ in columns()}
    if ext == "csv":
        df = pd.read_csv(path, dtype=want)  # pandas 3 parses doubles exactly (round trip)
    elif ext == "parquet":
        _need("pyarrow", "parquet")
        df = pd.read_parquet(path, engine="pyarrow")
    elif ext == "npz":
        with np.load(path) as z:
            df = pd.DataFrame({k: z[k] for k in z.files})
    else:
        raise ExportError(f"{path}: unknown extension .{ext}: expected .csv, .parquet or .npz")
    got = list(df.columns)
    if got != list(want):
        extra = [c for c in got if c not in want]
        miss = [c for c in want if c not in got]
        raise ExportError(f"{path}: columns differ from this version's table (missing {miss[:5]}, "
                          f"unexpected {extra[:5]}): written by another version of the exporter?")
    return df.astype(want)


def columns_markdown() -> str:
    lines = ["| column | type | unit | what |", "|---|---|---|---|"]
    for c, dt, unit, what in columns():
        lines.append(f"| `{c}` | {dt} | {unit or '—'} | {what.replace('|', '/')} |")
    return "\n".join(lines) + "\n"


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(prog="python -m hil.runner.export",
                                 description="Write a session folder's telemetry and ground truth as one "
                                 "table (docs/export.md).")
    ap.add_argument("folder", nargs="?", help="session folder (written by hil/run)")
    ap.add_argument("--format", default="parquet", choices=FORMATS, help="file format (default parquet)")
    ap.add_argument("--out", help="output file (default FOLDER/session.FORMAT)")
    ap.add_argument("--columns-md", action="store_true", help="print the column table of docs/export.md")
    a = ap.parse_args(argv)
    if a.columns_md:
        sys.stdout.write(columns_markdown())
        return 0
    if not a.folder:
        ap.error("a session folder is required")
    try:
        p = export(a.folder, a.format, a.out)
    except ExportError as e:
        print(f"export: {e}", file=sys.stderr)
        return 2
    print(p)
    return 0


if __name__ == "__main__":
    sys.exit(main())
