"""facts — the controller's enumerated facts, read from their one definition (firmware/facts/).

    from hil import facts
    facts.PHASE_TRACK                 # 2
    facts.PHASE_NAMES[2]              # "track"
    facts.FAULT_NAMES[13]             # "force_sat"  (SUP_FAULT_FORCE_SAT)
    facts.FAULT_TEXT[13]              # "force sensor saturated" (what scara-fc prints)
    facts.CONTROLLER_MODES            # ("hybrid", "compliance", ...): index = mode number
    facts.fault_value_text(1, 65536)  # "1.0 N"

The tables are firmware/facts/phases.csv, faults.csv, modes.csv (docs/facts.md). This module
reads them when it is imported, so Python never holds a copy that can go stale; the C header
($(BUILD)/gen/facts_gen.h) and the tables in docs/facts.md and hil/lcm/telemetry_t.lcm are
generated from the same reading (tools/gen_facts.py). Standard library only (the generator runs
at build time before any virtualenv exists).

A bad table gets FactsError naming the file, the line, the column and the value.
"""
from __future__ import annotations

import csv
import io
import math
import os
import re

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
FACTS_DIR = os.path.join(ROOT, "firmware", "facts")

# table -> (columns, C enumerator prefix, the column that names the C enumerator)
TABLES = {
    "phases": (("value", "name", "description"), "CTL_PHASE_", "name"),
    "faults": (("value", "name", "text", "unit", "description"), "SUP_FAULT_", "name"),
    "modes": (("value", "name", "c_name", "book", "ch5", "description"), "CTL_MODE_", "c_name"),
}
# the formats of a fault's tripping value (faults.csv column unit)
FAULT_UNITS = {"": "", "N": "[N] Q15.16", "N·m": "[N·m] Q15.16", "rad/s": "[rad/s] Q7.24",
               "rad": "signed binary angle, 2^31 = π", "m": "[m] Q7.24", "N/tick": "[N/tick] Q15.16",
               "status": "MODE_ST_* bits", "ticks": "ticks", "count": "a raw count"}
_NAME = re.compile(r"[a-z][a-z0-9_]*")
_CNAME = re.compile(r"[A-Z][A-Z0-9_]*")


class FactsError(Exception):
    pass


def _csv_rows(path: str, columns: tuple):
    """(line number, "path:line", cells, row dict) of each data line of a facts table: comments
    and blank lines skipped, the header and every line's column count checked."""
    try:
        with open(path, encoding="utf-8") as f:
            lines = f.readlines()
    except OSError as e:
        raise FactsError(f"{path}: {e.strerror}")
    header = None
    for lineno, line in enumerate(lines, 1):
        if not line.strip() or line.lstrip().startswith("#"):
            continue
        cells = next(csv.reader(io.StringIO(line)))
        where = f"{path}:{lineno}"
        if header is None:
            if tuple(cells) != columns:
                raise FactsError(f"{where}: header {','.join(cells)}: expected {','.join(columns)}")
            header = cells
            continue
        if len(cells) != len(columns):
            raise FactsError(f"{where}: {len(cells)} columns, expected {len(columns)} "
                             f"({','.join(columns)})")
        yield lineno, where, cells, dict(zip(columns, (c.strip() for c in cells)))


