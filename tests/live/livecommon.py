"""Shared by tests/live/test_*.py: a private LCM URL, an Xvfb display, a tiny session."""
import contextlib
import os
import subprocess
import sys
import threading
import time

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
BUILD = os.environ.get("BUILD", "build")
PY = sys.executable
TINY = os.path.join(ROOT, "tests", "live", "data", "tiny.toml")
sys.path.insert(0, ROOT)
from hil.runner import procs  # noqa: E402


def free_url() -> str:
    """An LCM URL (TTL 0) on a UDP port no socket uses: concurrent tests do not hear each other."""
    return f"udpm://239.255.76.67:{procs.free_udp_port(28000, 32000, 'the live view test')}?ttl=0"


def lcm_java_dir() -> str:
    d = os.environ.get("LCM_JAVA_DIR")
    if not d:
        import lcm
        d = os.path.realpath(os.path.join(os.path.dirname(lcm.__file__), "..", "share", "java"))
    return d


def spy_classpath(extra: list[str]) -> str:
    d = lcm_java_dir()
    jars = [os.path.join(d, j) for j in ("lcm.jar", "jchart2d-3.2.2.jar", "xmlgraphics-commons-1.3.1.jar",
                                         "jide-oss-2.9.7.jar")]
    missing = [j for j in jars if not os.path.isfile(j)]
    assert not missing, f"lcm-spy's jars are missing: {missing} (the venv's lcm wheel; make deps)"
    return ":".join(jars + extra)


def spy_jar() -> str:
    j = os.environ.get("SPY_JAR") or os.path.join(ROOT, BUILD, "gen", "java", "scara_lcm_types.jar")
    assert os.path.isfile(j), f"{j} is missing (make BUILD={BUILD} spy-jar)"
    return j


@contextlib.contextmanager
def xvfb():
    """An Xvfb server on a free display; yields the DISPLAY value."""
    for n in range(90 + os.getpid() % 50, 400):
        if not os.path.exists(f"/tmp/.X11-unix/X{n}") and not os.path.exists(f"/tmp/.X{n}-lock"):
            break
    p = subprocess.Popen(["Xvfb", f":{n}", "-screen", "0", "1024x768x24", "-nolisten", "tcp"],
                         stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    try:
        t0 = time.monotonic()
        while not os.path.exists(f"/tmp/.X11-unix/X{n}"):
            assert p.poll() is None, f"Xvfb :{n} exited with {p.returncode}"
            assert time.monotonic() - t0 < 20, f"Xvfb :{n} did not start in 20 s"
            time.sleep(0.05)
        yield f":{n}"
    finally:
        p.terminate()
        try:
            p.wait(10)
        except subprocess.TimeoutExpired:
            p.kill()
            p.wait()


def run_session(out: str, *extra: str) -> subprocess.CompletedProcess:
    """The tiny lockstep session (tests/live/data/tiny.toml) into `out`."""
    r = subprocess.run([os.path.join(ROOT, "hil", "run"), TINY, "--no-build", "--build", BUILD, "--out", out,
                        "--force", "--quiet", *extra], capture_output=True, text=True, cwd=ROOT, timeout=300)
    assert r.returncode == 0, f"hil/run {' '.join(extra)} exited {r.returncode}: {r.stdout[-800:]} {r.stderr[-800:]}"
    return r


class Started:
    """A process whose output lines are collected by a thread; `ready` is set when a line
    containing `ready_text` came (or the output ended)."""

    def __init__(self, argv: list[str], ready_text: str, env: dict | None = None, **kw):
        self.p = subprocess.Popen(argv, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True, env=env,
                                  cwd=kw.pop("cwd", ROOT), **kw)
        self.lines: list[str] = []
        self.ready = threading.Event()
        self._text = ready_text
        self._t = threading.Thread(target=self._read, daemon=True)
        self._t.start()

    def _read(self):
        for ln in self.p.stdout:
            self.lines.append(ln.rstrip("\n"))
            if self._text in ln:
                self.ready.set()
        self.ready.set()

    def wait_ready(self, timeout: float = 120.0) -> None:
        assert self.ready.wait(timeout) and self.p.poll() is None, \
            f"{self.p.args[:3]} did not print '{self._text}' in {timeout:g} s:\n" + "\n".join(self.lines[-20:])

    def finish(self, timeout: float = 120.0) -> int:
        try:
            rc = self.p.wait(timeout)
        except subprocess.TimeoutExpired:
            self.p.kill()
            rc = self.p.wait()
        self._t.join(5)
        return rc


def play_log(url: str, log: str, until: "Started", times: int = 3) -> None:
    """Plays an LCM log onto `url` with the venv's lcm-logplayer (at 1x: a lockstep log's time
    stamps are simulated time), again until `until` has exited, at most `times` times."""
    player = os.path.join(os.path.dirname(PY), "lcm-logplayer")
    for _ in range(times):
        subprocess.run([player, "-l", url, log], stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, timeout=60)
        if until.p.poll() is not None:
            return
        time.sleep(0.5)
