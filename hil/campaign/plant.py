"""The plant's parameter table as the campaign engine sees it, and plant parameter files.

The table (key, default, unit, range) is the plant's own: `$(BUILD)/sim/plant_info --params-md`
(built from sim/params.cc, the same table the plant checks its --plant-config file against).
Each generated parameter file is checked by `plant_info --check-config FILE`, which loads it
exactly as the plant does (ranges, cross-checks such as static_friction >= coulomb).
"""
from __future__ import annotations

import dataclasses
import math
import os
import re
import subprocess

from hil import kvfile
from hil.runner.params import ROOT

DEFAULT_CFG = os.path.join(ROOT, "sim", "models", "plant.cfg")


class PlantTableError(RuntimeError):
    """The plant's parameter table cannot be read (a set-up failure, exit 3)."""


@dataclasses.dataclass(frozen=True)
class PlantParam:
    key: str
    default: float | str
    unit: str
    lo: float | None  # None: not a number (a path)
    hi: float | None

    def allowed(self) -> str:
        if self.lo is None:
            return "a path"
        return f"a number, {self.lo:g} <= value <= {self.hi:g}" + (f" [{self.unit}]" if self.unit and self.unit != "-" else "")


def plant_info(build: str) -> str:
    return os.path.join(ROOT, build, "sim", "plant_info")


_ROW = re.compile(r"^\|\s*`([a-z0-9_.]+)`\s*\|\s*([^|]*?)\s*\|\s*([^|]*?)\s*\|\s*([^|]*?)\s*\|")


def parse_params_md(text: str) -> dict[str, PlantParam]:
    out = {}
    for ln in text.splitlines():
        m = _ROW.match(ln)
        if not m:
            continue
        key, dflt, unit, rng = m.groups()
        if "…" in rng:
            lo, hi = (float(v) for v in rng.split("…"))
            out[key] = PlantParam(key, float(dflt), unit, lo, hi)
        else:
            out[key] = PlantParam(key, dflt, unit, None, None)
    return out


def load_table(build: str) -> dict[str, PlantParam]:
    exe = plant_info(build)
    try:
        r = subprocess.run([exe, "--params-md"], capture_output=True, text=True, timeout=30)
    except OSError as e:
        raise PlantTableError(f"cannot run {exe} --params-md: {e.strerror} (build it: make BUILD={build} "
                              f"{build}/sim/plant_info, or run without --no-build)") from None
    if r.returncode != 0:
        raise PlantTableError(f"{exe} --params-md: exit {r.returncode}: {r.stderr.strip()}")
    table = parse_params_md(r.stdout)
    if not table:
        raise PlantTableError(f"{exe} --params-md printed no parameter rows")
    return table


def check_value(table: dict[str, PlantParam], key: str, value) -> str | None:
    """None when value is acceptable for plant parameter key (its range only), else why not."""
    p = table[key]
    if p.lo is None:
        return None if isinstance(value, str) else f"expected {p.allowed()}"
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(float(value)):
        return f"expected {p.allowed()}"
    if not p.lo <= float(value) <= p.hi:
        return f"out of the plant's range; expected {p.allowed()}"
    return None


def read_cfg(path: str) -> dict[str, str]:
    """key -> value text of a plant parameter file (comments dropped; a relative model path
    made absolute against the file's folder, as the plant resolves it)."""
    out = {}
    for k, v in kvfile.as_dict(path, OSError, lenient=True).items():
        if k.startswith("model.") and not os.path.isabs(v):
            v = os.path.normpath(os.path.join(os.path.dirname(os.path.abspath(path)), v))
        out[k] = v
    return out


def fmt(v) -> str:
    if isinstance(v, str):
        return v
    if isinstance(v, int) or float(v).is_integer():
        return str(int(v))
    return repr(float(v))


def cfg_text(values: dict, header: str) -> str:
    lines = [f"# {header}"] + [f"{k} = {fmt(values[k])}" for k in sorted(values)]
    return "\n".join(lines) + "\n"


def check_cfg_file(build: str, path: str) -> str | None:
    """None when the plant accepts the parameter file, else the plant's message."""
    r = subprocess.run([plant_info(build), "--check-config", path], capture_output=True, text=True, timeout=30)
    if r.returncode == 0:
        return None
    msg = r.stderr.strip() or r.stdout.strip() or f"exit {r.returncode}"
    return msg.removeprefix("plant_info: ")
