#!/usr/bin/env python3
"""A stand-in for the firmware / plant processes, for the runner's own tests.

It takes exactly the command line of the process contract (docs/scenarios.md), so a test that
runs it also checks that the runner's command lines match the contract (argparse refuses
anything else with exit 2).  The firmware writes a synthetic telemetry log (tests/runner/synth.py)
in the RUNNER_TEST format; the plant writes its truth log and exits when the firmware is done
(the firmware's last log line "NMT stop" stands for the bus's NMT stop command).

FAKE_<ROLE>_MODE (ROLE = FIRMWARE or PLANT): ok | crash@T (exit 3 at simulated T s) | cutlog
(the firmware's telemetry log ends in a cut event, exit 0) | refuse (exit 2 at start-up) |
segv@T (SIGSEGV) | hang@T (stops making progress) | linger (does not exit at the end) |
child (starts a grandchild `sleep 300` first, prints its pid)
`fake_node.py firmware --check-params FILE --timing MODE` answers the runner's input check (ok,
or FAKE_FIRMWARE_REFUSE's message with exit 2).
"""
import argparse
import os
import signal
import sys
import time

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
sys.path.insert(0, os.path.abspath(os.path.join(os.path.dirname(__file__), "..", "..")))

import synth  # noqa: E402
from hil.runner import lcmlog, telemetry  # noqa: E402


def stop_seen(fw_log):
    """The fake bus's NMT stop: the fake firmware's last line in its log."""
    try:
        with open(fw_log, encoding="utf-8", errors="replace") as fh:
            return "NMT stop" in fh.read()
    except OSError:
        return False


def main():
    role = sys.argv[1]
    if role == "firmware" and "--check-params" in sys.argv:
        # the firmware's own check of the session's parameter file (hil/runner/inputs.py):
        # FAKE_FIRMWARE_REFUSE = a message to refuse it with (exit 2)
        ck = argparse.ArgumentParser(prog="fake-firmware")
        ck.add_argument("--check-params", required=True)
        ck.add_argument("--timing", required=True, choices=("lockstep", "realtime"))
        c = ck.parse_args(sys.argv[2:])
        if not os.path.isfile(c.check_params):
            print(f"fake firmware: {c.check_params}: no such file", file=sys.stderr)
            return 2
        if os.environ.get("FAKE_FIRMWARE_REFUSE"):
            print(f"scara-fc: {c.check_params}: {os.environ['FAKE_FIRMWARE_REFUSE']}", file=sys.stderr)
            return 2
        print(f"{c.check_params}: ok")
        return 0
    ap = argparse.ArgumentParser(prog=f"fake-{role}")
    ap.add_argument("--transport", required=True)
    ap.add_argument("--timing", required=True, choices=("lockstep", "realtime"))
    ap.add_argument("--seed", required=True, type=int)
    ap.add_argument("--fault", action="append", default=[])
    ap.add_argument("--cpu", type=int)  # the real nodes pin their threads; the fake only checks the form
    ap.add_argument("--rt-priority", type=int)  # real time: the real nodes ask for SCHED_FIFO
    if role == "firmware":
        ap.add_argument("--params", required=True)
        ap.add_argument("--repetitions", required=True, type=int)
        ap.add_argument("--ilc-table", required=True)
        ap.add_argument("--telemetry-log", required=True)
        ap.add_argument("--candump", required=True)
    else:
        ap.add_argument("--workpiece", required=True)
        ap.add_argument("--workpiece-pose")
        ap.add_argument("--truth-log", required=True)
        ap.add_argument("--plant-config")
        ap.add_argument("--start")
        ap.add_argument("--elbow")
    a = ap.parse_args(sys.argv[2:])
    mode = os.environ.get(f"FAKE_{role.upper()}_MODE", "ok")
    if mode == "refuse":  # a bad configuration, refused at start-up
        print(f"fake {role}: refused: bad configuration", file=sys.stderr, flush=True)
        return 2
    kind, _, at = mode.partition("@")
    at = float(at) if at else 0.0
    track_s = float(os.environ.get("FAKE_TRACK_S", "1.0"))
    print(f"fake {role}: transport {a.transport}, timing {a.timing}, seed {a.seed}, faults {a.fault}", flush=True)
    if kind == "child":
        import subprocess
        c = subprocess.Popen(["sleep", "300"])
        print(f"grandchild {c.pid}", flush=True)
    if role == "firmware":
        session = os.path.dirname(a.telemetry_log)
        if not os.path.isfile(a.params):
            print(f"fake firmware: {a.params}: no such file", file=sys.stderr)
            return 2
        cols = synth.session(reps=a.repetitions, track_s=track_s, seed=a.seed)
        w = lcmlog.Writer(a.telemetry_log)
        with open(a.candump, "w") as cd:
            cd.write("(0.000000) can0 080#00000000000000\n")
        n = len(cols["tick"])
        for i in range(n):
            t = i / 1000.0
            if kind in ("crash", "segv", "hang") and t >= at:
                w.flush()
                if kind == "crash":
                    print(f"fake firmware: fault at t = {t:.3f} s, exiting 3", file=sys.stderr, flush=True)
                    return 3
                if kind == "segv":
                    os.kill(os.getpid(), signal.SIGSEGV)
                while True:
                    time.sleep(1)
            w.write(telemetry.TEST_CHANNEL, telemetry.encode_test_record({c: cols[c][i] for c in cols}), i * 1000)
            if i % 100 == 99:  # about 10x real time
                w.flush()
                time.sleep(0.01)
        w.close()
        if kind == "cutlog":  # a last event cut short, yet exit 0
            import struct
            with open(a.telemetry_log, "ab") as fh:
                fh.write(struct.pack(">I", lcmlog.SYNC) + b"\0" * 9)
        with open(os.path.join(session, "ilc_table.bin"), "wb") as fh:
            fh.write(b"fake")
        print(f"fake firmware: {a.repetitions} repetitions done, NMT stop", flush=True)
    else:
        session = os.path.dirname(a.truth_log)
        t0 = time.monotonic()
        w = lcmlog.Writer(a.truth_log)
        n = 0
        if True:
            while not stop_seen(os.path.join(session, "firmware.log")):
                t = time.monotonic() - t0  # the fake plant has no sim clock: wall time stands in
                if kind in ("crash", "segv", "hang") and t >= at:
                    if kind == "crash":
                        print("fake plant: exiting 3", file=sys.stderr, flush=True)
                        return 3
                    if kind == "segv":
                        os.kill(os.getpid(), signal.SIGSEGV)
                    while True:
                        time.sleep(1)
                w.write("FAKE_PLANT_ALIVE", b"x" * 64, n)
                w.flush()
                n += 1
                time.sleep(0.01)
        print("fake plant: stop received", flush=True)
    if kind == "linger":
        while True:
            time.sleep(1)
    return 0


if __name__ == "__main__":
    sys.exit(main())
