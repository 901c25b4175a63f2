"""Process supervision: start the session's processes, watch them, end them all.

Each child runs in its own process group (setsid) with PR_SET_PDEATHSIG = SIGKILL, so that
neither it nor its own children outlive the runner, even when the runner itself is killed with
SIGKILL.  The session ends
  - normally, when every process has exited with status 0;
  - with a failure naming the process and the reason when one exits non-zero or by a signal,
    makes no progress for hang_timeout_s (no output and none of its files growing), is still
    running exit_grace_s after the others ended, or the session exceeds max_wall_s;
  - when the runner gets SIGINT/SIGTERM/SIGHUP.
On every ending, each process group gets SIGTERM, then SIGKILL after term_grace_s, and is reaped.
"""
from __future__ import annotations

import ctypes
import dataclasses
import os
import signal
import subprocess
import time
from typing import Callable

PR_SET_PDEATHSIG = 1
PR_SET_CHILD_SUBREAPER = 36


def _prctl(option: int, arg: int) -> bool:
    try:
        libc = ctypes.CDLL(None, use_errno=True)
        return libc.prctl(option, arg, 0, 0, 0) == 0
    except Exception:  # noqa: BLE001 - not Linux: the process-group kill still applies
        return False


def group_members(pgid: int) -> list[int]:
    """Live (non-zombie) processes of process group pgid, from /proc."""
    out = []
    for d in os.listdir("/proc"):
        if not d.isdigit():
            continue
        try:
            with open(f"/proc/{d}/stat", encoding="ascii", errors="replace") as fh:
                f = fh.read().rsplit(")", 1)[1].split()
        except OSError:
            continue
        if int(f[2]) == pgid and f[0] != "Z":
            out.append(int(d))
    return out


def _child_setup() -> None:  # runs in the child between fork and exec
    _prctl(PR_SET_PDEATHSIG, signal.SIGKILL)
    # default signal dispositions for the child (the runner ignores/handles some)
    for s in (signal.SIGINT, signal.SIGTERM, signal.SIGHUP, signal.SIGPIPE):
        signal.signal(s, signal.SIG_DFL)


def signame(n: int) -> str:
    try:
        return signal.Signals(n).name
    except ValueError:
        return f"signal {n}"


def tail(path: str, n: int = 8, max_bytes: int = 8192) -> list[str]:
    try:
        with open(path, "rb") as fh:
            fh.seek(0, os.SEEK_END)
            size = fh.tell()
            fh.seek(max(0, size - max_bytes))
            data = fh.read().decode("utf-8", errors="replace")
    except OSError:
        return []
    return [ln for ln in data.splitlines() if ln.strip()][-n:]


def proc_state(pid: int) -> str | None:
    """The kernel's one-letter state of pid (R, S, D, T, Z, ...) or None if it is gone."""
    try:
        with open(f"/proc/{pid}/stat", encoding="ascii", errors="replace") as fh:
            return fh.read().rsplit(")", 1)[1].split()[0]
    except (OSError, IndexError):
        return None


@dataclasses.dataclass
class Proc:
    name: str
    argv: list[str]
    log: str  # stdout + stderr of the process
    progress_files: list[str] = dataclasses.field(default_factory=list)
    env: dict | None = None
    cwd: str | None = None
    popen: subprocess.Popen | None = None
    exit: int | None = None  # exit status, or None if killed by a signal / not ended
    signal: str | None = None
    ended_at: float | None = None
    last_size: int = -1
    last_progress: float = 0.0
    injected: str | None = None  # a fault the runner injected into this process

    def size(self) -> int:
        tot = 0
        for p in [self.log] + self.progress_files:
            try:
                tot += os.stat(p).st_size
            except OSError:
                pass
        return tot

    def describe_end(self) -> str:
        if self.signal is not None:
            s = f"{self.name} was killed by {self.signal}"
        else:
            s = f"{self.name} exited with status {self.exit}"
        if self.injected:
            s += f" (injected fault: {self.injected})"
        return s

    def to_report(self) -> dict:
        return {"argv": list(self.argv), "exit": self.exit, "signal": self.signal, "log": self.log,
                "pid": self.popen.pid if self.popen else None}


