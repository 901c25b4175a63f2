"""Campaign files: parsing, validation and the expansion into rows (docs/campaigns.md).

A campaign names a base scenario and its variations: a `[grid]` (every combination of the listed
values) and/or a `[sample]` (n random draws).  Keys address scenario keys (`task.force_n`,
`workpiece.name`, `workpiece.pose`, `controller.params.kvfb`, a whole section such as `workpiece`)
and plant parameters (`plant.j1.backlash` = that value, `plant_scale.j1.backlash` = that multiple
of the plant's default).  Every row gets an id (r0000, r0001, ...; the index in the expansion
order) and a session seed derived from the campaign seed and the row index, so a row is the same
session whenever and wherever it runs.

A bad file is refused with a CampaignError naming the file, the key, the value and what was
expected; every generated scenario is validated by the runner's own scenario loader and every
plant parameter file by the plant's loader (`plant_info --check-config`) before anything runs;
then each row's inputs as `hil/run --check` checks them (hil/runner/inputs.py): the firmware's
parameter file by the firmware's own cross-checks (`scara-fc --check-params`), a user workpiece
by the plant's loader.
"""
from __future__ import annotations

import copy
import dataclasses
import hashlib
import itertools
import json
import math
import os
import random
import re
import tempfile
import tomllib

import tomli_w

from hil.runner import cli as runner_cli
from hil.runner import inputs as runner_inputs
from hil.runner import params as fw_params
from hil.runner import scenario as S

from . import plant as P

TOP_KEYS = ("name", "description", "seed", "scenario", "run", "set", "grid", "sample")
RUN_KEYS = {"keep_logs": S.Field("bool", False, doc="keep each session's telemetry, truth and bus logs "
                                                    "(about 1.4 MB per simulated second); false: deleted "
                                                    "once the row's figures are computed")}
DISTS = ("uniform", "loguniform", "choice")
# scenario keys a campaign must not vary: the engine sets them
RESERVED = {"seed": "every row's seed is derived from the campaign seed and the row index",
            "name": "every row's session name is <campaign name>-<row id>",
            "plant.config": "the engine writes each row's plant parameter file; vary plant.<key> or "
                            "plant_scale.<key> instead"}
PATH_KEYS = (("workpiece", "mjcf"), ("ilc", "table"), ("plant", "config"))
_CONSTRAINT = re.compile(r"^\s*(plant\.[a-z0-9_.]+)\s*(>=|<=)\s*(?:([0-9.eE+-]+)\s*\*\s*)?(plant\.[a-z0-9_.]+)\s*$")
MAX_DRAWS = 1000


class CampaignError(ValueError):
    """A campaign file that cannot be used (exit 2); the message names file, key, value, expectation."""


@dataclasses.dataclass
class Row:
    index: int
    row_id: str
    seed: int
    values: dict  # varied key -> value (grid and sample keys, in campaign order)
    scenario_text: str
    plant_cfg: dict  # plant key -> value (base config + set + varied), {} = plant defaults
    raw: dict = dataclasses.field(default_factory=dict, repr=False)  # the row's scenario table
    spec_hash: str = ""

    def plant_cfg_text(self) -> str | None:
        if not self.plant_cfg:
            return None
        return P.cfg_text(self.plant_cfg, f"plant parameters of campaign row {self.row_id} (hil/campaign)")


@dataclasses.dataclass
class Campaign:
    path: str
    text: str
    name: str
    description: str
    seed: int
    base_path: str  # the base scenario file, or the campaign file for an inline scenario
    base_raw: dict
    fixed: dict  # [set]
    grid: list  # [(key, [values])]
    sample: dict  # key -> {"dist", "low", "high", "values"}
    n: int
    require: list  # [(a, op, factor, b, text)]
    keep_logs: bool

    @property
    def varied(self) -> list[str]:
        return [k for k, _ in self.grid] + [k for k in self.sample if k not in dict(self.grid)]


