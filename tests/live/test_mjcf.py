"""Every MJCF in the tree loads in stock MuJoCo 2.2 (Debian's libmujoco.so.2.2.2, the library
sim/ links, called through ctypes), and in the MuJoCo Python bindings the video replay uses
(tools/liveview/replay.py); so do the plant's viewable scenes (plant_info --scene A..F).
A model MuJoCo refuses (tests/modes/data/two_link.xml had an impossible inertia, issue 19) fails
with MuJoCo's own message.  Run by `make test-live` (tests/hil/run_tests.py)."""
import ctypes
import ctypes.util
import os
import subprocess
import tempfile
import unittest

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
BUILD = os.environ.get("BUILD", "build")


def mjcf_files() -> list[str]:
    """Every tracked .xml whose root element is <mujoco>."""
    out = subprocess.run(["git", "ls-files", "*.xml"], cwd=ROOT, capture_output=True, text=True, check=True)
    files = []
    for rel in out.stdout.split():
        with open(os.path.join(ROOT, rel), encoding="utf-8", errors="replace") as fh:
            if "<mujoco" in fh.read():
                files.append(rel)
    return files


def _lib():
    name = ctypes.util.find_library("mujoco") or "libmujoco.so"
    lib = ctypes.CDLL(name)
    lib.mj_loadXML.restype = ctypes.c_void_p
    lib.mj_loadXML.argtypes = [ctypes.c_char_p, ctypes.c_void_p, ctypes.c_char_p, ctypes.c_int]
    lib.mj_deleteModel.argtypes = [ctypes.c_void_p]
    lib.mj_versionString.restype = ctypes.c_char_p
    return lib


def load_c(path: str) -> str | None:
    """None when libmujoco loads `path`, else its error text."""
    lib = _lib()
    err = ctypes.create_string_buffer(1000)
    m = lib.mj_loadXML(path.encode(), None, err, len(err))
    if not m:
        return err.value.decode(errors="replace") or "mj_loadXML returned NULL"
    lib.mj_deleteModel(m)
    return None


def load_py(path: str) -> str | None:
    try:
        import mujoco
    except ImportError as e:
        raise unittest.SkipTest(f"MuJoCo Python bindings not installed ({e})")
    try:
        mujoco.MjModel.from_xml_path(path)
    except ValueError as e:
        return str(e)
    return None


def test_stock_mujoco_is_2_2():
    v = _lib().mj_versionString().decode()
    assert v.startswith("2.2"), f"libmujoco is {v}; sim/ is written for MuJoCo 2.2 (Debian libmujoco-dev 2.2.2)"


def test_every_mjcf_loads_in_stock_mujoco_2_2():
    files = mjcf_files()
    assert len(files) >= 4, f"only {files} found: the search for MJCF files is broken"
    bad = {f: e for f in files if (e := load_c(os.path.join(ROOT, f)))}
    assert not bad, "stock MuJoCo 2.2 refuses: " + "; ".join(f"{f}: {e}" for f, e in bad.items())


def test_every_mjcf_loads_in_the_python_bindings():
    bad = {f: e for f in mjcf_files() if (e := load_py(os.path.join(ROOT, f)))}
    assert not bad, "the MuJoCo Python bindings refuse: " + "; ".join(f"{f}: {e}" for f, e in bad.items())


def test_scenes_load():
    tool = os.path.join(ROOT, BUILD, "sim", "plant_info")
    if not os.access(tool, os.X_OK):
        raise AssertionError(f"{tool} is missing (make BUILD={BUILD})")
    with tempfile.TemporaryDirectory() as d:
        for w in "ABCDEF":
            p = os.path.join(d, f"scene_{w}.xml")
            with open(p, "w") as fh:
                subprocess.run([tool, "--scene", w], stdout=fh, check=True, cwd=ROOT)
            assert load_c(p) is None, f"scene {w}: {load_c(p)}"


def test_impossible_inertia_is_refused():
    """The check above can fail: the inertia two_link.xml used to have is refused, by name."""
    with open(os.path.join(ROOT, "tests/modes/data/two_link.xml"), encoding="utf-8") as fh:
        txt = fh.read()
    good = 'mass="4" diaginertia="0.03 0.04 0.05"'
    assert good in txt, "two_link.xml's link-a inertial changed: update this test"
    with tempfile.TemporaryDirectory() as d:
        p = os.path.join(d, "bad.xml")
        with open(p, "w", encoding="utf-8") as fh:
            fh.write(txt.replace(good, 'mass="4" diaginertia="0.01 0.02 0.05"'))
        e = load_c(p)
        assert e is not None and "inertia" in e.lower(), f"MuJoCo 2.2 loaded an impossible inertia (error: {e})"
