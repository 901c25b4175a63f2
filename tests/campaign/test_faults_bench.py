"""make bench-faults' own logic without its sessions (hil/campaign/faults.py): the fault list
covers every kind issue 18 names on every cyclic frame, each generated campaign passes the
campaign engine's validation (`check`: the scenario schema, the runner's loader, the plant's
parameter loader), and the ILC-table comparison ignores exactly the faulted-repetition count and
the CRC."""
import os
import subprocess
import sys

from conftest import ROOT

sys.path.insert(0, ROOT)
from hil.campaign import faults as FB  # noqa: E402

BUILD = os.environ.get("BUILD", "build")


def test_every_fault_kind_on_every_cyclic_frame():
    ks = FB.kinds(1.5, 30.0, (1.0, -2.0), (0.6, 0.8))
    names = [k["name"] for k in ks]
    assert len(names) == len(set(names))
    for fr in FB.FRAMES:
        for what in ("drop", "repeat") + (() if fr == "SYNC" else ("corrupt",)):
            assert f"{what} {fr} x{FB.BURST}" in names, (what, fr)
    for p in ("kill plant", "hang plant", "kill firmware", "hang firmware"):
        assert p in names
    plant = {f["kind"] for k in ks if k["group"] == "plant" for f in k["faults"]}
    assert plant == {"sensor_bias_step", "sensor_drift", "sensor_saturation", "encoder_glitch",
                     "drive_fault", "obstacle", "workpiece_moved"}
    # the bias steps lie along the contact normal, one raising and one lowering |F|
    steps = [f for k in ks for f in k["faults"] if f["kind"] == "sensor_bias_step"]
    assert sorted((f["fx"], f["fy"]) for f in steps) == [(-9.0, -12.0), (9.0, 12.0)]
    assert all(k["transport"] == "lcm" for k in ks if k["group"] == "process")


def test_generated_campaigns_pass_the_engines_check(tmp_path):
    table = tmp_path / "clean.ilc"
    table.write_bytes(b"\0" * 64)
    ks = FB.kinds(1.5, 30.0, (1.0, -2.0), (0.6, 0.8))
    for transport in ("loopback", "lcm"):
        sub = [k for k in ks if k.get("transport", "loopback") == transport]
        path = tmp_path / f"faults-C-{transport}.toml"
        path.write_text(FB.campaign_text(f"faults-C-{transport}", "C", str(table), sub, transport))
        r = subprocess.run([sys.executable, "-m", "hil.campaign", "check", str(path), "--build", BUILD],
                           capture_output=True, text=True, cwd=ROOT, env=dict(os.environ, PYTHONPATH=ROOT),
                           timeout=300)
        assert r.returncode == 0, r.stdout + r.stderr
        assert f"{len(sub)} rows" in r.stdout, r.stdout


def test_table_comparison_ignores_only_the_faulted_count_and_the_crc():
    before = bytes(range(100))
    faulted = bytearray(before)
    faulted[36] ^= 1  # repetitions faulted + 1
    faulted[-1] ^= 0x5A  # its CRC
    assert FB.table_same(before, bytes(faulted))
    for i in (0, 35, 40, 95):  # the header before the count, a cell, the byte before the CRC
        polluted = bytearray(faulted)
        polluted[i] ^= 1
        assert not FB.table_same(before, bytes(polluted)), i
    assert not FB.table_same(before, before[:-1])