def _fmt(v) -> str:
    return S._fmt(v) if not isinstance(v, (list, dict)) else json.dumps(v)


def _flatten(table: dict, stop, prefix: str = "") -> dict:
    """Dotted keys of a TOML table: `task.force_n = [..]` and `"task.force_n" = [..]` both give
    'task.force_n'; stop(value) says where a value begins (a list, a distribution table)."""
    out = {}
    for k, v in table.items():
        full = f"{prefix}.{k}" if prefix else k
        if isinstance(v, dict) and not stop(full, v):
            out.update(_flatten(v, stop, full))
        else:
            out[full] = v
    return out


class _Keys:
    """The keys a campaign may set, and their quick checks (type, range) against the scenario
    schema and the plant's parameter table; the full checks are the loaders' (per row)."""

    def __init__(self, path: str, plant_table: dict[str, P.PlantParam]):
        self.path = path
        self.plant = plant_table
        self.chk = S._Checker(path)

    def fail(self, where: str, key: str, msg: str):
        raise CampaignError(f"{self.path}: `{where}` key `{key}`: {msg}")

    def is_section(self, key: str) -> bool:
        return key in S.SCHEMA and key != ""

    def field(self, key: str) -> S.Field | None:
        if key in S.SCHEMA[""]:
            return S.SCHEMA[""][key]
        if "." in key:
            sec, k = key.rsplit(".", 1)
            if sec in S.SCHEMA and sec != "" and sec != "faults" and k in S.SCHEMA[sec]:
                return S.SCHEMA[sec][k]
        return None

    def known(self, where: str, key: str) -> None:
        if key in RESERVED:
            self.fail(where, key, f"cannot be varied: {RESERVED[key]}")
        if key.startswith(("plant.", "plant_scale.")):
            pk = key.split(".", 1)[1]
            if pk not in self.plant:
                import difflib
                close = difflib.get_close_matches(pk, list(self.plant), n=4, cutoff=0.6)
                self.fail(where, key, f"unknown plant parameter {pk!r}; expected one of the plant's "
                                      f"parameters (plant_info --params-md, docs/plant.md)"
                                      + (f", e.g. {', '.join(close[:4])}" if close else ""))
            if key.startswith("plant_scale.") and self.plant[pk].lo is None:
                self.fail(where, key, f"plant parameter {pk} is not a number; it cannot be scaled")
            return
        if key.startswith("controller.params."):
            name = key.split(".", 2)[2]
            table = fw_params.load_table()
            if table is not None and name not in table:
                self.fail(where, key, f"unknown firmware parameter {name!r}; expected a name of "
                                      f"firmware/params/params.csv")
            return
        if key == "workpiece.pose" or self.is_section(key) or self.field(key) is not None:
            return
        allowed = ("plant.<key>, plant_scale.<key> (sim/models/plant.cfg), controller.params.<name>, "
                   "workpiece.pose, a section (" + ", ".join(s for s in S.SCHEMA if s) + ") or one of its keys ("
                   + ", ".join(f"{s}.{k}" for s in S.SCHEMA if s and s != "faults" for k in S.SCHEMA[s]) + ")")
        self.fail(where, key, f"unknown key; expected {allowed}")

    def value(self, where: str, key: str, v) -> None:
        """Type and range of one value of key (its full check is the scenario's / plant's loader)."""
        label = f"{where}` key `{key}"
        if key.startswith("plant.") or key.startswith("plant_scale."):
            pk = key.split(".", 1)[1]
            p = self.plant[pk]
            if key.startswith("plant_scale."):
                if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(float(v)) or v <= 0:
                    self.fail(where, key, f"value {_fmt(v)} is not allowed; expected a positive number "
                                          f"(a multiple of the plant's default {P.fmt(p.default)})")
                why = P.check_value(self.plant, pk, float(p.default) * float(v))
                if why:
                    self.fail(where, key, f"value {_fmt(v)} gives {pk} = {float(p.default) * float(v):g}: {why}")
                return
            why = P.check_value(self.plant, pk, v)
            if why:
                self.fail(where, key, f"value {_fmt(v)} is not allowed; {why}")
            return
        if key.startswith("controller.params."):
            name = key.split(".", 2)[2]
            if isinstance(v, bool) or not isinstance(v, (int, float)):
                self.fail(where, key, f"value {_fmt(v)} is not allowed; expected a number")
            why = fw_params.check_value(fw_params.load_table(), name, float(v))
            if why:
                self.fail(where, key, why)
            return
        if key == "workpiece.pose":
            ok = (isinstance(v, list) and len(v) in (2, 3) and
                  all(isinstance(c, (int, float)) and not isinstance(c, bool) for c in v))
            if not ok:
                self.fail(where, key, f"value {_fmt(v)} is not allowed; expected [x_mm, y_mm] or "
                                      "[x_mm, y_mm, phi_deg]")
            for c, k in zip(v, ("x_mm", "y_mm", "phi_deg")):
                self.value(where, f"workpiece.{k}", c)
            return
        if self.is_section(key):
            if key == "faults":
                if not isinstance(v, list):
                    self.fail(where, key, f"value {_fmt(v)} is not allowed; expected a list of fault tables")
            elif not isinstance(v, dict):
                self.fail(where, key, f"value {_fmt(v)} is not allowed; expected a table (the whole [{key}] section)")
            return
        f = self.field(key)
        try:
            self.chk.value(label, f, v)
        except S.ScenarioError as e:
            raise CampaignError(str(e)) from None


