"""Scenario validation: a good file is read with its defaults; every kind of bad field is refused
with a message that names the file, the key, the value and what is allowed."""
import glob
import math
import os

import pytest

from hil.runner import params, scenario
from hil.runner.scenario import ScenarioError, parse

ROOT = os.path.abspath(os.path.join(os.path.dirname(__file__), "..", ".."))
MIN = '[workpiece]\nname = "C"\n'
TABLE = {"fn_set": params.Param("fn_set", "N", "Q15.16", 0, 60, 20, ""),
         "vt_set": params.Param("vt_set", "m/s", "Q7.24", -0.2, 0.2, 0.02, ""),
         "ilc_enable": params.Param("ilc_enable", "-", "bool", 0, 1, 1, ""),
         "ilc_gain": params.Param("ilc_gain", "-", "Q15.16", 0, 2, 0.5, ""),
         "kp_f": params.Param("kp_f", "-", "Q15.16", 0, 100, 0.3, ""),
         "trk_len": params.Param("trk_len", "m", "Q7.24", 0, 100, 0, "")}


def bad(text, *fragments, **kw):
    with pytest.raises(ScenarioError) as ei:
        parse(text, "my.toml", resolve_geometry=kw.pop("resolve_geometry", False), **kw)
    msg = str(ei.value)
    assert msg.startswith("my.toml: "), msg
    for f in fragments:
        assert f in msg, f"{f!r} not in {msg!r}"
    return msg


def test_minimal_file_gets_documented_defaults():
    sc = parse(MIN, "my.toml")
    assert sc.name == "my"
    assert sc.transport == "lcm:" + scenario.DEFAULT_LCM_URL
    assert sc.timing["mode"] == "lockstep" and sc.timing["cpu"] == "auto" and sc.seed == 1
    assert {k: sc.task[k] for k in ("force_n", "velocity_mm_s", "laps", "repetitions", "direction")} == \
        {"force_n": 20.0, "velocity_mm_s": 30.0, "laps": 1.0, "repetitions": 1, "direction": "ccw"}
    # one lap of disk C (radius 45 mm) is the ball-centre circle of radius 49 mm
    assert sc.task["length_mm"] == pytest.approx(2 * math.pi * 49.0, abs=1e-3)
    assert sc.ilc["enabled"] is True and sc.ilc["gain"] == 0.5 and sc.ilc["memory"] is None
    assert sc.faults == [] and sc.controller == {"mode": "hybrid", "gain_check": "warn", "params": {},
                                                 "target": "host"}
    assert sc.plant == {"config": None}


def test_full_file_is_read():
    sc = parse('''name = "full"
seed = 7
transport = "socketcan:vcan0"
[workpiece]
outline = { kind = "polygon", points_mm = [[0, 0], [60, 0], [60, 40]], fillet_mm = 3 }
x_mm = 350
y_mm = 100
phi_deg = 30
material = "wood"
[start]
x_mm = 300
y_mm = 150
elbow = "up"
[controller]
params = { kp_f = 0.4 }
[task]
force_n = 15
velocity_mm_s = 20
length_mm = 250
repetitions = 10
direction = "cw"
[ilc]
gain = 0.5
memory = 0.2
[timing]
mode = "realtime"
[[faults]]
kind = "corrupt_crc"
frame = "FT_Data"
every = 100
[limits]
max_rms_fn_ratio = 0.3
''', "x.toml", frames={"FT_Data"})
    assert sc.transport == "socketcan:vcan0" and sc.transport_kind == "socketcan"
    assert sc.workpiece["outline"]["points_mm"][1] == [60.0, 0.0]
    assert sc.faults[0] == {"kind": "corrupt_crc", "at_s": 0.0, "frame": "FT_Data", "every": 100, "count": 0}
    assert sc.firmware_params["vt_set"] == pytest.approx(-0.020)  # cw
    assert sc.firmware_params["trk_len"] == pytest.approx(0.25)
    assert sc.firmware_params["kp_f"] == 0.4 and sc.firmware_params["ilc_lambda"] == 0.2


def test_not_toml():
    bad('[workpiece\nname = "C"\n', "not valid TOML", "line 1")


def test_unknown_top_level_key():
    bad('sed = 3\n' + MIN, "`sed`", "unknown key", "seed", "[task]")
    # TOML: a key after [workpiece] belongs to it, and is refused there
    bad(MIN + 'seed = 3\n', "`workpiece.seed`", "unknown key")


