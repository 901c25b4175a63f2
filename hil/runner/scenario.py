"""Scenario files: the TOML schema, its validation, and the validated Scenario object.

The schema is one table (SCHEMA below): every key, its type, range or allowed values, unit,
default and meaning.  docs/scenarios.md documents the same table (a test checks that every key
is documented).  A bad file is refused whole with a ScenarioError naming the file, the key, the
value and what is allowed; unknown keys are errors (a typo must not silently mean "default").
"""
from __future__ import annotations

import dataclasses
import math
import os
import re
import tomllib
from typing import Any

from hil import facts

REQUIRED = object()  # marker: the key has no default
FIRMWARE_DEFAULT = None  # the key may be absent: the firmware's parameter default applies

PAPER_WORKPIECES = ("A", "B", "C", "D", "E", "F")
MATERIALS = ("aluminium", "iron", "wood")
# the controller's modes, index = the firmware parameter `mode`, and those whose gains have the
# book's Chapter 5 sufficient conditions (tools/gaincheck.py): firmware/facts/modes.csv
CONTROLLER_MODES = facts.CONTROLLER_MODES
CH5_MODES = facts.CH5_MODES
TIMING_MODES = ("lockstep", "realtime")
FAULT_KINDS = ("kill_plant", "kill_firmware", "hang_plant", "hang_firmware",
               "corrupt_crc", "stale_counter", "drop_frame", "delay_frame", "reorder_frame",
               "sensor_bias_step", "sensor_drift", "sensor_saturation", "encoder_glitch", "obstacle",
               "drive_fault", "workpiece_moved")
PROCESS_FAULTS = ("kill_plant", "kill_firmware", "hang_plant", "hang_firmware")
FRAME_FAULTS = ("corrupt_crc", "stale_counter", "drop_frame", "delay_frame", "reorder_frame")
# physical faults of the plant (its fault.* parameters, docs/plant.md), and the keys each takes
PLANT_FAULTS = {"sensor_bias_step": ("at_s", "fx", "fy"), "sensor_drift": ("at_s", "fx", "fy"),
                "sensor_saturation": ("at_s", "duration_s"),
                "encoder_glitch": ("at_s", "joint", "counts", "samples"),
                "obstacle": ("radius_mm", "at_deg"),
                "drive_fault": ("at_s", "joint"),
                "workpiece_moved": ("at_s", "dx_mm", "dy_mm")}
DEFAULT_LCM_URL = "udpm://239.255.76.67:7667?ttl=0"


class ScenarioError(ValueError):
    """A scenario file that cannot be used; the message names file, key, value, expectation."""


@dataclasses.dataclass(frozen=True)
class Field:
    kind: str  # "str" "int" "float" "bool" "choice" "table" "list"
    default: Any = REQUIRED
    lo: float | None = None  # inclusive unless lo_open
    hi: float | None = None
    lo_open: bool = False
    choices: tuple = ()
    unit: str = ""
    doc: str = ""


