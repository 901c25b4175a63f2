"""The firmware's parameter table (firmware/params/params.csv) seen from the runner.

The runner writes the session's parameter file from the scenario: the keys of the scenario that
are firmware parameters (PARAM_MAP) plus [controller.params].  Names and ranges are checked here
against the table, before anything starts, so that a bad scenario is refused with the scenario
file's key; the firmware's loader checks them again.
"""
from __future__ import annotations

import csv
import dataclasses
import math
import os

ROOT = os.path.abspath(os.path.join(os.path.dirname(__file__), "..", ".."))
TABLE_PATH = os.path.join(ROOT, "firmware", "params", "params.csv")


@dataclasses.dataclass(frozen=True)
class Param:
    name: str
    unit: str
    fmt: str
    lo: float
    hi: float
    default: float
    doc: str


def load_table(path: str | None = None) -> dict[str, Param] | None:
    """The table (HIL_PARAM_TABLE overrides the path), or None when the file does not exist."""
    path = path or os.environ.get("HIL_PARAM_TABLE") or TABLE_PATH
    if not os.path.isfile(path):
        return None
    out = {}
    with open(path, encoding="utf-8") as fh:
        rows = [ln for ln in fh if ln.strip() and not ln.lstrip().startswith("#")]
    for i, row in enumerate(csv.DictReader(rows)):
        if i == 0 and row.get("name") == "name":
            continue
        try:
            out[row["name"]] = Param(row["name"], row["unit"], row["format"], float(row["min"]),
                                     float(row["max"]), float(row["default"]), row.get("description", ""))
        except (KeyError, TypeError, ValueError) as e:
            raise ValueError(f"{path}: row {i + 2}: cannot read parameter row ({e})") from None
    return out


# scenario key -> (firmware parameter, conversion from the scenario's unit to the table's unit)
PARAM_MAP: dict[str, tuple[str, callable]] = {
    "task.force_n": ("fn_set", lambda v: v),
    "task.velocity_mm_s": ("vt_set", lambda v: v / 1000.0),
    "task.length_mm": ("trk_len", lambda v: v / 1000.0),
    "start.x_mm": ("start_x", lambda v: v / 1000.0),
    "start.y_mm": ("start_y", lambda v: v / 1000.0),
    "start.elbow": ("elbow", lambda v: 1 if v == "up" else -1),
    "start.approach_deg": ("app_dir", lambda v: v),
    "start.approach_mm_s": ("app_speed", lambda v: v / 1000.0),
    "ilc.enabled": ("ilc_enable", lambda v: 1 if v else 0),
    "ilc.gain": ("ilc_gain", lambda v: v),
    "ilc.memory": ("ilc_lambda", lambda v: v),
}


def check_value(table: dict[str, Param] | None, name: str, value: float) -> str | None:
    """None if value is acceptable for parameter name, else the reason."""
    if table is None:
        return None
    p = table.get(name)
    if p is None:
        return f"the firmware's parameter table ({os.path.relpath(TABLE_PATH, ROOT)}) has no parameter {name!r}"
    if not math.isfinite(value) or value < p.lo or value > p.hi:
        return f"value {value:g} is out of the range of firmware parameter {name} [{p.lo:g}, {p.hi:g}] {p.unit}"
    return None


def format_value(v: float) -> str:
    if isinstance(v, bool):
        return "1" if v else "0"
    if isinstance(v, int) or float(v).is_integer():
        return str(int(v))
    return repr(float(v))


def write_param_file(path: str, values: dict[str, float], header: str) -> None:
    with open(path, "w", encoding="utf-8") as fh:
        fh.write(f"# {header}\n# name = value, in the units of firmware/params/params.csv\n")
        for k in sorted(values):
            fh.write(f"{k} = {format_value(values[k])}\n")