def _derive_seed(campaign_seed: int, what: str) -> int:
    h = hashlib.sha256(f"scara-fc campaign:{campaign_seed}:{what}".encode()).digest()
    return 1 + int.from_bytes(h[:8], "big") % (2**31 - 2)


def _row_rng(campaign_seed: int, j: int) -> random.Random:
    return random.Random(_derive_seed(campaign_seed, f"sample:{j}"))


def draw(spec: dict, rng: random.Random):
    if spec["dist"] == "uniform":
        return spec["low"] + (spec["high"] - spec["low"]) * rng.random()
    if spec["dist"] == "loguniform":
        lo, hi = math.log(spec["low"]), math.log(spec["high"])
        return math.exp(lo + (hi - lo) * rng.random())
    return copy.deepcopy(spec["values"][rng.randrange(len(spec["values"]))])


def _load_base(c_path: str, sc) -> tuple[str, dict]:
    base_dir = os.path.dirname(os.path.abspath(c_path))
    if isinstance(sc, str):
        p = sc if os.path.isabs(sc) else os.path.join(base_dir, sc)
        try:
            with open(p, "rb") as fh:
                raw = tomllib.loads(fh.read().decode("utf-8"))
        except OSError as e:
            raise CampaignError(f"{c_path}: `scenario`: value {sc!r}: cannot read {p}: {e.strerror}") from None
        except (UnicodeDecodeError, tomllib.TOMLDecodeError) as e:
            raise CampaignError(f"{c_path}: `scenario`: {p}: not a valid TOML scenario file: {e}") from None
        path = os.path.abspath(p)
    elif isinstance(sc, dict):
        raw, path = copy.deepcopy(sc), os.path.abspath(c_path)
    else:
        raise CampaignError(f"{c_path}: `scenario`: value {_fmt(sc)} is not allowed; expected a scenario "
                            "file (path relative to the campaign file) or an inline [scenario] table")
    # the generated scenarios live elsewhere: their file paths must not depend on where
    d = os.path.dirname(path)
    for sec, k in PATH_KEYS:
        v = raw.get(sec, {}).get(k) if isinstance(raw.get(sec), dict) else None
        if isinstance(v, str) and not os.path.isabs(v):
            raw[sec][k] = os.path.normpath(os.path.join(d, v))
    return path, raw