class Supervisor:
    def __init__(self, procs: list[Proc], *, hang_timeout_s: float = 20.0, max_wall_s: float = 3600.0,
                 exit_grace_s: float = 5.0, term_grace_s: float = 2.0, poll_s: float = 0.05,
                 on_poll: Callable[["Supervisor"], None] | None = None):
        self.procs = procs
        self.hang_timeout_s = hang_timeout_s
        self.max_wall_s = max_wall_s
        self.exit_grace_s = exit_grace_s
        self.term_grace_s = term_grace_s
        self.poll_s = poll_s
        self.on_poll = on_poll
        self.failure: dict | None = None
        self._stop_signal: int | None = None
        self.t0 = 0.0

    def by_name(self, name: str) -> Proc:
        return next(p for p in self.procs if p.name == name)

    def inject(self, name: str, sig: int, what: str) -> None:
        """Send sig to a process's group as an injected fault (recorded in its end message)."""
        p = self.by_name(name)
        p.injected = what
        if p.popen and p.popen.poll() is None:
            os.killpg(p.popen.pid, sig)

    def _fail(self, process: str | None, reason: str) -> None:
        if self.failure is None:
            self.failure = {"process": process, "reason": reason}

    def _on_signal(self, signum, _frame) -> None:
        self._stop_signal = signum

    def _start(self) -> None:
        for p in self.procs:
            os.makedirs(os.path.dirname(os.path.abspath(p.log)), exist_ok=True)
            with open(p.log, "wb") as out:
                try:
                    p.popen = subprocess.Popen(p.argv, stdin=subprocess.DEVNULL, stdout=out,
                                               stderr=subprocess.STDOUT, start_new_session=True,
                                               preexec_fn=_child_setup, env=p.env, cwd=p.cwd,
                                               close_fds=True)
                except OSError as e:
                    raise RuntimeError(f"cannot start {p.name} ({p.argv[0]}): {e.strerror}") from None
            p.last_progress = time.monotonic()

    def _reap(self, p: Proc) -> bool:
        if p.popen is None or p.ended_at is not None:
            return p.ended_at is not None
        rc = p.popen.poll()
        if rc is None:
            return False
        p.ended_at = time.monotonic()
        if rc < 0:
            p.signal = signame(-rc)
        else:
            p.exit = rc
        return True

    def _others_state(self, failed: Proc) -> str:
        now = time.monotonic()
        parts = []
        for q in self.procs:
            if q is failed or q.ended_at is not None or q.popen is None:
                continue
            st = proc_state(q.popen.pid)
            idle = now - q.last_progress
            parts.append(f"{q.name} still running (state {st}, last progress {idle:.1f} s ago)")
        return ("; " + "; ".join(parts)) if parts else ""

    def run(self) -> dict | None:
        """Run to the end; returns the failure ({process, reason}) or None."""
        old = {s: signal.signal(s, self._on_signal) for s in (signal.SIGINT, signal.SIGTERM, signal.SIGHUP)}
        self.t0 = time.monotonic()
        # orphaned grandchildren are re-parented to the runner, which reaps them at the end
        _prctl(PR_SET_CHILD_SUBREAPER, 1)
        try:
            self._start()
            self._loop()
        finally:
            self.stop_all()
            for s, h in old.items():
                signal.signal(s, h)
        return self.failure

    def _loop(self) -> None:
        while True:
            now = time.monotonic()
            if self._stop_signal is not None:
                self._fail("runner", f"runner interrupted by {signame(self._stop_signal)}")
                return
            ended = [p for p in self.procs if self._reap(p)]
            for p in ended:
                if p.exit != 0:
                    lines = tail(p.log)
                    last = (": last output: " + " | ".join(lines)) if lines else " (no output)"
                    self._fail(p.name, p.describe_end() + self._others_state(p) + last)
                    return
            if len(ended) == len(self.procs):
                return
            if ended:
                first_end = min(p.ended_at for p in ended)
                if now - first_end > self.exit_grace_s:
                    for q in self.procs:
                        if q.ended_at is None:
                            self._fail(q.name, f"{q.name} still running {self.exit_grace_s:g} s after "
                                               f"{', '.join(p.name for p in ended)} ended with status 0")
                            return
            for p in self.procs:
                if p.ended_at is not None:
                    continue
                sz = p.size()
                if sz != p.last_size:
                    p.last_size = sz
                    p.last_progress = now
            stalled = [p for p in self.procs if p.ended_at is None and
                       now - p.last_progress > self.hang_timeout_s]
            if stalled:
                p = min(stalled, key=lambda q: q.last_progress)
                st = proc_state(p.popen.pid) if p.popen else None
                what = f" (injected fault: {p.injected})" if p.injected else ""
                self._fail(p.name, f"{p.name} hung: no progress for {now - p.last_progress:.1f} s "
                                   f"(no output, its files did not grow; process state {st}){what}"
                           + ("; also stalled: " + ", ".join(q.name for q in stalled if q is not p)
                              if len(stalled) > 1 else ""))
                return
            if now - self.t0 > self.max_wall_s:
                self._fail("runner", f"session exceeded max_wall_s = {self.max_wall_s:g} s")
                return
            if self.on_poll is not None:
                self.on_poll(self)
                if self.failure is not None:
                    return
            time.sleep(self.poll_s)

    def stop_all(self) -> None:
        """SIGTERM every process group, SIGKILL after term_grace_s, reap everything."""
        live = []
        for p in self.procs:
            if p.popen is None:
                continue
            try:
                os.killpg(p.popen.pid, signal.SIGCONT)  # a stopped process cannot act on SIGTERM
                os.killpg(p.popen.pid, signal.SIGTERM)
                live.append(p)
            except ProcessLookupError:
                pass
        deadline = time.monotonic() + self.term_grace_s
        for p in live:
            while p.popen.poll() is None and time.monotonic() < deadline:
                time.sleep(0.01)
            try:
                os.killpg(p.popen.pid, signal.SIGKILL)
            except ProcessLookupError:
                pass
        for p in self.procs:
            if p.popen is not None:
                p.popen.wait()
                self._reap(p)
        # the rest of each group (children that left their parent behind): SIGKILL until empty
        deadline = time.monotonic() + self.term_grace_s + 2.0
        for p in self.procs:
            if p.popen is None:
                continue
            while group_members(p.popen.pid) and time.monotonic() < deadline:
                try:
                    os.killpg(p.popen.pid, signal.SIGKILL)
                except ProcessLookupError:
                    break
                self._reap_orphans()
                time.sleep(0.01)
        self._reap_orphans()

    @staticmethod
    def _reap_orphans() -> None:
        """Reap re-parented grandchildren (the runner is their subreaper); never blocks."""
        while True:
            try:
                pid, _ = os.waitpid(-1, os.WNOHANG)
            except ChildProcessError:
                return
            if pid == 0:
                return
