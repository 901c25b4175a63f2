"""Fuzzing the scenario loader (hil/runner/scenario.py) with Hypothesis, and replaying the
libFuzzer corpora (tests/fuzz/corpus/) as regression tests.  `make test-fuzz-replay`.

The loader's contract: any text (any bytes in a file) is either accepted as a Scenario or refused
with ScenarioError (a ValueError whose message names the file); no other exception ever escapes
(a KeyError, TypeError, OverflowError, RecursionError ... from a bad file is a bug).  Three
generators, each a bounded, derandomized number of examples (the same examples every run):
  - byte mutations (replace, insert, delete, duplicate a span) of the project's own scenarios;
  - structural mutations: a value of the parsed TOML replaced, added or deleted with a value of
    any TOML type (huge and negative numbers, nan, inf, strings, arrays, tables, dates, booleans)
    and written back with tomli_w;
  - TOML documents from the loader's own section and key names (from nothing, or over the
    default scenario), with values of any TOML type.
"""
import datetime
import math
import os
import subprocess
import sys
import tomllib
from pathlib import Path

import pytest
import tomli_w
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

ROOT = Path(__file__).resolve().parents[2]
sys.path.insert(0, str(ROOT))
from hil.runner import params, scenario  # noqa: E402

BUILD = os.environ.get("FUZZ_BUILD", "build")
FRAMES = scenario.dbc_frame_names(str(ROOT / "hil" / "bus" / "scara.dbc"))
TABLE = params.load_table()
SEEDS = sorted((ROOT / "hil" / "scenarios").rglob("*.toml"))
SEED_TEXT = [p.read_bytes() for p in SEEDS]
EXAMPLES = int(os.environ.get("FUZZ_EXAMPLES", "150"))
SETTINGS = settings(max_examples=EXAMPLES, deadline=None, derandomize=True, database=None,
                    suppress_health_check=list(HealthCheck))


def load_or_refuse(path: Path):
    """The contract: a Scenario, or ScenarioError naming the file; anything else fails."""
    try:
        sc = scenario.load(str(path), frames=FRAMES, param_table=TABLE)
    except scenario.ScenarioError as e:
        assert str(path) in str(e), f"refusal does not name the file: {e}"
        return None
    assert isinstance(sc, scenario.Scenario)
    return sc


def parse_or_refuse(text: str, path: str):
    try:
        return scenario.parse(text, path, frames=FRAMES, param_table=TABLE)
    except scenario.ScenarioError as e:
        assert path in str(e), f"refusal does not name the file: {e}"
        return None


# ---- byte mutations of the project's scenarios ------------------------------------------------
@st.composite
def mutated_bytes(draw):
    i = draw(st.integers(0, len(SEED_TEXT) - 1))
    data = bytearray(SEED_TEXT[i])
    for _ in range(draw(st.integers(1, 8))):
        op = draw(st.sampled_from(["replace", "insert", "delete", "dup"]))
        pos = draw(st.integers(0, max(0, len(data) - 1)))
        if op == "replace" and data:
            data[pos] = draw(st.sampled_from(b"=[]{}\"'#.,\n\\-+0123456789e_ \x00\xff"))
        elif op == "insert":
            data[pos:pos] = draw(st.binary(min_size=1, max_size=8))
        elif op == "delete":
            del data[pos:pos + draw(st.integers(1, 16))]
        else:
            n = draw(st.integers(1, 64))
            data[pos:pos] = data[pos:pos + n]
    return SEEDS[i], bytes(data)


def test_scenario_byte_mutations(tmp_path):
    @SETTINGS
    @given(mutated_bytes())
    def run(case):
        seed, data = case
        # the file stays beside its seed's neighbours in spirit: relative paths (workpiece
        # files, plant configs, ILC tables) resolve against the copy's folder
        p = tmp_path / seed.name
        p.write_bytes(data)
        load_or_refuse(p)
    run()


# ---- structural mutations ---------------------------------------------------------------------
toml_scalars = st.one_of(
    st.booleans(),
    st.integers(min_value=-(2 ** 63), max_value=2 ** 63 - 1),
    st.floats(allow_nan=True, allow_infinity=True),
    st.text(max_size=40),
    st.sampled_from(["A", "F", "lcm", "loopback", "socketcan:vcan0", "hybrid", "lockstep",
                     "realtime", "drop", "corrupt", "kill_firmware", "hang_plant", "plant",
                     "Drive_Command", "SYNC", "../x.cfg", "/nonexistent", "auto", "none", "0"]),
    st.dates(), st.datetimes(), st.times(),
)
toml_values = st.recursive(
    toml_scalars,
    lambda inner: st.one_of(st.lists(inner, max_size=4),
                            st.dictionaries(st.text(min_size=1, max_size=12), inner, max_size=4)),
    max_leaves=8)