# section -> key -> Field.  "" is the top level.
SCHEMA: dict[str, dict[str, Field]] = {
    "": {
        "name": Field("str", FIRMWARE_DEFAULT, doc="session name (default: the file's stem)"),
        "description": Field("str", "", doc="free text, copied into the report"),
        "seed": Field("int", 1, lo=0, hi=2**31 - 1,
                      doc="seed of every random source (sensor noise, ...); same seed + lockstep = same bits"),
        "transport": Field("str", "lcm",
                           doc="`lcm` (LCM tunnel: group 239.255.76.67, TTL 0, on a UDP port that no "
                               "other socket uses, chosen per session so that concurrent sessions do "
                               "not mix), `lcm:<udpm url>` (exactly that URL), `loopback` (plant and "
                               "firmware in one process), or `socketcan:<interface>`"),
    },
    "workpiece": {
        "name": Field("choice", FIRMWARE_DEFAULT, choices=PAPER_WORKPIECES,
                      doc="one of the paper's workpieces (exactly one of name / outline / mjcf)"),
        "outline": Field("table", FIRMWARE_DEFAULT, doc="a user outline, see [workpiece.outline]"),
        "mjcf": Field("str", FIRMWARE_DEFAULT,
                      doc="a user MJCF file (path relative to the scenario file)"),
        "material": Field("choice", FIRMWARE_DEFAULT, choices=MATERIALS,
                          doc="contact material of a user workpiece (default aluminium; "
                              "A-F have their own)"),
        "x_mm": Field("float", FIRMWARE_DEFAULT, lo=-700, hi=700, unit="mm",
                      doc="pose of the workpiece origin in the robot base frame (A-F: the pose in sim/models/workpieces/<X>.wp if absent; user pieces: required)"),
        "y_mm": Field("float", FIRMWARE_DEFAULT, lo=-700, hi=700, unit="mm", doc="see x_mm"),
        "phi_deg": Field("float", FIRMWARE_DEFAULT, lo=-360, hi=360, unit="deg",
                         doc="rotation of the workpiece about z"),
    },
    "workpiece.outline": {
        "kind": Field("choice", REQUIRED, choices=("polygon", "circle", "ellipse"), doc="shape of the outline"),
        "points_mm": Field("list", FIRMWARE_DEFAULT, unit="mm",
                           doc="polygon vertices [[x, y], ...], at least 3, counter-clockwise"),
        "fillet_mm": Field("float", 0.0, lo=0, hi=100, unit="mm",
                           doc="polygon corner fillet radius"),
        "radius_mm": Field("float", FIRMWARE_DEFAULT, lo=1, hi=300, unit="mm", doc="circle radius"),
        "a_mm": Field("float", FIRMWARE_DEFAULT, lo=1, hi=300, unit="mm", doc="ellipse semi-axis along x"),
        "b_mm": Field("float", FIRMWARE_DEFAULT, lo=1, hi=300, unit="mm", doc="ellipse semi-axis along y"),
    },
    "start": {
        "x_mm": Field("float", FIRMWARE_DEFAULT, lo=-660, hi=660, unit="mm",
                      doc="start pose of the probe (ball centre) in the base frame, x_mm and y_mm together "
                          "(firmware start_x/start_y); default: derived from the workpiece outline"),
        "y_mm": Field("float", FIRMWARE_DEFAULT, lo=-660, hi=660, unit="mm", doc="see x_mm"),
        "elbow": Field("choice", FIRMWARE_DEFAULT, choices=("up", "down"),
                       doc="elbow of the start pose: 'up' = q2 > 0, 'down' = q2 < 0 (firmware elbow = +1 / -1); default: the firmware's"),
        "approach_deg": Field("float", FIRMWARE_DEFAULT, lo=-180, hi=180, unit="deg",
                              doc="direction of the guarded approach move in the base frame (firmware app_dir); "
                                  "default: derived with the start pose, else the firmware's"),
        "approach_mm_s": Field("float", FIRMWARE_DEFAULT, lo=1, hi=100, unit="mm/s",
                               doc="speed of the guarded approach move (firmware app_speed)"),
    },
    "controller": {
        "mode": Field("choice", "hybrid", choices=CONTROLLER_MODES,
                      doc="control law (firmware parameter `mode`)"),
        "gain_check": Field("choice", "warn", choices=("warn", "refuse", "off"),
                            doc="Chapter 5 modes (passivity, adaptive, output_feedback, regulator, "
                                "output_feedback_linear): the book's sufficient gain conditions are "
                                "checked before the session (tools/gaincheck.py --from-scenario, with "
                                "the workpiece's contact stiffness and the task speed). `warn` prints "
                                "and records a violated condition (gaincheck.txt) and runs; `refuse` "
                                "refuses the session naming the condition; `off` skips the check. "
                                "The conditions are sufficient, not necessary (docs/modes5.md)"),
        "params": Field("table", {}, doc="overrides of the firmware's parameter table: "
                                          "name = number; checked by the firmware's loader"),
        "target": Field("choice", "host", choices=("host", "pil"),
                        doc="where the control core runs: `host` = in the firmware process; `pil` = "
                            "processor-in-the-loop, on an emulated Cortex-M4 (qemu-system-arm -M "
                            "mps2-an386 -icount shift=0) behind its serial port, the bus node staying "
                            "on the host (scara-fc --pil); lockstep only; the instruction counts per "
                            "tick go to pil.json (docs/pil.md)"),
    },
    "task": {
        "force_n": Field("float", 20.0, lo=0, hi=60, lo_open=True, unit="N",
                         doc="normal-force set-point"),
        "velocity_mm_s": Field("float", 30.0, lo=0, hi=100, lo_open=True, unit="mm/s",
                               doc="tangential-velocity set-point"),
        "laps": Field("float", FIRMWARE_DEFAULT, lo=0, hi=20, lo_open=True,
                      doc="contour laps per repetition (exactly one of laps / length_mm; default 1 lap); "
                          "converted to length_mm with the ball-centre path length of the outline"),
        "length_mm": Field("float", FIRMWARE_DEFAULT, lo=0, hi=10000, lo_open=True, unit="mm",
                           doc="contour length tracked per repetition"),
        "repetitions": Field("int", 1, lo=1, hi=100, doc="repetitions of the same contour"),
        "direction": Field("choice", "ccw", choices=("ccw", "cw"),
                           doc="sense of travel around the contour"),
    },
    "ilc": {
        "enabled": Field("bool", True, doc="ILC of the normal-force set-point on or off"),
        "gain": Field("float", 0.5, lo=0, hi=2, unit="", doc="learning gain g (paper: 0.5)"),
        "memory": Field("float", FIRMWARE_DEFAULT, lo=0, hi=1,
                        doc="memory factor lambda on the stored sums (1 = the paper's literal tables, "
                            "0 = eq. 3); default: the firmware's"),
        "table": Field("str", FIRMWARE_DEFAULT,
                       doc="ILC table file to start from (copied into the session folder); "
                           "default: start from zero"),
    },
    "plant": {
        "config": Field("str", FIRMWARE_DEFAULT,
                        doc="plant parameter file (key = value, as sim/models/plant.cfg; path relative to the "
                            "scenario file), passed to the plant as --plant-config; default: the plant's defaults"),
    },
    "timing": {
        "mode": Field("choice", "lockstep", choices=TIMING_MODES,
                      doc="lockstep (1 ms of plant per tick, as fast as possible) or realtime (1 kHz wall clock)"),
        "hang_timeout_s": Field("float", 20.0, lo=0.5, hi=600, unit="s",
                                doc="a process that makes no progress this long is declared hung"),
        "max_wall_s": Field("float", 3600.0, lo=1, hi=86400, unit="s",
                            doc="the whole session is stopped (failed) after this wall time"),
        "rt_priority": Field("int", 80, lo=0, hi=99,
                             doc="real time: the SCHED_FIFO priority the firmware and the plant ask for "
                                 "(`--rt-priority`; 0 = none, SCHED_OTHER); where the system refuses it the "
                                 "session runs without and says so (report.json `realtime`, docs/realtime.md)"),
        "cpu": Field("str", "auto",
                     doc="CPU the firmware and plant processes are pinned to (`--cpu`): `auto` = "
                         "both processes (lcm, socketcan) or both threads of `scara-sil` "
                         "(loopback) on one CPU of this process's affinity set (each tick's hand-over "
                         "is then a context switch, not a cross-CPU wake-up: 1.5-2x faster in "
                         "lockstep, docs/bus.md; in real time pinned where granted, docs/realtime.md); "
                         "`none` = never pinned; or a CPU number (both processes on that CPU)"),
    },
    "faults": {  # each [[faults]] entry
        "kind": Field("choice", REQUIRED, choices=FAULT_KINDS,
                      doc="kill_* = SIGKILL, hang_* = SIGSTOP of that process (by the runner); "
                          "frame faults are applied by the process that sends the frame"),
        "at_s": Field("float", 0.0, lo=0, hi=1e5, unit="s",
                      doc="simulated time of a process fault, or first affected frame of a frame fault"),
        "frame": Field("str", FIRMWARE_DEFAULT,
                       doc="DBC frame name of a frame fault (corrupt_crc, stale_counter, drop_frame, "
                           "delay_frame, reorder_frame)"),
        "every": Field("int", 1, lo=1, hi=10**6, doc="a frame fault hits every N-th frame"),
        "delay_ticks": Field("int", 1, lo=1, hi=8, unit="tick",
                             doc="delay_frame: the frame goes out this many ticks late (its own counter "
                                 "and CRC: the sample of another tick); at most 8 held at once"),
        "count": Field("int", 0, lo=0, hi=10**6, doc="frame fault: number of hits (0 = unlimited)"),
        "fx": Field("float", 0.0, lo=-65, hi=65,
                    doc="sensor_bias_step: the step [N], sensor_drift: the drift [N/s], on the "
                        "sensor's x axis (the force ON the probe), from at_s"),
        "fy": Field("float", 0.0, lo=-65, hi=65, doc="see fx, the y axis"),
        "duration_s": Field("float", 0.0, lo=0, hi=1e5, unit="s",
                            doc="sensor_saturation: how long the x output is stuck at +full scale (0: to the end)"),
        "joint": Field("int", 1, lo=1, hi=2, doc="encoder_glitch, drive_fault: the joint (drive_fault: "
                                                      "from at_s that drive reports Fault and applies no torque)"),
        "counts": Field("int", 0, lo=-10**6, hi=10**6,
                        doc="encoder_glitch: counts added to the reported motor encoder"),
        "samples": Field("int", 1, lo=1, hi=10**6, doc="encoder_glitch: samples it lasts (1: one wrong sample)"),
        "radius_mm": Field("float", 5.0, lo=0, hi=50, lo_open=True, unit="mm",
                           doc="obstacle: a hidden disc of this radius (the workpiece's material), "
                               "there from the start, centred on the contour"),
        "at_deg": Field("float", 0.0, lo=-360, hi=360, unit="deg",
                        doc="obstacle: where: the contour point nearest the ray from the workpiece "
                            "centre in this direction (frame 0)"),
        "dx_mm": Field("float", 0.0, lo=-20, hi=20, unit="mm",
                       doc="workpiece_moved: from at_s (e.g. between two repetitions) the workpiece lies "
                           "this much further in x (frame 0)"),
        "dy_mm": Field("float", 0.0, lo=-20, hi=20, unit="mm", doc="workpiece_moved: see dx_mm, in y"),
    },
    "limits": {
        "max_rms_fn_last_n": Field("float", FIRMWARE_DEFAULT, lo=0, unit="N",
                                   doc="raw RMS normal-force error at the last repetition"),
        "max_rms_fn_ratio": Field("float", FIRMWARE_DEFAULT, lo=0,
                                  doc="raw RMS normal-force error, last / first repetition"),
        "max_rms_fn_lp_ratio": Field("float", FIRMWARE_DEFAULT, lo=0,
                                     doc="low-pass RMS normal-force error, last / first repetition"),
        "max_peak_fn_n": Field("float", FIRMWARE_DEFAULT, lo=0, unit="N",
                               doc="peak normal force during tracking, any repetition"),
        "max_rms_vt_mm_s": Field("float", FIRMWARE_DEFAULT, lo=0, unit="mm/s",
                                 doc="tangential-velocity RMS error at the last repetition"),
        "max_rms_vt_ratio": Field("float", FIRMWARE_DEFAULT, lo=0,
                                  doc="tangential-velocity RMS error, last / first repetition"),
        "max_frames_lost": Field("int", 0, lo=0, doc="frames lost over the session"),
        "max_deadline_misses": Field("int", FIRMWARE_DEFAULT, lo=0,
                                     doc="deadline misses over the session (realtime)"),
        "faults_allowed": Field("bool", False,
                                doc="a latched firmware fault does not fail the session by itself"),
        "min_crc_errors": Field("int", FIRMWARE_DEFAULT, lo=0,
                                doc="at least this many bad-CRC frames must be detected (fault tests)"),
        "min_stale_frames": Field("int", FIRMWARE_DEFAULT, lo=0,
                                  doc="at least this many sensor samples missing at their deadline must be counted"),
        "min_alive_errors": Field("int", FIRMWARE_DEFAULT, lo=0,
                                  doc="at least this many frames with a repeated alive counter must be detected "
                                      "(stale_counter fault tests)"),
        "expect_failure": Field("choice", FIRMWARE_DEFAULT,
                                choices=("plant", "firmware"),
                                doc="the session is expected to end because this process failed "
                                    "(fault-injection tests); the report passes only then"),
    },
}