def test_unknown_key_in_section():
    bad(MIN + '[task]\nvelocty_mm_s = 3\n', "`task.velocty_mm_s`", "unknown key", "velocity_mm_s")


def test_wrong_type():
    bad(MIN + '[task]\nforce_n = "20"\n', "`task.force_n`", "'20'", "a number")
    bad(MIN + '[task]\nrepetitions = 2.5\n', "`task.repetitions`", "2.5", "an integer")
    bad(MIN + '[ilc]\nenabled = 1\n', "`ilc.enabled`", "true or false")
    bad('workpiece = 3\n', "`workpiece`", "must be a table")


def test_out_of_range():
    m = bad(MIN + '[task]\nforce_n = 0\n', "`task.force_n`", "value 0 ", "0 < value <= 60", "[N]")
    assert "not allowed" in m
    bad(MIN + '[task]\nrepetitions = 101\n', "`task.repetitions`", "101", "1 <= value <= 100")
    bad(MIN + '[ilc]\nmemory = 1.5\n', "`ilc.memory`", "1.5", "0 <= value <= 1")
    bad('seed = -1\n' + MIN, "`seed`", "-1")
    bad(MIN + '[task]\nvelocity_mm_s = nan\n', "`task.velocity_mm_s`", "nan")


def test_bad_choice_lists_allowed_values():
    bad('[workpiece]\nname = "G"\n', "`workpiece.name`", "'G'", "'A', 'B', 'C', 'D', 'E', 'F'")
    bad(MIN + '[timing]\nmode = "fast"\n', "`timing.mode`", "'fast'", "'lockstep', 'realtime'")
    bad(MIN + '[controller]\nmode = "pid"\n', "`controller.mode`", "'pid'", "'hybrid'", "'impedance'")


def test_transport():
    bad('transport = "can0"\n' + MIN, "`transport`", "'can0'", "'lcm'", "'loopback'", "'socketcan:<interface>'")
    bad('transport = "socketcan:"\n' + MIN, "`transport`")
    assert parse('transport = "lcm:udpm://239.255.76.68:7668?ttl=0"\n' + MIN, "x").transport.endswith("7668?ttl=0")
    assert parse('transport = "loopback"\n' + MIN, "x").transport == "loopback"


def test_timing_cpu():
    from hil.runner import procs
    bad(MIN + '[timing]\ncpu = "fast"\n', "`timing.cpu`", "'fast'", "'auto', 'none' or a CPU number")
    bad(MIN + '[timing]\ncpu = 1\n', "`timing.cpu`", "a string")
    allowed = sorted(os.sched_getaffinity(0))
    lcm = parse('transport = "lcm"\n' + MIN, "x")
    assert lcm.timing["cpu"] == "auto"
    cpu = procs.session_cpu(lcm)  # auto, lockstep over the tunnel: pinned to an allowed CPU
    assert cpu in allowed
    assert procs.common_args(lcm)[-2:] == ["--cpu", str(cpu)]
    # auto, lockstep in process: scara-sil's two threads on one allowed CPU as well
    assert procs.session_cpu(parse('transport = "loopback"\n' + MIN, "x")) in allowed
    # auto in real time: pinned as well (docs/realtime.md), with --rt-priority
    assert procs.session_cpu(parse('transport = "loopback"\n' + MIN + '[timing]\nmode = "realtime"\n', "x")) in allowed
    rt = parse('transport = "lcm"\n' + MIN + '[timing]\nmode = "realtime"\n', "x")
    assert procs.session_cpu(rt) in allowed and procs.common_args(rt)[-2:] == ["--cpu", str(procs.session_cpu(rt))]
    # SCHED_FIFO: the firmware at rt_priority, the plant one below (its physics never delays the tick)
    assert [procs.rt_args(rt, r) for r in ("firmware", "plant", "sil")] == [
        ["--rt-priority", "80"], ["--rt-priority", "79"], ["--rt-priority", "80"]]
    assert procs.rt_args(parse('transport = "lcm"\n' + MIN + '[timing]\nmode = "realtime"\nrt_priority = 0\n', "x"),
                         "firmware") == []
    assert procs.rt_args(lcm, "firmware") == []  # lockstep
    assert procs.session_cpu(parse('transport = "lcm"\n' + MIN + '[timing]\ncpu = "none"\n', "x")) is None
    assert "--cpu" not in procs.common_args(parse('transport = "lcm"\n' + MIN + '[timing]\ncpu = "none"\n', "x"))
    mine = parse('transport = "loopback"\n' + MIN + f'[timing]\ncpu = "{allowed[-1]}"\n', "x")
    assert procs.session_cpu(mine) == allowed[-1]
    gone = parse('transport = "lcm"\n' + MIN + '[timing]\ncpu = "4000"\n', "x")
    with pytest.raises(RuntimeError, match="timing.cpu = 4000: CPU 4000 is not available"):
        procs.session_cpu(gone)