def read_table(kind: str, path: str | None = None) -> list[dict]:
    """The rows of one table, checked: values 0, 1, 2, … in order (they are on the wire and in
    logs: a gap or a renumbering is refused), names unique and C-identifier-shaped."""
    if kind not in TABLES:
        raise FactsError(f"unknown facts table '{kind}' (known: {', '.join(TABLES)})")
    columns, _, cname_col = TABLES[kind]
    path = path or os.path.join(FACTS_DIR, kind + ".csv")
    rows, seen = [], {}
    for lineno, where, _, row in _csv_rows(path, columns):
        try:
            row["value"] = int(row["value"], 10)
        except ValueError:
            raise FactsError(f"{where}: column value = '{row['value']}': expected an integer")
        if row["value"] != len(rows):
            raise FactsError(f"{where}: column value = {row['value']}: expected {len(rows)} "
                             f"(values are 0, 1, 2, … in order; they are on the wire: never renumber)")
        if row["value"] > 255:
            raise FactsError(f"{where}: column value = {row['value']}: expected at most 255 (one byte)")
        if not _NAME.fullmatch(row["name"]):
            raise FactsError(f"{where}: column name = '{row['name']}': expected lower-case "
                             f"letters, digits and _")
        if cname_col != "name" and not _CNAME.fullmatch(row[cname_col]):
            raise FactsError(f"{where}: column {cname_col} = '{row[cname_col]}': expected "
                             f"upper-case letters, digits and _")
        for col in {"name", cname_col}:
            key = (col, row[col])
            if key in seen:
                raise FactsError(f"{where}: column {col} = '{row[col]}': already defined at line "
                                 f"{seen[key]}")
            seen[key] = lineno
        if kind == "faults" and row["unit"] not in FAULT_UNITS:
            raise FactsError(f"{where}: column unit = '{row['unit']}': expected one of "
                             f"{', '.join(repr(u) for u in FAULT_UNITS)}")
        if kind == "modes":
            if row["ch5"] not in ("0", "1"):
                raise FactsError(f"{where}: column ch5 = '{row['ch5']}': expected 0 or 1")
            row["ch5"] = row["ch5"] == "1"
        if not row["description"]:
            raise FactsError(f"{where}: column description is empty")
        rows.append(row)
    if not rows:
        raise FactsError(f"{path}: no rows (expected the header {','.join(columns)} and one row "
                         f"per value)")
    return rows


def c_enumerator(kind: str, row: dict) -> str:
    _, prefix, col = TABLES[kind]
    return prefix + row[col].upper()


PHASES_TABLE = read_table("phases")
FAULTS_TABLE = read_table("faults")
MODES_TABLE = read_table("modes")

# phases: PHASE_IDLE = 0 … and their names
PHASE_NAMES = {r["value"]: r["name"] for r in PHASES_TABLE}
PHASE_VALUES = {r["name"]: r["value"] for r in PHASES_TABLE}
globals().update({"PHASE_" + r["name"].upper(): r["value"] for r in PHASES_TABLE})
PHASE_IDLE: int
PHASE_APPROACH: int
PHASE_TRACK: int
PHASE_RETRACT: int
PHASE_FAULT: int
PHASE_RETURN: int

# faults: FAULT_FORCE = 1 …, the C name in lower case, the text scara-fc prints, the unit
FAULT_NAMES = {r["value"]: r["name"] for r in FAULTS_TABLE}
FAULT_TEXT = {r["value"]: r["text"] for r in FAULTS_TABLE}
FAULT_UNIT = {r["value"]: r["unit"] for r in FAULTS_TABLE}
FAULT_VALUES = {r["name"]: r["value"] for r in FAULTS_TABLE}
globals().update({"FAULT_" + r["name"].upper(): r["value"] for r in FAULTS_TABLE})

# modes: index = the firmware parameter `mode`
CONTROLLER_MODES = tuple(r["name"] for r in MODES_TABLE)
CH5_MODES = tuple(r["name"] for r in MODES_TABLE if r["ch5"])
MODE_VALUES = {r["name"]: r["value"] for r in MODES_TABLE}


def fault_value_text(code: int, value: int) -> str:
    """A fault's tripping value in its unit (faults.csv), e.g. '12.3 N'."""
    unit = FAULT_UNIT.get(code, "")
    if unit in ("N", "N·m"):
        return f"{value / 65536:.1f} {unit}"
    if unit == "N/tick":  # at the 1 ms tick
        return f"{value / 65536:.2f} kN/s"
    if unit == "rad/s":
        return f"{value / 2 ** 24:.2f} rad/s"
    if unit == "rad":
        return f"{value * math.pi / 2 ** 31:.3f} rad"
    if unit == "m":
        return f"{value / 2 ** 24 * 1e3:.1f} mm"
    if unit == "ticks":
        return f"{value} ticks"
    if unit == "count":
        return f"raw count {value}"
    if unit == "status":
        return f"status 0x{value & 0xFFFFFFFF:X}"
    return str(value)