_KIND_NAMES = {"str": "a string", "int": "an integer", "float": "a number", "bool": "true or false",
               "choice": "a string", "table": "a table", "list": "a list"}
_TRANSPORT_RE = re.compile(r"^(lcm|loopback|lcm:udpm://[^\s]+|socketcan:[A-Za-z0-9_.-]{1,15})$")
_PARAM_NAME_RE = re.compile(r"^[a-z][a-z0-9_]{0,47}$")
_FRAME_NAME_RE = re.compile(r"^[A-Za-z_][A-Za-z0-9_]{0,63}$")


@dataclasses.dataclass
class Scenario:
    path: str
    name: str
    description: str
    seed: int
    transport: str  # canonical: loopback | lcm:<url> | socketcan:<if>
    workpiece: dict
    start: dict
    controller: dict
    task: dict
    ilc: dict
    timing: dict
    faults: list
    limits: dict
    raw: dict  # the file as parsed (for the report)
    firmware_params: dict = dataclasses.field(default_factory=dict)  # the session's parameter file
    plant: dict = dataclasses.field(default_factory=lambda: {"config": None})

    @property
    def transport_kind(self) -> str:
        return self.transport.split(":", 1)[0]

    def to_dict(self) -> dict:
        return {k: getattr(self, k) for k in ("name", "description", "seed", "transport", "workpiece",
                                             "start", "controller", "task", "ilc", "timing",
                                             "faults", "limits", "plant", "firmware_params")} | {"path": self.path}