def paths_of(d, prefix=()):
    """Every (path, container) of the nested dict/list value tree."""
    out = [prefix]
    if isinstance(d, dict):
        for k, v in d.items():
            out += paths_of(v, prefix + (k,))
    elif isinstance(d, list):
        for i, v in enumerate(d):
            out += paths_of(v, prefix + (i,))
    return out


def get_at(d, path):
    for k in path:
        d = d[k]
    return d


@st.composite
def mutated_tree(draw):
    i = draw(st.integers(0, len(SEED_TEXT) - 1))
    try:
        raw = tomllib.loads(SEED_TEXT[i].decode("utf-8"))
    except (tomllib.TOMLDecodeError, UnicodeDecodeError):
        raw = {}
    for _ in range(draw(st.integers(1, 4))):
        paths = paths_of(raw)
        path = draw(st.sampled_from(paths))
        parent = get_at(raw, path[:-1]) if path else None
        op = draw(st.sampled_from(["set", "add", "delete"]))
        if op == "delete" and path:
            del parent[path[-1]]
        elif op == "add":
            node = get_at(raw, path)
            if isinstance(node, dict):
                key = draw(st.one_of(st.sampled_from(sorted(scenario.SCHEMA.get(".".join(
                    str(p) for p in path), {})) or ["x"]), st.text(min_size=1, max_size=12)))
                node[key] = draw(toml_values)
            elif isinstance(node, list):
                node.append(draw(toml_values))
        elif path:
            parent[path[-1]] = draw(toml_values)
    return SEEDS[i], raw


def dumps_or_none(raw):
    try:
        return tomli_w.dumps(raw)
    except (TypeError, ValueError):
        return None  # not representable as TOML (e.g. a list of tables mixed with scalars)


def test_scenario_structural_mutations():
    @SETTINGS
    @given(mutated_tree())
    def run(case):
        seed, raw = case
        text = dumps_or_none(raw)
        if text is not None:
            parse_or_refuse(text, str(seed))
    run()


# ---- documents from the loader's own names ---------------------------------------------------
DEFAULT = tomllib.loads((ROOT / "hil" / "scenarios" / "default.toml").read_text())


@st.composite
def schema_doc(draw):
    # on top of the default scenario (accepted), or from nothing
    doc = tomllib.loads(tomli_w.dumps(DEFAULT)) if draw(st.booleans()) else {}
    for section, fields in scenario.SCHEMA.items():
        if section == "" or "." in section or not draw(st.booleans()):
            continue
        keys = sorted(fields)
        chosen = draw(st.lists(st.sampled_from(keys), max_size=3, unique=True)) if keys else []
        body = {k: draw(toml_values) for k in chosen}
        if section == "faults":
            doc[section] = [body]
        else:
            doc.setdefault(section, {}).update(body)
    for k in sorted(scenario.SCHEMA[""]):
        if draw(st.booleans()):
            doc[k] = draw(toml_values)
    return doc


def test_scenario_from_schema():
    @SETTINGS
    @given(schema_doc())
    def run(doc):
        text = dumps_or_none(doc)
        if text is not None:
            parse_or_refuse(text, "generated.toml")
    run()


# ---- libFuzzer corpora as regression tests ----------------------------------------------------
HARNESSES = ["can", "params", "ilc", "burst", "plantcfg", "workpiece"]


@pytest.mark.parametrize("name", HARNESSES)
def test_fuzz_corpus_replay(name):
    """Each harness over its committed corpus, once (-runs=0): every seed and every regression
    input passes the harness's contract under ASan + UBSan."""
    binary = ROOT / BUILD / "fuzz" / f"fuzz_{name}"
    corpus = ROOT / "tests" / "fuzz" / "corpus" / name
    assert binary.exists(), f"{binary} not built (make BUILD={BUILD} fuzz-build)"
    files = sorted(p for p in corpus.iterdir() if p.is_file())
    assert files, f"{corpus}: empty corpus"
    r = subprocess.run([str(binary), "-runs=0", f"-artifact_prefix={BUILD}/fuzz/replay-{name}-",
                        str(corpus)], cwd=ROOT, capture_output=True, text=True, timeout=300)
    tail = "\n".join(r.stderr.splitlines()[-25:])
    assert r.returncode == 0, f"fuzz_{name} failed on its corpus (exit {r.returncode}):\n{tail}"
    assert "Done" in r.stderr, tail