# ---- the telemetry record (firmware/facts/telemetry.csv): one row per member of scara.telemetry_t
TELEMETRY_COLUMNS = ("group", "name", "lcm_type", "n", "format", "source", "unit", "description")
TELEMETRY_GROUPS = ("head", "task", "modes", "excite", "bus")
TELEMETRY_LCM_TYPES = ("int8_t", "int16_t", "int32_t", "int64_t", "double")
TELEMETRY_FORMATS = {"q16": "Q15.16", "q24": "Q7.24", "bang": "binary angle",
                     "port": "set by fw_telemetry_fill"}
_SOURCE = re.compile(r"[a-z_][a-z0-9_]*(\.[a-z_][a-z0-9_]*)*")


def read_telemetry(path: str | None = None) -> list[dict]:
    """The members of the telemetry record, checked: names unique and identifier-shaped, an LCM
    type, a length, a format and (for the table's formats) a ctl_telemetry_t member path."""
    path = path or os.path.join(FACTS_DIR, "telemetry.csv")
    rows, seen, last_group = [], {}, 0
    for lineno, where, cells, row in _csv_rows(path, TELEMETRY_COLUMNS):
        if row["group"] not in TELEMETRY_GROUPS:
            raise FactsError(f"{where}: column group = '{row['group']}': expected one of "
                             f"{', '.join(TELEMETRY_GROUPS)}")
        g = TELEMETRY_GROUPS.index(row["group"])
        if g < last_group:
            raise FactsError(f"{where}: column group = '{row['group']}': expected the groups in "
                             f"the order {', '.join(TELEMETRY_GROUPS)}")
        last_group = g
        if not _NAME.fullmatch(row["name"]):
            raise FactsError(f"{where}: column name = '{row['name']}': expected lower-case "
                             f"letters, digits and _")
        if row["name"] in seen:
            raise FactsError(f"{where}: column name = '{row['name']}': already defined at line "
                             f"{seen[row['name']]}")
        seen[row["name"]] = lineno
        if row["lcm_type"] not in TELEMETRY_LCM_TYPES:
            raise FactsError(f"{where}: column lcm_type = '{row['lcm_type']}': expected one of "
                             f"{', '.join(TELEMETRY_LCM_TYPES)}")
        if row["n"] == "":
            row["n"] = 0
        else:
            try:
                row["n"] = int(row["n"], 10)
            except ValueError:
                row["n"] = -1
            if not 2 <= row["n"] <= 16:
                raise FactsError(f"{where}: column n = '{cells[3].strip()}': expected empty (a "
                                 f"scalar) or an array length 2..16")
        if row["format"] not in TELEMETRY_FORMATS:
            raise FactsError(f"{where}: column format = '{row['format']}': expected one of "
                             f"{', '.join(TELEMETRY_FORMATS)}")
        if row["format"] != "port":
            if row["lcm_type"] != "double":
                raise FactsError(f"{where}: column lcm_type = '{row['lcm_type']}': format "
                                 f"{row['format']} converts to double only")
            if not _SOURCE.fullmatch(row["source"]):
                raise FactsError(f"{where}: column source = '{row['source']}': expected a member "
                                 f"of ctl_telemetry_t (a.b.c)")
        elif not row["source"]:
            raise FactsError(f"{where}: column source is empty (say where the port takes it from)")
        if not row["description"] and not (rows and rows[-1]["group"] == row["group"]):
            raise FactsError(f"{where}: column description is empty (only a member that continues "
                             f"the previous one may leave it empty)")
        rows.append(row)
    if not rows:
        raise FactsError(f"{path}: no rows (expected the header {','.join(TELEMETRY_COLUMNS)} "
                         f"and one row per member)")
    return rows


TELEMETRY_TABLE = read_telemetry()
TELEMETRY_UNIT = {r["name"]: r["unit"] for r in TELEMETRY_TABLE}