def _fmt(v: Any) -> str:
    if isinstance(v, str):
        return repr(v)
    if isinstance(v, bool):
        return "true" if v else "false"
    return str(v)


def _allowed(f: Field) -> str:
    if f.kind == "choice":
        return "one of " + ", ".join(repr(c) for c in f.choices)
    if f.kind in ("int", "float"):
        g = (lambda v: f"{int(v)}") if f.kind == "int" else (lambda v: f"{v:g}")
        lo = "" if f.lo is None else (f"{g(f.lo)} < " if f.lo_open else f"{g(f.lo)} <= ")
        hi = "" if f.hi is None else f" <= {g(f.hi)}"
        rng = f"{lo}value{hi}" if (lo or hi) else ""
        unit = f" [{f.unit}]" if f.unit else ""
        return f"{_KIND_NAMES[f.kind]}{', ' + rng if rng else ''}{unit}"
    return _KIND_NAMES[f.kind]


class _Checker:
    def __init__(self, path: str):
        self.path = path

    def fail(self, key: str, msg: str) -> None:
        raise ScenarioError(f"{self.path}: `{key}`: {msg}")

    def value(self, key: str, f: Field, v: Any) -> Any:
        bad = f"value {_fmt(v)} is not allowed; expected {_allowed(f)}"
        if f.kind == "str":
            if not isinstance(v, str):
                self.fail(key, bad)
            return v
        if f.kind == "choice":
            if not isinstance(v, str) or v not in f.choices:
                self.fail(key, bad)
            return v
        if f.kind == "bool":
            if not isinstance(v, bool):
                self.fail(key, bad)
            return v
        if f.kind == "table":
            if not isinstance(v, dict):
                self.fail(key, bad)
            return v
        if f.kind == "list":
            if not isinstance(v, list):
                self.fail(key, bad)
            return v
        if f.kind == "int":
            if isinstance(v, bool) or not isinstance(v, int):
                self.fail(key, bad)
        elif f.kind == "float":
            if isinstance(v, bool) or not isinstance(v, (int, float)):
                self.fail(key, bad)
            v = float(v)
            if not math.isfinite(v):
                self.fail(key, bad)
        if f.lo is not None and (v < f.lo or (f.lo_open and v == f.lo)):
            self.fail(key, bad)
        if f.hi is not None and v > f.hi:
            self.fail(key, bad)
        return v

    def section(self, name: str, table: Any, schema: dict[str, Field]) -> dict:
        label = name or "top level"
        if not isinstance(table, dict):
            self.fail(name, f"must be a table ([{name}]), got {_fmt(table)}")
        for k in table:
            if k not in schema:
                full = f"{name}.{k}" if name else k
                self.fail(full, f"unknown key in {label}; allowed keys: {', '.join(schema)}")
        out = {}
        for k, f in schema.items():
            full = f"{name}.{k}" if name else k
            if k in table:
                out[k] = self.value(full, f, table[k])
            elif f.default is REQUIRED:
                self.fail(full, f"missing; expected {_allowed(f)}")
            else:
                out[k] = f.default
        return out