def test_workpiece_exactly_one_source():
    bad("seed = 1\n", "`workpiece`", "missing")
    bad('[workpiece]\nname = "C"\noutline = { kind = "circle", radius_mm = 40 }\n', "`workpiece`",
        "exactly one of", "name, outline")
    bad('[workpiece]\nx_mm = 300\ny_mm = 0\n', "`workpiece`", "exactly one of", "none")


def test_user_workpiece_needs_pose_and_valid_outline():
    bad('[workpiece]\noutline = { kind = "circle", radius_mm = 40 }\n', "`workpiece.x_mm`", "pose")
    ok = '[workpiece]\nx_mm = 350\ny_mm = 0\n'
    bad(ok + 'outline = { kind = "circle" }\n', "`workpiece.outline.radius_mm`", "missing", "'circle'")
    bad(ok + 'outline = { kind = "circle", radius_mm = 40, a_mm = 3 }\n', "`workpiece.outline.a_mm`", "not allowed")
    bad(ok + 'outline = { kind = "star" }\n', "`workpiece.outline.kind`", "'star'", "'polygon', 'circle', 'ellipse'")
    bad(ok + 'outline = { kind = "polygon", points_mm = [[0, 0], [1, 1]] }\n', "`workpiece.outline.points_mm`",
        "at least 3 points")
    bad(ok + 'outline = { kind = "polygon", points_mm = [[0, 0], [1, 1], ["a", 2]] }\n',
        "`workpiece.outline.points_mm`")
    bad(ok + 'outline = { kind = "circle", radius_mm = 40, colour = 1 }\n', "`workpiece.outline.colour`", "unknown key")
    bad(ok + 'mjcf = "no/such/file.xml"\n', "`workpiece.mjcf`", "no such file")
    bad('[workpiece]\nname = "C"\nmaterial = "wood"\n', "`workpiece.material`", "paper workpiece")


def test_exclusive_and_paired_keys():
    bad(MIN + '[task]\nlaps = 1\nlength_mm = 100\n', "`task.length_mm`", "laps")
    bad(MIN + '[start]\nx_mm = 300\n', "`start.y_mm`", "together")
    bad(MIN + '[start]\nx_mm = 700\ny_mm = 0\n', "`start.x_mm`", "700")
    bad(MIN + '[start]\nx_mm = 600\ny_mm = 300\n', "`start.x_mm`", "from the base", "655 mm")


def test_faults():
    bad(MIN + '[[faults]]\nat_s = 1\n', "`faults[0].kind`", "missing", "'kill_plant'")
    bad(MIN + '[[faults]]\nkind = "explode"\n', "`faults[0].kind`", "'explode'", "'corrupt_crc'")
    bad(MIN + '[[faults]]\nkind = "corrupt_crc"\n', "`faults[0].frame`", "missing")
    bad(MIN + '[[faults]]\nkind = "corrupt_crc"\nframe = "FT_Dat"\n', "`faults[0].frame`", "'FT_Dat'",
        "not a frame of the DBC", "FT_Data", frames={"FT_Data", "SYNC"})
    bad(MIN + '[[faults]]\nkind = "kill_plant"\nevery = 3\n', "`faults[0].every`", "not allowed")
    bad(MIN + '[[faults]]\nkind = "kill_plant"\nframe = "SYNC"\n', "`faults[0].frame`", "not allowed")
    bad(MIN + '[[faults]]\nkind = "kill_plant"\nwhen = 3\n', "`faults[0].when`", "unknown key")
    bad('transport = "loopback"\n' + MIN + '[[faults]]\nkind = "kill_plant"\n', "`faults[0].kind`", "loopback")
    bad(MIN + '[limits]\nexpect_failure = "plant"\n', "`limits.expect_failure`", "process fault")


