"""Supervision with real child processes: crash, signal, hang, lingering, grandchildren, and the
runner itself being interrupted or killed.  After each case no process of the session is left."""
import os
import signal
import subprocess
import sys
import textwrap
import time

import pytest

from hil.runner.supervise import Proc, Supervisor, proc_state

PY = sys.executable


def alive(pid):
    st = proc_state(pid)
    return st is not None and st != "Z"


def sh(name, script, tmp_path, files=()):
    return Proc(name, ["bash", "-c", script], str(tmp_path / f"{name}.log"), [str(tmp_path / f) for f in files])


def run(procs, **kw):
    kw.setdefault("hang_timeout_s", 3.0)
    kw.setdefault("poll_s", 0.02)
    sup = Supervisor(procs, **kw)
    t0 = time.monotonic()
    fail = sup.run()
    return sup, fail, time.monotonic() - t0


def all_gone(sup):
    for p in sup.procs:
        assert p.popen.returncode is not None
        assert not alive(p.popen.pid), f"{p.name} (pid {p.popen.pid}) still alive"
        # nothing left in its process group either
        out = subprocess.run(["pgrep", "-g", str(p.popen.pid)], capture_output=True, text=True).stdout.split()
        assert out == [], f"process group of {p.name} still has {out}"


def test_both_exit_zero(tmp_path):
    sup, fail, _ = run([sh("plant", "echo plant up; sleep 0.3", tmp_path),
                        sh("firmware", "echo fw up; sleep 0.2", tmp_path)])
    assert fail is None
    assert [p.exit for p in sup.procs] == [0, 0]
    assert (tmp_path / "plant.log").read_text() == "plant up\n"
    all_gone(sup)


def test_crash_of_one_ends_the_other_with_the_reason(tmp_path):
    sup, fail, dt = run([sh("plant", "sleep 30", tmp_path),
                         sh("firmware", "echo 'sup: fault 3 (stale encoder)' >&2; sleep 0.2; exit 3", tmp_path)])
    assert fail["process"] == "firmware"
    assert "firmware exited with status 3" in fail["reason"]
    assert "stale encoder" in fail["reason"]  # its last output
    assert "plant still running" in fail["reason"]
    assert dt < 5
    assert sup.by_name("plant").signal == "SIGTERM"
    all_gone(sup)


def test_killed_by_a_signal(tmp_path):
    sup, fail, _ = run([sh("plant", "sleep 0.2; kill -SEGV $$", tmp_path), sh("firmware", "sleep 30", tmp_path)])
    assert fail["process"] == "plant" and "killed by SIGSEGV" in fail["reason"]
    all_gone(sup)


def test_hang_is_detected_and_named(tmp_path):
    # the firmware keeps writing its log; the plant writes once and then goes silent
    fw = sh("firmware", "while true; do echo tick >> $0; sleep 0.05; done", tmp_path)
    fw.argv.append(str(tmp_path / "fw.progress"))
    fw.progress_files = [str(tmp_path / "fw.progress")]
    sup, fail, dt = run([sh("plant", "echo started; sleep 60", tmp_path), fw], hang_timeout_s=2.0)
    assert fail["process"] == "plant"
    assert "plant hung: no progress for 2." in fail["reason"]
    assert 2.0 <= dt < 10.0
    all_gone(sup)


def test_a_stopped_process_is_a_hang_and_is_still_ended(tmp_path):
    sup = Supervisor([sh("plant", "while true; do echo x; sleep 0.05; done", tmp_path),
                      sh("firmware", "while true; do echo y; sleep 0.05; done", tmp_path)],
                     hang_timeout_s=2.0, poll_s=0.02)
    done = []

    def poll(s):
        if not done and time.monotonic() - s.t0 > 0.3:
            done.append(1)
            s.inject("plant", signal.SIGSTOP, "hang_plant at t = 0.3 s")

    sup.on_poll = poll
    fail = sup.run()
    assert fail["process"] == "plant" and "hung" in fail["reason"] and "state T" in fail["reason"]
    assert "injected fault: hang_plant" in fail["reason"]
    all_gone(sup)


def test_injected_kill_is_reported_as_injected(tmp_path):
    sup = Supervisor([sh("plant", "sleep 30", tmp_path), sh("firmware", "sleep 30", tmp_path)], poll_s=0.02)
    sup.on_poll = lambda s: s.inject("plant", signal.SIGKILL, "kill_plant at t = 0 s") if not s.by_name("plant").injected else None
    fail = sup.run()
    assert fail == {"process": "plant",
                    "reason": fail["reason"]} and fail["reason"].startswith("plant was killed by SIGKILL (injected fault: kill_plant")
    all_gone(sup)