def _canonical_transport(chk: _Checker, t: str) -> str:
    if not _TRANSPORT_RE.match(t):
        chk.fail("transport", f"value {_fmt(t)} is not allowed; expected 'lcm', 'lcm:udpm://HOST:PORT?ttl=0', "
                              "'loopback' or 'socketcan:<interface>'")
    if t == "lcm":
        return "lcm:" + DEFAULT_LCM_URL
    return t


def _check_workpiece(chk: _Checker, wp: dict, base_dir: str) -> dict:
    given = [k for k in ("name", "outline", "mjcf") if wp[k] is not None]
    if len(given) != 1:
        chk.fail("workpiece", f"exactly one of `name`, `outline`, `mjcf` must be given, got "
                              f"{', '.join(given) if given else 'none'}")
    pose = [wp[k] is not None for k in ("x_mm", "y_mm")]
    if any(pose) and not all(pose):
        chk.fail("workpiece.x_mm" if not pose[0] else "workpiece.y_mm",
                 "missing; x_mm and y_mm are given together")
    if wp["name"] is None and not all(pose):
        chk.fail("workpiece.x_mm", "missing; a user workpiece needs its pose (x_mm, y_mm, phi_deg)")
    if wp["name"] is not None and wp["material"] is not None:
        chk.fail("workpiece.material", f"value {_fmt(wp['material'])} is not allowed with a paper "
                                       f"workpiece (A-F have their own material)")
    if wp["outline"] is not None:
        ol = chk.section("workpiece.outline", wp["outline"], SCHEMA["workpiece.outline"])
        need = {"polygon": ("points_mm",), "circle": ("radius_mm",), "ellipse": ("a_mm", "b_mm")}[ol["kind"]]
        for k in ("points_mm", "radius_mm", "a_mm", "b_mm"):
            if k in need and ol[k] is None:
                chk.fail(f"workpiece.outline.{k}", f"missing; required for kind = {ol['kind']!r}")
            if k not in need and ol[k] is not None:
                chk.fail(f"workpiece.outline.{k}", f"not allowed for kind = {ol['kind']!r}; "
                                                   f"that kind takes {', '.join(need)}")
        if ol["kind"] == "polygon":
            pts = ol["points_mm"]
            ok = len(pts) >= 3 and all(
                isinstance(p, list) and len(p) == 2 and
                all(isinstance(c, (int, float)) and not isinstance(c, bool) and math.isfinite(c) and abs(c) <= 1000
                    for c in p) for p in pts)
            if not ok:
                chk.fail("workpiece.outline.points_mm",
                         f"value {_fmt(pts)} is not allowed; expected at least 3 points [x, y] in mm, |x|, |y| <= 1000")
            ol["points_mm"] = [[float(c) for c in p] for p in pts]
        elif ol["kind"] != "polygon" and ol["fillet_mm"] != 0.0:
            chk.fail("workpiece.outline.fillet_mm", f"not allowed for kind = {ol['kind']!r}")
        wp = dict(wp, outline=ol)
    if wp["mjcf"] is not None:
        p = wp["mjcf"] if os.path.isabs(wp["mjcf"]) else os.path.join(base_dir, wp["mjcf"])
        if not os.path.isfile(p):
            chk.fail("workpiece.mjcf", f"value {_fmt(wp['mjcf'])}: no such file ({p})")
        wp = dict(wp, mjcf=os.path.abspath(p))
    if wp["name"] is None and wp["material"] is None:
        wp = dict(wp, material="aluminium")
    if wp["phi_deg"] is None and all(pose):
        wp = dict(wp, phi_deg=0.0)
    return wp


_BUS_FAULT_KEYS = ("kind", "at_s", "frame", "every", "count", "delay_ticks")  # process and frame faults