def parse(text: str, path: str, plant_table: dict[str, P.PlantParam]) -> Campaign:
    try:
        raw = tomllib.loads(text)
    except tomllib.TOMLDecodeError as e:
        raise CampaignError(f"{path}: not valid TOML: {e}") from None
    for k in raw:
        if k not in TOP_KEYS:
            raise CampaignError(f"{path}: `{k}`: unknown key at top level; allowed keys: {', '.join(TOP_KEYS)}")
    chk = S._Checker(path)

    def top(k, f):
        try:
            return chk.value(k, f, raw[k]) if k in raw else f.default
        except S.ScenarioError as e:
            raise CampaignError(str(e)) from None

    name = top("name", S.Field("str", os.path.splitext(os.path.basename(path))[0]))
    if not re.match(r"^[A-Za-z0-9_.-]{1,40}$", name):
        raise CampaignError(f"{path}: `name`: value {name!r} is not allowed; expected 1-40 characters of A-Z a-z 0-9 _ . -")
    desc = top("description", S.Field("str", ""))
    seed = top("seed", S.Field("int", 1, lo=0, hi=2**31 - 1))
    if "scenario" not in raw:
        raise CampaignError(f"{path}: `scenario`: missing; expected a scenario file (relative to the campaign "
                            "file) or an inline [scenario] table")
    base_path, base_raw = _load_base(path, raw["scenario"])
    run = raw.get("run", {})
    if not isinstance(run, dict):
        raise CampaignError(f"{path}: `run`: must be a table ([run])")
    for k in run:
        if k not in RUN_KEYS:
            raise CampaignError(f"{path}: `run.{k}`: unknown key; allowed keys: {', '.join(RUN_KEYS)}")
    try:
        keep = chk.value("run.keep_logs", RUN_KEYS["keep_logs"], run["keep_logs"]) if "keep_logs" in run else False
    except S.ScenarioError as e:
        raise CampaignError(str(e)) from None
    keys = _Keys(path, plant_table)

    for sec in ("set", "grid", "sample"):
        if sec in raw and not isinstance(raw[sec], dict):
            raise CampaignError(f"{path}: `{sec}`: must be a table ([{sec}])")
    # [set]: one value per key; [set.task] force_n = 20 is task.force_n (an outline table stays whole)
    fixed = _flatten(raw.get("set", {}), lambda full, v: full == "workpiece.outline")
    for k, v in fixed.items():
        keys.known("set", k)
        keys.value("set", k, v)
    grid = []
    for k, vals in _flatten(raw.get("grid", {}), lambda full, v: False).items():
        keys.known("grid", k)
        if not isinstance(vals, list) or not vals:
            keys.fail("grid", k, f"value {_fmt(vals)} is not allowed; expected a non-empty list of values")
        for v in vals:
            keys.value("grid", k, v)
        grid.append((k, vals))
    smp_raw = dict(raw.get("sample", {}))
    n = smp_raw.pop("n", None)
    req_raw = smp_raw.pop("require", [])
    sample = {}
    for k, spec in _flatten(smp_raw, lambda full, v: "dist" in v).items():
        keys.known("sample", k)
        if k in dict(grid):
            keys.fail("sample", k, "is also a [grid] key; vary a key in one of them")
        sample[k] = _check_dist(keys, k, spec)
    if sample:
        if isinstance(n, bool) or not isinstance(n, int) or not 1 <= n <= 100000:
            raise CampaignError(f"{path}: `sample.n`: value {_fmt(n)} is not allowed; expected an integer, "
                                "1 <= value <= 100000 (the number of draws)")
    elif n is not None:
        raise CampaignError(f"{path}: `sample.n`: value {_fmt(n)} without any sampled key in [sample]")
    if not isinstance(req_raw, list) or not all(isinstance(r, str) for r in req_raw):
        raise CampaignError(f"{path}: `sample.require`: value {_fmt(req_raw)} is not allowed; expected a list "
                            "of strings 'plant.A >= plant.B' or 'plant.A >= 1.2 * plant.B'")
    require = []
    for r in req_raw:
        m = _CONSTRAINT.match(r)
        if not m:
            raise CampaignError(f"{path}: `sample.require`: value {r!r} is not allowed; expected "
                                "'plant.A >= plant.B', 'plant.A <= plant.B' or with a factor 'plant.A >= 1.2 * plant.B'")
        a, op, fac, b = m.groups()
        for x in (a, b):
            keys.known("sample.require", x)
        require.append((a.split(".", 1)[1], op, float(fac) if fac else 1.0, b.split(".", 1)[1], r))
    for k in fixed:
        if k in dict(grid) or k in sample:
            keys.fail("set", k, "is also varied in [grid] or [sample]; a key is either fixed or varied")
    return Campaign(path=os.path.abspath(path), text=text, name=name, description=desc, seed=seed,
                    base_path=base_path, base_raw=base_raw, fixed=fixed, grid=grid, sample=sample,
                    n=n if sample else 1, require=require, keep_logs=keep)


