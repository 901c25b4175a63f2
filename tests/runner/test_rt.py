"""Real-time sessions (docs/realtime.md, issue 18 "real time that holds"): the report says what
each process asked for (SCHED_FIFO, locked memory, CPU) and what it was granted and why not,
gives the wake-up latency p50/p99/max of the firmware and the plant, and counts the deadline
misses exactly as the firmware's own log does, each in the telemetry record of the tick that
missed (the report counted one fewer than the log: a tick's miss was counted after its record
had been written)."""
import json
import os
import re
import signal
import subprocess
import time

import numpy as np

from hil.runner import realtime, report, scenario, telemetry

ROOT = os.path.abspath(os.path.join(os.path.dirname(__file__), "..", ".."))
BUILD = os.environ.get("BUILD", "build")
SCEN = os.path.join(ROOT, "hil", "scenarios", "test")


def _pid_of(prog, folder):
    """The pid of the session's process `prog` (its command line names the session folder)."""
    for d in os.listdir("/proc"):
        if not d.isdigit():
            continue
        try:
            with open(f"/proc/{d}/cmdline", "rb") as fh:
                argv = fh.read().split(b"\0")
        except OSError:
            continue
        if argv and os.path.basename(argv[0].decode(errors="replace")) == prog and \
                any(folder.encode() in a for a in argv):
            return int(d)
    return None


def _ticks_logged(path):
    try:
        return os.path.getsize(path) // 1000  # ~1.1 kB per telemetry event
    except OSError:
        return 0


def test_realtime_report_has_scheduling_jitter_and_the_logs_miss_count(tmp_path):
    out = tmp_path / "rt"
    p = subprocess.Popen([os.path.join(ROOT, "hil", "run"), os.path.join(SCEN, "realtime-lcm.toml"), "--out", str(out),
                          "--build", BUILD], stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                         env=dict(os.environ, HIL_PYTHON=os.path.join(ROOT, ".venv", "bin", "python")))
    # stop the firmware for 30 ms once it runs (~1.5 s in): at least 25 ticks then wake a whole
    # period or more late and miss their deadline, whatever the machine's load
    stopped = False
    t0 = time.monotonic()
    while p.poll() is None and time.monotonic() - t0 < 120:
        if not stopped and _ticks_logged(out / "telemetry.lcmlog") > 1500:
            pid = _pid_of("scara-fc", str(out))
            if pid is not None:
                os.kill(pid, signal.SIGSTOP)
                time.sleep(0.03)
                os.kill(pid, signal.SIGCONT)
                stopped = True
        time.sleep(0.005)
    so, se = p.communicate(timeout=120)
    assert stopped, "the firmware was never stopped: " + so[-2000:] + se[-2000:]
    doc = json.loads((out / "report.json").read_text())
    assert report.validate(doc) == []
    rt = doc["realtime"]
    assert rt is not None and rt["tick_us"] == 1000
    # requested and granted, per process; what was not granted says why
    for role in ("firmware", "plant"):
        pr = rt["processes"][role]
        req = pr["requested"]
        want = 80 if role == "firmware" else 79  # the plant one below the firmware
        assert {k: req[k] for k in ("policy", "priority", "mlock")} == {"policy": "SCHED_FIFO", "priority": want,
                                                                          "mlock": True}, pr
        assert req["cpu"] in os.sched_getaffinity(0), pr  # timing.cpu = auto pins real time too
        g = pr["granted"]
        assert g["policy"] in ("SCHED_FIFO", "SCHED_OTHER")
        if g["policy"] != "SCHED_FIFO" or not g["mlock"]:
            assert pr["not_granted"], pr
        else:
            assert g["priority"] == want and g["cpu"] == req["cpu"] and pr["not_granted"] is None
        lat = pr["latency_us"]
        assert lat["n"] > 1500 and 0 <= lat["p50_us"] <= lat["p99_us"] <= lat["max_us"], lat
        assert lat["max_us"] >= 25000, lat  # the 30 ms stop
    # the misses: telemetry = report = the firmware's own log line
    log = (out / "firmware.log").read_text()
    logged = int(re.findall(r"deadline misses (\d+), max jitter", log)[-1])
    assert rt["deadline_misses"] == rt["deadline_misses_log"] == logged == doc["telemetry"]["deadline_misses"]
    assert logged >= 25, logged
    # the stop is a stall of 30 ms or more; every late tick belongs to a stall
    st = rt["stalls"]
    assert st["events"] >= 1 and st["longest_ms"] >= 25 and st["late_ticks"] >= 25 and st["total_s"] >= 0.025, st
    assert all(f["max_latency_us_before"] >= 0 for f in rt["faults"])
    chk = {c["name"]: c for c in doc["checks"]}
    assert chk["deadline_misses_log"]["passed"], chk["deadline_misses_log"]
    # each miss in the record of the tick that missed: a tick that woke a whole period late
    # cannot have sent its command before the next SYNC's instant
    tr = telemetry.read_trace([str(out / "telemetry.lcmlog")])
    inc = np.diff(np.concatenate([[0], tr["deadline_misses"]]))
    late = tr["jitter_us"] >= 1000
    assert late.sum() >= 25
    assert np.all(inc[late] == 1), np.nonzero(late & (inc != 1))[0][:10]
    assert set(np.unique(inc)) <= {0, 1}
    # the logs, written by their writer threads in real time (hil/bus/logwriter.h), are whole
    assert doc["telemetry"]["gaps"] == 0 and doc["telemetry"]["truncated_logs"] == []
    assert len(tr) == rt["processes"]["firmware"]["log_latency_us"]["n"]
    assert (out / "bus.candump").read_text().count("\n") >= 3 * len(tr)
    # report.md and the console say it too
    md = (out / "report.md").read_text()
    assert "## Real time" in md and "Deadline misses: **%d**" % logged in md and "p99" in md
    assert "real time, firmware: requested SCHED_FIFO 80" in so and f"deadline misses {logged}" in so


def test_lockstep_reports_have_no_realtime_object():
    sc = scenario.parse('[workpiece]\nname = "A"\n', "x.toml")
    assert realtime.summary(sc, "/nonexistent", None, 0) is None
    assert realtime.markdown(None) == [] and realtime.console(None) == []


def test_latency_quantiles_are_those_of_the_samples():
    s = realtime.stats([5, 1, 3, float("nan"), 2, 4] + [100] * 0)
    assert s == {"n": 5, "p50_us": 3.0, "p99_us": 5.0, "max_us": 5.0}
    s = realtime.stats(list(range(1, 1001)))
    assert s["p50_us"] == 500 and s["p99_us"] == 990 and s["max_us"] == 1000
    assert realtime.stats([])["p50_us"] is None
    # stalls: runs of ticks a period or more late, the first of each run the stall's length
    assert realtime.stalls([0, 1500, 500, 0, 2000, 1000, 10, float("nan")]) == {
        "events": 2, "late_ticks": 3, "total_s": 0.0035, "longest_ms": 2.0}
    assert realtime.stalls([])["events"] == 0