def _check_faults(chk: _Checker, faults: Any, frames: set[str] | None) -> list:
    if not isinstance(faults, list):
        chk.fail("faults", f"must be an array of tables ([[faults]]), got {_fmt(faults)}")
    out = []
    for i, f in enumerate(faults):
        name = f"faults[{i}]"
        if not isinstance(f, dict):
            chk.fail(name, f"must be a table, got {_fmt(f)}")
        for k in f:
            if k not in SCHEMA["faults"]:
                chk.fail(f"{name}.{k}", f"unknown key; allowed keys: {', '.join(SCHEMA['faults'])}")
        ff = {}
        for k, fld in SCHEMA["faults"].items():
            if k in f:
                ff[k] = chk.value(f"{name}.{k}", fld, f[k])
            elif fld.default is REQUIRED:
                chk.fail(f"{name}.{k}", f"missing; expected {_allowed(fld)}")
            else:
                ff[k] = fld.default
        if "delay_ticks" in f and ff["kind"] != "delay_frame":
            chk.fail(f"{name}.delay_ticks", f"not allowed for kind = {ff['kind']!r} (only delay_frame)")
        if ff["kind"] in FRAME_FAULTS:
            if ff["frame"] is None:
                chk.fail(f"{name}.frame", f"missing; a {ff['kind']} fault names the DBC frame it corrupts")
            if not _FRAME_NAME_RE.match(ff["frame"]):
                chk.fail(f"{name}.frame", f"value {_fmt(ff['frame'])} is not a DBC frame name")
            if frames is not None and ff["frame"] not in frames:
                chk.fail(f"{name}.frame", f"value {_fmt(ff['frame'])} is not a frame of the DBC; "
                                          f"allowed: {', '.join(sorted(frames))}")
        elif ff["kind"] in PLANT_FAULTS:
            for k in f:
                if k != "kind" and k not in PLANT_FAULTS[ff["kind"]]:
                    chk.fail(f"{name}.{k}", f"not allowed for kind = {ff['kind']!r}; its keys: "
                                            f"{', '.join(PLANT_FAULTS[ff['kind']])}")
        else:
            for k in ("frame",):
                if ff[k] is not None:
                    chk.fail(f"{name}.{k}", f"not allowed for kind = {ff['kind']!r}")
            for k in ("every", "count"):
                if k in f:
                    chk.fail(f"{name}.{k}", f"not allowed for kind = {ff['kind']!r} (a process fault happens once, at at_s)")
        if ff["kind"] not in PLANT_FAULTS:
            for k in f:
                if k not in _BUS_FAULT_KEYS:
                    chk.fail(f"{name}.{k}", f"not allowed for kind = {ff['kind']!r} (a key of the "
                                            f"plant faults: {', '.join(PLANT_FAULTS)})")
            ff = {k: v for k, v in ff.items() if k in _BUS_FAULT_KEYS
                  and (k != "delay_ticks" or ff["kind"] == "delay_frame")}
        else:
            ff = {k: v for k, v in ff.items() if k == "kind" or k in PLANT_FAULTS[ff["kind"]]}
        out.append(ff)
    # one plant parameter set per fault: a kind once (bias step and drift share the bias keys)
    seen: dict[str, int] = {}
    for i, ff in enumerate(out):
        k = ff["kind"]
        if k in PLANT_FAULTS:
            g = "sensor_bias" if k in ("sensor_bias_step", "sensor_drift") else k
            if g in seen:
                chk.fail(f"faults[{i}].kind", f"value {k!r}: a second {g} fault (faults[{seen[g]}] is "
                                              f"one); the plant takes one of each")
            seen[g] = i
    return out


def plant_fault_lines(faults: list) -> list[str]:
    """The plant parameter lines (fault.* keys, docs/plant.md) of a scenario's plant faults."""
    out = []
    for f in faults:
        k = f["kind"]
        if k in ("sensor_bias_step", "sensor_drift"):
            what = "step" if k == "sensor_bias_step" else "drift"
            out += [f"fault.bias_at_s = {f['at_s']:g}", f"fault.bias_{what}_x = {f['fx']:g}",
                    f"fault.bias_{what}_y = {f['fy']:g}"]
        elif k == "sensor_saturation":
            out += [f"fault.sat_at_s = {f['at_s']:g}", f"fault.sat_for_s = {f['duration_s']:g}"]
        elif k == "encoder_glitch":
            out += [f"fault.enc_at_s = {f['at_s']:g}", f"fault.enc_joint = {f['joint']}",
                    f"fault.enc_counts = {f['counts']}", f"fault.enc_ticks = {f['samples']}"]
        elif k == "obstacle":
            out += [f"fault.obstacle_r = {f['radius_mm'] / 1000.0:g}", f"fault.obstacle_deg = {f['at_deg']:g}"]
        elif k == "drive_fault":
            out += [f"fault.drive_at_s = {f['at_s']:g}", f"fault.drive_joint = {f['joint']}"]
        elif k == "workpiece_moved":
            out += [f"fault.move_at_s = {f['at_s']:g}", f"fault.move_x = {f['dx_mm'] / 1000.0:g}",
                    f"fault.move_y = {f['dy_mm'] / 1000.0:g}"]
    return out


