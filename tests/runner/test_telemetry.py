"""The telemetry reader against logs written by the LCM library itself (lcm-gen's Python types,
lcm.EventLog): bulk decoding, fingerprint check, truth join, content hash."""
import os
import shutil
import subprocess
import sys

import numpy as np
import pytest

from hil.runner import lcmlog, lcmtype, telemetry

ROOT = os.path.abspath(os.path.join(os.path.dirname(__file__), "..", ".."))
LCM_DIR = os.path.join(ROOT, "hil", "lcm")
lcm = pytest.importorskip("lcm", reason="the lcm Python package (tools/requirements.txt) is needed")


@pytest.fixture(scope="module")
def gen(tmp_path_factory):
    exe = shutil.which("lcm-gen") or os.path.join(os.path.dirname(sys.executable), "lcm-gen")
    d = tmp_path_factory.mktemp("lcmpy")
    subprocess.run([exe, "-p", "--ppath", str(d), os.path.join(LCM_DIR, "telemetry_t.lcm"),
                    os.path.join(LCM_DIR, "plant_truth_t.lcm")], check=True)
    sys.path.insert(0, str(d))
    from scara import plant_truth_t, telemetry_t
    return telemetry_t, plant_truth_t


def test_fingerprint_is_lcm_gens(gen):
    telemetry_t, plant_truth_t = gen
    for cls, name in ((telemetry_t, "telemetry_t"), (plant_truth_t, "plant_truth_t")):
        t = lcmtype.LcmStruct(os.path.join(LCM_DIR, f"{name}.lcm"))
        assert t.fingerprint.to_bytes(8, "big") == cls._get_packed_fingerprint()
        assert t.dtype.itemsize == len(cls().encode())


def write_log(path, gen, n=300, gap_at=None, seed=0):
    telemetry_t, plant_truth_t = gen
    rng = np.random.default_rng(seed)
    log = lcm.EventLog(path, "w", overwrite=True)
    want = []
    for i in range(n):
        if gap_at is not None and i == gap_at:
            continue
        m = telemetry_t()
        m.utime = 10**15 + i * 1000 + int(rng.integers(0, 50))  # wall clock: differs run to run
        m.tick, m.rep, m.phase = i, 1 + i // 150, 2 if i % 150 > 20 else 1
        m.q = [0.1 + i * 1e-4, 1.5]
        m.fn, m.fn_ref, m.fn_ilc = 20.0 + 0.01 * i, 20.5, 0.5
        m.vt, m.vt_ref, m.theta = 0.029, 0.03, 0.3
        m.crc_errors = i // 100
        m.alive_errors = i // 50
        m.exec_us = float(rng.uniform(5, 9))
        log.write_event(m.utime, "SCARA_TELEMETRY", m.encode())
        t = plant_truth_t()
        t.tick = i
        t.in_contact = True
        t.contact_force = [3.0, 4.0]
        t.contact_normal = [0.6, 0.8]
        t.tip = [0.3, -0.2]
        log.write_event(m.utime, "SCARA_TRUTH", t.encode())
        want.append(m)
    log.close()
    return want


def test_bulk_decoding_equals_the_lcm_classes(tmp_path, gen):
    p = str(tmp_path / "t.lcmlog")
    want = write_log(p, gen)
    tr = telemetry.read_trace([p])
    assert len(tr) == 300 and tr.tick_gaps() == 0
    assert np.array_equal(tr["tick"], [m.tick for m in want])
    assert np.array_equal(tr["q1"], [m.q[0] for m in want])
    assert np.allclose(tr["fn"], [m.fn for m in want])
    assert np.allclose(tr["fn_ref"], 20.0) and np.allclose(tr["fn_cmd"], 20.5)  # nominal = cmd - ilc
    assert tr["alive_errors"][-1] == 299 // 50 and tr["crc_errors"][-1] == 2
    # truth: force ON the probe along the outward normal = 3*0.6 + 4*0.8 = 5 N pressing
    assert np.allclose(tr["fn_true"], 5.0) and np.allclose(tr["x_true"], 0.3)


def test_gap_in_the_log_is_counted(tmp_path, gen):
    p = str(tmp_path / "t.lcmlog")
    write_log(p, gen, gap_at=123)
    assert telemetry.read_trace([p]).tick_gaps() == 1


def test_other_type_version_is_refused(tmp_path, gen):
    p = str(tmp_path / "t.lcmlog")
    write_log(p, gen, n=5)
    evs = lcmlog.read(p)
    bad = [lcmlog.Event(e.number, e.utime, e.channel, bytes([e.data[0] ^ 1]) + e.data[1:]) for e in evs]
    q = tmp_path / "bad.lcmlog"
    q.write_bytes(b"".join(lcmlog.encode_event(e) for e in bad))
    with pytest.raises(lcmlog.LogError, match="fingerprint .* another version of the type"):
        telemetry.read_trace([str(q)])
    q.write_bytes(b"not a log at all")
    with pytest.raises(lcmlog.LogError, match="bad sync word"):
        telemetry.read_trace([str(q)])


def test_content_hash_ignores_wall_clock_fields_only(tmp_path, gen):
    a, b, c = (str(tmp_path / f"{x}.lcmlog") for x in "abc")
    write_log(a, gen, seed=1)
    write_log(b, gen, seed=2)  # other utime and exec_us, same content
    write_log(c, gen, seed=1, gap_at=7)  # other content
    ha, hb, hc = (telemetry.content_hash([p]) for p in (a, b, c))
    assert ha == hb and ha != hc
    with open(a, "rb") as fa, open(b, "rb") as fb:
        assert fa.read() != fb.read()  # the raw files differ


def test_log_tail_follows_a_growing_file(tmp_path):
    p = tmp_path / "g.lcmlog"
    evs = [lcmlog.Event(i, i, "X", bytes([i]) * 10) for i in range(5)]
    raw = b"".join(lcmlog.encode_event(e) for e in evs)
    tail = lcmlog.LogTail(str(p))
    assert tail.poll() == []
    p.write_bytes(raw[:50])
    got = tail.poll()
    with open(p, "ab") as fh:
        fh.write(raw[50:])
    got += tail.poll()
    assert got == evs


def test_log_cut_short_by_a_killed_writer(tmp_path, gen):
    p = tmp_path / "t.lcmlog"
    write_log(str(p), gen, n=50)
    p.write_bytes(p.read_bytes()[:-5])  # the writer died inside its last event
    with pytest.raises(lcmlog.LogError, match="truncated last event"):
        telemetry.read_trace([str(p)])
    cut = []
    tr = telemetry.read_trace([str(p)], truncated=cut)
    # the last event was tick 49's truth: the telemetry keeps all 50 ticks, the truth 49
    assert cut == ["t.lcmlog"] and len(tr) == 50
    assert np.isnan(tr["fn_true"][-1]) and np.all(np.isfinite(tr["fn_true"][:-1]))
