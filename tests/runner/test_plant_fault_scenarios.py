"""The plant-side physical faults of a scenario ([[faults]] kinds sensor_bias_step, sensor_drift,
sensor_saturation, encoder_glitch, obstacle; docs/scenarios.md): what the loader accepts and
refuses, the plant parameter file the runner writes for them, and one real session (the hidden
obstacle of hil/scenarios/test/plant-obstacle.toml: the supervisor stops before the plant's true
force reaches the limit)."""
import os

import numpy as np
import pytest

from hil.runner import procs, telemetry
from hil.runner.scenario import ScenarioError, parse

from test_sessions import session

MIN = '[workpiece]\nname = "C"\n'


def bad(text, *fragments):
    with pytest.raises(ScenarioError) as ei:
        parse(text, "my.toml", resolve_geometry=False)
    for f in fragments:
        assert f in str(ei.value), (f, str(ei.value))


def lines(text, tmp_path):
    sc = parse(MIN + text, "my.toml", resolve_geometry=False)
    p = procs.plant_config_file(sc, str(tmp_path))
    with open(p, encoding="utf-8") as fh:
        return [ln for ln in fh.read().splitlines() if not ln.startswith("#")]


def test_each_plant_fault_becomes_its_plant_parameters(tmp_path):
    assert lines('[[faults]]\nkind = "sensor_bias_step"\nat_s = 2.5\nfx = -15\n', tmp_path) == [
        "fault.bias_at_s = 2.5", "fault.bias_step_x = -15", "fault.bias_step_y = 0"]
    assert lines('[[faults]]\nkind = "sensor_drift"\nat_s = 1\nfy = 0.5\n', tmp_path) == [
        "fault.bias_at_s = 1", "fault.bias_drift_x = 0", "fault.bias_drift_y = 0.5"]
    assert lines('[[faults]]\nkind = "sensor_saturation"\nat_s = 3\nduration_s = 0.1\n', tmp_path) == [
        "fault.sat_at_s = 3", "fault.sat_for_s = 0.1"]
    assert lines('[[faults]]\nkind = "encoder_glitch"\nat_s = 3\njoint = 2\ncounts = -5000\n', tmp_path) == [
        "fault.enc_at_s = 3", "fault.enc_joint = 2", "fault.enc_counts = -5000", "fault.enc_ticks = 1"]
    assert lines('[[faults]]\nkind = "obstacle"\nradius_mm = 4\nat_deg = 150\n', tmp_path) == [
        "fault.obstacle_r = 0.004", "fault.obstacle_deg = 150"]
    # no plant fault: no file, plant.config as it is
    sc = parse(MIN + '[[faults]]\nkind = "kill_plant"\nat_s = 1\n', "my.toml", resolve_geometry=False)
    assert procs.plant_config_file(sc, str(tmp_path)) is None


def test_plant_faults_keep_plant_config_with_its_model_path_absolute(tmp_path):
    cfg = tmp_path / "my.cfg"
    cfg.write_text("contact.k_iron = 300000\nmodel.scara = models/arm.xml  # mine\n")
    sc = parse(MIN + f'[plant]\nconfig = "{cfg}"\n[[faults]]\nkind = "obstacle"\n', "my.toml",
               resolve_geometry=False)
    out = tmp_path / "session"
    out.mkdir()
    text = open(procs.plant_config_file(sc, str(out)), encoding="utf-8").read()
    assert "contact.k_iron = 300000\n" in text
    assert f"model.scara = {tmp_path / 'models' / 'arm.xml'}\n" in text
    assert "fault.obstacle_r = 0.005\n" in text


def test_plant_fault_keys_are_checked():
    bad(MIN + '[[faults]]\nkind = "sensor_saturation"\nradius_mm = 3\n', "`faults[0].radius_mm`",
        "not allowed for kind = 'sensor_saturation'", "at_s, duration_s")
    bad(MIN + '[[faults]]\nkind = "obstacle"\nat_s = 3\n', "`faults[0].at_s`", "radius_mm, at_deg")
    bad(MIN + '[[faults]]\nkind = "kill_plant"\ncounts = 3\n', "`faults[0].counts`", "not allowed")
    bad(MIN + '[[faults]]\nkind = "drop_frame"\nframe = "FT_Data"\nfx = 3\n', "`faults[0].fx`", "not allowed")
    bad(MIN + '[[faults]]\nkind = "sensor_bias_step"\nfx = 80\n', "`faults[0].fx`", "80")
    bad(MIN + '[[faults]]\nkind = "obstacle"\nradius_mm = 0\n', "`faults[0].radius_mm`")
    bad(MIN + '[[faults]]\nkind = "sensor_bias_step"\n[[faults]]\nkind = "sensor_drift"\n',
        "`faults[1].kind`", "a second sensor_bias fault")


def test_hidden_obstacle_session_stops_before_the_true_force_reaches_the_limit(tmp_path):
    r, doc = session(tmp_path, "plant-obstacle", roles=("sil",))
    assert r.returncode == 0, r.stdout[-3000:] + r.stderr[-3000:]
    out = tmp_path / "plant-obstacle"
    assert "fault.obstacle_r = 0.005" in (out / procs.F_PLANT_CFG).read_text()
    tr = telemetry.read_trace([str(out / procs.F_TRUTH), str(out / procs.F_TELEMETRY)])
    faults = set(int(f) for f in tr["fault"] if f)
    assert faults and faults <= {15, 16}, faults  # COLLISION, FORCE_PRED
    assert np.nanmax(tr["fn_true"]) < 60.0, np.nanmax(tr["fn_true"])


def test_delay_and_reorder_frame_faults_reach_the_sender():
    """delay_frame carries its delay_ticks to the sending process (the plant sends FT_Data, the
    firmware SYNC); reorder_frame has none; delay_ticks is refused on any other kind."""
    senders = {"FT_Data": "FTSensor", "SYNC": "Controller"}
    sc = parse(MIN + '[[faults]]\nkind = "delay_frame"\nframe = "FT_Data"\nat_s = 0.5\ndelay_ticks = 3\n'
               '[[faults]]\nkind = "reorder_frame"\nframe = "SYNC"\nevery = 7\n', "my.toml",
               resolve_geometry=False)
    assert procs.fault_args(sc, senders, "plant") == ["--fault", "delay_frame:FT_Data:every=1:count=0:from=0.5:delay=3"]
    assert procs.fault_args(sc, senders, "firmware") == ["--fault", "reorder_frame:SYNC:every=7:count=0:from=0"]
    bad(MIN + '[[faults]]\nkind = "drop_frame"\nframe = "FT_Data"\ndelay_ticks = 2\n',
        "`faults[0].delay_ticks`", "only delay_frame")
    bad(MIN + '[[faults]]\nkind = "delay_frame"\nframe = "FT_Data"\ndelay_ticks = 9\n', "`faults[0].delay_ticks`")