def dbc_frame_names(dbc_path: str) -> set[str] | None:
    """Frame names (BO_ lines) of a DBC file, or None if the file does not exist (yet)."""
    try:
        with open(dbc_path, encoding="utf-8", errors="replace") as fh:
            text = fh.read()
    except FileNotFoundError:
        return None
    return set(re.findall(r"^BO_\s+\d+\s+([A-Za-z_][A-Za-z0-9_]*)\s*:", text, flags=re.M))


def _firmware_params(chk: _Checker, sc: Scenario, table) -> dict:
    """The parameter file's values: scenario keys mapped by params.PARAM_MAP + [controller.params]."""
    from . import params as P
    out: dict[str, float] = {}
    src: dict[str, str] = {}
    for key, (pname, conv) in P.PARAM_MAP.items():
        sec, k = key.split(".")
        v = getattr(sc, sec)[k]
        if v is None:
            continue
        if sec == "ilc" and not sc.ilc["enabled"] and k != "enabled":
            continue
        if key == "ilc.enabled" and table is not None and pname not in table:
            if not v:
                continue  # a firmware without ILC parameters does not learn: "off" holds
            chk.fail(key, f"the firmware's parameter table has no ILC parameters ({pname}, ilc_gain, "
                          "ilc_lambda): this firmware cannot run the ILC; set [ilc] enabled = false")
        val = conv(v)
        if sec == "task" and k == "velocity_mm_s" and sc.task["direction"] == "cw":
            val = -val
        why = P.check_value(table, pname, float(val))
        if why:
            chk.fail(key, why)
        out[pname] = val
        src[pname] = key
    if sc.controller["mode"] != "hybrid":
        why = P.check_value(table, "mode", 0.0)
        if why:
            chk.fail("controller.mode", f"mode {sc.controller['mode']!r} cannot be selected: {why}")
        out["mode"] = CONTROLLER_MODES.index(sc.controller["mode"])
        src["mode"] = "controller.mode"
    for k, v in sc.controller["params"].items():
        if k in src:
            chk.fail(f"controller.params.{k}", f"firmware parameter {k} is set by `{src[k]}`; set it there")
        why = P.check_value(table, k, float(v))
        if why:
            chk.fail(f"controller.params.{k}", why)
        out[k] = v
    return out