def _check_dist(keys: _Keys, k: str, spec) -> dict:
    if not isinstance(spec, dict):
        keys.fail("sample", k, f"value {_fmt(spec)} is not allowed; expected a table {{dist = \"uniform\" | "
                               "\"loguniform\" | \"choice\", low = .., high = .. | values = [..]}")
    for kk in spec:
        if kk not in ("dist", "low", "high", "values"):
            keys.fail("sample", k, f"unknown distribution key {kk!r}; allowed: dist, low, high, values")
    d = spec.get("dist")
    if d not in DISTS:
        keys.fail("sample", k, f"dist = {_fmt(d)} is not allowed; expected one of {', '.join(repr(x) for x in DISTS)}")
    if d == "choice":
        vals = spec.get("values")
        if not isinstance(vals, list) or not vals or "low" in spec or "high" in spec:
            keys.fail("sample", k, f"dist = 'choice' needs values = [..] (non-empty) and no low/high; got {_fmt(spec)}")
        for v in vals:
            keys.value("sample", k, v)
        return {"dist": d, "values": vals}
    lo, hi = spec.get("low"), spec.get("high")
    num = lambda x: isinstance(x, (int, float)) and not isinstance(x, bool) and math.isfinite(x)  # noqa: E731
    if not (num(lo) and num(hi)) or "values" in spec or not lo < hi:
        keys.fail("sample", k, f"dist = {d!r} needs numbers low < high (and no values); got {_fmt(spec)}")
    if d == "loguniform" and lo <= 0:
        keys.fail("sample", k, f"dist = 'loguniform' needs 0 < low; got low = {lo:g}")
    if keys.field(k) is not None and keys.field(k).kind not in ("int", "float") and not k.startswith("plant"):
        keys.fail("sample", k, f"dist = {d!r} draws numbers, but {k} is not a number; use dist = 'choice'")
    if keys.field(k) is not None and keys.field(k).kind == "int":
        keys.fail("sample", k, f"dist = {d!r} draws real numbers, but {k} is an integer; use dist = 'choice'")
    for v in (lo, hi):
        keys.value("sample", k, float(v))
    return {"dist": d, "low": float(lo), "high": float(hi)}


def _set(raw: dict, key: str, v, plant: dict, plant_table: dict) -> None:
    """Apply one campaign key to a scenario's raw table (or to the plant parameters)."""
    if key.startswith("plant."):
        plant[key.split(".", 1)[1]] = v
        return
    if key.startswith("plant_scale."):
        pk = key.split(".", 1)[1]
        plant[pk] = float(plant_table[pk].default) * float(v)
        return
    if key == "workpiece.pose":
        for c, k in zip(v, ("x_mm", "y_mm", "phi_deg")):
            _set(raw, f"workpiece.{k}", c, plant, plant_table)
        return
    if key in S.SCHEMA and key and "." not in key:  # a whole section; `label` names it in the table
        raw[key] = copy.deepcopy({k: x for k, x in v.items() if k != "label"} if isinstance(v, dict) else v)
        return
    if key in S.SCHEMA[""]:
        raw[key] = v
        return
    parts = key.split(".")
    t = raw
    for p in parts[:-1]:
        t = t.setdefault(p, {})
    if parts[:-1] == ["workpiece"] and parts[-1] in ("name", "outline", "mjcf"):
        for other in ("name", "outline", "mjcf"):  # one workpiece replaces the other kind
            t.pop(other, None)
        if parts[-1] == "name":
            t.pop("material", None)  # A-F have their own material
    t[parts[-1]] = copy.deepcopy(v)