def test_controller_params_against_the_parameter_table():
    bad(MIN + '[controller]\nparams = { kp_x = 1 }\n', "`controller.params.kp_x`", "has no parameter 'kp_x'",
        param_table=TABLE)
    bad(MIN + '[controller]\nparams = { kp_f = 1000 }\n', "`controller.params.kp_f`", "1000", "[0, 100]",
        param_table=TABLE)
    bad(MIN + '[controller]\nparams = { kp_f = "high" }\n', "`controller.params.kp_f`", "'high'", "a number")
    bad(MIN + '[controller]\nparams = { fn_set = 10 }\n', "`controller.params.fn_set`", "`task.force_n`",
        param_table=TABLE)
    bad(MIN + '[controller]\nparams = { "Kp F" = 1 }\n', "`controller.params.Kp F`", "not a parameter name")
    # a scenario key whose parameter the firmware lacks is refused, not dropped
    bad(MIN + '[ilc]\nmemory = 0.5\n', "`ilc.memory`", "has no parameter 'ilc_lambda'", param_table=TABLE)
    sc = parse(MIN, "x", param_table=TABLE, resolve_geometry=False)
    assert sc.firmware_params == {"fn_set": 20.0, "vt_set": 0.03, "ilc_enable": 1, "ilc_gain": 0.5}
    # with the geometry resolved, start_x etc. are parameters too, and TABLE lacks them
    bad(MIN, "`start.x_mm`", "has no parameter 'start_x'", param_table=TABLE, resolve_geometry=True)


def test_start_pose_and_length_derived_from_the_workpiece():
    sc = parse('[workpiece]\nname = "C"\n', "x")
    from hil.runner import workpiece as W
    o = W.outline_of(sc.workpiece)
    cx, cy = o["x_mm"], o["y_mm"]
    # on the ray centre -> base, 45 mm radius + 4 mm ball + 10 mm standoff from the centre
    d = math.hypot(sc.start["x_mm"] - cx, sc.start["y_mm"] - cy)
    assert d == pytest.approx(59.0, abs=1e-2)
    cross = cx * sc.start["y_mm"] - cy * sc.start["x_mm"]
    assert abs(cross) / math.hypot(cx, cy) < 0.1  # [mm] on the line through the base and the centre
    assert math.hypot(sc.start["x_mm"], sc.start["y_mm"]) < math.hypot(cx, cy)
    # approach points from the start to the centre
    ang = math.degrees(math.atan2(cy - sc.start["y_mm"], cx - sc.start["x_mm"]))
    assert sc.start["approach_deg"] == pytest.approx(ang, abs=0.01)
    # a square of side 100 with fillet 10: 400 - 8*10 + 2*pi*10 (fillets) + 2*pi*4 (ball)
    sq = parse('[workpiece]\noutline = { kind = "polygon", points_mm = [[-50, -50], [50, -50], [50, 50], [-50, 50]], '
               'fillet_mm = 10 }\nx_mm = 300\ny_mm = 0\n[task]\nlaps = 2\n', "x")
    assert sq.task["length_mm"] == pytest.approx(2 * (400 - 80 + 2 * math.pi * 10 + 2 * math.pi * 4), abs=1e-2)
    # the start pose faces the middle of the side toward the base: x = 300 - 50 - 14 mm, y = 0
    assert sq.start["x_mm"] == pytest.approx(300 - 50 - 14, abs=1e-3)
    assert sq.start["y_mm"] == pytest.approx(0.0, abs=1e-3)
    assert sq.start["approach_deg"] == pytest.approx(0.0, abs=1e-6)


def test_ilc_only_with_hybrid_mode():
    bad(MIN + '[controller]\nmode = "impedance"\n[ilc]\nenabled = true\n', "`ilc.enabled`", "'hybrid'")
    assert parse(MIN + '[controller]\nmode = "impedance"\n', "x").ilc["enabled"] is False