def parse(text: str, path: str = "<scenario>", frames: set[str] | None = None,
          param_table=None, resolve_geometry: bool = True) -> Scenario:
    chk = _Checker(path)
    try:
        raw = tomllib.loads(text)
    except tomllib.TOMLDecodeError as e:
        raise ScenarioError(f"{path}: not valid TOML: {e}") from None
    sections = [s for s in SCHEMA if s and "." not in s]
    top_schema = SCHEMA[""]
    for k in raw:
        if k not in top_schema and k not in sections:
            raise ScenarioError(f"{path}: `{k}`: unknown key at top level; allowed keys: "
                                f"{', '.join(top_schema)}, and the tables "
                                f"{', '.join('[' + s + ']' for s in sections)}")
    top = chk.section("", {k: v for k, v in raw.items() if k in top_schema}, top_schema)
    base_dir = os.path.dirname(os.path.abspath(path)) if path != "<scenario>" else os.getcwd()
    sec = {}
    for s in sections:
        if s == "faults":
            continue
        if s == "workpiece" and s not in raw:
            chk.fail("workpiece", "missing; a scenario names its workpiece ([workpiece] name = \"A\" ... \"F\", outline or mjcf)")
        sec[s] = chk.section(s, raw.get(s, {}), SCHEMA[s])
    name = top["name"] if top["name"] is not None else os.path.splitext(os.path.basename(path))[0]
    if not re.match(r"^[A-Za-z0-9_.-]{1,64}$", name):
        chk.fail("name", f"value {_fmt(name)} is not allowed; expected 1-64 characters of A-Z a-z 0-9 _ . -")
    transport = _canonical_transport(chk, top["transport"])
    wp = _check_workpiece(chk, sec["workpiece"], base_dir)
    st = sec["start"]
    if (st["x_mm"] is None) != (st["y_mm"] is None):
        chk.fail("start.y_mm" if st["y_mm"] is None else "start.x_mm",
                 "missing; x_mm and y_mm are given together")
    if st["x_mm"] is not None:
        r = math.hypot(st["x_mm"], st["y_mm"])
        if not 10.0 <= r <= 655.0:
            chk.fail("start.x_mm", f"start pose ({st['x_mm']:g}, {st['y_mm']:g}) mm is {r:.1f} mm from the base; "
                                   "expected 10 mm to 655 mm (the reach of two 330 mm links, clear of q2 = 0)")
    task = sec["task"]
    if task["laps"] is not None and task["length_mm"] is not None:
        chk.fail("task.length_mm", "not allowed together with task.laps; give one of them")
    if task["laps"] is None and task["length_mm"] is None:
        task["laps"] = 1.0
    params = sec["controller"]["params"]
    for k, v in params.items():
        if not _PARAM_NAME_RE.match(k):
            chk.fail(f"controller.params.{k}", "not a parameter name (lower case, digits, _; "
                                               "the names of the firmware's parameter table)")
        if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(float(v)):
            chk.fail(f"controller.params.{k}", f"value {_fmt(v)} is not allowed; expected a number "
                                               "(its range is checked by the firmware's parameter table)")
    ilc = sec["ilc"]
    if ilc["table"] is not None:
        p = ilc["table"] if os.path.isabs(ilc["table"]) else os.path.join(base_dir, ilc["table"])
        if not os.path.isfile(p):
            chk.fail("ilc.table", f"value {_fmt(ilc['table'])}: no such file ({p})")
        ilc["table"] = os.path.abspath(p)
    if sec["controller"]["mode"] != "hybrid" and ilc["enabled"] and "ilc" in raw and "enabled" in raw["ilc"]:
        chk.fail("ilc.enabled", f"value true is not allowed with controller.mode = "
                                f"{sec['controller']['mode']!r}; the ILC runs with mode 'hybrid' only")
    if sec["controller"]["target"] == "pil" and sec["timing"]["mode"] != "lockstep":
        chk.fail("controller.target", f"value 'pil' is not allowed with timing.mode = "
                                      f"{sec['timing']['mode']!r}; processor-in-the-loop runs in lockstep only")
    if sec["controller"]["mode"] != "hybrid":
        ilc["enabled"] = False
    faults = _check_faults(chk, raw.get("faults", []), frames)
    if transport == "loopback":
        for i, f in enumerate(faults):
            if f["kind"] in PROCESS_FAULTS:
                chk.fail(f"faults[{i}].kind", f"value {f['kind']!r} is not allowed with transport = "
                                              "'loopback' (plant and firmware are one process); use 'lcm'")
    lim = sec["limits"]
    if lim["expect_failure"] is not None:
        kinds = {f["kind"] for f in faults}
        if not kinds & set(PROCESS_FAULTS):
            chk.fail("limits.expect_failure", "needs a process fault (kill_*/hang_*) in [[faults]]")
    cpu = sec["timing"]["cpu"]
    if cpu not in ("auto", "none") and not re.fullmatch(r"[0-9]{1,4}", cpu):
        chk.fail("timing.cpu", f"value {_fmt(cpu)} is not allowed; expected 'auto', 'none' or a CPU "
                               "number (0, 1, ...)")
    pl = sec["plant"]
    if pl["config"] is not None:
        p = pl["config"] if os.path.isabs(pl["config"]) else os.path.join(base_dir, pl["config"])
        if not os.path.isfile(p):
            chk.fail("plant.config", f"value {_fmt(pl['config'])}: no such file ({p})")
        pl["config"] = os.path.abspath(p)
    sc = Scenario(path=path, name=name, description=top["description"], seed=top["seed"],
                  transport=transport, workpiece=wp, start=st, controller=sec["controller"],
                  task=task, ilc=ilc, timing=sec["timing"], faults=faults, limits=lim, raw=raw,
                  plant=pl)
    if resolve_geometry:
        _resolve_geometry(chk, sc)
    sc.firmware_params = _firmware_params(chk, sc, param_table)
    return sc


def _resolve_geometry(chk: _Checker, sc: Scenario) -> None:
    """Start pose and contour length from the workpiece when the scenario leaves them out."""
    from . import workpiece as W
    need_start = sc.start["x_mm"] is None
    need_len = sc.task["length_mm"] is None
    if not (need_start or need_len):
        return
    try:
        o = W.outline_of(sc.workpiece)
        if need_start:
            x, y, app = W.start_pose(o)
            sc.start.update(x_mm=round(x, 3), y_mm=round(y, 3))
            if sc.start["approach_deg"] is None:
                sc.start["approach_deg"] = round(app, 3)
            sc.start["derived"] = "from the workpiece outline (hil/runner/workpiece.py)"
        if need_len:
            per = W.path_length_m(o)
            sc.task["length_mm"] = round(sc.task["laps"] * per * 1000.0, 3)
            sc.task["derived_length"] = f"{sc.task['laps']:g} lap(s) of the {per * 1000.0:.1f} mm ball-centre path"
    except W.WorkpieceError as e:
        chk.fail("start" if need_start else "task.laps", str(e))
    r = math.hypot(sc.start["x_mm"], sc.start["y_mm"])
    if need_start and not 10.0 <= r <= 655.0:
        chk.fail("start", f"the start pose derived from the workpiece, ({sc.start['x_mm']:g}, {sc.start['y_mm']:g}) mm, "
                          f"is {r:.1f} mm from the base, out of reach; give [start]")


def load(path: str, frames: set[str] | None = None, param_table=None) -> Scenario:
    try:
        with open(path, "rb") as fh:
            data = fh.read()
    except OSError as e:
        raise ScenarioError(f"{path}: cannot read scenario file: {e.strerror}") from None
    try:
        text = data.decode("utf-8")
    except UnicodeDecodeError as e:
        raise ScenarioError(f"{path}: not UTF-8 text (byte {e.start})") from None
    return parse(text, path, frames, param_table)