def test_a_process_that_lingers_after_the_other_ended(tmp_path):
    sup, fail, dt = run([sh("plant", "sleep 30", tmp_path), sh("firmware", "sleep 0.1", tmp_path)],
                        exit_grace_s=0.5)
    assert fail["process"] == "plant" and "still running 0.5 s after firmware ended" in fail["reason"]
    all_gone(sup)


def test_grandchildren_are_ended_too(tmp_path):
    pidfile = tmp_path / "gc.pid"
    sup, fail, _ = run([sh("plant", f"sleep 300 & echo $! > {pidfile}; sleep 0.3; exit 1", tmp_path),
                        sh("firmware", "sleep 30", tmp_path)])
    assert fail["process"] == "plant"
    gc = int(pidfile.read_text())
    time.sleep(0.1)
    assert not alive(gc), "the plant's own child survived"
    all_gone(sup)


def test_process_that_ignores_sigterm_is_killed(tmp_path):
    sup, fail, dt = run([sh("plant", "trap '' TERM; sleep 30 & wait; sleep 30", tmp_path),
                         sh("firmware", "sleep 0.1; exit 2", tmp_path)], term_grace_s=0.5)
    assert fail["process"] == "firmware"
    assert sup.by_name("plant").signal == "SIGKILL"
    all_gone(sup)


def test_missing_binary_is_a_clear_error(tmp_path):
    sup = Supervisor([Proc("plant", [str(tmp_path / "no-such-plant")], str(tmp_path / "p.log"))])
    with pytest.raises(RuntimeError, match="cannot start plant .*no-such-plant"):
        sup.run()


RUNNER = textwrap.dedent("""
    import sys, time
    sys.path.insert(0, {root!r})
    from hil.runner.supervise import Proc, Supervisor
    procs = [Proc("plant", ["bash", "-c", "sleep 300 & echo $! >> {pids}; wait"], {log1!r}),
             Proc("firmware", ["bash", "-c", "echo $$ >> {pids}; sleep 300"], {log2!r})]
    sup = Supervisor(procs, hang_timeout_s=100)
    def poll(s):
        if not getattr(s, "told", False):
            s.told = True
            print(" ".join(str(p.popen.pid) for p in s.procs), flush=True)
    sup.on_poll = poll
    fail = sup.run()
    print("FAIL", fail, flush=True)
    sys.exit(1 if fail else 0)
""")


def start_runner(tmp_path):
    root = os.path.abspath(os.path.join(os.path.dirname(__file__), "..", ".."))
    pids = tmp_path / "pids"
    code = RUNNER.format(root=root, pids=pids, log1=str(tmp_path / "p.log"), log2=str(tmp_path / "f.log"))
    r = subprocess.Popen([PY, "-c", code], stdout=subprocess.PIPE, text=True)
    leaders = [int(x) for x in r.stdout.readline().split()]
    deadline = time.monotonic() + 5
    while time.monotonic() < deadline and (not pids.exists() or len(pids.read_text().split()) < 2):
        time.sleep(0.02)
    inner = [int(x) for x in pids.read_text().split()]
    return r, leaders + inner


@pytest.mark.parametrize("sig", [signal.SIGINT, signal.SIGTERM])
def test_runner_interrupted_ends_the_session(tmp_path, sig):
    r, pids = start_runner(tmp_path)
    assert all(alive(p) for p in pids)
    r.send_signal(sig)
    out, _ = r.communicate(timeout=10)
    assert r.returncode == 1
    assert f"runner interrupted by {signal.Signals(sig).name}" in out
    time.sleep(0.1)
    assert [p for p in pids if alive(p)] == []


def test_runner_killed_with_sigkill_leaves_no_orphans(tmp_path):
    r, pids = start_runner(tmp_path)
    r.kill()
    r.wait(timeout=5)
    # the direct children die by PR_SET_PDEATHSIG; a grandchild of the plant would be orphaned
    # (the kernel sends PDEATHSIG only to direct children), so only the children are checked
    deadline = time.monotonic() + 3
    leaders = pids[:2]
    while time.monotonic() < deadline and any(alive(p) for p in leaders):
        time.sleep(0.05)
    assert [p for p in leaders if alive(p)] == []
    for p in pids[2:]:  # clean up what PDEATHSIG does not reach (documented limit)
        try:
            os.kill(p, signal.SIGKILL)
        except ProcessLookupError:
            pass