def _label(v):
    """The results-table value of a varied key (a table or list as compact JSON)."""
    if isinstance(v, dict):
        return v.get("label") or v.get("name") or json.dumps(v, sort_keys=True, separators=(",", ":"))
    if isinstance(v, list):
        return json.dumps(v, separators=(",", ":"))
    return v


def expand(c: Campaign, plant_table: dict[str, P.PlantParam]) -> list[Row]:
    """Every row of the campaign (no validation of the generated scenarios: see validate)."""
    base_plant: dict = {}
    pc = c.base_raw.get("plant", {}).get("config") if isinstance(c.base_raw.get("plant"), dict) else None
    if pc:
        try:
            base_plant = P.read_cfg(pc)
        except OSError as e:
            raise CampaignError(f"{c.base_path}: `plant.config`: cannot read {pc}: {e.strerror}") from None
    grid_points = list(itertools.product(*[vals for _, vals in c.grid])) or [()]
    draws = []
    for j in range(c.n):
        rng = _row_rng(c.seed, j)
        for attempt in range(MAX_DRAWS):
            d = {k: draw(spec, rng) for k, spec in sorted(c.sample.items())}
            d = {k: d[k] for k in c.sample}  # campaign order
            if _meets(c, d, base_plant, plant_table):
                break
        else:
            raise CampaignError(f"{c.path}: `sample.require`: draw {j}: no draw out of {MAX_DRAWS} meets "
                                f"{'; '.join(r[4] for r in c.require)}; widen the ranges")
        draws.append(d)
    rows = []
    width = max(4, len(str(len(grid_points) * len(draws) - 1)))
    for gi, gp in enumerate(grid_points):
        for j, d in enumerate(draws):
            idx = gi * len(draws) + j
            values = dict(zip([k for k, _ in c.grid], gp)) | d
            raw = copy.deepcopy(c.base_raw)
            plant = dict(base_plant)
            for k, v in list(c.fixed.items()) + list(values.items()):
                _set(raw, k, v, plant, plant_table)
            rid = f"r{idx:0{width}d}"
            raw["name"] = f"{c.name}-{rid}"
            raw["seed"] = _derive_seed(c.seed, f"row:{idx}")
            raw.setdefault("description", "")
            raw["description"] = (f"campaign {c.name} row {rid}: " +
                                  ", ".join(f"{k} = {_fmt(_label(v))}" for k, v in values.items()) +
                                  (f" ({raw['description']})" if raw["description"] else ""))
            if plant:
                raw.setdefault("plant", {})
            rows.append(Row(index=idx, row_id=rid, seed=raw["seed"], values=values,
                            scenario_text="", plant_cfg=plant, raw=raw))
    return rows


def _meets(c: Campaign, d: dict, base_plant: dict, plant_table: dict) -> bool:
    if not c.require:
        return True
    plant = dict(base_plant)
    for k, v in list(c.fixed.items()) + list(d.items()):
        if k.startswith(("plant.", "plant_scale.")):
            _set({}, k, v, plant, plant_table)

    def val(k):
        return float(plant[k]) if k in plant else float(plant_table[k].default)
    for a, op, fac, b, _ in c.require:
        if op == ">=" and not val(a) >= fac * val(b):
            return False
        if op == "<=" and not val(a) <= fac * val(b):
            return False
    return True