def test_plant_config_file(tmp_path):
    cfg = tmp_path / "my.cfg"
    cfg.write_text("j1.coulomb = 2\n")
    (tmp_path / "s.toml").write_text(MIN + '[plant]\nconfig = "my.cfg"\n')
    sc = scenario.load(str(tmp_path / "s.toml"))
    assert sc.plant["config"] == str(cfg)
    from hil.runner import procs
    a = procs.plant_args(sc, str(tmp_path))
    assert a[a.index("--plant-config") + 1] == str(cfg)
    bad(MIN + '[plant]\nconfig = "nope.cfg"\n', "`plant.config`", "no such file")
    bad(MIN + '[plant]\nfriction = 3\n', "`plant.friction`", "unknown key")


def test_missing_and_binary_files(tmp_path):
    with pytest.raises(ScenarioError, match="nope.toml: cannot read scenario file"):
        scenario.load(str(tmp_path / "nope.toml"))
    p = tmp_path / "bin.toml"
    p.write_bytes(b"\xff\xfe\x00")
    with pytest.raises(ScenarioError, match="bin.toml: not UTF-8"):
        scenario.load(str(p))


def scenario_files():
    return sorted(glob.glob(os.path.join(ROOT, "hil", "scenarios", "**", "*.toml"), recursive=True))


def test_shipped_scenarios_are_valid():
    files = scenario_files()
    assert len(files) >= 8, files
    frames = scenario.dbc_frame_names(os.path.join(ROOT, "hil", "bus", "scara.dbc"))
    names = set()
    for f in files:
        sc = scenario.load(f, frames=frames)
        assert sc.name not in names, f"duplicate scenario name {sc.name}"
        names.add(sc.name)


PAPER_SPEED = {"A": 30, "B": 30, "C": 10, "D": 20, "E": 10, "F": 30}


def test_paper_suite_is_the_papers():
    for f in glob.glob(os.path.join(ROOT, "hil", "scenarios", "paper", "*.toml")):
        sc = scenario.load(f)
        wp = sc.workpiece["name"]
        assert sc.task["repetitions"] == 10 and sc.task["force_n"] == 20.0, f
        assert sc.task["velocity_mm_s"] == PAPER_SPEED[wp], f
        assert sc.ilc["enabled"] and sc.ilc["gain"] == 0.5, f
    got = sorted(scenario.load(f).workpiece["name"] for f in glob.glob(os.path.join(ROOT, "hil", "scenarios", "paper", "*.toml")))
    assert got == list("ABCDEF")


def test_shipped_scenarios_match_the_firmware_parameter_table():
    table = params.load_table()
    if table is None or not any(k.startswith("ilc_") for k in table):
        pytest.skip("firmware/params/params.csv has no ILC parameters yet (ilc_enable, ilc_gain, ilc_lambda)")
    for f in scenario_files():
        scenario.load(f, param_table=table)


def test_every_schema_key_is_documented():
    with open(os.path.join(ROOT, "docs", "scenarios.md"), encoding="utf-8") as fh:
        doc = fh.read()
    for sec, fields in scenario.SCHEMA.items():
        for k in fields:
            assert f"`{k}`" in doc, f"docs/scenarios.md does not document [{sec}] {k}"
        if sec:
            assert f"[{sec}]" in doc or f"[[{sec}]]" in doc, sec


def test_docs_key_tables_are_generated_from_the_schema():
    from hil.runner import docgen
    with open(docgen.DOC, encoding="utf-8") as fh:
        text = fh.read()
    assert docgen.render(text) == text, "docs/scenarios.md is stale: python -m hil.runner.docgen"


def test_the_examples_in_the_docs_are_valid():
    import re
    with open(os.path.join(ROOT, "docs", "scenarios.md"), encoding="utf-8") as fh:
        blocks = re.findall(r"```toml\n(.*?)```", fh.read(), flags=re.S)
    assert len(blocks) >= 2
    frames = scenario.dbc_frame_names(os.path.join(ROOT, "hil", "bus", "scara.dbc"))
    for b in blocks:
        parse(b, "docs-example.toml", frames=frames)


def test_pil_target_needs_lockstep():
    """controller.target = "pil" (docs/pil.md) runs in lockstep only: real time is refused by name."""
    assert parse(MIN + '[controller]\ntarget = "pil"\n', "my.toml").controller["target"] == "pil"
    bad(MIN + '[controller]\ntarget = "pil"\n[timing]\nmode = "realtime"\n', "controller.target", "lockstep only")
    bad(MIN + '[controller]\ntarget = "qemu"\n', "controller.target")
