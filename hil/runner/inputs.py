"""The session's input files checked by the programs that will read them (docs/scenarios.md,
"What --check checks").

The scenario loader (scenario.py) checks each key against its own table and the firmware's
parameter ranges (params.csv).  What only the processes know is asked of them, with the files
the session would give them:
  the plant's parameter file        $(BUILD)/sim/plant_info --check-config CFG
  a workpiece (outline, MJCF; a paper piece moved)
                                    $(BUILD)/sim/plant_info --check-workpiece WP|A..F [--pose ..] [--plant-config CFG]
  the firmware's parameter file     $(BUILD)/bin/scara-fc --check-params FILE --timing MODE
                                    (the controller's own cross-checks, ctl_config_from_params)
A refusal is a bad input: scenario.ScenarioError with the program's message (hil/run exit 2).
`hil/run --check` runs these checks, and so does every session before it starts a process.
"""
from __future__ import annotations

import os
import re
import subprocess
import tempfile

from . import params, procs, scenario
from .params import ROOT

PLANT_INFO = os.path.join("sim", "plant_info")


class ToolMissing(RuntimeError):
    """A checking program is not built (hil/run: exit 3, like a failed build)."""


def tools(sc, build_dir: str) -> list[tuple[str, str | None]]:
    """(path, make target or None) of the programs that check this scenario's inputs."""
    out = []
    if sc.plant.get("config") or sc.workpiece["name"] is None or sc.workpiece.get("x_mm") is not None:
        out.append((os.path.join(ROOT, build_dir, PLANT_INFO), os.path.join(build_dir, PLANT_INFO)))
    argv, target = procs.command("firmware", build_dir)
    out.append((argv[0], target))
    return out


def _run(argv: list[str]) -> tuple[int, str]:
    if not (os.path.isfile(argv[0]) and os.access(argv[0], os.X_OK)):
        raise ToolMissing(f"{argv[0]} does not exist (run without --no-build, or `make`)")
    r = subprocess.run(argv, capture_output=True, text=True, timeout=60, cwd=ROOT)
    msg = (r.stderr.strip() or r.stdout.strip() or f"exit {r.returncode}").splitlines()
    return r.returncode, (msg[-1] if msg else "")


def _strip(msg: str, *prefixes: str) -> str:
    for p in prefixes:
        msg = msg.removeprefix(p)
    return msg


def plant_problems(sc, build_dir: str, tmp: str) -> list[str]:
    exe = os.path.join(ROOT, build_dir, PLANT_INFO)
    out = []
    cfg = sc.plant.get("config")
    if cfg:
        rc, msg = _run([exe, "--check-config", cfg])
        if rc != 0:
            out.append(f"plant.config: the plant refuses its parameter file: {_strip(msg, 'plant_info: ')}")
            return out  # the workpiece check would load the same file again
    wpf = procs.workpiece_file(sc)
    wp = sc.workpiece
    path = os.path.join(tmp, procs.F_WORKPIECE)
    argv = None
    if wpf is not None:
        with open(path, "w", encoding="utf-8") as fh:
            fh.write(wpf)
        argv = [exe, "--check-workpiece", path]
    elif cfg or wp.get("x_mm") is not None:  # a paper piece moved, or another arm / ball
        argv = [exe, "--check-workpiece", wp["name"]]
        if wp.get("x_mm") is not None:
            argv += ["--pose", f"{wp['x_mm']:g},{wp['y_mm']:g},{wp['phi_deg']:g}"]
    if argv is not None:
        rc, msg = _run(argv + (["--plant-config", cfg] if cfg else []))
        if rc != 0:
            key = ("workpiece.outline" if wp.get("outline") else "workpiece" if wpf is not None
                   else "workpiece.x_mm/y_mm/phi_deg")
            out.append(f"{key}: the plant refuses the workpiece: "
                       + _strip(msg, "plant_info: ", path + ": ").replace(path, procs.F_WORKPIECE))
    return out


def firmware_problems(sc, build_dir: str, tmp: str) -> list[str]:
    argv, _ = procs.command("firmware", build_dir)
    path = os.path.join(tmp, procs.F_PARAMS)
    params.write_param_file(path, sc.firmware_params, f"parameters of scenario {sc.name} (check)")
    rc, msg = _run(list(argv) + ["--check-params", path, "--timing", sc.timing["mode"]])
    if rc == 0:
        return []
    # the line numbers are the generated file's, not the scenario's: the parameter's name is
    # what the scenario has (a [controller.params] key or the key mapped to it)
    msg = _strip(msg, "scara-fc: ")
    msg = re.sub(re.escape(path) + r"(:\d+)?: ", "", msg)
    msg = re.sub(r" \(line \d+\)", "", msg).replace(path, procs.F_PARAMS)
    return [f"controller.params: the firmware refuses the session's parameters: {msg}"]


def _read(path: str | None) -> str | None:
    try:
        with open(path, encoding="utf-8", errors="replace") as fh:
            return fh.read()
    except (OSError, TypeError):
        return None


def problems(sc, build_dir: str, cache: dict | None = None, config_checked: bool = False) -> list[str]:
    """Every refusal of sc's input files by the plant and the firmware, [] when all are
    accepted.  cache (a dict kept across calls) skips files already checked with the same
    contents (a campaign's rows share most of them); config_checked: the caller has had the
    plant config checked already (then only a user workpiece is left to the plant)."""
    cache = {} if cache is None else cache
    wpf = procs.workpiece_file(sc)
    k_plant = ("plant", _read(sc.plant.get("config")), wpf)
    k_fw = ("firmware", tuple(sorted(sc.firmware_params.items())), sc.timing["mode"])
    todo = [(k_fw, firmware_problems)]
    if not (config_checked and wpf is None):
        todo.insert(0, (k_plant, plant_problems))
    out = []
    with tempfile.TemporaryDirectory(prefix="hil-check-") as tmp:
        for k, fn in todo:
            if k not in cache:
                cache[k] = fn(sc, build_dir, tmp)
            out += cache[k]
    return out


def check(sc, build_dir: str, cache: dict | None = None) -> None:
    """Raise scenario.ScenarioError naming every refused input of sc (ToolMissing when a
    checking program is not built)."""
    p = problems(sc, build_dir, cache)
    if p:
        raise scenario.ScenarioError(f"{sc.path}: " + "; ".join(p))