def row_files(row: Row, row_dir: str) -> tuple[str, str | None]:
    """(scenario text, plant cfg text) of a row whose folder is row_dir."""
    raw = copy.deepcopy(row.raw)
    cfg = row.plant_cfg_text()
    if cfg is not None:
        raw["plant"]["config"] = os.path.join(row_dir, "plant.cfg")
    head = (f"# campaign row {row.row_id}: generated by hil/campaign from the campaign file; "
            "run alone with `python -m hil.campaign rerun CAMPAIGN_DIR " + row.row_id + "`\n")
    return head + tomli_w.dumps(raw), cfg


def finish(c: Campaign, rows: list[Row], out_dir: str) -> None:
    """Fill each row's scenario text (for its folder under out_dir) and its spec hash (of the
    scenario and plant files, independent of where the campaign folder is)."""
    for r in rows:
        r.scenario_text, _ = row_files(r, os.path.join(os.path.abspath(out_dir), "sessions", r.row_id))
        text, cfg = row_files(r, "<ROW_DIR>")
        r.spec_hash = hashlib.sha256((text + "\0" + (cfg or "")).encode()).hexdigest()[:16]


def validate(c: Campaign, rows: list[Row], build: str) -> None:
    """Every row's scenario through the runner's loader and its plant file through the plant's."""
    frames = S.dbc_frame_names(runner_cli.DBC_PATH)
    table = fw_params.load_table()
    seen_cfg: dict[str, str | None] = {}
    checked: dict = {}  # runner_inputs.problems' cache: files with the same contents once
    with tempfile.TemporaryDirectory(prefix="campaign-check-") as tmp:
        for r in rows:
            rd = os.path.join(tmp, r.row_id)
            os.makedirs(rd)
            text, cfg = row_files(r, rd)
            what = ", ".join(f"{k} = {_fmt(_label(v))}" for k, v in r.values.items())
            where = f"{c.path}: row {r.row_id}" + (f" ({what})" if what else "")
            if cfg is not None:
                with open(os.path.join(rd, "plant.cfg"), "w", encoding="utf-8") as fh:
                    fh.write(cfg)
                key = cfg.split("\n", 1)[1]
                if key not in seen_cfg:
                    seen_cfg[key] = P.check_cfg_file(build, os.path.join(rd, "plant.cfg"))
                if seen_cfg[key]:
                    raise CampaignError(f"{where}: the plant refuses its parameter file: {seen_cfg[key]}")
            sp = os.path.join(rd, "scenario.toml")
            try:
                sc = S.parse(text, sp, frames=frames, param_table=table)
            except S.ScenarioError as e:
                msg = str(e).replace(f"{sp}: ", "")
                raise CampaignError(f"{where}: the generated scenario is refused by the runner: {msg}") from None
            # what only the processes know: the firmware's own cross-checks of its parameters
            # (ctl_config_from_params), the plant's of a user workpiece (as hil/run --check)
            try:
                bad = runner_inputs.problems(sc, build, checked, config_checked=True)
            except runner_inputs.ToolMissing as e:
                raise CampaignError(f"{where}: cannot check the row's inputs: {e}") from None
            if bad:
                raise CampaignError(f"{where}: " + "; ".join(bad))


def load(path: str, build: str, out_dir: str | None = None, text: str | None = None,
         plant_table: dict | None = None) -> tuple[Campaign, list[Row]]:
    """Parse, expand and validate a campaign file (text: its stored copy)."""
    if text is None:
        try:
            with open(path, "rb") as fh:
                text = fh.read().decode("utf-8")
        except OSError as e:
            raise CampaignError(f"{path}: cannot read campaign file: {e.strerror}") from None
        except UnicodeDecodeError as e:
            raise CampaignError(f"{path}: not UTF-8 text (byte {e.start})") from None
    table = plant_table if plant_table is not None else P.load_table(build)
    c = parse(text, path, table)
    rows = expand(c, table)
    validate(c, rows, build)
    finish(c, rows, out_dir or os.path.join(tempfile.gettempdir(), "campaign-" + c.name))
    return c, rows
